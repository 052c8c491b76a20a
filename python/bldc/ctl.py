"""bldc-ctl: the console of a running bldc-drive (bldc-ctl --help)."""

from __future__ import annotations

import argparse
import math
import sys

from . import drive as bd

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2

EPILOG = """\
Each command waits for the drive's reply and prints it; the commands that energise the motor
(identify, control, reference) arm it first. Exit status: 0 done, 1 refused by the drive or
no answer in time (the message names the drive and the URL), 2 bad arguments.

examples:
  bldc-ctl identify --then-control 5     arm, identify, then control for 5 s
  bldc-ctl reference constant 100        omega* = 100 rad/s
  bldc-ctl --drive BENCH_B watch         live view of the drive named BENCH_B
  bldc-ctl list                          every drive on the LCM URL and its state
"""


def _seconds(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number of seconds") from None
    if not math.isfinite(v) or v < 0.0:
        raise argparse.ArgumentTypeError(f"must be a finite time >= 0 s, got '{text}'")
    return v


def _speed(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a speed in rad/s") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be a finite speed in rad/s, got '{text}'")
    return v


class _Parser(argparse.ArgumentParser):
    """argparse with its usage dump cut to one line naming the argument (exit 2)."""

    def error(self, message: str):  # noqa: D401
        self.exit(EXIT_USAGE, f"{self.prog}: {message} (see {self.prog} --help)\n")


def make_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="bldc-ctl", description="Command and watch a running bldc-drive over LCM.",
                epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--drive", default=bd.DEFAULT_NAME, metavar="NAME",
                   help=f"the drive's name, its lcm.name (default {bd.DEFAULT_NAME})")
    p.add_argument("--lcm-url", default=bd.DEFAULT_URL, metavar="URL",
                   help=f"LCM URL (default: the drive's, {bd.DEFAULT_URL})")
    p.add_argument("--timeout", type=_seconds, default=bd.DEFAULT_TIMEOUT_S, metavar="S",
                   help="how long to wait for the drive's reply [s] (default %(default)s)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    sub.add_parser("status", help="the drive's state, fault, power stage and speed")
    sub.add_parser("arm", help="arm the drive for its arm window")
    sub.add_parser("disarm", help="end the arm window and stop the motor")
    ident = sub.add_parser("identify", help="arm, identify the motor, then control")
    ident.add_argument("--duration", type=_seconds, default=bd.DEFAULT_IDENTIFICATION_S,
                       metavar="S", help="identification time [s] (default: the drive's "
                       "identification.duration_s, %(default)s; 0: until 'control')")
    ident.add_argument("--then-control", type=_seconds, default=0.0, metavar="S",
                       help="control time after identification [s] (default 0: until 'stop')")
    ctrl = sub.add_parser("control", help="arm and start control (identified parameters)")
    ctrl.add_argument("--duration", type=_seconds, default=0.0, metavar="S",
                      help="control time [s] (default 0: until 'stop')")
    ref = sub.add_parser("reference", help="arm and set the velocity reference")
    kinds = ref.add_subparsers(dest="kind", metavar="KIND", parser_class=_Parser)
    kinds.required = True
    const = kinds.add_parser("constant", help="omega* = W [rad/s]")
    const.add_argument("omega_rad_s", type=_speed, metavar="W", help="omega* [rad/s]")
    kinds.add_parser("paper", help="the paper's reference (section V)")
    sub.add_parser("stop", help="stop the motor (to IDLE)")
    sub.add_parser("clear-fault", help="clear a latched fault")
    lst = sub.add_parser("list", help="every drive seen on the LCM URL, with its state")
    lst.add_argument("--listen", type=_seconds, default=1.0, metavar="S",
                     help="listen this long [s] (statuses come at 10 Hz; default %(default)s)")
    w = sub.add_parser("watch", help="live view: state, fault, omega vs omega*, currents, "
                       "estimates, loop timing (Ctrl-C ends it)")
    w.add_argument("--duration", type=_seconds, default=None, metavar="S",
                   help="end after S seconds and print the rate kept (default: until Ctrl-C)")
    w.add_argument("--rate", type=_seconds, default=20.0, metavar="HZ",
                   help="screen redraws per second at most (default %(default)s)")
    return p


def _print_reply(drive: bd.Drive, reply: bd.Reply) -> None:
    state = ""
    if reply.command != "ARM" and drive.last_status is not None:
        state = f"; drive {bd.mode_name(drive.last_status.mode)}"
    print(f"{drive.name}: {reply} (reply in {reply.round_trip_s * 1e3:.1f} ms{state})")


def _format_status(drive: bd.Drive, s) -> str:
    fault = "none" if s.fault_code == 0 else f"{s.fault_name} ({s.fault_code}): {s.fault_reason}"
    lines = [
        f"drive    {s.name or drive.name} on {drive.url}",
        f"state    {bd.mode_name(s.mode)} (since cycle {s.mode_since_sequence}, before "
        f"{bd.mode_name(s.previous_mode)})",
        f"fault    {fault}",
        f"power    {'enabled' if s.power_stage_enabled else 'disabled'} ({s.driver})",
        f"command  last applied seq {s.last_applied_command_seq}",
    ]
    st = drive.last_state
    if st is not None:
        lines.append(f"speed    {st.omega_rad_s:.2f} rad/s (reference {st.omega_ref_rad_s:.2f})")
    return "\n".join(lines)


def _run(args: argparse.Namespace) -> int:
    if args.command == "list":
        drives = bd.list_drives(args.lcm_url, args.listen)
        if not drives:
            print(f"bldc-ctl: no drive published a status on {args.lcm_url} within "
                  f"{args.listen:g} s", file=sys.stderr)
            return EXIT_FAILED
        print(f"{'NAME':<16} {'STATE':<9} {'FAULT':<24} DRIVER")
        for name, s in drives.items():
            fault = "none" if s.fault_code == 0 else s.fault_name
            print(f"{name:<16} {bd.mode_name(s.mode):<9} {fault:<24} {s.driver}")
        return EXIT_OK
    with bd.Drive(args.drive, args.lcm_url, args.timeout) as drive:
        if args.command == "watch":
            from .watch import watch
            return watch(drive, args.duration, args.rate)
        if args.command == "status":
            s = drive.status()
            drive.drain()
            print(_format_status(drive, s))
            return EXIT_OK
        if args.command in ("identify", "control", "reference"):
            _print_reply(drive, drive.arm())
        if args.command == "arm":
            reply = drive.arm()
        elif args.command == "disarm":
            reply = drive.disarm()
        elif args.command == "identify":
            reply = drive.identify(args.duration, args.then_control, arm=False)
        elif args.command == "control":
            reply = drive.control(args.duration, arm=False)
        elif args.command == "reference" and args.kind == "constant":
            reply = drive.reference_constant(args.omega_rad_s, arm=False)
        elif args.command == "reference":
            reply = drive.reference_paper(arm=False)
        elif args.command == "stop":
            reply = drive.stop()
        else:
            reply = drive.clear_fault()
        _print_reply(drive, reply)
        return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    try:
        return _run(args)
    except bd.DriveError as e:
        print(f"bldc-ctl: {e}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("bldc-ctl: interrupted", file=sys.stderr)
        return 130
