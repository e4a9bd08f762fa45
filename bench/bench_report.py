"""Report time and size for a one-hour recording at one goal per 10 s (360 goals), beside reading
and decoding the same recording alone, in the same run.

Usage: python bench/bench_report.py [--hours H] [--robots N] [--keep DIR]

The recording is made by :func:`explainable_nav.ros.sample_run.write_sample_run` on the default
floor (the nodes' own solve, words and messages, no DDS): goals cycle over eight rooms, a crowd
makes a corridor on the route dense every 60 goals (a re-plan and its change explanation), a
user prefers an alternative every 30 goals, a goal is refused every 50. Targets: <= 30 s and
<= 20 MB of HTML for one hour. Figures are one run; the ratio to the baseline is what compares
across machines.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.report.html import write_report
from explainable_nav.ros.recording.replay import read_recording
from explainable_nav.ros.recording.report_read import read_runs
from explainable_nav.ros.sample_run import write_sample_run

ROOMS = ["lab", "cafe", "office_3", "kitchen", "meeting_a", "lounge", "server_room", "lobby"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0, help="length of the recorded run (default 1)")
    ap.add_argument("--robots", type=int, default=1, help="robots, each its own file and namespace (default 1)")
    ap.add_argument("--keep", type=Path, help="write the recording and the report into this directory")
    args = ap.parse_args()
    folder = args.keep or Path(tempfile.mkdtemp(prefix="bench-report-"))
    folder.mkdir(parents=True, exist_ok=True)
    goals = int(args.hours * 3600 / 10)
    nav = load_map(find_config("maps/default_floor.yaml"))
    t0 = time.perf_counter()
    paths = []
    for r in range(args.robots):
        made = write_sample_run(folder / f"robot{r + 1}.mcap", nav, "lobby",
                                [ROOMS[(i + r) % len(ROOMS)] for i in range(goals)],
                                namespace=f"/robot{r + 1}" if args.robots > 1 else "/",
                                replan_at=range(59, goals, 60), prefer_at=range(29, goals, 30),
                                error_at=range(49, goals, 50))
        paths.append(made.path)
    made_s = time.perf_counter() - t0
    size_in = sum(p.stat().st_size for p in paths) / 1e6
    print(f"recording: {args.robots} robot(s) x {goals} goals ({args.hours:g} h at 1 goal / 10 s), "
          f"{size_in:.2f} MB of MCAP, made in {made_s:.1f} s (not counted)")

    t0 = time.perf_counter()
    for p in paths:  # the baseline: read every message and decode it, as replay does
        for m in read_recording(p).messages:
            m.message()
    baseline = time.perf_counter() - t0

    t0 = time.perf_counter()
    runs = read_runs(paths)
    read_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    page = write_report(runs, title="bench_report")
    write_s = time.perf_counter() - t1
    total = read_s + write_s
    out = folder / "report.html"
    out.write_text(page, encoding="utf-8")
    size = len(page.encode()) / 1e6
    plans = sum(len(r.plans) for r in runs)
    maps = len({k for r in runs for k in r.maps})
    print(f"baseline (read + decode every message): {baseline:.2f} s")
    print(f"report: {total:.2f} s ({total / baseline:.1f}x the baseline; reading {read_s:.2f} s, "
          f"maps and page {write_s:.2f} s), {size:.2f} MB of HTML for {plans} plans on {maps} map(s)")
    print(f"targets: <= 30 s {'met' if total <= 30 else 'MISSED'}, <= 20 MB {'met' if size <= 20 else 'MISSED'} "
          "(figures are one run)")
    print(f"report written to {out}")
    return 0 if total <= 30 and size <= 20 else 1


if __name__ == "__main__":
    sys.exit(main())
