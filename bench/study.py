"""Where the benchmarks find the original study (../shared/xplanning, or $EXPLAINABLE_NAV_SHARED)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path


def add_shared_arg(ap: argparse.ArgumentParser) -> None:
    default = Path(os.environ.get("EXPLAINABLE_NAV_SHARED", Path(__file__).resolve().parents[2] / "shared"))
    ap.add_argument("--shared", type=Path, default=default / "xplanning", help="the xplanning data directory")


def study_questions(shared: Path) -> list[Path]:
    """The study's question folders in numeric order; exits with status 1 and the reason when absent."""
    found = sorted((shared / "study").glob("question-mission*"), key=lambda p: int(p.name.split("mission")[1]))
    if not found:
        raise SystemExit(f"no study questions under {shared}")
    return found
