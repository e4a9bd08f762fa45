"""docs/ros.md's colcon recipe is what CI runs: the same `colcon test` files in `.ci/colcon.sh`,
each of them a test file of the suite."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _doc_tests() -> list[str]:
    text = (REPO / "docs" / "ros.md").read_text()
    m = re.search(r"^colcon test --paths [^\n]*--pytest-args((?:[^\n]*\\\n)*[^\n]*)", text, re.M)
    assert m, "docs/ros.md has no `colcon test ... --pytest-args` line"
    return [w for w in re.sub(r"\\\n", " ", m.group(1)).split() if w.startswith("test/")]


def _ci_tests() -> list[str]:
    text = (REPO / ".ci" / "colcon.sh").read_text()
    m = re.search(r"^TESTS=\(([^)]*)\)", text, re.M)
    assert m, ".ci/colcon.sh has no TESTS=(...) list"
    return m.group(1).split()


def test_the_documented_colcon_test_is_the_one_ci_runs():
    assert _doc_tests() == _ci_tests()
    assert all((REPO / t).is_file() for t in _ci_tests())
    assert "colcon test-result --verbose" in (REPO / "docs" / "ros.md").read_text()
