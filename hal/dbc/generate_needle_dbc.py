#!/usr/bin/python3
"""Writes needle_bus.dbc, the DBC description of every frame on the needle bus.

The layout is the one of firmware/can/codec.hpp and bus_layout.hpp (units and ranges there);
tests/hal/test_hal_dbc.cpp checks this file against the C++ encoders and decoders, and the vcan
test decodes a whole candump capture with it. Run: /usr/bin/python3 generate_needle_dbc.py
"""
import os

MASTER, TRACKER = "MASTER", "TRACKER"
DRIVES = [f"DRV{n}" for n in range(1, 8)]
TRACKER_NODE = 0x10


def sig(name, start, length, signed=False, factor=1, offset=0, lo=None, hi=None, unit="", rx=(MASTER,)):
    if lo is None:
        lo = -(2 ** (length - 1)) * factor if signed else 0
        hi = (2 ** (length - 1) - 1) * factor if signed else (2 ** length - 1) * factor
    sign = "-" if signed else "+"
    return (f' SG_ {name} : {start}|{length}@1{sign} ({factor:.12g},{offset:.12g}) '
            f'[{lo:.12g}|{hi:.12g}] "{unit}" {",".join(rx)}')


def message(can_id, name, length, sender, signals):
    return [f"BO_ {can_id} {name}: {length} {sender}"] + signals + [""]


def protected(counter_name, at, rx):
    lo, hi = (1, 240) if counter_name == "SyncCounter" else (0, 255)
    return [sig(counter_name, at * 8, 8, lo=lo, hi=hi, rx=rx), sig("Crc", at * 8 + 8, 8, rx=rx)]


def build():
    out = []
    out += ['VERSION "needle bus 1"', "", "NS_ :", "", "BS_:", "",
            "BU_: " + " ".join([MASTER] + DRIVES + [TRACKER]), ""]
    everyone = DRIVES + [TRACKER]
    out += message(0x000, "NMT", 2, MASTER, [sig("Command", 0, 8, rx=everyone), sig("Node", 8, 8, rx=everyone)])
    out += message(0x080, "SYNC", 1, MASTER, [sig("Counter", 0, 8, lo=1, hi=240, rx=everyone)])
    out += message(0x77F, "MASTER_HEARTBEAT", 1, MASTER, [sig("NmtState", 0, 8, rx=DRIVES)])
    for n, drv in enumerate(DRIVES, start=1):
        out += message(0x200 + n, f"{drv}_CMD_TORQUE", 7, MASTER,
                       [sig("Controlword", 0, 16, rx=(drv,)),
                        sig("TargetTorque", 16, 24, True, 0.001, 0, -250, 250, "Nm", rx=(drv,))]
                       + protected("SyncCounter", 5, (drv,)))
        out += message(0x300 + n, f"{drv}_CMD_POSITION", 8, MASTER,
                       [sig("Controlword", 0, 16, rx=(drv,)),
                        sig("TargetPosition", 16, 32, True, 1e-6, 0, -3.1416, 3.1416, "rad", rx=(drv,))]
                       + protected("SyncCounter", 6, (drv,)))
        out += message(0x180 + n, f"{drv}_FB_MOTION", 8, drv,
                       [sig("Position", 0, 32, True, 1e-6, 0, -3.1416, 3.1416, "rad"),
                        sig("Velocity", 32, 16, True, 0.001, 0, -10, 10, "rad/s")]
                       + protected("SyncCounter", 6, (MASTER,)))
        out += message(0x280 + n, f"{drv}_FB_STATUS", 8, drv,
                       [sig("Statusword", 0, 16), sig("Torque", 16, 16, True, 0.01, 0, -250, 250, "Nm"),
                        sig("ModeDisplay", 32, 8, True), sig("ErrorRegister", 40, 8)]
                       + protected("SyncCounter", 6, (MASTER,)))
    for node, name in [(n, d) for n, d in enumerate(DRIVES, start=1)] + [(TRACKER_NODE, TRACKER)]:
        out += message(0x080 + node, f"{name}_EMCY", 8, name,
                       [sig("ErrorCode", 0, 16), sig("ErrorRegister", 16, 8), sig("Manufacturer", 24, 40)])
        out += message(0x580 + node, f"{name}_SDO_TX", 8, name,
                       [sig("Command", 0, 8), sig("Index", 8, 16), sig("Subindex", 24, 8), sig("Data", 32, 32)])
        out += message(0x600 + node, f"{name}_SDO_RX", 8, MASTER,
                       [sig("Command", 0, 8, rx=(name,)), sig("Index", 8, 16, rx=(name,)),
                        sig("Subindex", 24, 8, rx=(name,)), sig("Data", 32, 32, rx=(name,))])
        out += message(0x700 + node, f"{name}_HEARTBEAT", 1, name, [sig("NmtState", 0, 8)])
    q = 2.0 ** -15
    out += message(0x180 + TRACKER_NODE, "TRK_HEADER", 8, TRACKER,
                   [sig("Timestamp", 0, 32, unit="us"), sig("PoseValid", 32, 1), sig("PartlyOccluded", 33, 1),
                    sig("FlagsReserved", 34, 6), sig("FitRms", 40, 8, False, 1e-5, 0, 0, 0.00255, "m")]
                   + protected("Sequence", 6, (MASTER,)))
    out += message(0x280 + TRACKER_NODE, "TRK_POS_XY", 8, TRACKER,
                   [sig("X", 0, 24, True, 1e-6, 0, -4, 4, "m"), sig("Y", 24, 24, True, 1e-6, 0, -4, 4, "m")]
                   + protected("Sequence", 6, (MASTER,)))
    out += message(0x380 + TRACKER_NODE, "TRK_POS_Z_QW", 8, TRACKER,
                   [sig("Z", 0, 24, True, 1e-6, 0, -4, 4, "m"), sig("Qw", 24, 16, True, q, 0, -1, 1),
                    sig("Reserved", 40, 8)] + protected("Sequence", 6, (MASTER,)))
    out += message(0x480 + TRACKER_NODE, "TRK_QUAT_XYZ", 8, TRACKER,
                   [sig("Qx", 0, 16, True, q, 0, -1, 1), sig("Qy", 16, 16, True, q, 0, -1, 1),
                    sig("Qz", 32, 16, True, q, 0, -1, 1)] + protected("Sequence", 6, (MASTER,)))
    out.append('CM_ "needle bus: CiA 301/402, 1 Mbit/s, drives 1..7, tracker 0x10, master 0x7F; '
               'SyncCounter/Sequence + Crc = E2E protection (CRC-8/AUTOSAR over COB-ID LE + data), '
               'a frame repeating the SyncCounter/Sequence of one already taken on its ID with other '
               'content = second sender (spoofing), counted conflicting, safe stop; '
               'see hal/dbc/PROTOCOL.md";')
    states = '0 "BootUp" 4 "Stopped" 5 "Operational" 127 "PreOperational"'
    for name in ["MASTER"] + DRIVES + [TRACKER]:
        can_id = 0x77F if name == "MASTER" else 0x700 + (TRACKER_NODE if name == TRACKER else int(name[3:]))
        out.append(f'VAL_ {can_id} NmtState {states} ;')
    out.append('VAL_ 0 Command 1 "Start" 2 "Stop" 128 "EnterPreOperational" 129 "ResetNode" 130 "ResetCommunication" ;')
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "needle_bus.dbc")
    with open(path, "w") as f:
        f.write(build())
    print("wrote", path)
