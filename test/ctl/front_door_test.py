#!/usr/bin/env python3
"""The front door: every script fed bad arguments exits 2 with one line naming the argument,
before it starts anything, and leaves no process behind (each runs in its own session, which
must be empty once it exited). BLDC_NO_SETUP=1: the scripts use the build as it is.

  front_door_test.py --root SOURCE_DIR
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
    ("soak", ["--minutes", "abc"], r"--minutes must be a number > 0, got 'abc'"),
    ("soak", ["--period-us", "0"], r"--period-us: Value 0 not in range"),
    ("soak", ["--bogus"], r"unknown option '--bogus'"),
    ("bench", ["--bogus"], r"unknown argument '--bogus'"),
    ("can-up", ["--bitrate", "abc"], r"--bitrate abc: the arbitration rate must be"),
    ("can-up", ["--node-id", "99"], r"--node-id 99: must be 0..15"),
    ("vmrun", ["--mtu", "x"], r"--mtu needs a number"),
    ("vmrun", [], r"no command given"),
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


def main() -> None:
    global ARGS
    p = argparse.ArgumentParser()
    p.add_argument("--root", required=True)
    ARGS, rest = p.parse_known_args()
    unittest.main(argv=[sys.argv[0], "-v", *rest])


if __name__ == "__main__":
    main()
