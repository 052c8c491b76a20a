#!/usr/bin/env python3
"""DBC consistency check: decodes frames encoded by the C++ codec (can_codec_dump) with cantools
against drivers/can/bldc_inverter.dbc, checks every signal's value (scale and offset applied)
against the value the C++ decoder reports, and re-encodes with cantools to the same bytes, so
the DBC and the codec cannot drift apart. Exits non-zero on any mismatch, and when cantools is
not importable (never passes silently)."""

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


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dump", required=True, help="path to can_codec_dump")
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--workdir", required=True)
    args = ap.parse_args()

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
