#!/usr/bin/env python3
"""bldc-ctl watch in a real terminal (tmux, a private server): the screen, captured while the
drive identifies and controls, shows the state, ω vs ω*, currents, estimates and loop timing;
Ctrl-C ends it with exit 0 and the terminal restored; a timed watch on a lockstep drive (which publishes
its 100 Hz state faster than real time) takes as many states per second as a plain subscriber.

  watch_tmux_test.py --build BUILD --url URL
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import time
import unittest

from bench import REPLY_TIMEOUT_S, Bench, add_paths

ARGS: argparse.Namespace
NAME = "WATCHED"


class Tmux:
    def __init__(self, socket: str):
        self.base = ["tmux", "-L", socket, "-f", "/dev/null"]

    def __call__(self, *args: str) -> str:
        return subprocess.run([*self.base, *args], capture_output=True, text=True, check=True,
                              timeout=10).stdout

    def screen(self) -> str:
        return self("capture-pane", "-p", "-t", "w")

    def wait_for(self, pattern: str, timeout_s: float = 20.0) -> str:
        deadline = time.monotonic() + timeout_s
        while True:
            text = self.screen()
            if re.search(pattern, text):
                return text
            if time.monotonic() > deadline:
                raise AssertionError(f"screen never showed {pattern!r}:\n{text}")
            time.sleep(0.1)

    def kill(self) -> None:
        subprocess.run([*self.base, "kill-server"], capture_output=True, timeout=10)


@unittest.skipIf(shutil.which("tmux") is None, "tmux is not installed (scripts/setup installs it)")
class Watch(unittest.TestCase):
    def test_watch_shows_the_drive_live_and_ends_cleanly_on_ctrl_c(self):
        import bldc
        with Bench(ARGS.build, ARGS.url) as bench:
            bench.pair(NAME, "lockstep")
            tmux = Tmux(f"bldc-watch-{bench.dir.name}")
            done = bench.dir / "exit"
            cmd = (f"{ARGS.build}/python/bldc-ctl --drive {NAME} --lcm-url '{ARGS.url}' watch; "
                   f"echo $? > {done}; sleep 30")
            try:
                tmux("new-session", "-d", "-s", "w", "-x", "120", "-y", "30", cmd)
                tmux.wait_for(rf"drive {NAME} on ")
                tmux.wait_for(r"state   IDLE")
                with bldc.Drive(NAME, ARGS.url, timeout_s=REPLY_TIMEOUT_S) as d:
                    d.identify(then_control_s=0.0)
                    d.wait_for_mode("CONTROL", 20)
                    d.reference_constant(60.0)
                screen = tmux.wait_for(r"state   CONTROL.*\n(.*\n)*omega +-?[0-9.]+ rad/s +omega\* +60\.00")
                for pattern in (r"i +-?[0-9.]+ +-?[0-9.]+ +-?[0-9.]+ +A +i\*",
                                r"estimates +Rs [0-9.e-]+ Ohm +L [0-9.e-]+ H +ep [0-9.e-]+ N\*m/A",
                                r"electrical conditioned",
                                r"loop +lockstep 100 us: \d+ cycles, \d+ overruns",  # 1 Hz
                                r"view +[0-9.]+ states/s received"):
                    screen = tmux.wait_for(pattern)
                print("\n--- captured screen ---\n" + screen, file=sys.stderr)
                with bldc.Drive(NAME, ARGS.url, timeout_s=REPLY_TIMEOUT_S) as d:
                    d.stop()
                tmux("send-keys", "-t", "w", "C-c")
                deadline = time.monotonic() + 10
                while not done.exists() and time.monotonic() < deadline:
                    time.sleep(0.1)
                self.assertTrue(done.exists(), tmux.screen())
                self.assertEqual(done.read_text().strip(), "0")
                after = tmux.screen()
                self.assertRegex(after, rf"watch: {NAME}: \d+ states in [0-9.]+ s")
                self.assertNotIn("Traceback", after)
            finally:
                tmux.kill()

    def test_a_timed_watch_keeps_up_with_the_drive_s_state(self):
        with Bench(ARGS.build, ARGS.url) as bench:
            # Lockstep: the drive runs as fast as the emulator answers, ~2-3x real time here, so
            # its 100 Hz (of drive time) state comes faster than in real time, and no host stall
            # can fault it.
            bench.pair(NAME + "_RATE", "lockstep")
            import bldc
            # the drive publishes while it runs
            with bldc.Drive(NAME + "_RATE", ARGS.url, timeout_s=REPLY_TIMEOUT_S) as d:
                d.identify(then_control_s=0.0)
                d.wait_for_mode("CONTROL", 20)
            tmux = Tmux(f"bldc-rate-{bench.dir.name}")
            done = bench.dir / "exit"
            cmd = (f"{ARGS.build}/python/bldc-ctl --drive {NAME}_RATE --lcm-url '{ARGS.url}' "
                   f"watch --duration 5; echo $? > {done}; sleep 30")
            # What the drive published meanwhile, counted by a plain subscriber beside the view.
            published = 0
            with bldc.Drive(NAME + "_RATE", ARGS.url, timeout_s=REPLY_TIMEOUT_S) as ref:
                try:
                    tmux("new-session", "-d", "-s", "w", "-x", "120", "-y", "30", cmd)
                    deadline = time.monotonic() + 20
                    t0 = time.monotonic()
                    for _ in ref.states():
                        published += 1
                        if done.exists():
                            break
                        self.assertLess(time.monotonic(), deadline, tmux.screen())
                    published_hz = published / (time.monotonic() - t0)
                    time.sleep(0.2)
                    screen = tmux.screen()
                finally:
                    tmux.kill()
            self.assertEqual(done.read_text().strip(), "0")
            found = re.findall(r"watch: .*redraws", screen)
            self.assertTrue(found, screen)
            line = found[-1]
            print(f"\n{line}", file=sys.stderr)
            m = re.search(r"(\d+) states in ([0-9.]+) s \(([0-9.]+)/s\), (\d+) gaps", line)
            self.assertIsNotNone(m, line)
            received, rate = int(m.group(1)), float(m.group(3))
            print(f"a plain subscriber meanwhile: {published} states, {published_hz:.1f}/s",
                  file=sys.stderr)
            # The view takes every state the drive publishes, at whatever rate the drive runs
            # (lockstep motor time runs slower than the wall clock in a sanitizer build).
            self.assertGreater(published, 20, "the drive published almost nothing")
            self.assertGreater(received, 20, line)
            self.assertGreater(rate, 0.95 * published_hz, line)


def main() -> None:
    global ARGS
    p = argparse.ArgumentParser()
    p.add_argument("--build", required=True)
    p.add_argument("--url", required=True)
    ARGS, rest = p.parse_known_args()
    add_paths(ARGS.build)
    unittest.main(argv=[sys.argv[0], "-v", *rest])


if __name__ == "__main__":
    main()
