#!/usr/bin/env python3
"""Soak: bldc-drive against bldc-plant in real time for a long run, with lcm-logger and a
live subscriber (as lcm-spy would be) attached. Reports overruns and worst wake latency, LCM
messages the subscriber and the log got against what the drive published (drive samples by
their sequence numbers), memory growth of both processes, and faults. Writes soak.json.

Run through scripts/soak (which does the set-up); see scripts/soak --help."""

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path


def rss_kB(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return -1


def with_big_receive_buffer(url: str) -> str:
    """url with a 4 MiB UDP receive buffer: the logger's and the live subscriber's."""
    return f"{url}{'&' if '?' in url else '?'}recv_buf_size=4194304"


# The default drive's channel names (bldc.Channels), filled in by main().
CH: dict[str, str] = {}

class Subscriber:
    """Counts every message per channel and the drive samples by sequence, like a monitor.

    Constant work per message: the samples seen are counted as the newest sequence moves on
    (a message that repeats older sequences adds nothing), so no per-message cost grows with the
    run's length. Its receive buffer is the logger's, 4 MiB: the live count must not lose
    messages the log keeps."""

    def __init__(self, lcm_mod, url: str, samples_type):
        self.lc = lcm_mod.LCM(with_big_receive_buffer(url))
        self.samples_type = samples_type
        self.counts: dict[str, int] = {}
        self.samples_seen = 0
        self.newest_seq = -1
        self.stop = False
        self.lc.subscribe(".*", self.on_message)
        self.thread = threading.Thread(target=self.run, daemon=True)

    def on_message(self, channel, data):
        self.counts[channel] = self.counts.get(channel, 0) + 1
        if channel == CH["samples"]:
            m = self.samples_type.decode(data)
            last = m.first_sequence + m.count - 1
            if last > self.newest_seq:
                self.samples_seen += last - max(m.first_sequence, self.newest_seq + 1) + 1
                self.newest_seq = last

    def run(self):
        while not self.stop:
            self.lc.handle_timeout(100)


def read_log(lcm_mod, path: Path, types) -> dict:
    samples_t, status_t, loop_t = types
    counts: dict[str, int] = {}
    seqs: set[int] = set()
    faults = []
    last_loop = None
    log = lcm_mod.EventLog(str(path), "r")
    for ev in log:
        counts[ev.channel] = counts.get(ev.channel, 0) + 1
        if ev.channel == CH["samples"]:
            m = samples_t.decode(ev.data)
            seqs.update(range(m.first_sequence, m.first_sequence + m.count))
        elif ev.channel == CH["status"]:
            m = status_t.decode(ev.data)
            new_fault = not faults or faults[-1]["name"] != m.fault_name
            if m.fault_code != status_t.FAULT_NONE and new_fault:
                faults.append({"code": m.fault_code, "name": m.fault_name,
                               "reason": m.fault_reason, "value": m.fault_value})
        elif ev.channel == CH["loop_stats"]:
            last_loop = loop_t.decode(ev.data)
    return {"counts": counts, "sample_seqs": seqs, "faults": faults, "loop": last_loop}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--venv", required=True)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--period-us", type=float, default=100.0)
    ap.add_argument("--lcm-url", default="udpm://239.255.76.67:7699?ttl=0")
    ap.add_argument("--out", required=True)
    ap.add_argument("--no-noise", action="store_true")
    ap.add_argument("--sample-every-s", type=float, default=10.0)
    args = ap.parse_args()
    if not (args.minutes > 0):
        ap.error("--minutes must be > 0")

    build = Path(args.build)
    sys.path[:0] = [str(build / "python"), str(build / "lcm_types" / "python")]
    import lcm  # noqa: E402  (the .venv's LCM)
    import bldc  # noqa: E402  (the channel names, from lcm_channels.hpp)
    CH.update(vars(bldc.Channels(bldc.DEFAULT_NAME)))
    from bldc_lcm import drive_samples_t, drive_status_t, loop_stats_t  # noqa: E402

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log_path = out / "soak.lcmlog"
    sock = f"/tmp/bldc-soak-{os.getpid()}.sock"
    duration_s = args.minutes * 60.0
    logger = next(Path(args.venv).glob("lib/python3*/site-packages/bin/lcm-logger"))
    procs = []

    def start(cmd, log_name):
        f = open(out / log_name, "w")
        p = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT)
        procs.append(p)
        return p

    try:
        logger_p = start([str(logger), "--quiet", "--force",
                          f"--lcm-url={with_big_receive_buffer(args.lcm_url)}", str(log_path)],
                         "logger.txt")
        sub = Subscriber(lcm, args.lcm_url, drive_samples_t)
        sub.thread.start()
        time.sleep(0.5)
        noise = ["--no-noise"] if args.no_noise else []
        plant = start([str(build / "plant/app/bldc-plant"), "--socket", sock, "--timing",
                       "realtime", "--period-us", str(args.period_us), "--cpu", "0",
                       "--priority", "70", "--lcm-url", args.lcm_url] + noise, "plant.txt")
        time.sleep(0.3)
        drive = start([str(build / "src/server/bldc-drive"), "--socket", sock, "--timing",
                       "realtime", "--period-us", str(args.period_us), "--cpu", "1",
                       "--priority", "80", "--lcm-url", args.lcm_url, "--run", "paper",
                       "--control-s", str(duration_s), "--exit-when-done",
                       "--summary", str(out / "summary.json")], "drive.txt")
        t0 = time.monotonic()
        memory = []
        next_sample = t0 + min(args.sample_every_s, 5.0)
        while drive.poll() is None:
            now = time.monotonic()
            if now >= next_sample:
                memory.append({"t_s": round(now - t0, 1), "drive_kB": rss_kB(drive.pid),
                               "plant_kB": rss_kB(plant.pid)})
                elapsed = now - t0
                print(f"[soak] {elapsed:6.0f} / {duration_s:.0f} s: drive RSS "
                      f"{memory[-1]['drive_kB']} kB, plant RSS {memory[-1]['plant_kB']} kB, "
                      f"{sub.samples_seen} samples seen live", flush=True)
                next_sample = now + args.sample_every_s
            if now - t0 > duration_s + 15:
                # A drive in FAULT never ends its sequence: stop it at the soak's end.
                print("[soak] the drive did not end its run (a fault?): stopping it", flush=True)
                drive.send_signal(signal.SIGINT)
                drive.wait(30)
                break
            time.sleep(0.2)
        drive_rc = drive.wait()
        time.sleep(0.5)
        plant.send_signal(signal.SIGINT)
        plant.wait(30)
        time.sleep(0.3)
        sub.stop = True
        logger_p.send_signal(signal.SIGINT)
        logger_p.wait(30)
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()

    logged = read_log(lcm, log_path, (drive_samples_t, drive_status_t, loop_stats_t))
    summary = {}
    try:
        summary = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        pass
    cycles = summary.get("loop", {}).get("cycles", 0)
    published = summary.get("loop", {}).get("samples_published", 0)
    seqs = logged["sample_seqs"]
    lost = published - len(seqs)
    growth = {}
    if len(memory) >= 2:
        # From the first sample after warm-up (the first is at <= 5 s) to the last.
        growth = {k: memory[-1][k] - memory[0][k] for k in ("drive_kB", "plant_kB")}
    loop = summary.get("loop", {})
    report = {
        "minutes": args.minutes,
        "period_us": args.period_us,
        "drive_exit": drive_rc,
        "cycles": cycles,
        "overruns": loop.get("overruns"),
        "missed_slots": loop.get("missed_slots"),
        "wake_latency_us": loop.get("wake_latency_us"),
        "compute_us": loop.get("compute_us"),
        "telemetry_dropped": loop.get("telemetry_dropped"),
        "samples_published": published,
        "samples_logged": len(seqs),
        "samples_lost_by_the_log": lost,
        "samples_seen_live": sub.samples_seen,
        "messages_logged": logged["counts"],
        "messages_seen_live": sub.counts,
        "memory_kB": memory,
        "memory_growth_kB": growth,
        "faults": summary.get("faults", []) or logged["faults"],
    }
    # The power stage's view of the late drive (bldc-plant's exit line): set-points that
    # outlived their lifetime (the bridge coasted), stale ones refused, watchdog trips.
    plant_line = ""
    try:
        plant_line = next((ln for ln in (out / "plant.txt").read_text().splitlines()
                           if "exit (" in ln), "")
    except OSError:
        pass
    stage = {}
    for key, pattern in (("coast_events", r"(\d+) late set-points coasted"),
                         ("coast_periods", r"coasted \((\d+) periods\)"),
                         ("stale_setpoints_refused", r"(\d+) stale set-points refused"),
                         ("watchdog_trips", r"(\d+) watchdog trips"),
                         ("plant_overruns", r"(\d+) overruns")):
        m = re.search(pattern, plant_line)
        if m:
            stage[key] = int(m.group(1))
    report["power_stage"] = stage
    report["coasted_samples_seen_by_the_drive"] = summary.get("link", {}).get("coasted_samples")
    (out / "soak.json").write_text(json.dumps(report, indent=2) + "\n")
    w = loop.get("wake_latency_us", {})
    print(f"[soak] {args.minutes:g} min at {1e6 / args.period_us:.0f} Hz: drive exit {drive_rc}, "
          f"{cycles} cycles, {loop.get('overruns')} overruns, wake latency p99 {w.get('p99')} "
          f"max {w.get('max')} us")
    print(f"[soak] drive samples (one per stepped cycle): {published} published, {len(seqs)} "
          f"logged ({lost} lost), {sub.samples_seen} seen live; dropped inside the drive "
          f"{loop.get('telemetry_dropped')}")
    print(f"[soak] memory growth: {growth} (samples every {args.sample_every_s:g} s)")
    print(f"[soak] power stage: {stage}; coasted samples seen by the drive: "
          f"{report['coasted_samples_seen_by_the_drive']}")
    print(f"[soak] faults: {report['faults'] or 'none'}")
    print(f"[soak] wrote {out / 'soak.json'}")
    ok = drive_rc == 0 and not report["faults"] and lost == 0 and all(
        v <= 1024 for v in growth.values())
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
