"""The shell examples of README.md and docs/*.md run as written.

Every ``$ explainable-nav ...`` line in a code block is run (in a scratch directory that sees the
repository's ``config/``), and the lines shown under it must be exactly what it prints; every
``explainable-nav ...`` line of a ``sh`` block must exit 0. Commands that need a ROS graph (demo,
bringup, replay) are left to the ROS tests, and an example whose input file is not in the
repository (``bad.json``: an illustration of an error) cannot be run; both are listed by
:func:`test_every_example_is_run_or_accounted_for`, so an example cannot drop out unnoticed.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
ENTRY = Path(sys.executable).parent / "explainable-nav"
NEEDS_ROS = {"demo", "bringup", "replay"}


@dataclass(frozen=True)
class Example:
    page: str
    line: int
    args: tuple[str, ...]
    shown: str | None  # the output the page shows under a "$ " line; None for a plain sh line

    @property
    def id(self) -> str:
        return f"{self.page}:{self.line}"


def _examples() -> list[Example]:
    out: list[Example] = []
    for page in PAGES:
        lines = page.read_text().splitlines()
        fence, i = None, 0
        while i < len(lines):
            line = lines[i]
            if line.startswith("```"):
                fence = None if fence is not None else line[3:].strip()
                i += 1
                continue
            if fence is not None and line.startswith("$ explainable-nav"):
                j = i + 1
                while j < len(lines) and not lines[j].startswith(("$ ", "```")):
                    j += 1
                out.append(Example(page.name, i + 1, tuple(shlex.split(line[2:])[1:]), "\n".join(lines[i + 1:j])))
                i = j
                continue
            if fence == "sh" and line.startswith("explainable-nav ") and not line.rstrip().endswith("\\"):
                out.append(Example(page.name, i + 1, tuple(shlex.split(line, comments=True)[1:]), None))
            i += 1
    return out


EXAMPLES = _examples()


def _missing_input(ex: Example) -> str | None:
    for arg in ex.args:
        if re.search(r"\.(json|ya?ml)$", arg) and not (REPO / arg).exists():
            return arg
    return None


def _run(args: tuple[str, ...], cwd: Path) -> subprocess.CompletedProcess:
    cmd = [str(ENTRY)] if ENTRY.exists() else [sys.executable, "-c",
                                              "import sys; from explainable_nav.cli import main; sys.exit(main())"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=300, cwd=cwd)


def _runnable() -> list[Example]:
    return [ex for ex in EXAMPLES if ex.args[0] not in NEEDS_ROS and _missing_input(ex) is None]


def test_every_example_is_run_or_accounted_for() -> None:
    runnable = _runnable()
    left = [ex for ex in EXAMPLES if ex not in runnable]
    # explain (2), check-preference, render, solve (2) on the pages today
    assert len(runnable) >= 6, [ex.id for ex in EXAMPLES]
    # what is not run: the ROS commands, and the two error illustrations whose bad file is imaginary
    assert {ex.args[0] for ex in left} <= NEEDS_ROS | {"solve", "explain"}
    assert sorted(_missing_input(ex) for ex in left if ex.args[0] not in NEEDS_ROS) == ["bad.json", "bad.yaml"]


@pytest.mark.parametrize("ex", _runnable(), ids=lambda ex: ex.id)
def test_shell_example_runs_as_the_page_says(ex: Example, tmp_path: Path) -> None:
    (tmp_path / "config").symlink_to(REPO / "config")  # the examples name config/... files
    res = _run(ex.args, tmp_path)
    if ex.shown is not None and ": error:" in ex.shown:
        assert res.returncode == 2 and res.stderr.strip() == ex.shown.strip(), res.stderr
        return
    assert res.returncode == 0, f"{ex.id}: explainable-nav {' '.join(ex.args)}\n{res.stderr[-2000:]}"
    if ex.shown is not None:
        assert res.stdout.rstrip("\n") == ex.shown.rstrip("\n"), f"{ex.id} shows other output than the command prints"


def _quote_after(page: Path, anchor: str) -> str:
    """The first blockquote after ``anchor`` on ``page``, as the plain text it quotes."""
    text = page.read_text()
    quote = re.search(r"((?:^>.*\n)+)", text[text.index(anchor):], re.M).group(1)
    paragraphs = re.split(r"\n>\s*\n", quote.strip())
    return "\n\n".join(" ".join(ln[1:].strip() for ln in p.splitlines()) for p in paragraphs)


HURRY = "explainable-nav explain --mission config/missions/hurry.yaml"


@pytest.mark.parametrize("page, style, anchor", [("README.md", "paper", f"`{HURRY}`"),
                                                 ("docs/engine.md", "paper", f"`{HURRY}`"),
                                                 ("docs/engine.md", "xplanning", "with `--style xplanning`")])
def test_quoted_hurry_explanation_is_what_explain_says(page: str, style: str, anchor: str, tmp_path: Path) -> None:
    (tmp_path / "config").symlink_to(REPO / "config")
    res = _run(tuple(HURRY.split()[1:]) + ("--style", style), tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == _quote_after(REPO / page, anchor)


def _anchors(page: Path) -> set[str]:
    """GitHub's heading anchors: lower case, punctuation dropped, spaces as dashes."""
    heads = re.findall(r"^#+ (.+)$", re.sub(r"```.*?```", "", page.read_text(), flags=re.S), re.M)
    return {re.sub(r"[^\w\- ]", "", h.strip().lower()).replace(" ", "-") for h in heads}


def test_links_between_the_pages_land() -> None:
    broken = []
    for page in PAGES:
        for target in re.findall(r"\]\(([^)\s]+)\)", page.read_text()):
            if re.match(r"[a-z]+:", target):
                continue
            path, _, anchor = target.partition("#")
            dest = (page.parent / path).resolve() if path else page
            if not dest.exists() or (anchor and anchor not in _anchors(dest)):
                broken.append(f"{page.name}: {target}")
    assert broken == []
