#!/usr/bin/env python3
"""Records the LCM log of one lockstep paper run (bldc-plant + bldc-drive + lcm-logger) for the
plot and replay tests: the ctest fixtures RecordedLockstepRun and RecordedOnlineLockstepRun. A
recording that lost messages is made again (up to five times).

  record_lockstep_log.py --plant BIN --drive BIN --logger BIN --url URL --out FILE
                         --types-dir BUILD/lcm_types/python [--seed N]
                         [--plant-arg=ARG]... [--drive-arg=ARG]...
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


def lost_messages(log: Path, types_dir: str) -> list[str]:
    """Gaps in the sequence numbers of the per-sample channels (a lockstep drive steps every
    cycle): messages the logger did not get."""
    sys.path.insert(0, types_dir)
    import lcm
    from bldc_lcm import drive_samples_t, plant_samples_t

    types = {"BLDC_DRIVE_SAMPLES": drive_samples_t, "BLDC_PLANT_TRUTH": plant_samples_t}
    seqs: dict[str, list[tuple[int, int]]] = {c: [] for c in types}
    for ev in lcm.EventLog(str(log), "r"):
        if ev.channel in types:
            m = types[ev.channel].decode(ev.data)
            seqs[ev.channel].append((m.first_sequence, m.count))
    problems = []
    for channel, s in seqs.items():
        if not s:
            problems.append(f"no {channel}")
            continue
        s.sort()
        missing = sum(b[0] - (a[0] + a[1]) for a, b in zip(s, s[1:]))
        if missing:
            problems.append(f"{channel}: {missing} samples lost")
    return problems


def logger_url(url: str) -> str:
    """The logger's own URL: the same group and port with a 4 MB receive buffer (the kernel's
    default 208 kB overflows when a lockstep run bursts)."""
    return url + ("&" if "?" in url else "?") + "recv_buf_size=4194304"


def record(a: argparse.Namespace, out: Path) -> None:
    out.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(prefix="bldc-record-") as tmp:
        sock = f"{tmp}/plant.sock"
        logger = subprocess.Popen([a.logger, "--quiet", "--force",
                                   f"--lcm-url={logger_url(a.url)}", str(out)])
        plant = None
        try:
            wait_subscribed(logger.pid, a.url)
            # Both ends on one CPU, as scripts/hil runs lockstep; the logger keeps the other.
            plant = subprocess.Popen([a.plant, "--socket", sock, "--timing", "lockstep",
                                      "--seed", a.seed, "--snr-db", "20", "--lcm-url", a.url,
                                      "--cpu", "1", "--quiet", *a.plant_arg])
            deadline = time.monotonic() + 10.0
            while not os.path.exists(sock):
                if time.monotonic() > deadline or plant.poll() is not None:
                    sys.exit("bldc-plant did not open its socket")
                time.sleep(0.01)
            drive = subprocess.run(
                [a.drive, "--socket", sock, "--timing", "lockstep", "--lcm-url", a.url,
                 "--cpu", "1", "--run", "paper", "--exit-when-done", "--exit-on-fault",
                 *a.drive_arg],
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
    if not out.exists() or out.stat().st_size == 0:
        sys.exit(f"{out} is empty")


def main() -> int:
    ap = argparse.ArgumentParser()
    for name in ("plant", "drive", "logger", "url", "out", "types-dir"):
        ap.add_argument(f"--{name}", required=True)
    ap.add_argument("--seed", default="1")
    # One more flag for either program each (--plant-arg=--schedule, --plant-arg=Rs_Ohm:...).
    ap.add_argument("--plant-arg", action="append", default=[])
    ap.add_argument("--drive-arg", action="append", default=[])
    a = ap.parse_args()
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    # Lockstep publishes ~13x faster than real time: on a loaded machine lcm-logger can still
    # fall behind and the kernel drop datagrams. That is not what the plot and replay tests
    # test, so a lossy recording is made again (and reported).
    for attempt in range(1, 6):
        record(a, out)
        problems = lost_messages(out, a.types_dir)
        if not problems:
            break
        print(f"recording {attempt}: {'; '.join(problems)}", file=sys.stderr)
    else:
        sys.exit(f"{out}: every recording lost messages")
    print(f"recorded {out} ({out.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
