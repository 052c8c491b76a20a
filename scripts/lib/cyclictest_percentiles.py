#!/usr/bin/env python3
"""Wake-up latency percentiles from cyclictest's histogram, as JSON.

Either runs cyclictest (rt-tests) itself:
    cyclictest_percentiles.py --run --cpu 1 --priority 80 --period-us 100 --loops 20000
which executes
    cyclictest -m -q -p PRIO -a CPU -t1 -i PERIOD_US -l LOOPS -h 2000
or parses output saved from such a run (``-`` reads stdin):
    cyclictest_percentiles.py --parse saved.txt

Prints one JSON object with p50_us, p99_us, p99_9_us, max_us (the same keys as
test/bench/periodic_timer_bench.cpp prints for bldc::rt::PeriodicTimer), plus mean_us, samples,
overflows and the run parameters. cyclictest bins are whole microseconds (a latency is truncated
to its bin's lower edge, as cyclictest's own Max is), so percentiles are integers; a percentile
whose rank falls in the overflow (>= -h µs) is reported as the maximum. Threads (-t N > 1)
are pooled. Standard library only. Exits 1 with a message if cyclictest fails or the input
holds no histogram, 2 for bad arguments.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import subprocess
import sys
from typing import Dict, List, Optional

HISTOGRAM_BINS = 2000  # -h: µs; latencies at or above it are counted as overflows


class ParseError(Exception):
    """The text is not cyclictest -q -h output."""


def _summary_values(line: str) -> List[int]:
    """Integers after the colon of a '# Name: v1 v2 ...' summary line."""
    _, _, rest = line.partition(":")
    return [int(v) for v in rest.split()]


def parse_histogram(text: str) -> Dict[str, object]:
    """Pools the per-thread histogram columns of cyclictest -h output.

    Returns {"counts": {latency_us: count}, "threads", "overflows", "max_us", "avg_us"};
    raises ParseError when there is no histogram.
    """
    counts: Dict[int, int] = {}
    threads = 0
    in_histogram = False
    overflows: Optional[List[int]] = None
    max_us: Optional[List[int]] = None
    avg_us: Optional[List[int]] = None
    totals: Optional[List[int]] = None
    for raw in text.splitlines():
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            if line == "# Histogram":
                in_histogram = True
            elif line.startswith("# Histogram Overflows:"):
                overflows = _summary_values(line)
            elif line.startswith("# Max Latencies:"):
                max_us = _summary_values(line)
            elif line.startswith("# Avg Latencies:"):
                avg_us = _summary_values(line)
            elif line.startswith("# Total:"):
                totals = _summary_values(line)
            if line.startswith("# Total:"):
                in_histogram = False
            continue
        if not in_histogram:
            continue
        fields = line.split()
        try:
            latency = int(fields[0])
            per_thread = [int(v) for v in fields[1:]]
        except ValueError as error:
            raise ParseError(f"unexpected histogram line {raw!r}") from error
        threads = max(threads, len(per_thread))
        counts[latency] = counts.get(latency, 0) + sum(per_thread)
    if not counts or max_us is None:
        raise ParseError("no cyclictest histogram found (was it run with -q and -h N?)")
    total_overflows = sum(overflows) if overflows else 0
    mean: Optional[float] = None
    if avg_us and totals and len(avg_us) == len(totals) and sum(totals) > 0:
        mean = sum(a * t for a, t in zip(avg_us, totals)) / sum(totals)
    return {
        "counts": counts,
        "threads": threads,
        "overflows": total_overflows,
        "max_us": max(max_us),
        "avg_us": mean,
    }


def percentile_us(counts: Dict[int, int], overflows: int, max_us: int, p: float) -> int:
    """Latency [µs] of the sample of rank ceil(p/100 · n) (at least 1); n counts overflows."""
    samples = sum(counts.values()) + overflows
    if samples == 0:
        return 0
    rank = max(1, math.ceil(p / 100.0 * samples))
    cumulative = 0
    for latency in sorted(counts):
        cumulative += counts[latency]
        if cumulative >= rank:
            return latency
    return max_us  # the rank is among the overflows


def summarize(parsed: Dict[str, object]) -> Dict[str, object]:
    counts = parsed["counts"]
    overflows = parsed["overflows"]
    max_us = parsed["max_us"]
    assert isinstance(counts, dict) and isinstance(overflows, int) and isinstance(max_us, int)
    summary: Dict[str, object] = {
        "source": "cyclictest",
        "samples": sum(counts.values()) + overflows,
        "threads": parsed["threads"],
    }
    for key, p in (("p50_us", 50.0), ("p99_us", 99.0), ("p99_9_us", 99.9)):
        summary[key] = percentile_us(counts, overflows, max_us, p)
    summary["max_us"] = max_us
    mean = parsed["avg_us"]
    summary["mean_us"] = round(mean, 2) if isinstance(mean, float) else None
    summary["overflows"] = overflows
    summary["resolution_us"] = 1
    return summary


def run_cyclictest(args: argparse.Namespace) -> str:
    command = [
        args.cyclictest, "-m", "-q", "-p", str(args.priority), "-a", str(args.cpu), "-t1",
        "-i", str(args.period_us), "-l", str(args.loops), "-h", str(HISTOGRAM_BINS),
    ]
    try:
        result = subprocess.run(command, capture_output=True, text=True, check=False)
    except OSError as error:
        sys.exit(f"cyclictest_percentiles: cannot run {args.cyclictest}: {error}")
    if result.returncode != 0:
        sys.exit(
            f"cyclictest_percentiles: `{shlex.join(command)}` exited {result.returncode}:\n"
            f"{result.stderr.strip()}"
        )
    if args.save:
        with open(args.save, "w", encoding="utf-8") as saved:
            saved.write(result.stdout)
    args.command = shlex.join(command)
    return result.stdout


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--run", action="store_true", help="run cyclictest and summarize it")
    mode.add_argument("--parse", metavar="FILE", help="summarize saved output ('-' = stdin)")
    parser.add_argument("--cpu", type=int, default=1, help="-a: CPU to pin to (default 1)")
    parser.add_argument("--priority", type=int, default=80, help="-p: SCHED_FIFO priority")
    parser.add_argument("--period-us", type=int, default=100, help="-i: period [µs]")
    parser.add_argument("--loops", type=int, default=20000, help="-l: number of cycles")
    parser.add_argument("--cyclictest", default="cyclictest", help="program to run")
    parser.add_argument("--save", metavar="FILE", help="with --run: also save the raw output")
    args = parser.parse_args(argv)
    if args.run:
        if not 1 <= args.priority <= 99:
            parser.error(f"--priority {args.priority} is outside 1..99")
        if args.period_us < 1 or args.loops < 1 or args.cpu < 0:
            parser.error(
                f"--period-us {args.period_us}, --loops {args.loops} must be >= 1 and "
                f"--cpu {args.cpu} >= 0"
            )
        text = run_cyclictest(args)
    else:
        try:
            if args.parse == "-":
                text = sys.stdin.read()
            else:
                with open(args.parse, encoding="utf-8") as saved:
                    text = saved.read()
        except OSError as error:
            sys.exit(f"cyclictest_percentiles: cannot read {args.parse}: {error}")
    try:
        summary = summarize(parse_histogram(text))
    except ParseError as error:
        sys.exit(f"cyclictest_percentiles: {args.parse or 'cyclictest output'}: {error}")
    if args.run:
        summary.update(
            period_us=args.period_us, loops=args.loops, cpu=args.cpu, priority=args.priority,
            command=args.command,
        )
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
