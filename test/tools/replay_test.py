#!/usr/bin/env python3
"""bldc-replay on a recorded lockstep run: the estimates it computes offline are those the live
run published on BLDC_IDENTIFIED_PARAMS at the start of control (the log carries every sample
as a double, so the replay performs the same floating-point operations: the tolerance is 1e-9
relative and the match is expected to be exact); other settings give other estimates.

  replay_test.py --replay BIN --log RUN.lcmlog --types-dir DIR --workdir DIR
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import unittest
from pathlib import Path

ARGS: argparse.Namespace
FIELDS = ("Rs_Ohm", "L_H", "ep_Nm_A", "J_kgm2", "ep_over_J")


def replay(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([ARGS.replay, *args], capture_output=True, text=True, timeout=60)


def replay_json(name: str, *args: str) -> dict:
    out = Path(ARGS.workdir) / f"{name}.json"
    out.unlink(missing_ok=True)
    r = replay(ARGS.log, "--json", str(out), *args)
    if r.returncode != 0:
        raise AssertionError(f"bldc-replay failed ({r.returncode}): {r.stderr}")
    return json.loads(out.read_text())


def live_estimate() -> dict:
    """The last estimate the live drive published (at the start of control), decoded here."""
    sys.path.insert(0, ARGS.types_dir)
    import lcm
    from bldc_lcm import identified_params_t

    last = None
    for ev in lcm.EventLog(ARGS.log, "r"):
        if ev.channel == "BLDC_IDENTIFIED_PARAMS":
            last = identified_params_t.decode(ev.data)
    if last is None:
        raise AssertionError("the log holds no BLDC_IDENTIFIED_PARAMS")
    return {f: getattr(last, f) for f in FIELDS}


class Replay(unittest.TestCase):
    def test_the_replayed_estimates_match_those_the_live_run_published(self):
        got = replay_json("default")
        live = live_estimate()
        self.assertEqual(got["samples_used"], 500)  # 50 ms at 100 us
        self.assertEqual(got["gaps"], 0)
        self.assertTrue(got["replay"]["electrical_conditioned"])
        self.assertTrue(got["replay"]["mechanical_conditioned"])
        for f in FIELDS:
            a, b = got["replay"][f], live[f]
            rel = abs(a - b) / abs(b)
            print(f"{f}: replay {a!r} live {b!r} relative difference {rel:.3g}")
            self.assertLessEqual(rel, 1e-9, f)

    def test_the_tool_reads_the_same_live_estimate_from_the_log(self):
        got = replay_json("default-live")
        live = live_estimate()
        for f in FIELDS:
            self.assertEqual(got["live"][f], live[f], f)

    def test_other_settings_give_other_conditioned_estimates_near_the_true_values(self):
        base = replay_json("base")["replay"]
        for name, args in (("all-phases", ("--all-phases",)), ("window", ("--window-s", "0.03"))):
            got = replay_json(name, *args)
            est, true = got["replay"], got["true"]
            self.assertTrue(est["electrical_conditioned"] and est["mechanical_conditioned"], name)
            self.assertNotEqual(est["Rs_Ohm"], base["Rs_Ohm"], name)
            for f in ("Rs_Ohm", "L_H", "ep_Nm_A", "J_kgm2"):
                self.assertLess(abs(est[f] / true[f] - 1.0), 0.15, f"{name}: {f}")
        self.assertEqual(replay_json("window-count", "--window-s", "0.03")["samples_used"], 301)

    def test_a_window_longer_than_the_logged_stage_is_refused(self):
        r = replay(ARGS.log, "--window-s", "0.2")
        self.assertEqual(r.returncode, 2)
        self.assertIn("longer than the logged identification stage", r.stderr)

    def test_a_file_that_is_not_an_lcm_log_is_an_error(self):
        junk = Path(ARGS.workdir) / "junk.lcmlog"
        junk.write_bytes(bytes(range(256)) * 64)
        r = replay(str(junk))
        self.assertEqual(r.returncode, 2)
        self.assertIn("not an LCM log", r.stderr)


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
