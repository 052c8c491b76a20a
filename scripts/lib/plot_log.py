#!/usr/bin/env python3
"""Turns the LCM log of a drive run into the paper's figures as PNG files (called by
scripts/plot and scripts/hil).

  fig2_parameters.png  the four estimates vs identification time, true values dashed (Fig. 2)
  fig3_velocity.png    omega vs omega* and the tracking error (Fig. 3)
  fig4_currents.png    phase currents vs their references (Fig. 4)
  fig5_voltages.png    phase voltages with the bus limit (Fig. 5)
  loop_timing.png      wake-latency and compute-time histograms of the control loop
  online_parameters.png  the on-line estimator's Rs, L, ep, J, tauL over control with their ±σ
                       and state, against the truth, and the winding's temperature (only for a
                       log with ESTIMATOR_ONLINE estimates: a run with identification.online)

Needs BLDC_DRIVE_SAMPLES (every control sample); uses BLDC_PLANT_PARAMS (true parameters),
BLDC_PLANT_TRUTH (true speed, currents and parameters), BLDC_LOOP_STATS (loop percentiles),
BLDC_IDENTIFIED_PARAMS and BLDC_WINDING_TEMPERATURE when the log has them. The Python classes of bldc_lcm come from the build (build/lcm_types/python).
Exit codes: 0 figures written, 2 bad input (missing / empty / non-LCM file, missing channel).
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_TYPES = ROOT / "build" / "lcm_types" / "python"

# The channels read, set by use_drive() from the build's bldc package (lcm_channels.hpp).
CH_SAMPLES = CH_PLANT_PARAMS = CH_TRUTH = CH_LOOP = CH_IDENTIFIED = CH_WINDING = ""


def use_drive(types_dir: Path, name: str | None) -> None:
    """Reads the channels of drive `name` (None: the default name): NAME_DRIVE_SAMPLES, ..."""
    global CH_SAMPLES, CH_PLANT_PARAMS, CH_TRUTH, CH_LOOP, CH_IDENTIFIED, CH_WINDING
    sys.path[:0] = [str(types_dir.parent.parent / "python"), str(types_dir)]
    try:
        import bldc
    except ImportError as e:
        raise InputError(f"the bldc Python package is not built next to {types_dir} ({e}): "
                         "run scripts/setup") from e
    ch = bldc.Channels(name or bldc.DEFAULT_NAME)
    CH_SAMPLES, CH_PLANT_PARAMS, CH_TRUTH, CH_LOOP, CH_IDENTIFIED, CH_WINDING = (
        ch.samples, ch.plant_params, ch.plant_truth, ch.loop_stats, ch.identified,
        ch.winding_temperature)
# identified_params_t's standard deviation field of each parameter field.
SIGMA_FIELD = {"Rs_Ohm": "Rs_sigma_Ohm", "L_H": "L_sigma_H", "ep_Nm_A": "ep_sigma_Nm_A",
               "J_kgm2": "J_sigma_kgm2"}
# Control-time windows in which the run summary scores tracking (src/report/run_summary.cpp).
TRACKING_WINDOWS_S = ((0.15, 0.25), (0.40, 0.50), (0.60, 1.00))
PHASE_COLORS = ("tab:blue", "tab:orange", "tab:green")


class InputError(Exception):
    """Bad input: the message says which file and what is wrong."""


def fail(msg: str) -> "NoReturn":  # noqa: F821
    print(f"[plot] error: {msg}", file=sys.stderr)
    sys.exit(2)


def note(msg: str) -> None:
    print(f"[plot] {msg}", file=sys.stderr)


# ---------------------------------------------------------------------------------------------
# Reading the log


@dataclass
class Run:
    """Every signal the figures need, as numpy arrays over samples."""

    drive: dict
    truth: dict | None
    plant_params: object | None
    loop_stats: object | None
    channels: dict = field(default_factory=dict)
    refined: object | None = None  # the first output-error identified_params_t, if any
    # The on-line estimates (ESTIMATOR_ONLINE) as arrays over messages in time order: t_s (the
    # sample each follows), each parameter of ONLINE_PARAMS, its "<name>_sigma", and "state"
    # (messages × 5); None when the log has none.
    online: dict | None = None
    # The winding_temperature_t messages with valid values, as arrays (utime, temperature_C,
    # sigma_K, ...); None when there are none.
    winding: dict | None = None
    # (first_sample_utime, t_s of sample 0) of every drive batch: the host clock against the
    # drive's time base, for messages that carry only the host's time.
    clock: object | None = None


def _concat(batches: list[dict]) -> dict:
    import numpy as np

    return {k: np.concatenate([b[k] for b in batches]) for k in batches[0]}


def read_log(path: Path, types_dir: Path) -> Run:
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if not path.is_file():
        raise InputError(f"{path}: not a file")
    if path.stat().st_size == 0:
        raise InputError(f"{path}: empty file")
    if not (types_dir / "bldc_lcm" / "drive_samples_t.py").is_file():
        raise InputError(
            f"the Python classes of bldc_lcm are not in {types_dir} (run scripts/setup, which "
            "builds them, or pass --types-dir)")
    sys.path.insert(0, str(types_dir))
    import lcm
    import numpy as np
    from bldc_lcm import (drive_samples_t, identified_params_t, loop_stats_t, plant_params_t,
                          plant_samples_t, winding_temperature_t)

    drive_fields = ("mode", "t_s", "stage_time_s", "i_A", "omega_rad_s", "theta_rad", "u_V",
                    "omega_ref_rad_s", "i_ref_A", "Rs_Ohm", "L_H", "ep_Nm_A", "J_kgm2",
                    "saturation_mask", "wake_latency_us", "compute_us")
    truth_fields = ("t_s", "i_A", "omega_rad_s", "u_V", "tau_load_Nm", "Rs_Ohm", "L_H",
                    "ep_Nm_A", "J_kgm2")
    drive_batches, truth_batches, online, winding, clock = [], [], [], [], []
    plant_params = loop_stats = refined = None
    channels: dict[str, int] = {}
    log = lcm.EventLog(str(path), "r")
    for ev in log:
        channels[ev.channel] = channels.get(ev.channel, 0) + 1
        try:
            if ev.channel == CH_SAMPLES:
                m = drive_samples_t.decode(ev.data)
                n = m.count
                drive_batches.append({f: np.asarray(getattr(m, f))[:n] for f in drive_fields})
                if n > 0:
                    clock.append((m.first_sample_utime, m.t_s[0]))
            elif ev.channel == CH_TRUTH:
                m = plant_samples_t.decode(ev.data)
                n = m.count
                truth_batches.append({f: np.asarray(getattr(m, f))[:n] for f in truth_fields})
            elif ev.channel == CH_PLANT_PARAMS and plant_params is None:
                # The first: the truth the identification at the start is scored against (a
                # scheduled change publishes the later ones).
                plant_params = plant_params_t.decode(ev.data)
            elif ev.channel == CH_LOOP:
                loop_stats = loop_stats_t.decode(ev.data)
            elif ev.channel == CH_IDENTIFIED:
                m = identified_params_t.decode(ev.data)
                if m.estimator == identified_params_t.ESTIMATOR_OUTPUT_ERROR and refined is None:
                    refined = m
                elif m.estimator == identified_params_t.ESTIMATOR_ONLINE:
                    online.append(m)
            elif ev.channel == CH_WINDING:
                m = winding_temperature_t.decode(ev.data)
                if m.valid:
                    winding.append(m)
        except ValueError as e:  # lcm's decode: wrong fingerprint
            raise InputError(f"{path}: a message on {ev.channel} does not decode with this "
                             f"build's bldc_lcm types ({e}): a log of another version?") from e
    log.close()
    if not channels:
        raise InputError(f"{path}: no LCM events (not an LCM log?)")
    if not drive_batches:
        have = ", ".join(f"{c} ({n})" for c, n in sorted(channels.items()))
        raise InputError(f"{path}: no {CH_SAMPLES} messages, which every figure needs "
                         f"(the log has: {have})")
    for ch in (CH_PLANT_PARAMS, CH_TRUTH, CH_LOOP):
        if ch not in channels:
            what = {CH_PLANT_PARAMS: "no true parameter values in Fig. 2",
                    CH_TRUTH: "speed and currents are the measured ones",
                    CH_LOOP: "loop percentiles computed from the samples"}[ch]
            note(f"{path.name} has no {ch}: {what}")
    drive = _concat(drive_batches)
    order = np.argsort(drive["t_s"], kind="stable")
    drive = {k: v[order] for k, v in drive.items()}
    steps = np.diff(drive["t_s"])
    if steps.size:
        period = float(np.median(steps))
        missing = int(np.sum(np.round(steps[steps > 1.5 * period] / period) - 1))
        if missing:
            note(f"{path.name}: {missing} periods missing between the logged drive samples "
                 f"(of {len(drive['t_s']) + missing}): lost by the log, or samples the drive "
                 "missed")
    truth = None
    if truth_batches:
        truth = _concat(truth_batches)
        order = np.argsort(truth["t_s"], kind="stable")
        truth = {k: v[order] for k, v in truth.items()}
    return Run(drive, truth, plant_params, loop_stats, channels, refined,
               online_arrays(online), winding_arrays(winding),
               np.asarray(sorted(clock), dtype=float) if clock else None)


# The on-line estimator's values in its order (bldc::core::OnlineParam), with their σ fields.
ONLINE_PARAMS = (("Rs_Ohm", "Rs_sigma_Ohm"), ("L_H", "L_sigma_H"), ("ep_Nm_A", "ep_sigma_Nm_A"),
                 ("J_kgm2", "J_sigma_kgm2"), ("tau_load_Nm", "tau_load_sigma_Nm"))
WINDING_FIELDS = ("utime", "temperature_C", "sigma_K", "rise_K", "Rs_Ohm", "reference_Rs_Ohm",
                  "reference_C", "current_limit_factor", "foldback_C", "trip_C")


def online_arrays(msgs: list) -> dict | None:
    import numpy as np

    if not msgs:
        return None
    msgs = sorted(msgs, key=lambda m: m.sample_t_s)
    out = {"t_s": np.array([m.sample_t_s for m in msgs]),
           "state": np.array([list(m.online_state) for m in msgs], dtype=int)}
    for name, sigma in ONLINE_PARAMS:
        out[name] = np.array([getattr(m, name) for m in msgs])
        out[name + "_sigma"] = np.array([getattr(m, sigma) for m in msgs])
    return out


def winding_arrays(msgs: list) -> dict | None:
    import numpy as np

    if not msgs:
        return None
    msgs = sorted(msgs, key=lambda m: m.utime)
    return {f: np.array([getattr(m, f) for m in msgs], dtype=float) for f in WINDING_FIELDS}


def align_truth(run: Run, t_s):
    """The true signals at the drive's sample times t_s (NaN where the log has none)."""
    import numpy as np

    if run.truth is None or len(t_s) == 0:
        return None
    tt = run.truth["t_s"]
    idx = np.clip(np.searchsorted(tt, t_s), 0, len(tt) - 1)
    period = np.median(np.diff(tt)) if len(tt) > 1 else 1e-4
    ok = np.abs(tt[idx] - t_s) < 0.25 * period
    if not ok.any():
        return None
    out = {}
    for k in ("omega_rad_s", "i_A", "u_V"):
        v = run.truth[k][idx].astype(float)
        v[~ok] = np.nan
        out[k] = v
    return out


# ---------------------------------------------------------------------------------------------
# Figures


def setup_matplotlib():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({
        "figure.dpi": 100, "savefig.dpi": 150, "font.size": 9, "axes.titlesize": 10,
        "axes.labelsize": 9, "legend.fontsize": 8, "axes.grid": True, "grid.alpha": 0.3,
        "lines.linewidth": 1.0, "legend.framealpha": 0.9, "axes.formatter.useoffset": False,
    })
    return plt


def subtitle(run: Run) -> str:
    p = run.plant_params
    if p is None:
        return "drive log (no emulator parameters recorded)"
    noise = {"none": "no noise", "snr": f"{p.snr_db:g} dB SNR",
             "absolute": "absolute noise"}.get(p.noise_mode, p.noise_mode)
    return f"emulator, {p.timing}, {p.period_us:g} µs period, {noise}, seed {p.seed}"


def shade_identification(ax, t_id_end: float | None, t_first: float) -> None:
    if t_id_end is not None and t_first < t_id_end:
        ax.axvspan(t_first, t_id_end, color="0.85", alpha=0.5, lw=0, zorder=0)


def save(fig, out_dir: Path, name: str, written: list[Path]) -> None:
    path = out_dir / name
    fig.savefig(path, bbox_inches="tight")
    written.append(path)
    import matplotlib.pyplot as plt

    plt.close(fig)


def fig_parameters(plt, run: Run, out_dir: Path, written: list[Path]) -> None:
    import numpy as np
    from bldc_lcm import drive_samples_t  # on sys.path since read_log

    d = run.drive
    sel = d["mode"] == drive_samples_t.MODE_IDENTIFY
    if not sel.any():
        note(f"Fig. 2 skipped: no IDENTIFY samples in {CH_SAMPLES}")
        return
    # The first identification stage: up to the first sample that is not IDENTIFY.
    first = int(np.argmax(sel))
    last = first
    while last + 1 < len(sel) and sel[last + 1] and d["stage_time_s"][last + 1] > 0.0:
        last += 1
    s = slice(first, last + 1)
    t_ms = d["stage_time_s"][s] * 1e3
    p = run.plant_params
    panels = (
        ("Rs_Ohm", "$\\hat R_s$", "Ω", 1.0, p.Rs_Ohm if p else None, "resistance $R_s$"),
        ("L_H", "$\\hat L$", "mH", 1e3, p.L_H if p else None, "inductance $L = L_s + M$"),
        ("ep_Nm_A", "$\\hat e_p$", "N·m/A", 1.0, p.ep_Nm_A if p else None, "torque constant $e_p$"),
        ("J_kgm2", "$\\hat J$", "10⁻⁴ kg·m²", 1e4, p.J_kgm2 if p else None, "inertia $J$"),
    )
    fig, axes = plt.subplots(2, 2, figsize=(9, 6), sharex=True, constrained_layout=True)
    for ax, (key, sym, unit, scale, true, title) in zip(axes.flat, panels):
        est = d[key][s] * scale
        final = est[-1]
        label = f"estimate {sym} (final {final:.4g} {unit}"
        if true is not None:
            label += f", {100.0 * (final / (true * scale) - 1.0):+.2f} %"
        ax.plot(t_ms, est, color="tab:blue", label=label + ")")
        r = run.refined
        if r is not None:
            # The output-error fit of the whole window, drawn at its end with its ±2σ band.
            value = getattr(r, key) * scale
            sd = getattr(r, SIGMA_FIELD[key]) * scale
            err = f", {100.0 * (value / (true * scale) - 1.0):+.2f} %" if true is not None else ""
            ax.errorbar([t_ms[-1]], [value], yerr=[2.0 * sd], fmt="o", color="tab:red",
                        capsize=4, label=f"output-error fit {value:.4g} ± {2.0 * sd:.2g} "
                                         f"(2σ){err}")
            ax.axhspan(value - 2.0 * sd, value + 2.0 * sd, color="tab:red", alpha=0.12, lw=0)
        ref = true * scale if true is not None else final
        if true is not None:
            ax.axhline(ref, color="k", ls="--", lw=1.2, label=f"true {ref:.4g} {unit}")
            ax.axhspan(0.95 * ref, 1.05 * ref, color="0.5", alpha=0.15, lw=0, label="true ± 5 %")
        # The first samples solve a nearly singular system (values far off, of either sign):
        # the axis shows 0 to twice the true (or final) value, clipping that start.
        hi = 2.0 * abs(ref) if np.isfinite(ref) and ref != 0.0 else 1.0
        ax.set_ylim(min(0.0, 1.1 * final), max(hi, 1.1 * final))
        ax.set_title(title)
        ax.set_ylabel(f"{sym} [{unit}]")
        ax.legend(loc="lower right")
    for ax in axes[1]:
        ax.set_xlabel("identification time t [ms]")
    axes[0, 0].set_xlim(0.0, t_ms[-1])
    fit = ", with the output-error fit ±2σ" if run.refined is not None else ""
    fig.suptitle(f"Fig. 2 — Algebraic parameter identification ({t_ms[-1]:.1f} ms){fit}\n"
                 f"{subtitle(run)}", fontsize=11)
    save(fig, out_dir, "fig2_parameters.png", written)


@dataclass
class Timeline:
    """Time base of Figs. 3–5: 0 at the start of control (the paper's control time)."""

    t: object            # [s] per drive sample
    t_control0: float    # drive time of the first CONTROL sample [s]
    id_end: float | None  # end of identification on this time base (0), None without one


def timeline(run: Run) -> Timeline | None:
    import numpy as np
    from bldc_lcm import drive_samples_t  # on sys.path since read_log

    d = run.drive
    ctrl = d["mode"] == drive_samples_t.MODE_CONTROL
    if not ctrl.any():
        return None
    t0 = float(d["t_s"][int(np.argmax(ctrl))])
    has_id = (d["mode"] == drive_samples_t.MODE_IDENTIFY).any()
    return Timeline(d["t_s"] - t0, t0, 0.0 if has_id else None)


def fig_velocity(plt, run: Run, tl: Timeline, out_dir: Path, written: list[Path]) -> None:
    import numpy as np
    from bldc_lcm import drive_samples_t  # on sys.path since read_log

    d = run.drive
    t = tl.t
    truth = align_truth(run, d["t_s"])
    ctrl = d["mode"] == drive_samples_t.MODE_CONTROL
    w_meas = d["omega_rad_s"]
    w_true = truth["omega_rad_s"] if truth is not None else None
    w = w_true if w_true is not None else w_meas
    w_ref = np.where(ctrl, d["omega_ref_rad_s"], np.nan)
    err = np.where(ctrl, w - d["omega_ref_rad_s"], np.nan)

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True,
                                   gridspec_kw={"height_ratios": [3, 2]}, constrained_layout=True)
    shade_identification(ax1, tl.id_end, float(t[0]))
    shade_identification(ax2, tl.id_end, float(t[0]))
    if w_true is not None:
        ax1.plot(t, w_meas, color="0.6", lw=0.4, alpha=0.6, label="ω measured (with noise)")
        ax1.plot(t, w_true, color="tab:blue", lw=1.3, label="ω (emulator's true speed)")
    else:
        ax1.plot(t, w_meas, color="tab:blue", lw=0.8, label="ω measured")
    ax1.plot(t, w_ref, color="k", ls="--", lw=1.2, label="reference ω*")
    ax1.set_ylabel("speed ω [rad/s]")
    ax1.set_title("Velocity ω and reference ω*")
    ax1.legend(loc="upper right", ncols=3)
    if tl.id_end is not None:
        ax1.text(0.5 * (t[0] + tl.id_end), 0.04, "identification", transform=ax1.get_xaxis_transform(),
                 ha="center", va="bottom", fontsize=7, color="0.3", rotation=90)

    which = "true" if w_true is not None else "measured"
    ax2.plot(t, err, color="tab:red", lw=0.9, label=f"e = ω − ω* ({which} ω)")
    ax2.axhline(0.0, color="k", lw=0.6)
    # The summary's windows (after each reference step has settled), shaded, with their RMS.
    lims = []
    for i, (a, b) in enumerate(TRACKING_WINDOWS_S):
        win = ctrl & (t >= a) & (t < b)
        if not win.any():
            continue
        e = err[win]
        rms, peak = float(np.sqrt(np.nanmean(e ** 2))), float(np.nanmax(np.abs(e)))
        lims.append(peak)
        ax2.axvspan(a, b, color="tab:green", alpha=0.08, lw=0,
                    label="scored windows" if i == 0 else None)
        ax2.text(0.5 * (a + b), 0.97, f"[{a:.2f}, {b:.2f}) s\nRMS {rms:.3g}, max {peak:.3g}",
                 transform=ax2.get_xaxis_transform(), ha="center", va="top", fontsize=7)
    ax2.set_ylabel("tracking error e [rad/s]")
    ax2.set_xlabel("control time t [s] (identification before 0)")
    ax2.set_title("Tracking error (RMS and max in rad/s)")
    ax2.legend(loc="lower right")
    # The transients after the reference steps dwarf the steady error: the axis is scaled to
    # the scored windows and the transients are clipped, with their size written down.
    if lims:
        lim = 2.2 * max(lims)
        ax2.set_ylim(-lim, lim)
        if np.nanmax(np.abs(err)) > lim:
            ax2.text(0.005, 0.03, f"axis clipped at ±{lim:.3g} rad/s: the transients after the "
                     f"reference steps reach {np.nanmax(np.abs(err)):.0f} rad/s",
                     transform=ax2.transAxes, fontsize=7, color="0.3")
    ax2.set_xlim(float(t[0]), float(t[-1]))
    fig.suptitle(f"Fig. 3 — Velocity control\n{subtitle(run)}", fontsize=11)
    save(fig, out_dir, "fig3_velocity.png", written)


# Zoom of Fig. 4 in control time: the start of the sinusoidal reference, where the rotor
# accelerates hardest (|Ip| ≈ 1 A; in the steady stretches the light load needs ~0.01 A and
# the references are all measurement noise); one electrical period there is ~60 ms.
ZOOM_S = (0.50, 0.56)


def zoom_window(t, ctrl):
    """The zoom of Figs. 4–5 in control time: ZOOM_S if the run has it, else 30 ms mid-control."""
    tc = t[ctrl]
    if tc.size == 0:
        return None
    if tc[-1] >= ZOOM_S[1]:
        return ZOOM_S
    mid = 0.5 * (tc[0] + tc[-1])
    return (mid - 0.015, mid + 0.015)


def fig_currents(plt, run: Run, tl: Timeline, out_dir: Path, written: list[Path]) -> None:
    import numpy as np
    from bldc_lcm import drive_samples_t  # on sys.path since read_log

    d = run.drive
    t = tl.t
    truth = align_truth(run, d["t_s"])
    ctrl = d["mode"] == drive_samples_t.MODE_CONTROL
    zoom = zoom_window(t, ctrl)
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharey="col", constrained_layout=True,
                             gridspec_kw={"width_ratios": [2.2, 1]})
    peak = float(np.nanmax(np.abs(truth["i_A"] if truth is not None else d["i_A"])))
    for k in range(3):
        i_ref = np.where(ctrl, d["i_ref_A"][:, k], np.nan)
        i_true = truth["i_A"][:, k] if truth is not None else None
        for col, ax in enumerate(axes[k]):
            full = col == 0
            if full:
                shade_identification(ax, tl.id_end, float(t[0]))
                if zoom is not None:
                    ax.axvspan(*zoom, color="tab:purple", alpha=0.12, lw=0)
            ax.step(t, i_ref, where="post", color="k", lw=0.5 if full else 0.7,
                    label="reference $i_k^*$")
            if i_true is not None:
                if not full:
                    ax.plot(t, d["i_A"][:, k], ".", ms=1.5, color="0.55", label="measured (noisy)")
                ax.plot(t, i_true, color=PHASE_COLORS[k], lw=0.8 if full else 1.2,
                        label="true $i_k$ (emulator)")
            else:
                ax.plot(t, d["i_A"][:, k], color=PHASE_COLORS[k], lw=0.7, label="measured $i_k$")
            if full:
                ax.set_ylabel(f"$i_{k+1}$ [A]")
                ax.set_xlim(float(t[0]), float(t[-1]))
                ax.set_title(f"Phase {k+1}")
            else:
                if zoom is not None:
                    ax.set_xlim(*zoom)
                ax.set_title(f"Phase {k+1}, zoom")
    lim = 1.1 * max(peak, float(np.nanmax(np.abs(d["i_ref_A"]))), 1e-3)
    axes[0, 0].set_ylim(-lim, lim)
    if zoom is not None:  # the zoom's own scale: the data only span the whole run's axis
        inside = (t >= zoom[0]) & (t <= zoom[1])
        parts = [d["i_ref_A"][inside], d["i_A"][inside]]
        if truth is not None:
            parts.append(truth["i_A"][inside])
        zlim = 1.15 * max(float(np.nanmax(np.abs(np.concatenate(parts)))), 1e-3)
        axes[0, 1].set_ylim(-zlim, zlim)
    axes[2, 0].set_xlabel("control time t [s] (identification before 0)")
    axes[2, 1].set_xlabel("control time t [s]")
    handles, labels = axes[0, 1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels))
    fig.suptitle("Fig. 4 — Phase currents and their references $i_k^* = I_p\\,i_S(θ_k)$ "
                 f"(peak |i| = {peak:.2f} A)\n{subtitle(run)}", fontsize=11)
    save(fig, out_dir, "fig4_currents.png", written)


def fig_voltages(plt, run: Run, tl: Timeline, out_dir: Path, written: list[Path]) -> None:
    import numpy as np

    d = run.drive
    t = tl.t
    fig, axes = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True, sharey=True,
                             constrained_layout=True)
    bus = 200.0  # MotorLimits::phase_voltage_limit_V (the paper's peak voltage)
    clamped_total = 0
    for k, ax in enumerate(axes):
        shade_identification(ax, tl.id_end, float(t[0]))
        ax.step(t, d["u_V"][:, k], where="post", color=PHASE_COLORS[k], lw=0.6,
                label="commanded $u_k$ (held one period)")
        sat = ((d["saturation_mask"].astype(int) >> k) & 1) == 1
        clamped_total += int(sat.sum())
        ax.plot(t[sat], d["u_V"][sat, k], "o", ms=2.5, mfc="none", color="tab:red",
                label="clamped at the bus limit")
        ax.axhline(bus, color="k", ls="--", lw=0.8, label=f"bus limit ±{bus:g} V")
        ax.axhline(-bus, color="k", ls="--", lw=0.8)
        ax.set_ylabel(f"$u_{k+1}$ [V]")
        ax.set_title(f"Phase {k+1}: " + (f"{int(sat.sum())} clamped sample" +
                                          ("s" if sat.sum() != 1 else "")))
    peak = float(np.max(np.abs(d["u_V"])))
    axes[0].set_ylim(-1.1 * max(bus, peak), 1.1 * max(bus, peak))
    axes[-1].set_xlabel("control time t [s] (identification before 0)" if tl.id_end is not None
                        else "control time t [s]")
    axes[-1].set_xlim(float(t[0]), float(t[-1]))
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels))
    fig.suptitle(f"Fig. 5 — Phase voltages (peak |u| = {peak:.1f} V)\n{subtitle(run)}",
                 fontsize=11)
    save(fig, out_dir, "fig5_voltages.png", written)


def fig_loop(plt, run: Run, out_dir: Path, written: list[Path]) -> None:
    import numpy as np

    d = run.drive
    s = run.loop_stats
    timing = s.timing if s is not None else (run.plant_params.timing if run.plant_params else "?")
    period_us = s.period_us if s is not None else (
        run.plant_params.period_us if run.plant_params else None)
    realtime = timing == "realtime"
    panels = [("wake", d["wake_latency_us"].astype(float),
               "wake-up latency after the deadline [µs]", "Wake-up latency")] if realtime else []
    panels.append(("compute", d["compute_us"].astype(float),
                   "read → voltages written [µs]" + ("" if realtime else
                                                     " (lockstep: includes the emulator's step)"),
                   "Compute time per cycle"))
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels) + 1, 4.2),
                             constrained_layout=True, squeeze=False)
    styles = (("p50", 50, ":"), ("p99", 99, "--"), ("p99.9", 99.9, "-."))
    for ax, (_, v, xlabel, title) in zip(axes[0], panels):
        v = v[np.isfinite(v)]
        vmax = float(v.max())
        # A few stalls of the machine (ms) would squeeze the bulk into one bin: the axis ends
        # past p99.9 and the period, and what lies beyond is counted in a note.
        hi = max(1.5 * float(np.percentile(v, 99.9)), 1.2 * (period_us or 0.0), 1.0)
        hi = min(hi, 1.05 * vmax) if vmax > 0.0 else hi
        hi = max(hi, 1.2 * (period_us or 0.0), 1.0)
        ax.hist(np.minimum(v, hi), bins=np.linspace(0.0, hi, 150), color="tab:blue", alpha=0.85,
                label=f"{len(v)} logged cycles")
        ax.set_yscale("log")
        for label, q, ls in styles:
            val = float(np.percentile(v, q))
            ax.axvline(val, color="k", ls=ls, lw=1.0, label=f"{label} {val:.1f} µs")
        if vmax <= hi:
            ax.axvline(vmax, color="k", lw=1.0, label=f"max {vmax:.1f} µs")
        if period_us:
            ax.axvline(period_us, color="tab:red", lw=1.5, label=f"period {period_us:g} µs")
        beyond = int((v > hi).sum())
        if beyond:
            ax.text(0.98, 0.45, f"{beyond} cycle{'s' if beyond != 1 else ''} beyond {hi:.0f} µs\n"
                    f"(in the last bin), max {vmax:.0f} µs", transform=ax.transAxes, ha="right",
                    fontsize=8, color="tab:red")
        ax.set_xlim(0.0, hi)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("cycles (log scale)")
        ax.set_title(title)
        ax.legend(loc="upper right")
    info = timing
    if s is not None:
        info += (f", {s.cycles} cycles, {s.overruns} overruns, {s.missed_slots} missed slots, "
                 f"{s.telemetry_dropped} telemetry drops, "
                 f"SCHED_FIFO {s.rt_priority if s.rt_priority else 'off'}, "
                 f"CPU {s.cpu if s.cpu >= 0 else 'not pinned'}")
        if realtime:
            info += (f"\nover all cycles (BLDC_LOOP_STATS): wake latency p99 "
                     f"{s.wake_latency_p99_us:.1f} µs, max {s.wake_latency_max_us:.0f} µs; "
                     f"compute p99 {s.compute_p99_us:.1f} µs")
    if not realtime:
        info += "\n(no wake-up latency in lockstep: the loop runs on the emulator's replies)"
    fig.suptitle(f"Control loop timing of the logged cycles\n{info}", fontsize=11)
    save(fig, out_dir, "loop_timing.png", written)


# The on-line estimator's states (bldc::core::OnlineState, identified_params_t.ONLINE_*) as
# shaded: colour, label; "updating" is left clear.
ONLINE_STATE_SHADES = {1: ("0.55", "frozen"), 3: ("tab:orange", "exciting"),
                       4: ("tab:red", "implausible")}
COPPER_ALPHA_PER_K = 0.00393  # when the log does not show the drive's (thermal.alpha_per_K)


def fig_online(plt, run: Run, tl: Timeline, out_dir: Path, written: list[Path]) -> None:
    """Each on-line estimate against the truth over control, with its ±σ band and the state
    shaded; and the winding's temperature from Rs when the log has it."""
    import numpy as np
    from matplotlib.patches import Patch

    o = run.online
    t = o["t_s"] - tl.t_control0
    truth = run.truth
    t_true = truth["t_s"] - tl.t_control0 if truth is not None else None
    in_control = (t_true >= t[0]) & (t_true <= t[-1]) if truth is not None else None
    panels = (
        ("Rs_Ohm", "$\\hat R_s$", "Ω", 1.0, "resistance $R_s$"),
        ("L_H", "$\\hat L$", "mH", 1e3, "inductance $L = L_s + M$"),
        ("ep_Nm_A", "$\\hat e_p$", "N·m/A", 1.0, "torque constant $e_p$"),
        ("J_kgm2", "$\\hat J$", "10⁻⁴ kg·m²", 1e4, "inertia $J$"),
        ("tau_load_Nm", "$\\hat τ_L$", "mN·m", 1e3, "load torque $τ_L$"),
    )
    winding = run.winding
    rows = len(panels) + (1 if winding is not None else 0)
    fig, axes = plt.subplots(rows, 1, figsize=(10, 2.0 * rows + 1.0), sharex=True,
                             constrained_layout=True)
    for k, (ax, (key, sym, unit, scale, title)) in enumerate(zip(axes, panels)):
        est, sd = o[key] * scale, o[key + "_sigma"] * scale
        states = o["state"][:, k]
        for code, (color, _) in ONLINE_STATE_SHADES.items():
            if (states == code).any():
                ax.fill_between(t, 0.0, 1.0, where=states == code, step="post", color=color,
                                alpha=0.18, lw=0, transform=ax.get_xaxis_transform())
        band = ax.fill_between(t, est - sd, est + sd, step="post", color="tab:blue", alpha=0.25,
                               lw=0, label="±σ")
        label = f"on-line estimate {sym} (end {est[-1]:.4g} {unit}"
        if truth is not None and in_control.any():
            true = truth[key][in_control] * scale
            ax.step(t_true[in_control], true, where="post", color="k", ls="--", lw=1.1,
                    label=f"true (end {true[-1]:.4g} {unit})")
            if key != "tau_load_Nm" and true[-1] != 0.0:
                label += f", {100.0 * (est[-1] / true[-1] - 1.0):+.2f} %"
            else:
                label += f", {est[-1] - true[-1]:+.2g} {unit}"
            lo, hi = float(min(true.min(), est.min())), float(max(true.max(), est.max()))
        else:
            lo, hi = float(est.min()), float(est.max())
        (line,) = ax.step(t, est, where="post", color="tab:blue", lw=1.2, label=label + ")")
        # The band may be wide while a parameter is frozen: the axis follows the values.
        pad = 0.15 * max(hi - lo, 0.05 * max(abs(hi), abs(lo)), 1e-12)
        ax.set_ylim(lo - pad, hi + pad)
        ax.set_ylabel(f"{sym} [{unit}]")
        ax.set_title(title, loc="left")
        handles, _ = ax.get_legend_handles_labels()
        rest = [h for h in handles if h is not line and h is not band]
        ax.legend(handles=[line, band, *rest], loc="upper left", ncols=3)
    if winding is not None:
        ax = axes[-1]
        clock = run.clock
        tw = np.interp(winding["utime"], clock[:, 0], clock[:, 1]) - tl.t_control0
        keep = (tw >= t[0]) & (tw <= t[-1])
        temp, sk = winding["temperature_C"][keep], winding["sigma_K"][keep]
        tw = tw[keep]
        alpha = COPPER_ALPHA_PER_K
        if tw.size:
            # Published on change (and at 10 Hz of the host's clock): each value holds until
            # the next, the last to the end.
            tw, temp, sk = (np.append(tw, t[-1]), np.append(temp, temp[-1]),
                            np.append(sk, sk[-1]))
            ax.fill_between(tw, temp - sk, temp + sk, step="post", color="tab:red", alpha=0.2,
                            lw=0, label="±σ")
            ax.step(tw, temp, where="post", color="tab:red", lw=1.2,
                    label=f"from the drive's Rs (end {temp[-1]:.1f} °C)")
            rise = winding["rise_K"][keep]
            ratio = winding["Rs_Ohm"][keep] / winding["reference_Rs_Ohm"][keep] - 1.0
            known = np.abs(rise) > 1e-6
            if known.any():  # the drive's α, from what it published
                alpha = float(np.median(ratio[known] / rise[known]))
            if truth is not None and in_control.any() and run.plant_params is not None:
                # The truth's: the true Rs against the one the identification saw, at T0.
                t0_c = float(winding["reference_C"][keep][-1])
                true_c = t0_c + (truth["Rs_Ohm"][in_control] / run.plant_params.Rs_Ohm - 1.0) \
                    / alpha
                ax.step(t_true[in_control], true_c, where="post", color="k", ls="--", lw=1.1,
                        label=f"from the true Rs (end {true_c[-1]:.1f} °C)")
            for level, name in ((winding["foldback_C"][keep][-1], "fold-back"),
                                (winding["trip_C"][keep][-1], "trip")):
                if level > 0.0:
                    ax.axhline(level, color="tab:purple", ls=":", lw=1.0,
                               label=f"{name} {level:g} °C")
            ax.legend(loc="upper left", ncols=3)
        ax.set_ylabel("winding T [°C]")
        ax.set_title(f"winding temperature from $R_s$ (α = {alpha:.5g} /K)", loc="left")
    handles = [Patch(color=c, alpha=0.3, label=name) for c, name in ONLINE_STATE_SHADES.values()]
    handles.append(Patch(facecolor="white", edgecolor="0.7", label="updating"))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles),
               title="estimator state (shaded)")
    axes[-1].set_xlabel("control time t [s]")
    axes[-1].set_xlim(float(t[0]), float(t[-1]))
    fig.suptitle(f"On-line re-identification in CONTROL: each estimate against the truth, ±σ, "
                 f"and the estimator's state\n{subtitle(run)}", fontsize=11)
    save(fig, out_dir, "online_parameters.png", written)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="scripts/plot",
        description="Turn the LCM log of a drive run into the paper's figures (PNG).")
    ap.add_argument("log", type=Path, help="LCM log (scripts/hil --lcm-log FILE, lcm-logger)")
    ap.add_argument("--out", type=Path, default=None,
                    help="directory for the PNG files (default: beside the log)")
    ap.add_argument("--name", default=None,
                    help="the drive whose channels to plot (lcm.name; default: the default name)")
    ap.add_argument("--types-dir", type=Path, default=DEFAULT_TYPES,
                    help=f"folder holding the bldc_lcm Python package (default {DEFAULT_TYPES})")
    args = ap.parse_args(argv)
    out_dir = args.out if args.out is not None else args.log.resolve().parent
    try:
        use_drive(args.types_dir, args.name)
        run = read_log(args.log, args.types_dir)
    except InputError as e:
        fail(str(e))
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        fail(f"cannot create the output directory {out_dir}: {e}")
    if not os.access(out_dir, os.W_OK):
        fail(f"cannot write to {out_dir}")

    plt = setup_matplotlib()
    written: list[Path] = []
    fig_parameters(plt, run, out_dir, written)
    tl = timeline(run)
    if tl is None:
        note(f"Figs. 3-5 skipped: no CONTROL samples in {CH_SAMPLES}")
    else:
        fig_velocity(plt, run, tl, out_dir, written)
        fig_currents(plt, run, tl, out_dir, written)
        fig_voltages(plt, run, tl, out_dir, written)
        if run.online is not None:
            fig_online(plt, run, tl, out_dir, written)
    fig_loop(plt, run, out_dir, written)
    for p in written:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
