#!/usr/bin/env python3
"""Records the LCM log of one lockstep paper run (bldc-plant + bldc-drive + lcm-logger) for the
plot and replay tests: the ctest fixture RecordedLockstepRun. Standard library only.

  record_lockstep_log.py --plant BIN --drive BIN --logger BIN --url URL --out FILE
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def wait_subscribed(pid: int, url: str, timeout_s: float = 10.0) -> None:
    """Waits for the logger's receive socket on the udpm port (it subscribes after opening the
    file, so a run started before that would be missing its first messages)."""
    port = int(re.match(r"udpm://[^:/?]+:(\d+)", url).group(1))
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        inodes = set()
        for fd in Path(f"/proc/{pid}/fd").iterdir():
            try:
                target = os.readlink(fd)
            except OSError:
                continue
            if target.startswith("socket:["):
                inodes.add(target[8:-1])
        for line in Path("/proc/net/udp").read_text().splitlines()[1:]:
            cols = line.split()
            if int(cols[1].split(":")[1], 16) == port and cols[9] in inodes:
                return
        time.sleep(0.01)
    sys.exit(f"lcm-logger did not subscribe to {url} within {timeout_s} s")


def main() -> int:
    ap = argparse.ArgumentParser()
    for name in ("plant", "drive", "logger", "url", "out"):
        ap.add_argument(f"--{name}", required=True)
    ap.add_argument("--seed", default="1")
    a = ap.parse_args()
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(prefix="bldc-record-") as tmp:
        sock = f"{tmp}/plant.sock"
        logger = subprocess.Popen([a.logger, "--quiet", "--force", f"--lcm-url={a.url}", str(out)])
        plant = None
        try:
            wait_subscribed(logger.pid, a.url)
            plant = subprocess.Popen([a.plant, "--socket", sock, "--timing", "lockstep",
                                      "--seed", a.seed, "--snr-db", "20", "--lcm-url", a.url,
                                      "--quiet"])
            deadline = time.monotonic() + 10.0
            while not os.path.exists(sock):
                if time.monotonic() > deadline or plant.poll() is not None:
                    sys.exit("bldc-plant did not open its socket")
                time.sleep(0.01)
            drive = subprocess.run(
                [a.drive, "--socket", sock, "--timing", "lockstep", "--lcm-url", a.url,
                 "--run", "paper", "--exit-when-done", "--exit-on-fault"],
                timeout=60, stdout=subprocess.DEVNULL)
            if drive.returncode != 0:
                sys.exit(f"bldc-drive exited with {drive.returncode}")
        finally:
            if plant is not None:
                plant.send_signal(signal.SIGTERM)
                plant.wait(timeout=10)
            time.sleep(0.3)  # the logger drops what it has not written when it stops
            logger.send_signal(signal.SIGINT)
            logger.wait(timeout=10)
    size = out.stat().st_size if out.exists() else 0
    if size == 0:
        sys.exit(f"{out} is empty")
    print(f"recorded {out} ({size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
