#!/usr/bin/env python3
"""lcm-spy decodes every channel of a real run (ctest LcmSpyDecodesEveryChannel).

Under a private Xvfb display and on a private LCM URL, with scripts/spy and lcm-logger listening:
  1. records the paper's experiment (bldc-plant + bldc-drive in lockstep, --run paper);
  2. runs the drive on (a long control stage, stopped by the test) and, while its messages flow,
     screenshots lcm-spy's channel table (lcm_spy_channels.png), double-clicks BLDC_DRIVE_STATE
     and screenshots its decoded fields (lcm_spy_drive_state.png), both saved in --outdir;
     checks the screenshots are not blank, that the table filled in (against the screenshot of
     the empty table), that the viewer opened and that lcm-spy loaded the 11 types of the jar;
  3. runs LcmLogTypesCheck on the log of step 1: every channel's type is found by fingerprint as
     lcm-spy finds it, every message decodes, and every channel of --require is there.
Exits 0 on success, 1 naming what failed, 77 (ctest skip) when Xvfb, java, xdotool or ImageMagick
is not installed (scripts/setup installs them), so a missing tool never passes silently."""

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from typing import NoReturn

SKIP = 77
MIN_COLOURS = 8           # an empty Xvfb root is 1 colour; lcm-spy's empty window about 20
ROW0_Y_PX, ROW_HEIGHT_PX = 27, 16  # lcm-spy's channel table at its default font (Xvfb)
MIN_CHANGED_PIXELS = 2000  # eight table rows of text, against the empty table


def log(msg: str) -> None:
    print(f"[spy_test] {msg}", flush=True)


def fail(msg: str) -> NoReturn:
    print(f"[spy_test] FAIL: {msg}", flush=True)
    sys.exit(1)


def wait_for(what: str, predicate, timeout_s: float, proc: subprocess.Popen | None = None):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            fail(f"{what}: the process ended first with exit code {proc.returncode}")
        time.sleep(0.1)
    fail(f"{what}: not within {timeout_s:.0f} s")


def read(path: str) -> str:
    try:
        with open(path, errors="replace") as f:
            return f.read()
    except FileNotFoundError:
        return ""


def stop(proc: subprocess.Popen | None, sig: int = signal.SIGTERM, timeout_s: float = 5) -> None:
    if proc is None or proc.poll() is not None:
        return
    proc.send_signal(sig)
    try:
        proc.wait(timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def screenshot(display: str, path: str) -> None:
    env = dict(os.environ, DISPLAY=display)
    subprocess.run(["import", "-window", "root", path], env=env, check=True)


def colours(path: str) -> int:
    out = subprocess.run(["identify", "-format", "%k", path], check=True, capture_output=True,
                         text=True).stdout
    return int(out.strip())


def changed_pixels(a: str, b: str) -> int:
    # compare exits 1 when the images differ: that is the expected case, not an error.
    r = subprocess.run(["compare", "-metric", "AE", a, b, "null:"], capture_output=True,
                       text=True)
    if r.returncode not in (0, 1):
        fail(f"compare failed: {r.stderr.strip()}")
    return int(float(r.stderr.split()[0]))


def start_pair(args, socket: str, extra: list[str]) -> tuple[subprocess.Popen, subprocess.Popen]:
    """bldc-plant and bldc-drive in lockstep on the paper's sequence; extra: drive flags."""
    plant = subprocess.Popen([args.plant, "--socket", socket, "--timing", "lockstep",
                              "--lcm-url", args.lcm_url, "--quiet"])
    # The test is about what lcm-spy shows, not the link's safety nets: a host stall (a vCPU
    # taken for 50-100 ms) or a sanitizer build's 5-15x slowdown must not end the run, so the
    # drive waits up to 2 s for a lockstep reply (default 200 ms).
    drive = subprocess.Popen([args.drive, "--socket", socket, "--timing", "lockstep",
                              "--lcm-url", args.lcm_url, "--run", "paper", "--exit-when-done",
                              "--exit-on-fault", "--lockstep-timeout-ms", "2000", *extra],
                             stdout=subprocess.DEVNULL)
    return plant, drive


def end_pair(plant: subprocess.Popen, drive: subprocess.Popen, what: str) -> None:
    """Waits for the drive (which ends the plant's link), then stops the plant; both must exit 0."""
    try:
        drive.wait(60)
    except subprocess.TimeoutExpired:
        fail(f"{what}: bldc-drive did not end within 60 s")
    stop(plant)
    if drive.returncode != 0 or plant.returncode != 0:
        fail(f"{what}: bldc-drive exited with {drive.returncode}, bldc-plant with "
             f"{plant.returncode}")


def send_arm(args, drive: subprocess.Popen) -> None:
    """ARM commands (harmless: ARM only opens the arm window) on BLDC_DRIVE_COMMAND every 20 ms
    until the drive has answered three on BLDC_DRIVE_COMMAND_REPLY (or the run ended): a lockstep
    run lasts only a few hundred ms, a command sent before the drive has subscribed is not heard,
    and lcm-logger, beside the run's sample traffic, can lose one datagram (UDP)."""
    import lcm
    sys.path.insert(0, args.types_dir)
    from bldc_lcm import drive_command_t
    lc = lcm.LCM(args.lcm_url)
    replies = []
    lc.subscribe("BLDC_DRIVE_COMMAND_REPLY", lambda channel, data: replies.append(data))
    seq = 0
    while len(replies) < 3 and drive.poll() is None:
        seq += 1
        m = drive_command_t()
        m.utime = int(time.time() * 1e6)
        m.seq = seq
        m.command = drive_command_t.ARM
        lc.publish("BLDC_DRIVE_COMMAND", m.encode())
        lc.handle_timeout(20)
    if not replies:
        fail(f"the drive answered none of {seq} ARM commands before it ended")


def xdotool(display: str, *words: str) -> str:
    return subprocess.run(["xdotool", *words], env=dict(os.environ, DISPLAY=display),
                          capture_output=True, text=True).stdout.strip()


def visible_popups(display: str) -> dict[str, str]:
    """The visible windows other than lcm-spy's main one (channel viewers, charts): id -> name."""
    ids = xdotool(display, "search", "--onlyvisible", "--name", ".").split()
    names = {w: xdotool(display, "getwindowname", w) for w in ids}
    return {w: n for w, n in names.items() if n and not n.startswith("LCM Spy")}


def open_viewer(display: str, channel: str, channels: list[str]) -> None:
    """Double-clicks lcm-spy's table row of channel until its viewer window is open.

    Rows are sorted by channel name, every channel seen since lcm-spy started (those of the
    recorded run included), so the row is where the sorted list of required channels puts it,
    unless lcm-spy has missed or gained a channel (LCM_SELF_TEST; under load it once showed
    BLDC_IDENTIFIED_PARAMS two rows early). A click that opens another channel's viewer says
    which way to go; that viewer is closed first, else it covers the table and takes the
    following clicks (it did: every later row then "opened nothing"). A click that opens nothing
    (missed under load) is repeated once, then the row is stepped away from the guess."""
    guess = channels.index(channel)
    around = iter([r for d in range(1, 8) for r in (guess + d, guess - d) if r >= 0])
    row, tried, missed_here = guess, [], 0
    for _ in range(16):
        popups = visible_popups(display)
        if channel in popups.values():  # opened late, after the last wait
            return
        for w in popups:
            xdotool(display, "windowunmap", "--sync", w)
        y = ROW0_Y_PX + ROW_HEIGHT_PX * row
        xdotool(display, "mousemove", "80", str(y), "click", "--repeat", "2", "--delay", "80",
                "1")
        tried.append(row)
        deadline = time.monotonic() + 4.0
        opened: list[str] = []
        while time.monotonic() < deadline and not opened:
            time.sleep(0.1)
            opened = [n for n in visible_popups(display).values()
                      if n.startswith(("BLDC_", "LCM_"))]  # channel viewers, not charts
        if channel in opened:
            return
        if opened:
            log(f"row {row} opened {opened[0]}'s viewer, not {channel}'s; moving "
                f"{'down' if opened[0] < channel else 'up'}")
            row = row + 1 if opened[0] < channel else max(row - 1, 0)
            missed_here = 0
        else:
            missed_here += 1
            if missed_here == 2:  # twice nothing: the next row around the guess, both sides
                row, missed_here = next(around, guess), 0
            log(f"a double click opened nothing; trying row {row}")
    fail(f"lcm-spy's {channel} viewer: no double click opened it (rows tried: {tried})")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spy", required=True, help="scripts/spy")
    ap.add_argument("--jar", required=True, help="the types jar")
    ap.add_argument("--check-classpath", required=True, help="class path of LcmLogTypesCheck")
    ap.add_argument("--plant", required=True)
    ap.add_argument("--drive", required=True)
    ap.add_argument("--logger", required=True, help="the wheel's lcm-logger binary")
    ap.add_argument("--lcm-url", required=True)
    ap.add_argument("--outdir", required=True, help="where the screenshots and the log go")
    ap.add_argument("--require", action="append", default=[], help="a channel that must be logged")
    ap.add_argument("--types-dir", required=True,
                    help="the build's Python bldc_lcm classes (to send a command)")
    args = ap.parse_args()

    for tool in ("Xvfb", "java", "xdotool", "import", "identify", "compare"):
        if shutil.which(tool) is None:
            print(f"SKIP: {tool} is not installed (scripts/setup installs xvfb, default-jre, "
                  "xdotool and imagemagick)", flush=True)
            return SKIP

    os.makedirs(args.outdir, exist_ok=True)
    shot_empty = os.path.join(args.outdir, "lcm_spy_empty.png")
    shot_table = os.path.join(args.outdir, "lcm_spy_channels.png")
    shot_viewer = os.path.join(args.outdir, "lcm_spy_drive_state.png")
    log_file = os.path.join(args.outdir, "run.lcm")
    spy_out = os.path.join(args.outdir, "spy.out")
    for f in (shot_empty, shot_table, shot_viewer, log_file, spy_out):
        if os.path.exists(f):
            os.remove(f)

    start = time.monotonic()
    run_dir = tempfile.mkdtemp(prefix="bldc-spy-test.")
    xvfb = spy = logger = plant = drive = None
    try:
        # -displayfd: Xvfb picks a free display number and writes it to the pipe when ready.
        read_fd, write_fd = os.pipe()
        xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(write_fd), "-screen", "0", "1024x640x24",
                                 "-nolisten", "tcp"], pass_fds=(write_fd,),
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(write_fd)
        with os.fdopen(read_fd) as r:
            number = r.readline().strip()
        if not number.isdigit():
            fail(f"Xvfb did not start (exit code {xvfb.poll()})")
        display = f":{number}"
        log(f"Xvfb on {display}")

        logger = subprocess.Popen([args.logger, "--quiet", "--force", f"--lcm-url={args.lcm_url}",
                                   log_file])
        with open(spy_out, "w") as out:
            spy = subprocess.Popen([args.spy, "--no-setup", "--jar", args.jar, "--lcm-url",
                                    args.lcm_url], env=dict(os.environ, DISPLAY=display),
                                   stdout=out, stderr=subprocess.STDOUT)
        # lcm-spy prints the types it found, shows its window, then opens LCM (which prints
        # its TTL line) and subscribes to every channel.
        wait_for("lcm-spy start", lambda: "TTL set to zero" in read(spy_out), 30, spy)
        found = re.search(r"Found (\d+) LCM types", read(spy_out))
        if not found or int(found.group(1)) < 11:
            fail(f"lcm-spy did not load the 11 types of {args.jar}: "
                 f"{found.group(0) if found else 'no Found line'} (see {spy_out})")
        time.sleep(0.5)
        screenshot(display, shot_empty)
        log(f"lcm-spy up ({found.group(0)}) after {time.monotonic() - start:.1f} s")

        # 1. The recorded run.
        socket = os.path.join(run_dir, "plant.sock")
        plant, drive = start_pair(args, socket, [])
        send_arm(args, drive)  # so the command channels carry traffic too
        end_pair(plant, drive, "recorded run")
        time.sleep(0.2)  # let the last messages reach the logger
        stop(logger, signal.SIGINT)
        if logger.returncode != 0:
            fail(f"lcm-logger exited with {logger.returncode}")
        log(f"paper run recorded to {log_file} after {time.monotonic() - start:.1f} s")

        # 2. lcm-spy while messages flow: a drive running on until the test stops it.
        plant, drive = start_pair(args, socket, ["--control-s", "600"])
        time.sleep(2.5)  # lcm-spy computes its rates once a second
        screenshot(display, shot_table)
        # BLDC_DRIVE_STATE's viewer shows every decoded field.
        open_viewer(display, "BLDC_DRIVE_STATE", sorted(args.require))
        time.sleep(1.5)
        screenshot(display, shot_viewer)
        if drive.poll() is not None:
            fail(f"bldc-drive ended (exit code {drive.returncode}) before the screenshots")
        drive.send_signal(signal.SIGINT)
        end_pair(plant, drive, "live run")
        if spy.poll() is not None:
            fail(f"lcm-spy ended during the run with exit code {spy.returncode} (see {spy_out})")
        log(f"screenshots taken after {time.monotonic() - start:.1f} s")

        for shot in (shot_table, shot_viewer):
            n_colours = colours(shot)
            n_changed = changed_pixels(shot_empty, shot)
            log(f"{shot}: {n_colours} colours, {n_changed} pixels differ from the empty table")
            if n_colours < MIN_COLOURS:
                fail(f"{shot} is blank: {n_colours} colours (< {MIN_COLOURS})")
            if n_changed < MIN_CHANGED_PIXELS:
                fail(f"{shot}: lcm-spy did not fill in: {n_changed} pixels changed "
                     f"(< {MIN_CHANGED_PIXELS})")
    finally:
        stop(drive, signal.SIGINT)
        stop(plant)
        stop(spy)
        stop(logger, signal.SIGINT)
        stop(xvfb)
        shutil.rmtree(run_dir, ignore_errors=True)

    # 3. Every channel of the recorded run decodes.
    check = subprocess.run(["java", "-cp", args.check_classpath, "LcmLogTypesCheck", log_file]
                           + [a for c in args.require for a in ("--require", c)])
    if check.returncode != 0:
        fail(f"LcmLogTypesCheck failed on {log_file} (exit code {check.returncode})")
    log(f"passed in {time.monotonic() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
