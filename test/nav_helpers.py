"""Helpers of the tests that read ../shared: where it is, the original study's data, its rounding."""

from __future__ import annotations

import json
import os
from decimal import ROUND_HALF_UP, Decimal
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def shared_root() -> Path:
    """../shared beside the checkout, or $EXPLAINABLE_NAV_SHARED."""
    env = os.environ.get("EXPLAINABLE_NAV_SHARED")
    return Path(env) if env else REPO.parent / "shared"


def shared_dir() -> Path:
    return shared_root() / "xplanning"


XPLANNING = shared_dir()
SKIP_REASON = f"the original study's data is not at {XPLANNING} (set EXPLAINABLE_NAV_SHARED to its parent)"
needs_shared = pytest.mark.skipif(not XPLANNING.is_dir(), reason=SKIP_REASON)


def study_questions() -> list[Path]:
    if not XPLANNING.is_dir():
        return []
    return sorted((XPLANNING / "study").glob("question-mission*"), key=lambda p: int(p.name.split("mission")[1]))


def explanation_folders() -> list[Path]:
    """Every folder with a stored explanation: each agent's of each question, and examples/."""
    if not XPLANNING.is_dir():
        return []
    out = [e for q in study_questions() for e in sorted(q.glob("explanation-agent*"))]
    return out + sorted(p for p in (XPLANNING / "examples").iterdir() if p.is_dir())


def folder_id(p: Path) -> str:
    return f"{p.parent.name}/{p.name}" if p.name.startswith("explanation") else p.name


def explanation_file(folder: Path) -> Path:
    return next(folder.glob("*_explanation.json"))


def load_json(p: Path):
    return json.loads(p.read_text())


def half_up(x: float, decimals: int) -> Decimal:
    """The original's rounding of a stated value: half-up at ``decimals`` places."""
    return Decimal(repr(float(x))).quantize(Decimal(1).scaleb(-decimals), rounding=ROUND_HALF_UP)


def stored_number(text: str) -> Decimal:
    return Decimal(text)


# The shared README: in these robot missions a float tie made the original skip an alternative
# that exact arithmetic finds, so ours has one alternative (and one paragraph) more.
TIE_MISSIONS = frozenset({"mission22", "mission23", "mission25"})

DECIMALS = {"travel_time": 0, "collision": 1, "intrusiveness": 0}
ORIGINAL_KEY = {"travel_time": "travelTime", "collision": "collision", "intrusiveness": "intrusiveness"}


def stored_values(entry: dict) -> tuple[dict[str, Decimal], dict[str, Decimal]]:
    """(QA values, intrusiveness event counts) of a stored ``{"travelTime", ...}`` entry."""
    qa = {q: Decimal(entry[k]["Value"] if isinstance(entry[k], dict) else entry[k]) for q, k in ORIGINAL_KEY.items()}
    events = {lv: Decimal(c) for lv, c in entry["intrusiveness"]["Event-based Values"].items()}
    return qa, events


def our_rounded(qa: dict[str, float], events: dict[str, dict[str, float]]) -> tuple[dict, dict]:
    return ({q: half_up(qa[q], DECIMALS[q]) for q in DECIMALS},
            {lv: half_up(c, 0) for lv, c in events["intrusiveness"].items()})
