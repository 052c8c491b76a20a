#!/usr/bin/env python3
"""clang-tidy over translation units, skipping those a previous run found clean.

A unit is skipped when the cache holds a clean result for the same key: the clang-tidy
version, the .clang-tidy files that apply to the unit (the root's and any in the directories
between it and the unit), the unit's compile arguments and its preprocessed text (which
holds every header it includes, with their paths). Findings are never cached: a unit with
findings is analysed again on every run. Hand-written because neither Debian 12 nor PyPI
ships a clang-tidy result cache (ctcache and clang-tidy-cache are not packaged).

Usage: tidy_cached.py --build-dir DIR --cache-dir DIR [--clang-tidy PROGRAM] [--jobs N]
                      [--extra-arg ARG]... UNIT...
Prints each unit's findings, then one line: analysed, skipped (cached), with findings.
Exits 1 if any unit has findings or clang-tidy failed, 2 on bad arguments.
"""

import argparse
import concurrent.futures
import hashlib
import json
import os
import shlex
import subprocess
import sys

FINDING_MARKERS = ("warning: ", "error: ")


def compile_args(entry):
    """The compiler's arguments of a compile_commands entry, without compiler and output."""
    args = entry["arguments"] if "arguments" in entry else shlex.split(entry["command"])
    # Drop the launcher (ccache, env VAR=...) and the compiler itself.
    while args and ("=" in args[0] or os.path.basename(args[0]) in ("env", "ccache")):
        args = args[1:]
    args = args[1:]
    out, skip = [], False
    for a in args:
        if skip:
            skip = False
            continue
        if a in ("-o", "-MF", "-MT", "-MQ"):
            skip = True
            continue
        if a in ("-c", "-MD", "-MMD") or a == entry["file"]:
            continue
        out.append(a)
    return out


def nested_configs(unit, root):
    """The text of every .clang-tidy between the root (the root configuration's directory) and
    the unit."""
    d, found = os.path.dirname(os.path.realpath(unit)), []
    while d.startswith(root + os.sep):
        path = os.path.join(d, ".clang-tidy")
        if os.path.isfile(path):
            with open(path, "rb") as f:
                found.append(path.encode() + b"\0" + f.read())
        d = os.path.dirname(d)
    return b"\0".join(found)


def unit_key(entry, args, salt, extra_args, root):
    """Hash of everything clang-tidy's result on this unit depends on. The checkout's own path
    is taken out of the arguments and the preprocessed text, so that a clone elsewhere on the
    machine finds the same keys."""
    pre = subprocess.run(
        ["clang++", "-E", *args, *extra_args, "-Wno-everything", entry["file"]],
        cwd=entry["directory"], capture_output=True, check=False)
    if pre.returncode != 0:
        return None  # analyse it: clang-tidy reports why it does not preprocess
    h = hashlib.sha256(salt)
    h.update("\0".join(args).replace(root, "<root>").encode())
    h.update(pre.stdout.replace(root.encode(), b"<root>"))
    return h.hexdigest()


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--build-dir", required=True)
    p.add_argument("--cache-dir", required=True)
    p.add_argument("--config", default=".clang-tidy")
    p.add_argument("--clang-tidy", default="clang-tidy", help="the clang-tidy program")
    p.add_argument("--jobs", type=int, default=os.cpu_count())
    p.add_argument("--extra-arg", action="append", default=[])
    p.add_argument("units", nargs="+")
    a = p.parse_args()
    if a.jobs < 1:
        p.error("--jobs must be >= 1")

    db_path = os.path.join(a.build_dir, "compile_commands.json")
    try:
        db = {os.path.realpath(os.path.join(e["directory"], e["file"])): e
              for e in json.load(open(db_path, encoding="utf-8"))}
    except (OSError, ValueError) as err:
        print(f"tidy_cached: cannot read {db_path}: {err}", file=sys.stderr)
        return 2
    missing = [u for u in a.units if os.path.realpath(u) not in db]
    if missing:
        print(f"tidy_cached: not in {db_path}: {' '.join(missing)}", file=sys.stderr)
        return 2

    version = subprocess.run([a.clang_tidy, "--version"], capture_output=True,
                             check=True).stdout
    with open(a.config, "rb") as f:
        salt = version + b"\0" + f.read() + b"\0" + "\0".join(a.extra_arg).encode()
    os.makedirs(a.cache_dir, exist_ok=True)
    root = os.path.dirname(os.path.realpath(a.config))

    def run(unit):
        entry = db[os.path.realpath(unit)]
        key = unit_key(entry, compile_args(entry), salt + nested_configs(unit, root),
                       a.extra_arg, root)
        marker = os.path.join(a.cache_dir, key) if key else None
        if marker and os.path.exists(marker):
            return unit, "cached", ""
        cmd = [a.clang_tidy, "-quiet", "-p", a.build_dir,
               *[f"-extra-arg={x}" for x in a.extra_arg], unit]
        r = subprocess.run(cmd, capture_output=True, text=True, check=False)
        text = r.stdout + r.stderr
        found = r.returncode != 0 or any(m in text for m in FINDING_MARKERS)
        if not found and marker:
            with open(marker, "w", encoding="utf-8") as f:
                f.write(unit + "\n")
        return unit, "findings" if found else "clean", text

    counts = {"clean": 0, "cached": 0, "findings": 0}
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        for unit, result, text in pool.map(run, a.units):
            counts[result] += 1
            if result == "findings":
                print(f"== {unit}\n{text}", flush=True)
    print(f"tidy_cached: {counts['clean'] + counts['findings']} analysed, "
          f"{counts['cached']} skipped (clean in the cache), "
          f"{counts['findings']} with findings", flush=True)
    return 1 if counts["findings"] else 0


if __name__ == "__main__":
    sys.exit(main())
