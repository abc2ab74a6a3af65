#!/usr/bin/python3
"""An independent CANopen client written with Debian's python3-can: it knows the needle bus
only from hal/dbc/PROTOCOL.md (CiA 301/402 conventions, byte layouts, CRC-8/AUTOSAR E2E), not
from the C++ code. It configures drive 1 by SDO, starts it, walks its CiA 402 state machine to
Operation enabled over SYNC/PDO, applies 0.05 Nm and checks the joint accelerates as the
simulated plant (J = 0.5 kg m^2, b = 0.2 Nm s/rad, one-period command delay) predicts.
Exit code 0 on success."""
import math
import os
import struct
import sys
import time

import can

NODE = 1
TS = 0.005


def crc8_autosar(data):
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x2F) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def e2e_crc(cob_id, payload_without_crc, session_identity=0):
    """Commands (RPDOs) are keyed by the master's session identity: its 4 bytes (little endian)
    come first; feedback is not keyed (identity 0)."""
    key = session_identity.to_bytes(4, "little") if session_identity else b""
    return crc8_autosar(key + bytes([cob_id & 0xFF, (cob_id >> 8) & 0x07]) + bytes(payload_without_crc))


assert crc8_autosar(b"123456789") == 0xDF  # catalogue check value


class Client:
    def __init__(self):
        self.bus = can.interface.Bus(channel="vcan0", interface="socketcan")

    def send(self, cob_id, data):
        self.bus.send(can.Message(arbitration_id=cob_id, data=bytes(data), is_extended_id=False))

    def wait_for(self, predicate, timeout=5.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = self.bus.recv(timeout=max(0.0, deadline - time.monotonic()))
            if msg is not None and not msg.is_error_frame and predicate(msg):
                return msg
        raise TimeoutError("no matching frame")

    def sdo_write(self, index, sub, size, value):
        command = {1: 0x2F, 2: 0x2B, 3: 0x27, 4: 0x23}[size]
        self.send(0x600 + NODE, struct.pack("<BHBI", command, index, sub, value))
        reply = self.wait_for(lambda m: m.arbitration_id == 0x580 + NODE)
        cmd, r_index, r_sub, data = struct.unpack("<BHBI", reply.data)
        if cmd != 0x60 or r_index != index or r_sub != sub:
            raise RuntimeError(f"SDO write {index:04X}:{sub} failed: {reply.data.hex()} (abort {data:08X})")

    def sdo_read(self, index, sub):
        self.send(0x600 + NODE, struct.pack("<BHBI", 0x40, index, sub, 0))
        reply = self.wait_for(lambda m: m.arbitration_id == 0x580 + NODE)
        cmd, _, _, data = struct.unpack("<BHBI", reply.data)
        if cmd & 0xF3 != 0x43:
            raise RuntimeError(f"SDO read {index:04X}:{sub} failed: {reply.data.hex()}")
        return data

    def map_pdo(self, communication, mapping, cob_id, entries):
        self.sdo_write(communication, 1, 4, 0x80000000 | cob_id)
        self.sdo_write(mapping, 0, 1, 0)
        for i, entry in enumerate(entries, start=1):
            self.sdo_write(mapping, i, 4, entry)
        self.sdo_write(mapping, 0, 1, len(entries))
        self.sdo_write(communication, 2, 1, 1)  # synchronous, every SYNC
        self.sdo_write(communication, 1, 4, cob_id)


def state_of(statusword):
    s4f, s6f = statusword & 0x4F, statusword & 0x6F
    if s4f == 0x40: return "switch_on_disabled"
    if s6f == 0x21: return "ready_to_switch_on"
    if s6f == 0x23: return "switched_on"
    if s6f == 0x27: return "operation_enabled"
    if s4f == 0x08: return "fault"
    return f"other({statusword:04X})"


CONTROLWORD = {"switch_on_disabled": 0x06, "ready_to_switch_on": 0x07, "switched_on": 0x0F,
               "operation_enabled": 0x0F, "fault": 0x80}


def main():
    c = Client()
    c.send(0x000, [0x82, 0])  # NMT reset communication, all nodes
    c.wait_for(lambda m: m.arbitration_id == 0x700 + NODE and m.data[0] == 0x00)
    device_type = c.sdo_read(0x1000, 0)
    assert device_type == 0x00020192, f"not a CiA 402 servo drive: {device_type:08X}"
    # The master's session identity (0x2010, never 0); a drive refuses one with the CRC seed of
    # the identity it holds (1 in 256): draw again.
    identity = 0
    for _ in range(4):
        candidate = int.from_bytes(os.urandom(4), "little") or 1
        try:
            c.sdo_write(0x2010, 0, 4, candidate)
            identity = candidate
            break
        except RuntimeError:
            continue
    assert identity != 0, "the drive refused every session identity"
    c.sdo_write(0x6060, 0, 1, 10)  # cyclic synchronous torque
    c.map_pdo(0x1400, 0x1600, 0x200 + NODE, [0x60400010, 0x20710018, 0x2F000008, 0x2F010008])
    c.map_pdo(0x1800, 0x1A00, 0x180 + NODE, [0x20640020, 0x206C0010, 0x2F000008, 0x2F010008])
    c.map_pdo(0x1801, 0x1A01, 0x280 + NODE,
              [0x60410010, 0x20770010, 0x60610008, 0x10010008, 0x2F000008, 0x2F010008])
    assert c.sdo_read(0x6061, 0) == 10
    c.send(0x000, [0x01, NODE])  # NMT start drive 1 only

    counter, torque, enabled_at = 0, 0.05, None
    positions = []
    for k in range(600):
        counter = counter % 240 + 1
        c.send(0x080, [counter])
        feedback = {}
        while len(feedback) < 2:
            m = c.wait_for(lambda m: m.arbitration_id in (0x180 + NODE, 0x280 + NODE))
            assert m.data[6] == counter, f"feedback of SYNC {m.data[6]} while expecting {counter}"
            assert m.data[7] == e2e_crc(m.arbitration_id, m.data[:7]), "E2E CRC of the drive is wrong"
            feedback[m.arbitration_id] = m.data
        position_urad, velocity_mrad_s = struct.unpack_from("<ih", feedback[0x180 + NODE], 0)
        statusword, torque_cnm, mode = struct.unpack_from("<Hhb", feedback[0x280 + NODE], 0)
        assert mode == 10
        state = state_of(statusword)
        if state == "operation_enabled" and enabled_at is None:
            enabled_at = k
        positions.append(position_urad * 1e-6)
        commanded = torque if state == "operation_enabled" else 0.0
        torque_mnm = round(commanded / 0.001).to_bytes(3, "little", signed=True)  # INTEGER24, mNm
        payload = struct.pack("<H", CONTROLWORD.get(state, 0x00)) + torque_mnm + bytes([counter])
        c.send(0x200 + NODE, payload + bytes([e2e_crc(0x200 + NODE, payload, identity)]))

    assert enabled_at is not None and enabled_at < 10, f"drive not enabled in time ({enabled_at})"
    # The first torque goes out after the feedback of cycle enabled_at, acts from the next SYNC,
    # shows from the feedback of cycle enabled_at + 2 on.
    J, b = 0.5, 0.2
    q0 = positions[enabled_at]
    worst = 0.0
    for k in range(enabled_at + 2, len(positions)):
        t = (k - enabled_at - 1) * TS
        expected = torque / b * (t - J / b * (1 - math.exp(-b * t / J)))
        worst = max(worst, abs(positions[k] - q0 - expected))
    print(f"python-can client: enabled at cycle {enabled_at}, moved {positions[-1] - q0:.6f} rad, "
          f"worst deviation from the analytic motion {worst:.2e} rad")
    assert worst < 2e-6, worst
    c.send(0x000, [0x80, 0])  # everyone back to pre-operational
    c.bus.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
