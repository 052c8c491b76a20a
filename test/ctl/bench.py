"""Test bench for the console tests: bldc-plant + bldc-drive pairs by name on one LCM URL, run as
a user runs them (the service's --run none), stopped and checked at the end.

  with Bench(args, url) as bench:
      bench.pair("A", timing="lockstep")
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def add_paths(build: str) -> None:
    """The build's bldc package and LCM types, as bldc-ctl's launcher sets them."""
    sys.path[:0] = [f"{build}/python", f"{build}/lcm_types/python"]


class Bench:
    def __init__(self, build: str, url: str):
        self.build = build
        self.url = url
        self.dir = Path(tempfile.mkdtemp(prefix="bldc-ctl-test."))
        self.procs: list[tuple[str, subprocess.Popen]] = []

    def __enter__(self) -> "Bench":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self, label: str, argv: list[str]) -> subprocess.Popen:
        with open(self.dir / f"{label}.log", "w") as log:
            p = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                 start_new_session=True)
        self.procs.append((label, p))
        return p

    def pair(self, name: str, timing: str = "lockstep", plant_args: tuple = (),
             drive_args: tuple = ()) -> None:
        """Starts the emulator and the drive `name` and waits until the drive publishes."""
        sock = str(self.dir / f"{name}.sock")
        common = ["--name", name, "--lcm-url", self.url, "--timing", timing, "--socket", sock]
        # No load: an idle emulator's constant load torque would spin the rotor up backwards.
        self.start(f"{name}-plant", [f"{self.build}/plant/app/bldc-plant", *common,
                                     "--load-Nm", "0", "--watchdog-ms", "5000", *plant_args])
        deadline = time.monotonic() + 10
        while not os.path.exists(sock):
            self.check_alive()
            if time.monotonic() > deadline:
                raise AssertionError(f"bldc-plant {name} made no socket in 10 s: {self.log(name + '-plant')}")
            time.sleep(0.02)
        # These tests are about the console: a host stall (this VM loses its vCPU for 50-100 ms
        # at times) must not fault the drive, so its link tolerates 2 s of silence.
        tolerant = ["--lockstep-timeout-ms", "2000", "--max-missed", "20000",
                    "--max-late-per-block", "1000000"]
        self.start(f"{name}-drive", [f"{self.build}/src/server/bldc-drive", *common, *tolerant,
                                     *drive_args])
        import bldc
        with bldc.Drive(name, self.url, timeout_s=0.2) as d:
            deadline = time.monotonic() + 10
            while True:
                self.check_alive()
                try:
                    d.status()
                    return
                except bldc.NoReply:
                    if time.monotonic() > deadline:
                        raise

    def log(self, label: str) -> str:
        return (self.dir / f"{label}.log").read_text()

    def check_alive(self) -> None:
        for label, p in self.procs:
            if p.poll() is not None:
                raise AssertionError(f"{label} exited ({p.returncode}): {self.log(label)}")

    def stop_all(self) -> None:
        """SIGINT to drives and logger, then SIGTERM to the emulators; each must end in 5 s."""
        for label, p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGINT if "plant" not in label else signal.SIGTERM)
                try:
                    p.wait(5)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
                    raise AssertionError(f"{label} did not end within 5 s of its signal")
        self.procs.clear()

    def close(self) -> None:
        self.stop_all()
        shutil.rmtree(self.dir, ignore_errors=True)


# How long the tests wait for a drive's reply. A loaded CI machine can hold one past
# bldc-ctl's default; these tests check the answers, and measure the round trip separately.
# A later --timeout in a test's arguments wins.
REPLY_TIMEOUT_S = 10.0


def ctl(build: str, *args: str, timeout: float = 30) -> subprocess.CompletedProcess:
    return subprocess.run([f"{build}/python/bldc-ctl", "--timeout", f"{REPLY_TIMEOUT_S:g}", *args],
                          capture_output=True, text=True, timeout=timeout)


def round_trip_ms(stdout: str) -> list[float]:
    return [float(x) for x in re.findall(r"reply in ([0-9.]+) ms", stdout)]
