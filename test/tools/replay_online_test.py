#!/usr/bin/env python3
"""bldc-replay --online on a recorded lockstep run with the on-line estimator on and a plant that
changes (Rs ramps +30 %, J steps +50 %): the drive published its estimates at a steady rate with
their σ and states; the replay repeats every one of them (the log carries every sample as a
double and lockstep is deterministic, so the replay performs the live run's floating-point
operations: the tolerance is 1e-9 and the match is expected to be exact), and they end near the
truth.

  replay_online_test.py --replay BIN --log RUN.lcmlog --types-dir DIR --workdir DIR
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import unittest
from pathlib import Path

ARGS: argparse.Namespace
PARAMS = ("Rs_Ohm", "L_H", "ep_Nm_A", "J_kgm2", "tau_load_Nm")
PERIOD_S = 1e-4
STATE_PERIOD_S = 0.01  # 100 Hz (the drive's state rate)


def replay(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([ARGS.replay, *args], capture_output=True, text=True, timeout=60)


def replay_json(name: str, *args: str) -> dict:
    out = Path(ARGS.workdir) / f"{name}.json"
    out.unlink(missing_ok=True)
    r = replay(ARGS.log, "--online", "--json", str(out), *args)
    if r.returncode != 0:
        raise AssertionError(f"bldc-replay failed ({r.returncode}): {r.stderr}")
    print(r.stdout)
    return json.loads(out.read_text())


def live_online() -> list:
    """Every on-line estimate the live drive published, decoded here."""
    sys.path.insert(0, ARGS.types_dir)
    import lcm
    from bldc_lcm import identified_params_t

    out = []
    for ev in lcm.EventLog(ARGS.log, "r"):
        if ev.channel == "BLDC_IDENTIFIED_PARAMS":
            m = identified_params_t.decode(ev.data)
            if m.estimator == identified_params_t.ESTIMATOR_ONLINE:
                out.append(m)
    return out


def first_true_params():
    sys.path.insert(0, ARGS.types_dir)
    import lcm
    from bldc_lcm import plant_params_t

    for ev in lcm.EventLog(ARGS.log, "r"):
        if ev.channel == "BLDC_PLANT_PARAMS":
            return plant_params_t.decode(ev.data)
    raise AssertionError("the log holds no BLDC_PLANT_PARAMS")


class ReplayOnline(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.live = live_online()
        cls.got = replay_json("online")

    def test_the_drive_published_the_online_estimate_at_a_steady_rate_with_sigma_and_state(self):
        live = self.live
        # 1 s of control at 100 Hz.
        self.assertGreaterEqual(len(live), 95)
        times = sorted(m.sample_t_s for m in live)
        steps = [b - a for a, b in zip(times, times[1:])]
        # One per block of 100 cycles, every block: the first may be closer (control's start).
        for step in steps[1:]:
            self.assertAlmostEqual(step, STATE_PERIOD_S, delta=0.5 * PERIOD_S)
        self.assertLessEqual(steps[0], STATE_PERIOD_S + 0.5 * PERIOD_S)
        for m in live:
            for sigma in (m.Rs_sigma_Ohm, m.L_sigma_H, m.ep_sigma_Nm_A, m.J_sigma_kgm2,
                          m.tau_load_sigma_Nm):
                self.assertGreater(sigma, 0.0)
            for s in m.online_state:
                self.assertIn(s, (m.ONLINE_FROZEN, m.ONLINE_UPDATING, m.ONLINE_EXCITING))
        # It did more than hold: some parameter updated, and the states were not all one.
        self.assertTrue(any(m.ONLINE_UPDATING in m.online_state for m in live))
        self.assertGreater(len({tuple(m.online_state) for m in live}), 1)

    def test_the_replay_repeats_every_published_online_estimate(self):
        got, live = self.got, self.live
        self.assertEqual(got["gaps"], 0)
        self.assertEqual(got["compared"]["messages"], len(live))
        self.assertEqual(got["compared"]["unmatched"], 0)
        self.assertEqual(got["compared"]["state_mismatches"], 0)
        self.assertEqual(got["rebases_applied"], 2)  # control's start and the refined estimate
        for p in PARAMS:
            print(f"{p}: max difference {got['compared']['max_diff'][p]:.3g}, of sigma "
                  f"{got['compared']['max_sigma_diff'][p]:.3g}")
            self.assertLessEqual(got["compared"]["max_diff"][p], 1e-9, p)
            self.assertLessEqual(got["compared"]["max_sigma_diff"][p], 1e-9, p)
        last = max(live, key=lambda m: m.sample_t_s)
        for p in PARAMS:
            self.assertEqual(got["live"][p]["value"], getattr(last, p), p)

    def test_the_replayed_estimates_end_near_the_truth_of_the_changed_plant(self):
        got = self.got
        start = first_true_params()
        true = got["true"]
        # The schedule acted: Rs is 1.3 times and J 1.5 times what the identification saw.
        self.assertAlmostEqual(true["Rs_Ohm"] / start.Rs_Ohm, 1.3, places=6)
        self.assertAlmostEqual(true["J_kgm2"] / start.J_kgm2, 1.5, places=6)
        for p, bound in (("Rs_Ohm", 0.05), ("L_H", 0.10), ("ep_Nm_A", 0.03), ("J_kgm2", 0.10)):
            err = got["replay"][p]["value"] / true[p] - 1.0
            print(f"{p}: {100 * err:+.2f} % of the truth")
            self.assertLess(abs(err), bound, p)

    def test_the_trace_has_each_change_with_sigma_state_and_truth(self):
        trace = Path(ARGS.workdir) / "trace.csv"
        trace.unlink(missing_ok=True)
        r = replay(ARGS.log, "--online", "--trace", str(trace))
        self.assertEqual(r.returncode, 0, r.stderr)
        with trace.open() as f:
            rows = list(csv.DictReader(f))
        # At least one row per electrical block (5 ms) of 1 s of control.
        self.assertGreater(len(rows), 150)
        for p in PARAMS:
            self.assertIn(f"{p}_sigma", rows[0])
            self.assertIn(rows[-1][f"{p}_state"], ("frozen", "updating", "exciting"))
        first, last = float(rows[0]["true_Rs_Ohm"]), float(rows[-1]["true_Rs_Ohm"])
        self.assertAlmostEqual(last / first, 1.3, places=3)
        times = [float(row["control_time_s"]) for row in rows]
        self.assertEqual(times, sorted(times))

    def test_a_stage_the_log_does_not_have_is_refused(self):
        r = replay(ARGS.log, "--online", "--stage", "2")
        self.assertEqual(r.returncode, 2)
        self.assertIn("control stage(s)", r.stderr)


def main() -> int:
    global ARGS
    ap = argparse.ArgumentParser()
    for name in ("replay", "log", "types-dir", "workdir"):
        ap.add_argument(f"--{name}", required=True)
    ARGS, rest = ap.parse_known_args()
    Path(ARGS.workdir).mkdir(parents=True, exist_ok=True)
    prog = unittest.main(argv=[sys.argv[0], "-v", *rest], exit=False)
    return 0 if prog.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
