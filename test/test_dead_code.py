"""No dead code in the package: vulture over the package, the tests and the benchmarks (a name only
a test or a benchmark uses is alive), with the few names libraries read by name in
dead_code_whitelist.py."""

from __future__ import annotations

from pathlib import Path

import vulture

REPO = Path(__file__).resolve().parents[1]


def _unused(*paths: Path) -> list[str]:
    v = vulture.Vulture()
    v.scavenge([str(p) for p in paths])
    return [f"{item.filename}:{item.first_lineno}: {item.message}"
            for item in v.get_unused_code(min_confidence=60)]


def test_the_package_has_no_unused_code() -> None:
    found = _unused(REPO / "explainable_nav", REPO / "test", REPO / "bench", REPO / "test" / "dead_code_whitelist.py")
    package = str(REPO / "explainable_nav")
    assert [f for f in found if f.startswith(package)] == []


def test_the_check_sees_an_unused_function(tmp_path: Path) -> None:
    (tmp_path / "mod.py").write_text("def used():\n    return 1\n\n\ndef unused():\n    return 2\n\n\nused()\n")
    found = _unused(tmp_path)
    assert len(found) == 1 and "unused function 'unused'" in found[0]
