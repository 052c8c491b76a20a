#!/usr/bin/env python3
"""DBC checks with cantools against drivers/can/bldc_inverter.dbc. Two modes:

--dump EXE --workdir DIR: decodes frames encoded by the C++ codec (can_codec_dump), checks every
signal's value (scale and offset applied) against the value the C++ decoder reports, and
re-encodes with cantools to the same bytes, so the DBC and the codec cannot drift apart.

--candump FILE: decodes every frame of a `candump -L` log of a real run with the DBC, checks
each frame's E2E CRC (CRC-16/CCITT-FALSE over the data ID 0xB000|ID and bytes 2..) and that each
ID's alive counter advances by one, and prints the frames per message, their sizes and the
bus's payload rate. --expect KIND requires at least one frame of that kind; --expect-fault-bits
B requires a Fault frame with those bits set.

Exits non-zero on any mismatch, and when cantools is not importable (never passes silently)."""

import argparse
import json
import math
import os
import re
import subprocess
import sys

try:
    import cantools
except ImportError as e:  # never pass silently
    print(f"dbc_check.py: FAIL: cantools is not importable with {sys.executable} ({e}); "
          "install it with scripts/setup (requirements.txt pins cantools)", file=sys.stderr)
    sys.exit(2)

LINE = re.compile(r"^\((\d+\.\d+)\) (\S+) ([0-9A-F]{3})##([0-9A-F])([0-9A-F]*)$")
CLASSIC_LINE = re.compile(r"^\((\d+\.\d+)\) (\S+) ([0-9A-F]{3,8})#([0-9A-F]*)$")


def e2e_crc16(data_id: int, payload: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) over the data ID (LE) and payload."""
    crc = 0xFFFF
    for byte in bytes([data_id & 0xFF, data_id >> 8]) + payload:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def check_candump(args, db) -> int:
    failures = 0
    counts = {}
    sizes = {}
    last_counter = {}
    gaps = 0
    fault_bits_seen = 0
    first_ts = last_ts = None
    payload_bytes = 0
    with open(args.candump) as f:
        lines = [l.strip() for l in f if l.strip()]
    if not lines:
        print(f"FAIL: {args.candump} is empty (candump recorded nothing)")
        return 1
    for n, line in enumerate(lines, 1):
        m = LINE.match(line)
        if not m:
            if CLASSIC_LINE.match(line):
                print(f"FAIL: line {n}: a classic CAN frame, the protocol is CAN FD only: {line}")
            else:
                print(f"FAIL: line {n}: not a candump -L line: {line!r}")
            failures += 1
            continue
        ts = float(m.group(1))
        first_ts = ts if first_ts is None else first_ts
        last_ts = ts
        can_id = int(m.group(3), 16)
        data = bytes.fromhex(m.group(5))
        try:
            msg = db.get_message_by_frame_id(can_id)
        except KeyError:
            print(f"FAIL: line {n}: ID 0x{can_id:03X} is not in the DBC")
            failures += 1
            continue
        if args.node is not None and not msg.name.endswith(f"_N{args.node}"):
            print(f"FAIL: line {n}: {msg.name} is not node {args.node}'s")
            failures += 1
            continue
        kind = msg.name.split("_N")[0]
        if len(data) != msg.length:
            print(f"FAIL: line {n}: {msg.name} has {len(data)} B, the DBC says {msg.length}")
            failures += 1
            continue
        decoded = msg.decode(data, decode_choices=False, scaling=True)
        crc_name = next(s.name for s in msg.signals if s.name.endswith("_Crc"))
        counter_name = next(s.name for s in msg.signals if s.name.endswith("_Counter"))
        want = e2e_crc16(0xB000 | can_id, data[2:])
        if decoded[crc_name] != want:
            print(f"FAIL: line {n}: {msg.name} E2E CRC 0x{decoded[crc_name]:04X}, "
                  f"computed 0x{want:04X}")
            failures += 1
            continue
        counter = decoded[counter_name]
        if can_id in last_counter and counter != (last_counter[can_id] + 1) % 256:
            gaps += 1
        last_counter[can_id] = counter
        if kind == "Fault":
            fault_bits_seen |= int(decoded["Flt_Bits"])
        counts[kind] = counts.get(kind, 0) + 1
        sizes[kind] = len(data)
        payload_bytes += len(data)
    span = (last_ts - first_ts) if first_ts is not None and last_ts > first_ts else 0.0
    for kind in sorted(counts):
        print(f"  {kind:<9} {counts[kind]:7d} frames of {sizes[kind]:2d} B")
    rate = f", {payload_bytes / span / 1e3:.1f} kB/s of payload over {span:.2f} s" if span else ""
    print(f"dbc_check.py: {len(lines)} frames decoded with the DBC, E2E CRC checked{rate}; "
          f"{gaps} alive-counter gaps, {failures} failures")
    if gaps:
        print(f"FAIL: {gaps} alive-counter gaps (frames lost on the bus or by candump)")
        failures += 1
    for kind in args.expect or []:
        if counts.get(kind, 0) == 0:
            print(f"FAIL: no {kind} frame in the log")
            failures += 1
    if args.expect_fault_bits and (fault_bits_seen & args.expect_fault_bits) != args.expect_fault_bits:
        print(f"FAIL: no Fault frame with bits 0x{args.expect_fault_bits:X} "
              f"(seen 0x{fault_bits_seen:X})")
        failures += 1
    return 1 if failures else 0


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--dump", help="codec mode: path to can_codec_dump")
    ap.add_argument("--workdir", help="codec mode: where can_codec_dump writes")
    ap.add_argument("--candump", help="log mode: a candump -L log of a run")
    ap.add_argument("--node", type=int, help="log mode: every frame must be this node's")
    ap.add_argument("--expect", action="append", help="log mode: a message kind that must occur")
    ap.add_argument("--expect-fault-bits", type=lambda v: int(v, 0), default=0)
    args = ap.parse_args()
    if args.candump:
        return check_candump(args, cantools.database.load_file(args.dbc))
    if not args.dump or not args.workdir:
        ap.error("give --candump FILE, or --dump EXE and --workdir DIR")

    prefix = os.path.join(args.workdir, "can_codec_dump")
    subprocess.run([args.dump, prefix], check=True)
    with open(prefix + ".log") as f:
        lines = [l.strip() for l in f if l.strip()]
    with open(prefix + ".json") as f:
        expected = json.load(f)
    db = cantools.database.load_file(args.dbc)

    if len(lines) != len(expected) or not lines:
        print(f"FAIL: {len(lines)} candump lines but {len(expected)} JSON records")
        return 1
    failures = 0
    kinds = set()
    for line, exp in zip(lines, expected):
        m = LINE.match(line)
        if not m:
            print(f"FAIL: not a candump -L FD line: {line!r}")
            failures += 1
            continue
        can_id = int(m.group(3), 16)
        data = bytes.fromhex(m.group(5))
        if can_id != exp["id"]:
            print(f"FAIL: line id 0x{can_id:03X} but JSON id 0x{exp['id']:03X}")
            failures += 1
            continue
        msg = db.get_message_by_frame_id(can_id)
        kinds.add(msg.name.split("_N")[0])
        if not msg.is_fd or msg.length != len(data):
            print(f"FAIL: {msg.name}: DBC length {msg.length} fd={msg.is_fd}, codec {len(data)} B")
            failures += 1
            continue
        decoded = msg.decode(data, decode_choices=False, scaling=True)
        names = {s.name for s in msg.signals}
        if names != set(exp["values"]):
            print(f"FAIL: {msg.name}: DBC signals {sorted(names)} != codec fields "
                  f"{sorted(exp['values'])}")
            failures += 1
        for name, want in exp["values"].items():
            got = decoded.get(name)
            sig = msg.get_signal_by_name(name) if name in names else None
            tol = 1e-6 * max(1.0, abs(want)) + (abs(sig.scale) * 1e-3 if sig else 0.0)
            if got is None or not math.isclose(float(got), float(want), abs_tol=tol, rel_tol=0):
                print(f"FAIL: {msg.name}.{name}: DBC decodes {got}, codec says {want}")
                failures += 1
        reencoded = msg.encode(decoded, scaling=True, strict=True)
        if bytes(reencoded) != data:
            print(f"FAIL: {msg.name}: cantools re-encodes {bytes(reencoded).hex()} "
                  f"but the codec sent {data.hex()}")
            failures += 1
    for kind in ("Command", "Feedback", "Heartbeat", "Fault"):
        if kind not in kinds:
            print(f"FAIL: no {kind} frame checked")
            failures += 1
    print(f"dbc_check.py: {len(lines)} frames, {failures} mismatches")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
