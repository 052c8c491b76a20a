#!/usr/bin/env python3
"""The front door: every script and every program fed bad arguments exits 2 with one line
naming the argument, before it starts anything, and leaves no process behind (each runs in its
own session, which must be empty once it exited). BLDC_NO_SETUP=1: the scripts use the build as
it is.

  front_door_test.py --root SOURCE_DIR --build BUILD_DIR
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import unittest

ARGS: argparse.Namespace

# script, arguments, what the one line must say
CASES = [
    ("hil", ["--snr-db", "abc"], r"--snr-db: Value abc not in range"),
    ("hil", ["--period-us", "0"], r"--period-us: Value 0 not in range 10 to 10000"),
    ("hil", ["--name", "a-b"], r"--name: lcm.name: 'a-b' has '-'"),
    ("hil", ["--timing", "fast"], r"--timing must be realtime or lockstep, got 'fast'"),
    ("hil", ["--seed"], r"--seed needs a value"),
    ("hil", ["--bogus"], r"unknown argument '--bogus'"),
    ("spy", ["--bogus"], r"unknown argument '--bogus'"),
    ("spy", ["--lcm-url"], r"--lcm-url needs a value"),
    ("plot", [], r"usage: scripts/plot LOG"),
    ("plot", ["/nonexistent/run.lcmlog"], r"/nonexistent/run.lcmlog: no such file"),
    ("replay", ["/nonexistent/run.lcmlog"], r"/nonexistent/run.lcmlog: no such file"),
    ("replay", ["--bogus"], r"^bldc-replay: unknown argument '--bogus'"),
    ("soak", ["--minutes", "abc"], r"--minutes must be a number > 0, got 'abc'"),
    ("soak", ["--period-us", "0"], r"--period-us: Value 0 not in range"),
    ("soak", ["--bogus"], r"unknown option '--bogus'"),
    ("bench", ["--bogus"], r"unknown argument '--bogus'"),
    ("can-up", ["--bitrate", "abc"], r"--bitrate abc: the arbitration rate must be"),
    ("can-up", ["--node-id", "99"], r"--node-id 99: must be 0..15"),
    ("vmrun", ["--mtu", "x"], r"--mtu needs a number"),
    ("vmrun", [], r"no command given"),
]

# The programs (CLI11, config/command_line.hpp): a program under BUILD_DIR, arguments, the line.
# An unknown flag is named even where a required argument is missing too (bldc-replay's LOG).
PROGRAM_CASES = [
    ("src/server/bldc-drive", ["--bogus"], r"^bldc-drive: unknown argument '--bogus'"),
    ("src/server/bldc-drive", ["--node-id", "16"], r"^bldc-drive: --node-id: Value 16 not in"),
    ("plant/app/bldc-plant", ["--bogus"], r"^bldc-plant: unknown argument '--bogus'"),
    ("src/sim/bldc-sim", ["--bogus"], r"^bldc-sim: unknown argument '--bogus'"),
    ("src/sim/bldc-sim", ["--seeds"], r"^bldc-sim: --seeds: 1 required .* missing"),
    ("src/replay/bldc-replay", ["--bogus"], r"^bldc-replay: unknown argument '--bogus'"),
    ("src/replay/bldc-replay", ["a.log", "b.log"], r"^bldc-replay: unknown argument 'b.log'"),
    ("src/replay/bldc-replay", [], r"^bldc-replay: log is required"),
    ("src/sim/bldc-identify-bench", ["--bogus"],
     r"^bldc-identify-bench: unknown argument '--bogus'"),
    ("src/sim/bldc-track-bench", ["--bogus"], r"^bldc-track-bench: unknown argument '--bogus'"),
    ("src/sim/bldc-track-bench", ["--seeds", "0"], r"^bldc-track-bench: --seeds: Value 0 not in"),
    ("src/sim/bldc-track-bench", ["--snr-db", "loud"], r"^bldc-track-bench: --snr-db: 'loud'"),
]


def session_members(sid: int) -> list[str]:
    out = subprocess.run(["ps", "-eo", "sid=,pid=,args="], capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if line.split(None, 1)[0] == str(sid)]


class FrontDoor(unittest.TestCase):
    def test_every_script_refuses_bad_arguments_at_once_with_exit_2(self):
        env = dict(os.environ, BLDC_NO_SETUP="1")
        for script, argv, message in CASES:
            with self.subTest(script=script, argv=argv):
                p = subprocess.Popen([f"{ARGS.root}/scripts/{script}", *argv], env=env,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     start_new_session=True)
                out, err = p.communicate(timeout=30)
                self.assertEqual(p.returncode, 2, f"{script} {argv}: {err}")
                self.assertRegex(err, message)
                self.assertFalse(session_members(p.pid), f"{script} left processes behind")
                if script not in ("plot",):  # argparse adds its usage line above the error
                    self.assertEqual(len(err.strip().splitlines()), 1, err)

    def test_every_program_refuses_bad_arguments_with_exit_2_and_one_line(self):
        for program, argv, message in PROGRAM_CASES:
            with self.subTest(program=program, argv=argv):
                p = subprocess.run([f"{ARGS.build}/{program}", *argv], capture_output=True,
                                   text=True, timeout=30)
                self.assertEqual(p.returncode, 2, f"{program} {argv}: {p.stderr}")
                self.assertRegex(p.stderr, message)
                self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)
                self.assertEqual(p.stdout, "")


def main() -> None:
    global ARGS
    p = argparse.ArgumentParser()
    p.add_argument("--root", required=True)
    p.add_argument("--build", required=True)
    ARGS, rest = p.parse_known_args()
    unittest.main(argv=[sys.argv[0], "-v", *rest])


if __name__ == "__main__":
    main()
