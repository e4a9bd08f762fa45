"""Property: whatever a malformed MDP file, map or mission holds, the CLI answers it or refuses
it with exit 2 and one line (``explainable-nav CMD: error: ...``), never a traceback.

Hypothesis starts from the shipped, valid files and breaks them: a value anywhere replaced by
an arbitrary JSON value (wrong types, huge and tiny numbers, deep lists, odd strings), a key
removed or renamed, or raw bytes spliced into the text. The CLI's main runs in-process; each
example is bounded by pytest-timeout, not timed.
"""

from __future__ import annotations

import contextlib
import io
import json
import tempfile
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from explainable_nav.cli import main

REPO = Path(__file__).resolve().parents[1]
CORRIDOR = json.loads((REPO / "config/examples/corridor.json").read_text())
FLOOR_PATH = REPO / "config/maps/default_floor.yaml"
FLOOR = yaml.safe_load(FLOOR_PATH.read_text())
MISSION = {**yaml.safe_load((REPO / "config/missions/default.yaml").read_text()), "map": str(FLOOR_PATH)}

NUMBERS = st.one_of(st.integers(), st.integers(min_value=10**300, max_value=10**400), st.floats(),
                    st.sampled_from([0, -1, 1e-300, 5e-324, 1e308, 1.7976931348623157e308, 1e-9, 1e12, 2**63]))
TEXT = st.one_of(st.text(max_size=20), st.sampled_from(["", "nan", "1e400", "\x00", "../../etc/passwd", "lab",
                                                        "goal", "corridor", "dense", "private", "travel_time"]))
VALUES = st.recursive(st.one_of(st.none(), st.booleans(), NUMBERS, TEXT),
                      lambda inner: st.one_of(st.lists(inner, max_size=4),
                                              st.dictionaries(TEXT, inner, max_size=4)), max_leaves=12)


def paths(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Every place in a document, as a key path."""
    out = [prefix]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += paths(v, prefix + (i,))
    return out


@st.composite
def broken(draw: st.DrawFn, doc: Any, suffix: str) -> bytes:
    """``doc`` with one or two mutations, serialised (JSON or YAML), maybe with bytes spliced in."""
    doc = json.loads(json.dumps(doc))
    for _ in range(draw(st.integers(1, 2))):
        place = draw(st.sampled_from(paths(doc)))
        how = draw(st.sampled_from(["replace", "delete", "rename"] if place else ["replace"]))
        if not place:
            doc = draw(VALUES)
            continue
        parent = doc
        try:
            for k in place[:-1]:
                parent = parent[k]
            key = place[-1]
            if how == "replace":
                parent[key] = draw(VALUES)
            elif isinstance(parent, dict):
                value = parent.pop(key)
                if how == "rename":
                    parent[draw(TEXT)] = value
            else:
                del parent[key]
        except (KeyError, IndexError, TypeError):  # an earlier mutation removed the place
            pass
    if suffix == ".json":
        text = json.dumps(doc).encode()  # NaN/Infinity literals come through as Python writes them
    else:
        text = yaml.safe_dump(doc, allow_unicode=True).encode("utf-8", "surrogatepass")
    if draw(st.booleans()) and text:
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.binary(min_size=1, max_size=6)) + text[at:]
    return text


def assert_contract(text: bytes, name: str, *argv: str) -> None:
    """Write ``text`` as ``name``, run the CLI with the file as the last argument, check the contract."""
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / name
        f.write_bytes(text)
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main([*argv, str(f)])
    lines = err.getvalue().strip().splitlines()
    assert code in (0, 2), (code, err.getvalue())
    if code == 2:
        assert len(lines) == 1 and lines[0].startswith(f"explainable-nav {argv[0]}: error: "), err.getvalue()


PROPERTY = settings(max_examples=150, deadline=None, derandomize=False,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@pytest.mark.timeout(900)
@PROPERTY
@given(data=st.data(), suffix=st.sampled_from([".json", ".yaml"]))
def test_malformed_mdp_files_get_one_line(data, suffix):
    assert_contract(data.draw(broken(CORRIDOR, suffix)), f"model{suffix}", "solve")


@pytest.mark.timeout(900)
@settings(PROPERTY, max_examples=100)
@given(data=st.data())
def test_malformed_maps_get_one_line(data):
    assert_contract(data.draw(broken(FLOOR, ".yaml")), "map.yaml", "explain", "--map")


@pytest.mark.timeout(900)
@settings(PROPERTY, max_examples=100)
@given(data=st.data(), suffix=st.sampled_from([".json", ".yaml"]))
def test_malformed_missions_get_one_line(data, suffix):
    assert_contract(data.draw(broken(MISSION, suffix)), f"mission{suffix}", "explain", "--mission")
