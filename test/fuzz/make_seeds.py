#!/usr/bin/env python3
"""Writes the seed inputs of test/fuzz/corpus/<target>/seed-*: a few valid inputs per target in
the layout its LLVMFuzzerTestOneInput documents, from which libFuzzer mutates. Run it again
after a layout change; crash regressions (crash-*) found by scripts/fuzz live beside them."""
import math
import pathlib
import struct

CORPUS = pathlib.Path(__file__).resolve().parent / "corpus"


def write(target, name, data):
    d = CORPUS / target
    d.mkdir(parents=True, exist_ok=True)
    (d / f"seed-{name}").write_bytes(bytes(data))


# can_codec_fuzz ------------------------------------------------------------------------------
def raw_frame(node, can_id, length, payload, flags=0):
    data = bytearray(64)
    data[2 : 2 + len(payload)] = payload  # bytes 0-1: CRC, filled in by the target (flags 0x10 off)
    return bytes([0, node, flags]) + struct.pack("<HB", can_id, length) + bytes(data)


fb = struct.pack("<BB3hHiH3hII", 7, 1, 120, -60, -60, 16384, 150000, 20000, 1000, -500, -500, 0, 123456)
write("can_codec_fuzz", "raw-feedback", raw_frame(1, 0x181, 32, fb))
write("can_codec_fuzz", "raw-command", raw_frame(1, 0x101, 16, struct.pack("<BBBx3hI", 3, 1, 2, 2000, -1000, -1000, 123400)))
write("can_codec_fuzz", "raw-heartbeat", raw_frame(2, 0x702, 8, struct.pack("<BBI", 9, 2, 60000)))
write("can_codec_fuzz", "raw-fault", raw_frame(0, 0x080, 8, struct.pack("<BxI", 1, 8)))
write("can_codec_fuzz", "encode-command", bytes([1, 0, 1, 5, 0b1001]) + struct.pack("<3d", 12.34, -6.17, -6.17))
write("can_codec_fuzz", "encode-feedback",
      bytes([1, 1, 3, 200, 1]) + struct.pack("<3dddd3dII", 1.2, -0.6, -0.6, 7.0, 150.0, 200.0, 10.0, -5.0, -5.0, 0, 99))
write("can_codec_fuzz", "encode-heartbeat", bytes([1, 2, 15, 0, 1]) + struct.pack("<I", 1000))
write("can_codec_fuzz", "encode-fault", bytes([1, 3, 4, 0]) + struct.pack("<I", 0x8))
e2e = bytes([2, 1, 3]) + struct.pack("<I", 5_000_000)
for counter, how in [(0, 0), (1, 0), (2, 0), (2, 0), (5, 0), (6, 0x80 | 9), (7, 0x40), (8, 0x20), (20, 0), (21, 0)]:
    e2e += struct.pack("<BBHH", counter, how, 100, 100)
write("can_codec_fuzz", "e2e-sequence", e2e)

# emulator_protocol_fuzz ----------------------------------------------------------------------
def header(ftype, length, seq):
    return struct.pack("<IHBBIQ", 0x45444C42, 2, ftype, 0, length, seq)  # protocol version 2


hello = header(1, 140, 0) + struct.pack("<5dqBB6x4dQdqd", 0.71, 2.9e-3, 0.51, 2.1e-4, 1e-4, 100000, 1, 2,
                                          20.0, 0.0, 0.0, 1e-3, 1, -0.01, 20_000_000, 0.0)
command = header(2, 60, 17) + struct.pack("<3dBB6xQ", 12.5, -6.25, -6.25, 1, 2, 16)  # basis: sample 16
sample = header(3, 172, 18) + struct.pack("<Qd3d2d3d2dd3dIB3xqQ",
                                          17, 0.0018, 1.0, -0.5, -0.5, 150.0, 3.0,
                                          1.01, -0.49, -0.52, 149.5, 2.99, 0.01, 12.5, -6.25, -6.25,
                                          0, 1, 4200, 0)
assert len(hello) == 140 and len(command) == 60 and len(sample) == 172
write("emulator_protocol_fuzz", "hello", hello)
write("emulator_protocol_fuzz", "command", command)
write("emulator_protocol_fuzz", "sample", sample)

# drive_command_fuzz --------------------------------------------------------------------------
START_US = 1_700_000_000_000_000


def cmd(dt_us, now_us, seq, command, ident=0.0, control=0.0, ref_kind=0, omega=0.0):
    body = struct.pack(">qqbddbd", now_us, seq, command, ident, control, ref_kind, omega)
    return struct.pack("<IB", dt_us, 0x80 | len(body)) + body


now = START_US
run = bytes([0])
steps = [(1000, 6), (1000, 1, 0.05, 1.0), (100000, 3, 0, 0, 1, 100.0), (100000, 3, 0, 0, 2, 0.0),
         (1000, 4), (1000, 2, 0, 0.5, 1, -50.0), (1000, 7), (1000, 2), (1000, 5)]
for seq, step in enumerate(steps, start=1):
    now += step[0]
    run += cmd(step[0], now, seq, *step[1:])
write("drive_command_fuzz", "arm-identify-control-disarm", run)
burst = bytes([0x40 | 0x10])
now = START_US
for seq in range(1, 6):
    now += 10
    burst += cmd(10, now, seq, 4)
write("drive_command_fuzz", "stop-burst-rate-limited", burst)
bad = bytes([0])
now = START_US + 1000
bad += cmd(1000, now, 1, 1, math.nan, 0.0)
bad += cmd(0, now - 5_000_000, 2, 4)
bad += cmd(0, now, 3, 3, 0, 0, 1, 1e9)
bad += cmd(0, now, 3, 42)
write("drive_command_fuzz", "rejected-values", bad)
print(f"seeds written under {CORPUS}")
