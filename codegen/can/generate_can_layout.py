#!/usr/bin/env python3
"""Makes the needle bus layout from one table, codegen/can/frame_table.json.

  generate_can_layout.py TABLE --header OUT.hpp   constexpr signal layouts for firmware/can/codec.cpp
  generate_can_layout.py TABLE --dbc OUT.dbc      the DBC description (hal/dbc/needle_bus.dbc)
  generate_can_layout.py TABLE --check-dbc FILE   exit 1 unless FILE is that DBC, byte for byte

Both outputs carry a "generated, do not edit" banner and the inputs hash (FNV-1a 64 of the table
and of this script). The build runs the header step (firmware/can/CMakeLists.txt); the DBC is
checked in and a test regenerates it and compares bytes (tests/can/CMakeLists.txt).
"""
import argparse
import json
import os
import sys

GENERATOR = os.path.abspath(__file__)


def fnv1a64(data):
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def inputs_hash(table_path):
    with open(table_path, "rb") as f, open(GENERATOR, "rb") as g:
        return f"{fnv1a64(f.read() + g.read()):016x}"


def node_names(nodes):
    drives = [(nodes["first_drive"] + i, f"DRV{nodes['first_drive'] + i}") for i in range(nodes["drive_count"])]
    return drives, (nodes["tracker"], "TRACKER")


def default_range(s):
    length, factor = s["length"], s.get("factor", 1)
    if s.get("signed", False):
        return -(2 ** (length - 1)) * factor, (2 ** (length - 1) - 1) * factor
    return 0, (2 ** length - 1) * factor


def signal_range(s):
    lo, hi = default_range(s)
    return s.get("min", lo), s.get("max", hi)


def instances(table):
    """(frame, node, node name) in DBC order: runs of frames with the same `per`, node-major."""
    drives, tracker = node_names(table["nodes"])
    groups = {"none": [(0, "MASTER")], "drive": drives, "node": drives + [tracker], "tracker": [tracker]}
    frames, out, i = table["frames"], [], 0
    while i < len(frames):
        j = i
        while j < len(frames) and frames[j]["per"] == frames[i]["per"]:
            j += 1
        add_node = frames[i]["per"] != "none"
        for node, name in groups[frames[i]["per"]]:
            out += [(f, node if add_node else 0, name) for f in frames[i:j]]
        i = j
    return out


def frame_by_name(table, name):
    return next(f for f in table["frames"] if f["name"] == name)


# ---- DBC -----------------------------------------------------------------------------------

def dbc_signal(s, receivers):
    lo, hi = signal_range(s)
    sign = "-" if s.get("signed", False) else "+"
    factor = s.get("factor", 1)
    return (f' SG_ {s["name"]} : {s["start"]}|{s["length"]}@1{sign} ({factor:.12g},{0:.12g}) '
            f'[{lo:.12g}|{hi:.12g}] "{s.get("unit", "")}" {",".join(receivers)}')


def render_dbc(table, digest):
    drives, tracker = node_names(table["nodes"])
    everyone = [n for _, n in drives] + [tracker[1]]
    out = [f'VERSION "needle bus 1; GENERATED - DO NOT EDIT: made by codegen/can/generate_can_layout.py '
           f'from codegen/can/frame_table.json, inputs hash {digest}"', "", "NS_ :", "", "BS_:", "",
           "BU_: " + " ".join(["MASTER"] + everyone), ""]
    roles = {"master": lambda n: ["MASTER"], "self": lambda n: [n], "tracker": lambda n: ["TRACKER"],
             "everyone": lambda n: everyone, "drives": lambda n: [d for _, d in drives]}
    ids = []
    for frame, node, name in instances(table):
        can_id = frame["cob_id"] + node
        ids.append((frame["name"], can_id))
        sender, receivers = roles[frame["sender"]](name)[0], roles[frame["receivers"]](name)
        out.append(f'BO_ {can_id} {frame["dbc"].format(node=name)}: {frame["length"]} {sender}')
        out += [dbc_signal(s, receivers) for s in frame["signals"]] + [""]
    out.append(f'CM_ "{table["dbc_comment"]}";')
    out += [f'CM_ SG_ {i} Crc "{table["session_keyed_crc_comment"]}";'
            for f, i in ids if frame_by_name(table, f).get("session_keyed", False)]
    for entry in table["dbc_values"]:
        text = " ".join(f'{v} "{label}"' for v, label in entry["values"])
        out += [f'VAL_ {i} {entry["signal"]} {text} ;' for n in entry["frames"] for f, i in ids if f == n]
    return "\n".join(out) + "\n"


# ---- C++ header ----------------------------------------------------------------------------

def cpp(x):
    return repr(float(x))


ROLES = {"value": "kValue", "counter": "kCounter", "crc": "kCrc", "reserved": "kReserved"}


def accept_bounds(s):
    """C++ expressions of the range the codec accepts (encode and decode)."""
    lo, hi = signal_range(s)
    if s.get("role") == "reserved":
        return "0.0", "0.0"
    if "accept_tolerance" in s:
        t = cpp(s["accept_tolerance"])
        return f"-({cpp(hi)} + {t})", f"{cpp(hi)} + {t}"
    if "accept_extra_lsb" in s:
        return cpp(lo), f'{cpp(hi)} + {cpp(s["accept_extra_lsb"])} * {cpp(s.get("factor", 1))}'
    return cpp(lo), cpp(hi)


def cpp_signal(s):
    lo, hi = accept_bounds(s)
    return (f'      {{{s["start"]}, {s["length"]}, {str(s.get("signed", False)).lower()}, '
            f'SignalRole::{ROLES[s.get("role", "value")]}, {cpp(s.get("factor", 1))}, {lo}, {hi}, '
            f'{str(s.get("saturate", False)).lower()}}},  // {s["name"]}')


def named_constants(table):
    """scale:: and limit:: constants named in the table; one value per name."""
    scales, limits = dict(table.get("extra_scales", {})), {}

    def put(store, name, value):
        if name in store and store[name] != value:
            sys.exit(f"frame_table: {name} has two values, {store[name]} and {value}")
        store[name] = value
    for frame in table["frames"]:
        for s in frame["signals"]:
            if "scale_name" in s:
                put(scales, s["scale_name"], s["factor"])
            if "limit_name" in s:
                put(limits, s["limit_name"], signal_range(s)[1])
            if "tolerance_name" in s:
                put(limits, s["tolerance_name"], s["accept_tolerance"])
    return scales, limits


def check_frame(frame):
    used = 0
    for s in frame["signals"]:
        bits = ((1 << s["length"]) - 1) << s["start"]
        if used & bits or s["start"] + s["length"] > 8 * frame["length"]:
            sys.exit(f'frame_table: {frame["name"]}.{s["name"]} overlaps or leaves the frame')
        used |= bits
        if frame.get("session_keyed", False) and frame["signals"][-1].get("role") != "crc":
            sys.exit(f'frame_table: {frame["name"]}: session_keyed needs a CRC')
        if s.get("role") == "crc" and s["start"] != 8 * (frame["length"] - 1):
            sys.exit(f'frame_table: {frame["name"]}: the CRC must be the last byte (firmware/can/e2e.hpp)')


def render_header(table, digest):
    n = table["nodes"]
    out = ["// GENERATED - DO NOT EDIT.",
           "// Made by codegen/can/generate_can_layout.py from codegen/can/frame_table.json;",
           "// the build regenerates it when the table or the generator change.",
           f"// inputs hash (FNV-1a 64 of the table + the generator): {digest}",
           "#pragma once", "#include <cstdint>", "", '#include "firmware/can/signal_layout.hpp"', "",
           "namespace needle::can {", "",
           f"inline constexpr std::uint64_t kBusLayoutInputsHash = 0x{digest}ULL;",
           f'inline constexpr std::uint8_t kFirstDriveNode = {n["first_drive"]};',
           f'inline constexpr std::uint8_t kDriveNodeCount = {n["drive_count"]};',
           f'inline constexpr std::uint8_t kTrackerNode = {n["tracker"]};',
           f'inline constexpr std::uint8_t kMasterNode = {n["master"]};', ""]
    lengths = {}
    for f in table["frames"]:
        check_frame(f)
        if lengths.setdefault(f["length_name"], f["length"]) != f["length"]:
            sys.exit(f'frame_table: {f["length_name"]} has two lengths')
    out += [f"inline constexpr std::uint8_t {k} = {v};" for k, v in lengths.items()]
    scales, limits = named_constants(table)
    out += ["", "namespace scale {"] + [f"inline constexpr double {k} = {cpp(v)};" for k, v in scales.items()]
    out += ["}  // namespace scale", "", "namespace limit {"]
    out += [f"inline constexpr double {k} = {cpp(v)};" for k, v in limits.items()] + ["}  // namespace limit", ""]
    out += ["namespace layout {"]
    drives = (n["first_drive"], n["first_drive"] + n["drive_count"] - 1)
    for f in (f for f in table["frames"] if f.get("codec")):
        lo, hi = {"none": (0, 0), "drive": drives, "tracker": (n["tracker"], n["tracker"]), "node": (0, 127)}[f["per"]]
        out.append(f'inline constexpr FrameLayout<{len(f["signals"])}> k{f["name"]} = {{'
                   f'0x{f["cob_id"]:03X}, {f["length"]}, {lo}, {hi}, '
                   f'{str(f.get("session_keyed", False)).lower()}, {{{{')
        out += [cpp_signal(s) for s in f["signals"]] + ["}}};"]
    out += ["}  // namespace layout", "", "}  // namespace needle::can", ""]
    return "\n".join(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("table")
    parser.add_argument("--header")
    parser.add_argument("--dbc")
    parser.add_argument("--check-dbc", help="exit 1 unless this file is the DBC the table gives")
    args = parser.parse_args()
    try:
        with open(args.table) as f:
            table = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"generate_can_layout: cannot read {args.table}: {e}")
    digest = inputs_hash(args.table)
    if args.check_dbc:
        with open(args.check_dbc) as f:
            if f.read() != render_dbc(table, digest):
                sys.exit(f"{args.check_dbc} is not what {args.table} gives: run hal/dbc/generate_needle_dbc.py")
    for path, text in ((args.header, render_header), (args.dbc, render_dbc)):
        if path:
            try:
                content = text(table, digest)
            except (KeyError, TypeError) as e:
                sys.exit(f"generate_can_layout: {args.table}: missing or malformed entry {e}")
            os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
            with open(path, "w") as out:
                out.write(content)


if __name__ == "__main__":
    main()
