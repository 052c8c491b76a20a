#!/usr/bin/env python3
"""scripts/plot (scripts/lib/plot_log.py) on a recorded lockstep run: every figure is written,
is a real PNG of report size with content, and bad input gives exit code 2 and a reason (class
Plot, on a run without the on-line estimator: no on-line figure); on a run with it, the on-line
figure too (class PlotOnline).

  plot_test.py --log RUN.lcmlog --types-dir DIR --workdir DIR [Plot | PlotOnline]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PLOT = ROOT / "scripts" / "lib" / "plot_log.py"
FIGURES = ("fig2_parameters.png", "fig3_velocity.png", "fig4_currents.png", "fig5_voltages.png",
           "loop_timing.png")
ARGS: argparse.Namespace


def run_plot(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(PLOT), "--types-dir", ARGS.types_dir, *args],
                          capture_output=True, text=True, timeout=120)


def check_figures(test: unittest.TestCase, out: Path, figures: tuple[str, ...]) -> None:
    """Plots ARGS.log into `out`: exactly `figures` are listed, each a nonblank PNG."""
    import matplotlib.image as mpimg
    import numpy as np

    for f in figures:
        (out / f).unlink(missing_ok=True)
    r = run_plot(ARGS.log, "--out", str(out))
    test.assertEqual(r.returncode, 0, r.stderr)
    listed = [Path(line).name for line in r.stdout.split()]
    test.assertEqual(sorted(listed), sorted(figures), r.stdout)
    for f in figures:
        path = out / f
        test.assertTrue(path.is_file(), f)
        test.assertEqual(path.read_bytes()[:8], b"\x89PNG\r\n\x1a\n", f)
        test.assertGreater(path.stat().st_size, 30_000, f)
        img = mpimg.imread(path)
        h, w = img.shape[:2]
        test.assertGreater(w, 1000, f)
        test.assertGreater(h, 500, f)
        # Mostly white background with plotted content: not blank, not one colour.
        gray = img[..., :3].mean(axis=2)
        test.assertGreater(float((gray < 0.5).mean()), 0.005, f"{f} looks blank")
        test.assertGreater(float(np.std(gray)), 0.05, f"{f} looks blank")


class Plot(unittest.TestCase):
    def test_a_recorded_run_gives_every_figure_as_a_nonblank_png_and_lists_it(self):
        # A run without the on-line estimator has no on-line figure.
        check_figures(self, Path(ARGS.workdir) / "figures", FIGURES)

    def test_a_missing_file_is_an_error_that_names_it(self):
        r = run_plot(str(Path(ARGS.workdir) / "no-such.lcmlog"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("no such file", r.stderr)

    def test_an_empty_file_is_an_error(self):
        empty = Path(ARGS.workdir) / "empty.lcmlog"
        empty.write_bytes(b"")
        r = run_plot(str(empty), "--out", str(Path(ARGS.workdir) / "empty-figs"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("empty file", r.stderr)
        self.assertFalse((Path(ARGS.workdir) / "empty-figs").exists())

    def test_a_file_that_is_not_an_lcm_log_is_an_error(self):
        junk = Path(ARGS.workdir) / "junk.lcmlog"
        junk.write_bytes(bytes(range(256)) * 64)
        r = run_plot(str(junk))
        self.assertEqual(r.returncode, 2)
        self.assertIn("not an LCM log", r.stderr)

    def test_a_log_without_the_drive_samples_names_the_missing_channel(self):
        import lcm

        partial = Path(ARGS.workdir) / "no-samples.lcmlog"
        src = lcm.EventLog(ARGS.log, "r")
        dst = lcm.EventLog(str(partial), "w", overwrite=True)
        for ev in src:
            if ev.channel != "BLDC_DRIVE_SAMPLES":
                dst.write_event(ev.timestamp, ev.channel, ev.data)
        dst.close()
        r = run_plot(str(partial))
        self.assertEqual(r.returncode, 2)
        self.assertIn("no BLDC_DRIVE_SAMPLES", r.stderr)
        self.assertIn("BLDC_PLANT_TRUTH", r.stderr)  # and says what the log has


class PlotOnline(unittest.TestCase):
    def test_a_run_with_the_online_estimator_also_gives_the_online_figure(self):
        out = Path(ARGS.workdir) / "figures"
        check_figures(self, out, FIGURES + ("online_parameters.png",))
        # Six panels (five estimates and the winding's temperature) make a tall figure.
        import matplotlib.image as mpimg

        h, w = mpimg.imread(out / "online_parameters.png").shape[:2]
        self.assertGreater(h, w)


def main() -> int:
    global ARGS
    ap = argparse.ArgumentParser()
    ap.add_argument("--log", required=True)
    ap.add_argument("--types-dir", required=True)
    ap.add_argument("--workdir", required=True)
    ARGS, rest = ap.parse_known_args()
    Path(ARGS.workdir).mkdir(parents=True, exist_ok=True)
    prog = unittest.main(argv=[sys.argv[0], "-v", *rest], exit=False)
    return 0 if prog.result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
