"""bldc.Drive: one running bldc-drive, commanded and watched over LCM.

Every command is a bldc_lcm.drive_command_t on NAME_DRIVE_COMMAND; the drive answers each on
NAME_DRIVE_COMMAND_REPLY (accepted, or why not), and a command it accepted reaches the control
loop, which the drive's status (NAME_DRIVE_STATUS, last_applied_command_seq) confirms, or which
refuses it with a second reply. The methods wait for both and raise DriveError subclasses:
NoReply when nothing answers in time, Refused with the drive's reason.

Nothing here restates the C++ side: channel suffixes and the default drive name come from
lcm_channels.hpp (_channels.py), defaults (LCM URL, identification time) from bldc-drive
--print-config (drive_defaults.toml), state, command and reference codes from the LCM types.
"""

from __future__ import annotations

import re
import time
import tomllib
from collections import deque
from pathlib import Path
from typing import Callable, Iterator

import lcm
from bldc_lcm import (
    command_reply_t,
    drive_command_t,
    drive_samples_t,
    drive_state_t,
    drive_status_t,
    identified_params_t,
    link_stats_t,
    loop_stats_t,
)

from . import _channels

DEFAULT_NAME: str = _channels.DEFAULT_NAME
_DEFAULTS = tomllib.loads((Path(__file__).with_name("drive_defaults.toml")).read_text())
DEFAULT_URL: str = _DEFAULTS["lcm"]["url"]
DEFAULT_IDENTIFICATION_S: float = _DEFAULTS["identification"]["duration_s"]
DEFAULT_TIMEOUT_S = 2.0


def _constants(cls, keep: Callable[[str], bool]) -> dict[int, str]:
    return {getattr(cls, k): k for k in dir(cls)
            if k.isupper() and isinstance(getattr(cls, k), int) and keep(k)}


#: State codes (drive_status_t.MODE_*) to names: {0: "IDLE", 1: "IDENTIFY", ...}.
MODE_NAMES = {v: k[len("MODE_"):] for v, k in
              _constants(drive_status_t, lambda k: k.startswith("MODE_")).items()}
#: Command codes (drive_command_t) to names: {1: "START_IDENTIFICATION", ...}.
COMMAND_NAMES = _constants(
    drive_command_t, lambda k: not k.startswith("REFERENCE_"))
_MODE = {name: code for code, name in MODE_NAMES.items()}


def mode_name(code: int) -> str:
    return MODE_NAMES.get(code, f"mode {code}")


class Channels:
    """The channels of drive `name` (NAME + each suffix of lcm_channels.hpp)."""

    def __init__(self, name: str):
        self.name = name
        for key, suffix in _channels.SUFFIXES.items():
            setattr(self, _snake(key), name + suffix)

    def __iter__(self):
        return iter(self.name + s for s in _channels.SUFFIXES.values())


def _snake(camel: str) -> str:
    return re.sub(r"(?<!^)([A-Z])", r"_\1", camel).lower()


def _exact(channel: str) -> str:
    """LCM subscribes by regular expression: match this channel only."""
    return re.escape(channel)


class DriveError(Exception):
    """A command did not succeed; str() says which drive, on which URL, and why."""


class NoReply(DriveError):
    """Nothing answered in time."""


class Refused(DriveError):
    """The drive refused a command; .reason is the drive's own words."""

    def __init__(self, message: str, command: str, reason: str):
        super().__init__(message)
        self.command = command
        self.reason = reason


class Faulted(DriveError):
    """The drive latched a fault while we waited; .status is its drive_status_t."""

    def __init__(self, message: str, status: drive_status_t):
        super().__init__(message)
        self.status = status


class Reply:
    """An accepted command: the drive's reply text and the measured round trip."""

    def __init__(self, command: str, seq: int, reason: str, round_trip_s: float):
        self.command, self.seq, self.reason, self.round_trip_s = command, seq, reason, round_trip_s

    def __str__(self) -> str:
        text = f"{self.command} accepted"
        return text + (f": {self.reason}" if self.reason else "")


class Drive:
    """One drive, by name, on one LCM URL.

    >>> with bldc.Drive("BLDC") as d:
    ...     d.identify(then_control_s=2.0)        # arms, starts, waits for IDENTIFY
    ...     for state in d.states(duration_s=2.0):
    ...         print(state.omega_rad_s, state.omega_ref_rad_s)
    """

    def __init__(self, name: str = DEFAULT_NAME, url: str | None = None,
                 timeout_s: float = DEFAULT_TIMEOUT_S):
        self.name = name
        self.url = url or DEFAULT_URL
        self.timeout_s = timeout_s
        self.channels = Channels(name)
        try:
            self._lc = lcm.LCM(self.url)
        except (RuntimeError, OSError) as e:
            raise DriveError(f"cannot open LCM at '{self.url}': {e} (a udpm URL needs a "
                             f"multicast route: ip route add 239.0.0.0/8 dev lo)") from e
        self._replies: deque[command_reply_t] = deque()
        self._last_seq = 0
        self.last_status: drive_status_t | None = None
        self.last_state: drive_state_t | None = None
        self.last_identified: identified_params_t | None = None
        self.last_loop: loop_stats_t | None = None
        self.last_link: link_stats_t | None = None
        self._status_count = 0
        self._listeners: list[Callable[[str, object], None]] = []
        self._subs = []
        self._subscribe(self.channels.command_reply, command_reply_t, self._on_reply)
        self._subscribe(self.channels.status, drive_status_t, self._on_latest("last_status"))
        self._subscribe(self.channels.state, drive_state_t, self._on_latest("last_state"))
        self._subscribe(self.channels.identified, identified_params_t,
                        self._on_latest("last_identified"))
        self._subscribe(self.channels.loop_stats, loop_stats_t, self._on_latest("last_loop"))
        self._subscribe(self.channels.link_stats, link_stats_t, self._on_latest("last_link"))

    # --- plumbing ---------------------------------------------------------------------------
    def _subscribe(self, channel: str, cls, handler) -> None:
        def on(ch: str, data: bytes) -> None:
            try:
                msg = cls.decode(data)
            except ValueError:
                return  # not this type (another program on the channel): nothing to show
            handler(msg)
            for listener in self._listeners:
                listener(ch, msg)
        sub = self._lc.subscribe(_exact(channel), on)
        sub.set_queue_capacity(1000)
        self._subs.append(sub)

    def _on_reply(self, msg: command_reply_t) -> None:
        self._replies.append(msg)

    def _on_latest(self, attr: str):
        def on(msg) -> None:
            setattr(self, attr, msg)
            if attr == "last_status":
                self._status_count += 1
        return on

    def close(self) -> None:
        for sub in self._subs:
            self._lc.unsubscribe(sub)
        self._subs.clear()

    def __enter__(self) -> "Drive":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def fileno(self) -> int:
        """The LCM socket, for select(): readable when handle() has a message to dispatch."""
        return self._lc.fileno()

    def handle(self, timeout_s: float) -> bool:
        """Dispatches at most one message, waiting up to timeout_s; False when none came."""
        return self._lc.handle_timeout(max(0, int(timeout_s * 1e3))) > 0

    def drain(self) -> int:
        """Dispatches every message already received, without waiting; returns how many."""
        n = 0
        while self._lc.handle_timeout(0) > 0:
            n += 1
        return n

    def _where(self) -> str:
        return f"drive '{self.name}' on {self.url}"

    def _no_reply(self, what: str, timeout_s: float) -> NoReply:
        return NoReply(f"no {what} from {self._where()} within {timeout_s:g} s (is bldc-drive "
                       f"running there with --name {self.name}? 'bldc-ctl list' shows the "
                       f"drives on this URL)")

    # --- commands ---------------------------------------------------------------------------
    def _send(self, code: int, *, confirm: bool, timeout_s: float | None = None,
              **fields) -> Reply:
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        name = COMMAND_NAMES[code]
        msg = drive_command_t()
        msg.utime = time.time_ns() // 1000
        # The drive accepts a seq only after the last accepted one of any sender: the time in us
        # keeps successive invocations of bldc-ctl increasing.
        msg.seq = max(msg.utime, self._last_seq + 1)
        self._last_seq = msg.seq
        msg.command = code
        for key, value in fields.items():
            setattr(msg, key, value)
        self.drain()
        self._replies.clear()
        statuses_before = self._status_count
        start = time.perf_counter()
        self._lc.publish(self.channels.command, msg.encode())
        reply = self._wait_reply(msg.seq, start + timeout_s, first=True)
        if reply is None:
            raise self._no_reply(f"reply to {name}", timeout_s)
        round_trip_s = time.perf_counter() - start
        if not reply.accepted:
            raise Refused(f"{self.name} refused {name}: {reply.reason}", name, reply.reason)
        if confirm:
            self._wait_applied(msg.seq, name, start + timeout_s, timeout_s, statuses_before)
        return Reply(name, msg.seq, reply.reason, round_trip_s)

    def _wait_reply(self, seq: int, deadline: float, first: bool) -> command_reply_t | None:
        while True:
            while self._replies:
                r = self._replies.popleft()
                if r.seq == seq and (first or not r.accepted):
                    return r
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                return None
            self.handle(min(remaining, 0.05))

    def _wait_applied(self, seq: int, name: str, deadline: float, timeout_s: float,
                      statuses_before: int) -> None:
        """Until the control loop applied seq (a status says so) or refused it (a reply)."""
        while True:
            while self._replies:
                r = self._replies.popleft()
                if r.seq == seq and not r.accepted:
                    raise Refused(f"{self.name} refused {name}: {r.reason}", name, r.reason)
            s = self.last_status
            if (s is not None and self._status_count > statuses_before
                    and s.last_applied_command_seq >= seq):
                return
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                raise self._no_reply(f"confirmation that the control loop applied {name}",
                                     timeout_s)
            self.handle(min(remaining, 0.05))

    def arm(self) -> Reply:
        """ARM: commands that energise the motor are accepted for the drive's arm window."""
        return self._send(drive_command_t.ARM, confirm=False)

    def disarm(self) -> Reply:
        """DISARM: ends the arm window and stops the motor."""
        return self._send(drive_command_t.DISARM, confirm=True)

    def identify(self, duration_s: float = DEFAULT_IDENTIFICATION_S,
                 then_control_s: float = 0.0, arm: bool = True) -> Reply:
        """Arms (unless arm=False) and starts identification for duration_s [s] (0: stay in
        IDENTIFY until control()), then control for then_control_s [s] (0: until stop())."""
        if arm:
            self.arm()
        return self._send(drive_command_t.START_IDENTIFICATION, confirm=True,
                          identification_s=float(duration_s), control_s=float(then_control_s))

    def control(self, duration_s: float = 0.0, arm: bool = True) -> Reply:
        """Arms (unless arm=False) and starts control for duration_s [s] (0: until stop())."""
        if arm:
            self.arm()
        return self._send(drive_command_t.START_CONTROL, confirm=True,
                          control_s=float(duration_s))

    def reference_constant(self, omega_rad_s: float, arm: bool = True) -> Reply:
        """Arms (unless arm=False) and sets a constant velocity reference omega* [rad/s]."""
        if arm:
            self.arm()
        return self._send(drive_command_t.SET_REFERENCE, confirm=True,
                          reference_kind=drive_command_t.REFERENCE_CONSTANT,
                          omega_ref_rad_s=float(omega_rad_s))

    def reference_paper(self, arm: bool = True) -> Reply:
        """Arms (unless arm=False) and sets the paper's velocity reference (section V)."""
        if arm:
            self.arm()
        return self._send(drive_command_t.SET_REFERENCE, confirm=True,
                          reference_kind=drive_command_t.REFERENCE_PAPER)

    def stop(self) -> Reply:
        return self._send(drive_command_t.STOP, confirm=True)

    def clear_fault(self) -> Reply:
        return self._send(drive_command_t.CLEAR_FAULT, confirm=True)

    # --- watching ---------------------------------------------------------------------------
    def status(self, timeout_s: float | None = None) -> drive_status_t:
        """The next status the drive publishes (at least 10 Hz)."""
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        self.drain()
        before = self._status_count
        deadline = time.perf_counter() + timeout_s
        while self._status_count == before:
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                raise self._no_reply(f"status ({self.channels.status})", timeout_s)
            self.handle(min(remaining, 0.05))
        return self.last_status

    def wait_for_mode(self, mode: str, timeout_s: float) -> drive_status_t:
        """Until the drive is in `mode` ("IDLE", "IDENTIFY", "CONTROL", "FAULT"); raises
        Faulted when it faults instead, NoReply when the time is up."""
        want = _MODE[mode]
        deadline = time.perf_counter() + timeout_s
        while True:
            s = self.status(max(self.timeout_s, deadline - time.perf_counter()))
            if s.mode == want:
                return s
            if s.mode == drive_status_t.MODE_FAULT:
                raise Faulted(f"{self.name} faulted: {s.fault_name}: {s.fault_reason}", s)
            if time.perf_counter() >= deadline:
                raise NoReply(f"{self._where()} is {mode_name(s.mode)}, not {mode}, after "
                              f"{timeout_s:g} s")

    def _messages(self, channel: str, cls, duration_s: float | None,
                  timeout_s: float | None) -> Iterator:
        timeout_s = self.timeout_s if timeout_s is None else timeout_s
        got: deque = deque()
        sub = None
        if channel == self.channels.samples:  # not subscribed by default: 500 messages/s
            sub = self._lc.subscribe(_exact(channel), lambda ch, data: got.append(cls.decode(data)))
            sub.set_queue_capacity(5000)
        else:
            def listener(ch: str, msg) -> None:
                if ch == channel:
                    got.append(msg)
            self._listeners.append(listener)
        try:
            end = None if duration_s is None else time.perf_counter() + duration_s
            last = time.perf_counter()
            while end is None or time.perf_counter() < end:
                while got:
                    last = time.perf_counter()
                    yield got.popleft()
                if time.perf_counter() - last > timeout_s:
                    raise self._no_reply(f"message on {channel}", timeout_s)
                self.handle(0.05)
        finally:
            if sub is not None:
                self._lc.unsubscribe(sub)
            else:
                self._listeners.remove(listener)

    def states(self, duration_s: float | None = None,
               timeout_s: float | None = None) -> Iterator[drive_state_t]:
        """Every drive_state_t (100 Hz) for duration_s [s] (None: forever); NoReply after
        timeout_s without one."""
        return self._messages(self.channels.state, drive_state_t, duration_s, timeout_s)

    def statuses(self, duration_s: float | None = None,
                 timeout_s: float | None = None) -> Iterator[drive_status_t]:
        return self._messages(self.channels.status, drive_status_t, duration_s, timeout_s)

    def samples(self, duration_s: float | None = None,
                timeout_s: float | None = None) -> Iterator[drive_samples_t]:
        """Every drive_samples_t batch (20 control samples each) for duration_s [s]."""
        return self._messages(self.channels.samples, drive_samples_t, duration_s, timeout_s)


def list_drives(url: str | None = None, listen_s: float = 1.0) -> dict[str, drive_status_t]:
    """Every drive whose status (published at 10 Hz) arrives on url within listen_s [s]."""
    url = url or DEFAULT_URL
    try:
        lc = lcm.LCM(url)
    except (RuntimeError, OSError) as e:
        raise DriveError(f"cannot open LCM at '{url}': {e}") from e
    suffix = _channels.SUFFIXES["Status"]
    seen: dict[str, drive_status_t] = {}

    def on(channel: str, data: bytes) -> None:
        try:
            msg = drive_status_t.decode(data)
        except ValueError:
            return
        seen[msg.name or channel[:-len(suffix)]] = msg

    sub = lc.subscribe(".*" + re.escape(suffix), on)
    deadline = time.perf_counter() + listen_s
    while (remaining := deadline - time.perf_counter()) > 0:
        lc.handle_timeout(max(1, int(remaining * 1e3)))
    lc.unsubscribe(sub)
    return dict(sorted(seen.items()))
