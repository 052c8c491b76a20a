#!/usr/bin/env python3
"""Two drive + emulator pairs, A and B, on one LCM URL with lcm-logger recording everything: A is
identified and controlled while B idles, then B while A idles. In the log no message crosses
over: every channel is A_... or B_..., each status and plant_params carries its own name, each
command reaches only its drive (its seq is answered on its own reply channel only), and B's
samples stay IDLE while A runs. bldc-ctl list shows both. lcm-spy's type check (the types jar)
decodes every channel of both drives.

  two_drives_test.py --build BUILD --url URL --logger LCM_LOGGER [--spy-check-classpath CP]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
import unittest
from collections import defaultdict

from bench import REPLY_TIMEOUT_S, Bench, add_paths, ctl

ARGS: argparse.Namespace


class TwoDrives(unittest.TestCase):
    def test_two_pairs_on_one_url_never_hear_each_other(self):
        import bldc
        import lcm
        from bldc_lcm import command_reply_t, drive_command_t, drive_samples_t, drive_status_t
        from bldc_lcm import plant_params_t

        with Bench(ARGS.build, ARGS.url) as bench:
            log = bench.dir / "two.lcmlog"
            bench.start("logger", [ARGS.logger, "--quiet", "--force", f"--lcm-url={ARGS.url}",
                                   str(log)])
            time.sleep(0.5)  # the logger subscribes after it opened its file
            bench.pair("A", plant_args=("--seed", "1"))
            bench.pair("B", plant_args=("--seed", "2"))
            listed = ctl(ARGS.build, "--lcm-url", ARGS.url, "list").stdout
            self.assertRegex(listed, r"\nA\s+IDLE .*\nB\s+IDLE ")

            sent = {"A": set(), "B": set()}
            for active, idle in (("A", "B"), ("B", "A")):
                with (bldc.Drive(active, ARGS.url, timeout_s=REPLY_TIMEOUT_S) as d,
                      bldc.Drive(idle, ARGS.url, timeout_s=REPLY_TIMEOUT_S) as other):
                    for reply in (d.identify(then_control_s=0.3),):
                        sent[active].add(reply.seq)
                    d.wait_for_mode("CONTROL", 20)
                    self.assertEqual(other.status().mode, drive_status_t.MODE_IDLE)
                    d.wait_for_mode("IDLE", 20)
                    sent[active].add(d.stop().seq)
            # What each drive itself counted: ARM, START_IDENTIFICATION and STOP, its own three.
            for n in ("A", "B"):
                with bldc.Drive(n, ARGS.url, timeout_s=REPLY_TIMEOUT_S) as d:
                    self.assertEqual(d.status().commands_received, 3, n)
            time.sleep(0.3)
            bench.check_alive()
            bench.stop_all()

            by_channel = defaultdict(list)
            for ev in lcm.EventLog(str(log), "r"):
                if ev.channel != "LCM_SELF_TEST":  # LCM's own start-up probe
                    by_channel[ev.channel].append(ev.data)
            names = {ch.split("_", 1)[0] for ch in by_channel}
            span = {n: (float("inf"), float("-inf")) for n in ("A", "B")}
            self.assertEqual(names, {"A", "B"}, sorted(by_channel))
            for n in ("A", "B"):
                for suffix in ("_DRIVE_SAMPLES", "_DRIVE_STATE", "_DRIVE_STATUS", "_LOOP_STATS",
                               "_LINK_STATS", "_IDENTIFIED_PARAMS", "_DRIVE_COMMAND",
                               "_DRIVE_COMMAND_REPLY", "_PLANT_TRUTH", "_PLANT_PARAMS"):
                    self.assertIn(n + suffix, by_channel)
                for data in by_channel[n + "_DRIVE_STATUS"]:
                    self.assertEqual(drive_status_t.decode(data).name, n)
                for data in by_channel[n + "_PLANT_PARAMS"]:
                    self.assertEqual(plant_params_t.decode(data).name, n)
                commands = {drive_command_t.decode(d).seq for d in by_channel[n + "_DRIVE_COMMAND"]}
                replies = {command_reply_t.decode(d).seq
                           for d in by_channel[n + "_DRIVE_COMMAND_REPLY"]}
                other = "B" if n == "A" else "A"
                # lcm-logger may lose a datagram on a loaded machine (UDP): the log must show
                # commands and replies on each channel, none of them the other drive's; that
                # each drive got exactly its own is its count above.
                self.assertTrue(commands and replies, (n, commands, replies))
                self.assertFalse(commands & sent[other], f"{other}'s commands on {n}'s channel")
                self.assertFalse(replies & sent[other], f"replies to {other} on {n}'s channel")
                modes = set()
                for data in by_channel[n + "_DRIVE_SAMPLES"]:
                    m = drive_samples_t.decode(data)
                    modes.update(m.mode[:m.count])
                    span[n] = (min(span[n][0], m.first_sample_utime),
                               max(span[n][1], m.first_sample_utime))
                # An idle drive steps nothing: its samples are its own run's.
                self.assertEqual(modes, {drive_samples_t.MODE_IDENTIFY,
                                         drive_samples_t.MODE_CONTROL}, n)
            # A ran, then B: B's samples all come after A's (B never ran on A's commands).
            self.assertLess(span["A"][1], span["B"][0], span)
            if ARGS.spy_check_classpath:
                require = [a for ch in sorted(by_channel) for a in ("--require", ch)]
                r = subprocess.run(["java", "-cp", ARGS.spy_check_classpath, "LcmLogTypesCheck",
                                    str(log), *require], capture_output=True, text=True,
                                   timeout=60)
                self.assertEqual(r.returncode, 0, r.stdout + r.stderr)


def main() -> None:
    global ARGS
    p = argparse.ArgumentParser()
    p.add_argument("--build", required=True)
    p.add_argument("--url", required=True)
    p.add_argument("--logger", required=True)
    p.add_argument("--spy-check-classpath", default="")
    ARGS, rest = p.parse_known_args()
    add_paths(ARGS.build)
    unittest.main(argv=[sys.argv[0], "-v", *rest])


if __name__ == "__main__":
    main()
