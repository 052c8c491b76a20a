"""bldc-ctl watch: a live terminal view of one drive, redrawn in place (curses).

Every message is handled as it arrives (the drive's state comes at 100 Hz); the screen is
redrawn at most `rate_hz` times a second from the newest of each. The footer says what the view
kept up with: states received per second and gaps (states absent from drive_state_t.sequence:
cycles the drive skipped, or messages lost on the way), so that a view that falls behind says so. Ctrl-C ends it; with a duration it ends by itself and
prints the same figures on stdout.
"""

from __future__ import annotations

import curses
import select
import sys
import time

from . import drive as bd


class StateRate:
    """States received, missed (sequence gaps of more than one decimation step) and the rate."""

    def __init__(self) -> None:
        self.received = 0
        self.missed = 0
        self.step = None
        self.last_sequence = None
        self.first_t = None
        self.window: list[float] = []

    def add(self, sequence: int, now: float) -> None:
        self.received += 1
        if self.first_t is None:
            self.first_t = now
        if self.last_sequence is not None:
            d = sequence - self.last_sequence
            if d > 0 and (self.step is None or d < self.step):
                self.step = d
            if self.step and d > self.step:
                self.missed += round(d / self.step) - 1
        self.last_sequence = sequence
        self.window.append(now)
        while self.window and self.window[0] < now - 1.0:
            self.window.pop(0)

    def hz(self, now: float) -> float:
        if self.first_t is None:
            return 0.0
        span = min(1.0, now - self.first_t)
        return len(self.window) / span if span > 0.05 else 0.0


def _fmt(v: float, width: int = 8, digits: int = 2) -> str:
    return f"{v:{width}.{digits}f}"


def _lines(drive: bd.Drive, rate: StateRate, now: float, redraws: int, started: float) -> list[str]:
    s, st, ident, loop, link = (drive.last_status, drive.last_state, drive.last_identified,
                                drive.last_loop, drive.last_link)
    out = [f"bldc-ctl watch: drive {drive.name} on {drive.url}    (Ctrl-C ends)", ""]
    if s is None and st is None:
        out.append(f"waiting for {drive.channels.status} / {drive.channels.state} ... "
                   f"{now - started:.0f} s (is bldc-drive running with --name {drive.name}?)")
        return out
    if s is not None:
        fault = "none" if s.fault_code == 0 else f"{s.fault_name}: {s.fault_reason}"
        out.append(f"state   {bd.mode_name(s.mode):<9} power {'on ' if s.power_stage_enabled else 'off'}"
                   f"  driver {s.driver}")
        out.append(f"fault   {fault}")
    if st is not None:
        out.append("")
        out.append(f"omega   {_fmt(st.omega_rad_s)} rad/s   omega* {_fmt(st.omega_ref_rad_s)} rad/s"
                   f"   error {_fmt(st.omega_error_rad_s)} rad/s")
        out.append("i       " + " ".join(_fmt(x, 7) for x in st.i_A) + "  A   i* "
                   + " ".join(_fmt(x, 7) for x in st.i_ref_A) + "  A")
        out.append("u       " + " ".join(_fmt(x, 7, 1) for x in st.u_V) + "  V   Ip "
                   + _fmt(st.ip_A, 7) + " A   stage " + _fmt(st.stage_time_s, 7, 3) + " s")
    if ident is not None or st is not None:
        src = ident if ident is not None else st
        out.append("")
        out.append(f"estimates  Rs {src.Rs_Ohm:.4g} Ohm   L {src.L_H:.4g} H   "
                   f"ep {src.ep_Nm_A:.4g} N*m/A   J {src.J_kgm2:.4g} kg*m^2")
        quality = (f"electrical {'conditioned' if src.electrical_conditioned else 'not yet'}, "
                   f"mechanical {'conditioned' if src.mechanical_conditioned else 'not yet'}")
        if ident is not None:
            quality += f", Gram rcond {ident.gram_rcond:.3g}"
        out.append(f"           {quality}")
        if ident is not None and ident.estimator == ident.ESTIMATOR_OUTPUT_ERROR:
            def rel(sd, v):
                return f"{100.0 * sd / v:.2f} %" if v else "-"
            status = {ident.REFINE_NONE: "arriving", ident.REFINE_OK: "in use"}.get(
                ident.refine_status, f"refused, status {ident.refine_status}")
            out.append(f"           output-error fit ({status}), sigma "
                       f"Rs {rel(ident.Rs_sigma_Ohm, ident.Rs_Ohm)}  L {rel(ident.L_sigma_H, ident.L_H)}"
                       f"  ep {rel(ident.ep_sigma_Nm_A, ident.ep_Nm_A)}"
                       f"  J {rel(ident.J_sigma_kgm2, ident.J_kgm2)}; "
                       f"{1e3 * ident.fit_compute_s:.1f} ms, {ident.fit_iterations} iterations")
        elif ident is not None and ident.estimator == ident.ESTIMATOR_ONLINE:
            def rel(sd, v):
                return f"{100.0 * sd / v:.2f} %" if v else "-"
            names = {ident.ONLINE_OFF: "off", ident.ONLINE_FROZEN: "frozen",
                     ident.ONLINE_UPDATING: "updating", ident.ONLINE_EXCITING: "exciting",
                     ident.ONLINE_IMPLAUSIBLE: "IMPLAUSIBLE"}
            states = [names.get(s, str(s)) for s in ident.online_state]
            out.append(f"           on-line, sigma Rs {rel(ident.Rs_sigma_Ohm, ident.Rs_Ohm)} "
                       f"({states[0]})  L {rel(ident.L_sigma_H, ident.L_H)} ({states[1]})  "
                       f"ep {rel(ident.ep_sigma_Nm_A, ident.ep_Nm_A)} ({states[2]})  "
                       f"J {rel(ident.J_sigma_kgm2, ident.J_kgm2)} ({states[3]})")
            out.append(f"           load {ident.tau_load_Nm:.4f} +- {ident.tau_load_sigma_Nm:.4f} N*m"
                       f" ({states[4]})")
        elif ident is not None:
            out.append("           algebraic estimate (no sigma)")
    if loop is not None:
        out.append("")
        out.append(f"loop    {loop.timing} {loop.period_us:.0f} us: {loop.cycles} cycles, "
                   f"{loop.overruns} overruns, wake p99 {loop.wake_latency_p99_us:.0f} us "
                   f"(max {loop.wake_latency_max_us:.0f}), compute p99 {loop.compute_p99_us:.1f} us")
    if link is not None:
        out.append(f"link    {link.driver} {'connected' if link.connected else 'DISCONNECTED'}, "
                   f"round trip {link.round_trip_mean_us:.0f} us mean "
                   f"(max {link.round_trip_max_us:.0f}), {link.timeouts} timeouts")
    out.append("")
    out.append(f"view    {rate.hz(now):5.1f} states/s received, {rate.received} in all, "
               f"{rate.missed} gaps; {redraws} redraws")
    return out


def _draw(scr, lines: list[str]) -> None:
    scr.erase()
    h, w = scr.getmaxyx()
    for y, text in enumerate(lines[:h]):
        try:
            scr.addnstr(y, 0, text, w - 1)
        except curses.error:
            pass
    scr.refresh()


def _loop(scr, drive: bd.Drive, duration_s: float | None, rate_hz: float, rate: StateRate,
          counters: dict) -> None:
    curses.curs_set(0)
    started = time.perf_counter()
    end = None if duration_s is None else started + duration_s
    frame_s = 1.0 / max(rate_hz, 1.0)
    next_frame = started

    def on(channel: str, msg) -> None:
        if channel == drive.channels.state:
            rate.add(msg.sequence, time.perf_counter())

    drive._listeners.append(on)
    while end is None or time.perf_counter() < end:
        now = time.perf_counter()
        if now >= next_frame:
            counters["redraws"] += 1
            _draw(scr, _lines(drive, rate, now, counters["redraws"], started))
            next_frame = now + frame_s
        wait = max(0.0, min(next_frame, end or next_frame) - time.perf_counter())
        ready, _, _ = select.select([drive.fileno()], [], [], wait)
        if ready:
            drive.drain()


def watch(drive: bd.Drive, duration_s: float | None, rate_hz: float) -> int:
    if not sys.stdout.isatty():
        print("bldc-ctl: watch needs a terminal (stdout is not one); for a script, iterate "
              "bldc.Drive(...).states()", file=sys.stderr)
        return 2
    rate = StateRate()
    counters = {"redraws": 0}
    started = time.perf_counter()
    try:
        curses.wrapper(_loop, drive, duration_s, rate_hz, rate, counters)
    except KeyboardInterrupt:
        pass
    elapsed = time.perf_counter() - started
    mean_hz = rate.received / elapsed if elapsed > 0 else 0.0
    print(f"watch: {drive.name}: {rate.received} states in {elapsed:.1f} s ({mean_hz:.1f}/s), "
          f"{rate.missed} gaps, {counters['redraws']} redraws")
    return 0
