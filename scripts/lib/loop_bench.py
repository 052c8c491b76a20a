#!/usr/bin/env python3
"""The drive loop against the machine's own limit, in one run (called by scripts/bench).

1. cyclictest at the drive's period, on the drive's CPU, at its priority: the machine's limit.
2. bldc-drive in real time against bldc-plant (real time, the other CPU) for --seconds:
   wake latency p50/p99/p99.9/max, overruns per 1e4 cycles, compute per cycle.
3. bldc-drive in lockstep against bldc-plant: simulated seconds per wall second (median,
   min and max of --lockstep-repeats runs), ARKODE on one CPU and on two, CVODE on one.

Prints a table and, with --json FILE, the numbers as JSON. Standard library only.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "build"
PLANT = BUILD / "plant" / "app" / "bldc-plant"
DRIVE = BUILD / "src" / "server" / "bldc-drive"


def wait_for(path: Path, timeout_s: float) -> None:
    end = time.monotonic() + timeout_s
    while not path.exists():
        if time.monotonic() > end:
            raise RuntimeError(f"{path} did not appear within {timeout_s} s")
        time.sleep(0.005)


def run_pair(tmp: Path, timing: str, period_us: float, control_s: float,
             plant_args: list[str], drive_args: list[str]) -> tuple[dict, float]:
    sock = tmp / f"plant-{timing}.sock"
    summary = tmp / f"summary-{timing}.json"
    plant = subprocess.Popen([str(PLANT), "--socket", str(sock), "--timing", timing,
                              "--period-us", str(period_us), "--no-noise", "--no-lcm",
                              "--quiet", *plant_args])
    try:
        wait_for(sock, 10.0)
        t0 = time.monotonic()
        drive = subprocess.run([str(DRIVE), "--socket", str(sock), "--timing", timing,
                                "--period-us", str(period_us), "--no-lcm", "--run", "paper",
                                "--control-s", str(control_s), "--exit-when-done",
                                "--exit-on-fault", "--summary", str(summary), *drive_args],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                               timeout=120)
        wall = time.monotonic() - t0
        if drive.returncode not in (0, 1) or not summary.exists():
            raise RuntimeError(f"bldc-drive ({timing}) exited {drive.returncode}:\n{drive.stderr}")
        result = json.loads(summary.read_text())
        if drive.returncode == 1:  # a fault ended the run early: its timing still counts
            print(f"loop_bench: note: the {timing} run ended on a fault: "
                  f"{result['faults']}", file=sys.stderr)
        return result, wall
    finally:
        plant.terminate()
        plant.wait(timeout=10)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--period-us", type=float, default=100.0)
    ap.add_argument("--seconds", type=float, default=2.0, help="real-time run length [s]")
    ap.add_argument("--cpu", type=int, default=1, help="the drive's control-thread CPU")
    ap.add_argument("--plant-cpu", type=int, default=0)
    ap.add_argument("--priority", type=int, default=80)
    ap.add_argument("--spin-us", type=float, default=200.0,
                    help="lockstep on two CPUs: each side's busy-poll before it sleeps [us]")
    ap.add_argument("--lockstep-repeats", type=int, default=5)
    ap.add_argument("--json", type=Path, help="also write the numbers here")
    args = ap.parse_args()
    for exe in (PLANT, DRIVE):
        if not exe.exists():
            print(f"loop_bench: {exe} not built (run scripts/setup)", file=sys.stderr)
            return 1

    loops = int(round(args.seconds * 1e6 / args.period_us))

    def cyclictest() -> dict:
        ct = subprocess.run([sys.executable, str(ROOT / "scripts/lib/cyclictest_percentiles.py"),
                             "--run", "--cpu", str(args.cpu), "--priority", str(args.priority),
                             "--period-us", str(int(args.period_us)), "--loops", str(loops)],
                            capture_output=True, text=True)
        if ct.returncode != 0:
            raise RuntimeError(f"cyclictest failed:\n{ct.stderr}")
        return json.loads(ct.stdout)

    cyclic = cyclictest()
    # The same, with the emulator running in real time on the other CPU, as during the drive's
    # run: the machine's limit under the load the drive itself sees.
    with tempfile.TemporaryDirectory(prefix="bldc-bench.") as d:
        sock = Path(d) / "idle.sock"
        plant = subprocess.Popen([str(PLANT), "--socket", str(sock), "--timing", "realtime",
                                  "--period-us", str(args.period_us), "--no-lcm", "--quiet",
                                  "--cpu", str(args.plant_cpu), "--priority",
                                  str(args.priority - 10), "--integrator", "arkode-erk"])
        try:
            wait_for(sock, 10.0)
            cyclic_loaded = cyclictest()
        finally:
            plant.terminate()
            plant.wait(timeout=10)

    with tempfile.TemporaryDirectory(prefix="bldc-bench.") as d:
        tmp = Path(d)
        rt, _ = run_pair(tmp, "realtime", args.period_us, max(args.seconds - 0.05, 0.0),
                         ["--cpu", str(args.plant_cpu), "--priority", str(args.priority - 10),
                          "--integrator", "arkode-erk"],
                         # A stall limit of 0.1 s: this run measures the loop, it is not a
                         # fault test, so a stall of the host of a few ms must not end it.
                         ["--cpu", str(args.cpu), "--priority", str(args.priority),
                          "--max-missed", "1000"])
        lockstep = {}
        # (name, integrator, plant args, drive args). Both ends on one CPU: each hand-off
        # through the shared-memory ring is a futex wake and a context switch. On two CPUs,
        # each side busy-polls the ring for its answer (bounded by --spin-us, then it sleeps),
        # so a hand-off is a cache line moving between the CPUs.
        cpu = str(args.cpu)
        spin = ["--spin-us", str(args.spin_us)]
        runs = [("arkode-erk, one CPU", "arkode-erk", ["--cpu", cpu], ["--cpu", cpu]),
                ("arkode-erk, two CPUs", "arkode-erk", ["--cpu", str(args.plant_cpu), *spin],
                 ["--cpu", cpu, *spin]),
                ("cvode, one CPU", "cvode", ["--cpu", cpu], ["--cpu", cpu])]
        for name, integrator, plant_args, drive_args in runs:
            speeds = []
            for _ in range(args.lockstep_repeats):
                summ, wall = run_pair(tmp, "lockstep", args.period_us, 5.0,
                                      ["--integrator", integrator, *plant_args], drive_args)
                sim_s = summ["loop"]["cycles"] * args.period_us * 1e-6
                speeds.append(sim_s / wall)
            speeds.sort()
            lockstep[name] = {"sim_s": sim_s, "speed_median": speeds[len(speeds) // 2],
                              "speed_min": speeds[0], "speed_max": speeds[-1],
                              "runs": len(speeds),
                              "compute_p50_us": summ["loop"]["compute_us"]["p50"],
                              "telemetry_dropped": summ["loop"]["telemetry_dropped"]}

    loop = rt["loop"]
    wl = loop["wake_latency_us"]
    cycles = max(loop["cycles"], 1)
    result = {
        "period_us": args.period_us,
        "cyclictest_us": {k: cyclic[k] for k in ("p50_us", "p99_us", "p99_9_us", "max_us")},
        "cyclictest_with_emulator_us": {k: cyclic_loaded[k]
                                        for k in ("p50_us", "p99_us", "p99_9_us", "max_us")},
        "drive_wake_latency_us": {"p50": wl["p50"], "p99": wl["p99"], "p999": wl["p999"],
                                  "max": wl["max"]},
        "p99_ratio_to_cyclictest": wl["p99"] / max(cyclic["p99_us"], 1e-9),
        "p99_ratio_to_cyclictest_with_emulator": wl["p99"] / max(cyclic_loaded["p99_us"], 1e-9),
        "cycles": loop["cycles"],
        "overruns": loop["overruns"],
        "overruns_per_1e4_cycles": 1e4 * loop["overruns"] / cycles,
        "missed_slots": loop["missed_slots"],
        "compute_us": loop["compute_us"],
        "telemetry_dropped": loop["telemetry_dropped"],
        "lockstep": lockstep,
    }
    print(f"\ndrive loop at {args.period_us:.0f} us on CPU {args.cpu}, SCHED_FIFO "
          f"{args.priority}, {loop['cycles']} cycles")
    print(f"  wake latency [us]      p50      p99    p99.9      max")
    print(f"  cyclictest        {cyclic['p50_us']:8.1f} {cyclic['p99_us']:8.1f} "
          f"{cyclic['p99_9_us']:8.1f} {cyclic['max_us']:8.1f}")
    print(f"  cyclictest + emu  {cyclic_loaded['p50_us']:8.1f} {cyclic_loaded['p99_us']:8.1f} "
          f"{cyclic_loaded['p99_9_us']:8.1f} {cyclic_loaded['max_us']:8.1f}")
    print(f"  bldc-drive        {wl['p50']:8.1f} {wl['p99']:8.1f} {wl['p999']:8.1f} "
          f"{wl['max']:8.1f}")
    print(f"  p99 ratio drive/cyclictest: {result['p99_ratio_to_cyclictest']:.2f} idle, "
          f"{result['p99_ratio_to_cyclictest_with_emulator']:.2f} with the emulator running "
          f"(target <= 1.5)")
    print(f"  overruns: {loop['overruns']} ({result['overruns_per_1e4_cycles']:.2f} per 1e4 "
          f"cycles), missed slots {loop['missed_slots']}, telemetry dropped "
          f"{loop['telemetry_dropped']}")
    c = loop["compute_us"]
    print(f"  compute per cycle [us]: p50 {c['p50']:.1f}, p99 {c['p99']:.1f}, max {c['max']:.1f}")
    for name, v in lockstep.items():
        print(f"  lockstep ({name}): {v['speed_median']:.1f}x real time, median of {v['runs']} "
              f"runs of {v['sim_s']:.2f} simulated s (min {v['speed_min']:.1f}x, max "
              f"{v['speed_max']:.1f}x; target >= 50x with arkode-erk)")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
