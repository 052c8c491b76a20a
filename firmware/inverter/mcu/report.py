#!/usr/bin/env python3
"""The firmware build's report: flash and RAM of the library (arm-none-eabi-size), the worst
stack of each entry point from GCC's call graphs (-fcallgraph-info=su), and, from a qemu run
of the test image, the measured cost of the two calls (SysTick under -icount, converted to
instructions with the image's calibration loop) and their painted stack.

  report.py --lib libbldc_inv.a --ci-dir DIR [--qemu-output FILE]
"""
import argparse
import pathlib
import re
import subprocess
import sys

ROOTS = ["bldc_inv_on_frame", "bldc_inv_on_period", "bldc_inv_service", "bldc_inv_init"]


def parse_callgraphs(ci_dir):
    frames, edges = {}, {}
    for ci in sorted(pathlib.Path(ci_dir).rglob("*.ci")):
        for line in ci.read_text().splitlines():
            m = re.match(r'node: \{ title: "([^"]+)" label: "([^"]*)"', line)
            if m:
                b = re.search(r"\\n(\d+) bytes \((static|dynamic[^)]*)\)", m.group(2))
                if b:
                    frames[m.group(1)] = int(b.group(1))
                continue
            m = re.match(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', line)
            if m:
                edges.setdefault(m.group(1), set()).add(m.group(2))
    return frames, edges


def worst_stack(name, frames, edges, seen=()):
    """Bytes of the deepest chain from name, and whether it calls through the port."""
    if name in seen:
        sys.exit(f"recursion through {name}: no bound on the stack")
    own = frames.get(name, 0)
    best, port = 0, False
    for t in edges.get(name, ()):
        if t == "__indirect_call":
            port = True
            continue
        d, p = worst_stack(t, frames, edges, seen + (name,))
        best, port = max(best, d), port or p
    return own + best, port


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lib", required=True)
    ap.add_argument("--ci-dir", required=True)
    ap.add_argument("--qemu-output")
    ap.add_argument("--size", default="arm-none-eabi-size")
    a = ap.parse_args()

    out = subprocess.run([a.size, "-t", a.lib], check=True, capture_output=True, text=True).stdout
    total = [l for l in out.splitlines() if "(TOTALS)" in l][0].split()
    text, data, bss = int(total[0]), int(total[1]), int(total[2])
    print("bldc_inv on Cortex-M4F (-Os, hard float):")
    print(out.rstrip())
    print(f"  flash {text + data} B (text {text}, data {data}); static RAM {data + bss} B "
          "(the caller owns the bldc_inv state)")

    frames, edges = parse_callgraphs(a.ci_dir)
    missing = [r for r in ROOTS if r not in frames]
    if missing:
        sys.exit(f"report.py: no call graph for {', '.join(missing)} under {a.ci_dir} "
                 "(-fcallgraph-info=su writes *.ci beside each object; a compiler cache that "
                 "does not restore them leaves them out)")
    print("  worst stack by call graph (library frames; + the port's own functions):")
    for r in ROOTS:
        d, port = worst_stack(r, frames, edges)
        print(f"    {r:22} {d:5} B{' + port' if port else ''}")

    if a.qemu_output:
        lines = pathlib.Path(a.qemu_output).read_text().splitlines()
        m = {}
        for l in lines:
            f = l.split()
            if len(f) == 6 and f[0] == "M":
                m[f[1]] = (int(f[3]), int(f[5]))
            if l.startswith("sizeof(bldc_inv)"):
                print(f"  RAM of one inverter: sizeof(bldc_inv) = {l.split()[1]} B")
        cal = m.pop("calibration_2000_insns")[0] / 2000.0
        print(f"  measured under qemu (-icount; {cal:.3f} SysTick ticks per instruction), with "
              "the test's recording port:")
        for name, (ticks, stack) in m.items():
            print(f"    {name:22} {ticks / cal:7.0f} instructions, {stack:4} B stack (painted)")


if __name__ == "__main__":
    main()
