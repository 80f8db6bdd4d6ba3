#!/usr/bin/env python3
"""Write the book's benchmark table from criterion's results.

Reads the median point estimate (ns) of every benchmark of the benches
`dynamics`, `solvers`, `controller` and `simulator` from criterion's output directory
(default `target/native/criterion`, where `make bench` puts it) and writes a
markdown table to `book/src/bench-table.md`, which the chapter "Benchmarks"
includes. The caption line names the commit, the date and the build flags.

Criterion (0.8) stores one directory per benchmark id:
`<criterion>/<group>/<function>/new/estimates.json` for a function of a
benchmark group, `<criterion>/<function>/new/estimates.json` for a top-level
`bench_function` (ids are made filename-safe: `/` and a few other characters
become `_`). A benchmark is looked up by its full id, read from
`new/benchmark.json` where present, first as `<bench>/<function>` (the benches'
functions grouped under the bench's name) and then as `<function>`.

Python 3 standard library only. `python3 book/bench_table.py --help`.
"""

import argparse
import datetime
import json
import os
import subprocess
import sys

# The rows of the table: bench, then (criterion id within the bench, what it
# measures). Solver groups are expanded over the solvers found on disk.
SOLVER_ORDER = ["active-set", "psfl", "osqp", "clarabel"]

BENCHES = [
    ("dynamics", [
        ("fk", "placements of all bodies and frames"),
        ("jacobian", "EE Jacobian (6 x 9), the route Dynamics::terms takes"),
        ("jacobian_and_bias", "J and Jdot nu in one world-frame sweep (the tests' oracle)"),
        ("crba", "joint-space inertia M (9 x 9)"),
        ("bias", "c(q, nu) and g(q), one RNEA sweep"),
        ("aba", "forward dynamics (articulated-body algorithm)"),
        ("terms", "everything of Dynamics::terms"),
    ]),
    ("solvers", [
        ("pf/*", "one solve, P and f new at every step"),
        ("f-only/*", "one solve, P frozen"),
        ("rows6/*", "one solve, pf plus six general rows"),
        ("kernels/own-9x9", "9 x 9 Cholesky factor and solve, aphri's size-fixed kernel"),
        ("kernels/nalgebra-fixed-9x9", "the same, nalgebra SMatrix<9, 9>"),
        ("kernels/nalgebra-dynamic-9x9", "the same, nalgebra DMatrix (its copy made outside the timing)"),
    ]),
    ("controller", [
        ("step-qp", "Controller::step, QP at every step (goal 3 µs)"),
        ("step-shortcut", "Controller::step, the shortcut steps only"),
        ("step-mix", "Controller::step, default configuration over the recorded run"),
        ("step-prioritized", "Controller::step, two-stage formulation, recorded run"),
        ("terms", "Dynamics::terms on the recorded run"),
        ("qp", "the inner-loop solves alone on the recorded run"),
    ]),
    ("simulator", [
        ("run-20s", "pulses.toml for 20 s, recorded (goal: 100x real time, 200 ms)"),
        ("run-20s-unrecorded", "the same without recording"),
        ("control-period", "one control step and its two RK4 physics steps"),
        ("rk4-step", "one RK4 step of the plant (four ABA derivatives)"),
        ("derivative", "one plant derivative: rotor forces, ABA with the EE wrench"),
    ]),
]


def load_results(root):
    """Map every benchmark's full id (and its directory name) to its median, ns."""
    results = {}
    for dirpath, _dirnames, filenames in os.walk(root):
        if os.path.basename(dirpath) != "new" or "estimates.json" not in filenames:
            continue
        bench_dir = os.path.dirname(dirpath)
        with open(os.path.join(dirpath, "estimates.json")) as f:
            median = json.load(f)["median"]["point_estimate"]
        keys = {os.path.relpath(bench_dir, root).replace(os.sep, "/")}
        meta = os.path.join(dirpath, "benchmark.json")
        if os.path.exists(meta):
            with open(meta) as f:
                full_id = json.load(f).get("full_id")
            if full_id:
                keys.add(full_id)
        for key in keys:
            results[key] = median
    return results


def lookup(results, bench, ident):
    """The median of `ident` in `bench`: nested under the bench's name first."""
    for key in (f"{bench}/{ident}", ident):
        if key in results:
            return results[key], key
    return None, None


def expand(results, bench, ident):
    """`group/*` becomes one id per solver found for that group."""
    if not ident.endswith("/*"):
        return [ident]
    group = ident[:-2]
    found = set()
    for key in results:
        for prefix in (f"{bench}/{group}/", f"{group}/"):
            if key.startswith(prefix) and "/" not in key[len(prefix):]:
                found.add(key[len(prefix):])
    ordered = [s for s in SOLVER_ORDER if s in found]
    ordered += sorted(found - set(ordered))
    return [f"{group}/{s}" for s in ordered]


def fmt(ns):
    if ns < 1000:
        return f"{ns:.0f} ns"
    if ns < 100_000:
        return f"{ns / 1000:.2f} µs"
    return f"{ns / 1000:.0f} µs"


def git(*args):
    try:
        return subprocess.run(["git", *args], capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def table(results, commit, date, flags, note):
    lines = []
    caption = f"Criterion medians, commit `{commit}`, {date}, build `{flags}`."
    if note:
        caption += f" {note}"
    lines.append(caption)
    lines.append("")
    lines.append("| bench | id | what one iteration does | median |")
    lines.append("|---|---|---|---|")
    missing = []
    used = {}
    for bench, rows in BENCHES:
        for ident, what in rows:
            ids = expand(results, bench, ident)
            if not ids:
                missing.append(f"{bench}/{ident}")
            for full in ids:
                median, key = lookup(results, bench, full)
                if median is None:
                    missing.append(f"{bench}/{full}")
                    continue
                used.setdefault(key, []).append(bench)
                lines.append(f"| {bench} | `{full}` | {what} | {fmt(median)} |")
                what = ""  # the rest of an expanded group: the same measurement
    shared = sorted(k for k, b in used.items() if len(b) > 1)
    if shared or missing:
        lines.append("")
    for key in shared:
        lines.append(f"`{key}` is the same criterion id in the benches "
                     f"{' and '.join(used[key])}, which overwrite each other: "
                     f"its median is that of the bench run last.")
    if missing:
        lines.append("Not found: " + ", ".join(f"`{m}`" for m in missing) + ".")
    return "\n".join(lines) + "\n", missing


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    repo = os.path.dirname(here)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--criterion", default=os.path.join(repo, "target/native/criterion"),
                        help="criterion's output directory (default: %(default)s)")
    parser.add_argument("--out", default=os.path.join(here, "src/bench-table.md"),
                        help="the markdown file to write (default: %(default)s)")
    parser.add_argument("--commit", help="commit of the measured build (default: git HEAD)")
    parser.add_argument("--date", help="date of the runs (default: today, UTC)")
    parser.add_argument("--flags", default=os.environ.get("BENCH_FLAGS"),
                        help="build flags for the caption (default: $BENCH_FLAGS)")
    parser.add_argument("--note", default="", help="a sentence appended to the caption")
    parser.add_argument("--allow-missing", action="store_true",
                        help="write the table even if a benchmark has no result")
    args = parser.parse_args()

    if not os.path.isdir(args.criterion):
        sys.exit(f"bench_table: no criterion directory {args.criterion} (run `make bench`)")
    results = load_results(args.criterion)
    if not results:
        sys.exit(f"bench_table: no new/estimates.json under {args.criterion}")
    commit = args.commit or git("-C", repo, "rev-parse", "--short", "HEAD") or "unknown"
    if not args.commit and git("-C", repo, "status", "--porcelain", "--untracked-files=no"):
        commit += "+dirty"
    date = args.date or datetime.datetime.now(datetime.timezone.utc).date().isoformat()
    flags = args.flags or "native build (make bench)"
    text, missing = table(results, commit, date, flags, args.note)
    if missing and not args.allow_missing:
        sys.exit("bench_table: no result for " + ", ".join(missing)
                 + " (run all three benches, or pass --allow-missing)")
    with open(args.out, "w") as f:
        f.write("<!-- Generated by book/bench_table.py (make bench-table); do not edit. -->\n\n")
        f.write(text)
    print(f"bench_table: wrote {args.out} ({len(results)} results read)")


if __name__ == "__main__":
    main()
