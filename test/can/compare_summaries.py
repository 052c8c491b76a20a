#!/usr/bin/env python3
"""Compares two bldc-drive --summary JSON files of the same scenario (e.g. the emulator link as
the reference and the CAN link as the candidate): the identified parameters (relative), the RMS
speed error per tracking window (absolute, or as a ratio to the reference's) and the peak
current (absolute). Prints both side by side with
the candidate's link statistics; exits 1 when a difference exceeds its tolerance, when either
run faulted, or when a field is missing."""

import argparse
import json
import sys

PARAMS = [("Rs_Ohm", "Rs"), ("L_H", "L"), ("ep_Nm_A", "ep"), ("J_kgm2", "J")]


def speed(run) -> str:
    return "true" if run["tracking_on_true_speed"] else "measured"


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--reference", required=True)
    ap.add_argument("--candidate", required=True)
    ap.add_argument("--estimate-rel-tol", type=float, required=True)
    ap.add_argument("--rms-abs-tol", type=float, help="[rad/s]")
    ap.add_argument("--rms-max-ratio", type=float,
                    help="instead of --rms-abs-tol: the candidate's RMS at most this times the "
                         "reference's, per window (the peak current then only with its tol)")
    ap.add_argument("--peak-i-abs-tol", type=float, help="[A]")
    ap.add_argument("--estimates-only", action="store_true",
                    help="compare the estimates only (tracking and peaks printed, not checked)")
    args = ap.parse_args()
    if (not args.estimates_only and args.rms_max_ratio is None
            and (args.rms_abs_tol is None or args.peak_i_abs_tol is None)):
        ap.error("--rms-abs-tol and --peak-i-abs-tol (or --rms-max-ratio) are needed unless "
                 "--estimates-only")
    try:
        with open(args.reference) as f:
            ref = json.load(f)
        with open(args.candidate) as f:
            can = json.load(f)
    except (OSError, ValueError) as e:
        print(f"compare_summaries.py: FAIL: {e}")
        return 1
    failures = []
    try:
        for name, run in (("reference", ref), ("candidate", can)):
            if run["faults"]:
                failures.append(f"the {name} run faulted: {run['faults']}")
        true = ref["identification"]["true"]
        print(f"{'':10}{'true':>12}{'reference':>14}{'candidate':>14}{'rel. diff':>12}")
        for key, label in PARAMS:
            a = ref["identification"]["estimated"][key]
            b = can["identification"]["estimated"][key]
            t = true[key] if true else float("nan")
            d = b / a - 1.0
            print(f"{label:10}{t:12.6g}{a:14.6g}{b:14.6g}{100 * d:+11.4f}%")
            if abs(d) > args.estimate_rel_tol:
                failures.append(f"{label}: {b} vs {a} ({100 * d:+.4f} %)")
        for w_ref, w_can in zip(ref["tracking"], can["tracking"], strict=True):
            a, b = w_ref["rms_rad_s"], w_can["rms_rad_s"]
            if a is None or b is None:  # null: a window the run never reached
                failures.append(f"window [{w_ref['from_s']}, {w_ref['to_s']}) not reached")
                continue
            print(f"RMS speed error [{w_ref['from_s']:.2f}, {w_ref['to_s']:.2f}) s: "
                  f"{a:.4f} vs {b:.4f} rad/s (on the {speed(ref)} / {speed(can)} speed)")
            if args.estimates_only:
                continue
            if args.rms_max_ratio is not None:
                print(f"  ratio {b / a:.3f} (at most {args.rms_max_ratio})")
                if b > args.rms_max_ratio * a:
                    failures.append(f"window [{w_ref['from_s']}, {w_ref['to_s']}): {b} rad/s is "
                                    f"{b / a:.3f} x the reference's {a}")
            elif abs(b - a) > args.rms_abs_tol:
                failures.append(f"window [{w_ref['from_s']}, {w_ref['to_s']}): {b} vs {a} rad/s")
        a, b = ref["peaks"]["abs_i_A"], can["peaks"]["abs_i_A"]
        print(f"peak |i|: {a:.3f} vs {b:.3f} A; peak |u|: {ref['peaks']['abs_u_V']:.2f} vs "
              f"{can['peaks']['abs_u_V']:.2f} V")
        if (not args.estimates_only and args.peak_i_abs_tol is not None
                and abs(b - a) > args.peak_i_abs_tol):
            failures.append(f"peak |i| {b} vs {a} A")
        for name, run in (("reference", ref), ("candidate", can)):
            k = run["link"]
            print(f"{name} link: {k['driver']}, {k['commands_sent']} commands, "
                  f"{k['samples_received']} samples, {k['timeouts']} timeouts, "
                  f"{k['e2e_failures']} E2E failures, {k['frames_lost']} frames lost, round trip "
                  f"mean/max {k['round_trip_mean_us']:.1f}/{k['round_trip_max_us']:.1f} us")
    except (KeyError, TypeError, ValueError) as e:
        failures.append(f"malformed summary: {e!r}")
    for f in failures:
        print(f"compare_summaries.py: FAIL: {f}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
