#!/usr/bin/env python3
"""bldc-ctl as a person uses it, against a real bldc-plant + bldc-drive (the service's --run none)
in lockstep or real time: every command, its reply and exit status, every refusal with the
drive's reason, and the bad inputs (unknown drive, unreachable URL, out-of-range value, bad
argument) each with one clear line and a non-zero exit.

  ctl_commands_test.py --build BUILD --url URL --timing lockstep|realtime
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import unittest

from bench import REPLY_TIMEOUT_S, Bench, add_paths, ctl, round_trip_ms

ARGS: argparse.Namespace
NAME = "CTL_TEST"


class Console(unittest.TestCase):
    bench: Bench

    @classmethod
    def setUpClass(cls):
        cls.bench = Bench(ARGS.build, ARGS.url)
        cls.bench.pair(NAME, ARGS.timing)

    @classmethod
    def tearDownClass(cls):
        cls.bench.close()

    def ctl(self, *args: str, rc: int = 0) -> str:
        r = ctl(ARGS.build, "--drive", NAME, "--lcm-url", ARGS.url, *args)
        self.assertEqual(r.returncode, rc, f"bldc-ctl {' '.join(args)}: {r.stdout}{r.stderr}")
        return r.stdout if rc == 0 else r.stderr

    def wait_mode(self, mode: str, timeout_s: float = 20.0) -> None:
        import bldc
        with bldc.Drive(NAME, ARGS.url, timeout_s=REPLY_TIMEOUT_S) as d:
            d.wait_for_mode(mode, timeout_s)

    def test_1_a_fresh_drive_is_listed_and_idle(self):
        out = ctl(ARGS.build, "--lcm-url", ARGS.url, "list").stdout
        self.assertRegex(out, rf"{NAME}\s+IDLE\s+none\s+emulator")
        out = self.ctl("status")
        self.assertIn(f"drive    {NAME} on {ARGS.url}", out)
        self.assertIn("state    IDLE", out)

    def test_2_control_before_identification_is_refused_by_the_control_loop(self):
        err = self.ctl("control", rc=1)
        self.assertIn(f"{NAME} refused START_CONTROL: refused by the control loop: "
                      "identification not conditioned", err)

    def test_3_a_reference_beyond_the_speed_limit_is_refused_with_the_limit(self):
        err = self.ctl("reference", "constant", "1000", rc=1)
        self.assertRegex(err, r"refused SET_REFERENCE: omega_ref_rad_s must be finite and "
                              r"within ±[0-9.]+ rad/s, got 1000")

    def test_4_identify_then_control_runs_the_sequence_and_every_command_is_answered(self):
        out = self.ctl("identify")  # control until stop
        self.assertIn(f"{NAME}: ARM accepted: armed for", out)
        self.assertRegex(out, rf"{NAME}: START_IDENTIFICATION accepted \(reply in [0-9.]+ ms; "
                              r"drive (IDENTIFY|CONTROL)\)")
        self.wait_mode("CONTROL")
        out = self.ctl("reference", "constant", "50")
        self.assertIn("SET_REFERENCE accepted", out)
        out = self.ctl("reference", "paper")
        self.assertIn("SET_REFERENCE accepted", out)
        self.assertIn("state    CONTROL", self.ctl("status"))
        out = self.ctl("stop")
        self.assertRegex(out, r"STOP accepted \(reply in [0-9.]+ ms; drive IDLE\)")
        out = self.ctl("control", "--duration", "1")  # identified now: control is allowed
        self.assertIn("START_CONTROL accepted", out)
        self.assertRegex(self.ctl("disarm"), r"DISARM accepted .*drive IDLE")

    def test_5_an_energising_command_without_arm_is_refused_after_disarm(self):
        import bldc
        with bldc.Drive(NAME, ARGS.url, timeout_s=REPLY_TIMEOUT_S) as d:
            d.disarm()
            with self.assertRaises(bldc.Refused) as e:
                d.control(arm=False)
            self.assertIn("not armed: send ARM first", e.exception.reason)

    def test_6_a_faulted_drive_refuses_until_clear_fault(self):
        self.ctl("clear-fault")  # not faulted: the control loop applies it as a no-op
        name = NAME + "_TRIP"  # a second drive whose emulator reports 100 A spikes
        # For 5 ms, from 0.5 s of plant time in lockstep (its clock starts with the drive) or
        # 4 s in real time (its clock runs before the drive has connected): a real-time drive
        # that cannot keep up (a sanitizer build) takes the newest sample and may skip one
        # spike, not fifty.
        first = 5000 if ARGS.timing == "lockstep" else 40000
        spikes = [a for p in range(first, first + 50) for a in ("--inject", f"spike@{p}:100")]
        with Bench(ARGS.build, ARGS.url) as bench:
            bench.pair(name, ARGS.timing, plant_args=tuple(spikes))
            base = ("--drive", name, "--lcm-url", ARGS.url)
            import bldc
            with bldc.Drive(name, ARGS.url, timeout_s=REPLY_TIMEOUT_S) as d:
                # Lockstep plant time runs at the drive's pace: 0.3x the wall clock under TSan.
                d.wait_for_mode("FAULT", 60)
            status = ctl(ARGS.build, *base, "status").stdout
            self.assertRegex(status, r"state    FAULT .*\nfault    over_current \(\d+\): phase "
                                     r"current .* beyond the trip level")
            r = ctl(ARGS.build, *base, "identify")
            self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
            self.assertIn(f"{name} refused START_IDENTIFICATION: refused by the control loop: "
                          "the drive is in FAULT (clear_fault first)", r.stderr)
            r = ctl(ARGS.build, *base, "clear-fault")
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertRegex(r.stdout, r"CLEAR_FAULT accepted .*drive IDLE")

    def test_7_round_trip_of_a_command_is_milliseconds(self):
        import bldc
        rts = []
        with bldc.Drive(NAME, ARGS.url, timeout_s=REPLY_TIMEOUT_S) as d:
            for _ in range(20):
                rts.append(d.arm().round_trip_s * 1e3)
                time.sleep(0.06)  # under the drive's rate limit (20/s)
        rts.sort()
        p50, worst = statistics.median(rts), rts[-1]
        print(f"\nround trip ARM -> reply ({ARGS.timing}, in-process bldc.Drive): "
              f"median {p50:.2f} ms, max {worst:.2f} ms over {len(rts)}", file=sys.stderr)
        self.assertLess(p50, 50.0)
        t0 = time.perf_counter()
        out = self.ctl("arm")
        wall_ms = (time.perf_counter() - t0) * 1e3
        print(f"bldc-ctl arm: reply in {round_trip_ms(out)[0]:.2f} ms, whole process "
              f"{wall_ms:.0f} ms", file=sys.stderr)

    def test_8_bad_input_gives_one_clear_line_and_a_non_zero_exit(self):
        r = ctl(ARGS.build, "--drive", "NOBODY", "--lcm-url", ARGS.url, "--timeout", "0.5",
                "status")
        self.assertEqual(r.returncode, 1)
        self.assertIn(f"no status (NOBODY_DRIVE_STATUS) from drive 'NOBODY' on {ARGS.url} "
                      "within 0.5 s", r.stderr)
        r = ctl(ARGS.build, "--drive", "NOBODY", "--lcm-url", ARGS.url, "--timeout", "0.5", "arm")
        self.assertEqual(r.returncode, 1)
        self.assertIn("no reply to ARM from drive 'NOBODY'", r.stderr)
        r = ctl(ARGS.build, "--drive", NAME, "--lcm-url", "udpm://239.255.76.67:7799?ttl=0",
                "--timeout", "0.5", "stop")
        self.assertEqual(r.returncode, 1)
        self.assertIn(f"from drive '{NAME}' on udpm://239.255.76.67:7799?ttl=0", r.stderr)
        r = ctl(ARGS.build, "--lcm-url", "nonsense://x", "status")
        self.assertEqual(r.returncode, 1)
        self.assertIn("cannot open LCM at 'nonsense://x'", r.stderr)
        for argv, word in ((["identify", "--duration", "-1"], "--duration"),
                           (["reference", "constant", "fast"], "argument W"),
                           (["--timeout", "soon", "status"], "--timeout"),
                           (["spin"], "invalid choice: 'spin'")):
            r = ctl(ARGS.build, *argv)
            self.assertEqual(r.returncode, 2, argv)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertIn(word, r.stderr)
        r = ctl(ARGS.build, "--drive", NAME, "--lcm-url", ARGS.url, "watch")  # no terminal
        self.assertEqual(r.returncode, 2)
        self.assertIn("watch needs a terminal", r.stderr)

    def test_9_the_processes_ran_throughout(self):
        self.bench.check_alive()


def main() -> None:
    global ARGS
    p = argparse.ArgumentParser()
    p.add_argument("--build", required=True)
    p.add_argument("--url", required=True)
    p.add_argument("--timing", choices=["lockstep", "realtime"], required=True)
    ARGS, rest = p.parse_known_args()
    add_paths(ARGS.build)
    unittest.main(argv=[sys.argv[0], "-v", *rest])


if __name__ == "__main__":
    main()
