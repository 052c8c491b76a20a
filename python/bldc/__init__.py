"""The bldc drive from Python: command and watch a running bldc-drive over LCM.

    import bldc
    with bldc.Drive("BLDC") as drive:          # the drive's name (lcm.name) and, optionally, URL
        drive.identify(then_control_s=2.0)     # arms, identifies, then controls for 2 s
        for state in drive.states(duration_s=2.0):
            print(f"{state.omega_rad_s:8.2f} rad/s, reference {state.omega_ref_rad_s:8.2f}")

bldc-ctl (python/bldc/ctl.py) is this module's console.
"""

from .drive import (  # noqa: F401
    COMMAND_NAMES,
    DEFAULT_NAME,
    DEFAULT_URL,
    MODE_NAMES,
    Channels,
    Drive,
    DriveError,
    Faulted,
    NoReply,
    Refused,
    Reply,
    list_drives,
    mode_name,
)
