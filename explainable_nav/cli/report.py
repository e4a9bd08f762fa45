"""`explainable-nav report LOG.mcap [LOG.mcap ...] --out report.html`: a run on one page.

One self-contained HTML file (pictures and styles inline, nothing fetched: it opens from a USB
stick): a summary (goals, distance, explanations, changes of plan, corrections, unproven
answers, errors), the timeline of the run, each plan on its map with each alternative, its words
and its QA table, and each change of plan with the old route beside the new one. Several
files of one run (planner and explainer) are merged; each robot (namespace) gets a section.
A recording cut off by a crash still reports, saying where it ends.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from explainable_nav.cli import UserError
from explainable_nav.core.documents import exists, is_dir, is_file


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("report", help="write an HTML report of MCAP recordings (plans, words, changes)",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("logs", nargs="+", metavar="LOG.mcap",
                        help="recordings of the nodes (or a rosbag2 directory); several robots' files may be given")
    parser.add_argument("--out", required=True, metavar="FILE", help="the HTML file to write, e.g. report.html")
    parser.add_argument("--title", default="Run report", help="the page's title")
    return parser


def run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if out.suffix.lower() not in (".html", ".htm"):
        raise UserError(f"--out: '{out}' must end in .html")
    if exists(out) and not is_file(out):
        raise UserError(f"--out: '{out}' exists and is not a regular file; choose another path")
    if not is_dir(out.parent):
        raise UserError(f"--out: folder '{out.parent}' does not exist; create it or choose another path")
    from explainable_nav.report.html import write_report
    from explainable_nav.ros.recording import replay
    from explainable_nav.ros.recording.report_read import read_runs

    try:
        runs = read_runs(args.logs)
    except replay.ReplayError as exc:
        raise UserError(str(exc)) from None
    except replay.schemas.SchemaError as exc:
        raise UserError(f"{', '.join(args.logs)}: {exc}") from None
    page = write_report(runs, title=args.title)
    try:
        out.write_text(page, encoding="utf-8")
    except OSError as exc:
        raise UserError(f"--out: cannot write '{out}': {exc.strerror or exc}") from None
    plans = sum(len(r.plans) for r in runs)
    print(f"{out}: {len(runs)} robot(s), {plans} plan(s), {len(page.encode()) / 1e6:.2f} MB")
    return 0
