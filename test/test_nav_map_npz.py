"""The binary map layout (.npz, navigation/formats.py): it round-trips a map exactly, a map made
from arrays answers every look-up as the networkx graph it builds on demand does, and every
malformed or oversized file is one MapError line, refused before its members are read."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest

from explainable_nav.navigation.formats import dump_npz_map, load_map
from explainable_nav.navigation.map import Corridor, Density, Location, MapError, NavMap, Area
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap


def _small() -> NavMap:
    return NavMap.build([Location("a", 0, 0), Location("b, 1", 3, 4, Area.PRIVATE), Location("c", 6, 0)],
                        [Corridor("a", "b, 1", 5.0, Density.DENSE), Corridor("c", "b, 1", 5.5)], name="small")


def _same(m1: NavMap, m2: NavMap) -> None:
    assert m1.name == m2.name and m1.ids == m2.ids
    assert m1.locations == m2.locations
    assert {frozenset((c.a, c.b)): (c.length, c.density) for c in m1.corridors} == \
        {frozenset((c.a, c.b)): (c.length, c.density) for c in m2.corridors}
    for v in m1.ids:
        assert m1.neighbours(v) == m2.neighbours(v)


def test_a_built_map_round_trips(tmp_path):
    nav = _small()
    dump_npz_map(nav, tmp_path / "m.npz")
    back = load_map(tmp_path / "m.npz")
    _same(nav, back)
    assert back.corridor("b, 1", "a") == nav.corridor("b, 1", "a")  # the corridor's own ends, either way round


def test_a_roadmap_round_trips_and_its_lookups_match_its_graph(tmp_path):
    occ = np.zeros((60, 80), np.int8)
    occ[20:25, 10:70] = 100
    nav = build_roadmap(Grid(occ, 0.1), RoadmapParams(spacing=0.5))
    dump_npz_map(nav, tmp_path / "r.npz")
    back = load_map(tmp_path / "r.npz")
    g = back.graph  # built on demand: the look-ups read the arrays, the graph must agree
    for v in back.ids[:50]:
        assert back.location(v) == g.nodes[v]["location"]
        assert back.neighbours(v) == list(g.neighbors(v))
        for w in back.neighbours(v):
            assert back.corridor(v, w) == g.edges[v, w]["corridor"]
    _same(nav, back)
    assert back.n_corridors == g.number_of_edges() and back.n_locations == len(g)


def test_connectivity_is_read_from_the_arrays():
    nav = NavMap.from_arrays(["a", "b", "c"], np.zeros(3), np.arange(3.0), np.zeros(3, int), [0], [1], [1.0], [0])
    nav.require_path("a", "b")
    with pytest.raises(MapError, match="'c' is not reachable from 'a'"):
        nav.require_path("a", "c")
    with pytest.raises(MapError, match="unknown location 'x'"):
        nav.require("x")
    with pytest.raises(MapError, match="no corridor between 'a' and 'c'"):
        nav.corridor("a", "c")


def _members(nav: NavMap, tmp_path) -> dict:
    dump_npz_map(nav, tmp_path / "ok.npz")
    with np.load(tmp_path / "ok.npz") as z:
        return {k: z[k] for k in z.files}


@pytest.mark.parametrize("change, message", [
    (lambda m: m.pop("length"), "missing member 'length'"),
    (lambda m: m.update(format=np.array("other 2")), "format 'other 2' is not"),
    (lambda m: m.update(x=m["x"][:-1]), "member 'x' has 2 entries, not 3"),
    (lambda m: m.update(a=m["a"].astype(float)), "member 'a' is float64"),
    (lambda m: m.update(y=np.array([0.0, np.nan, 1.0])), r"y\[1\] = nan must be a finite number"),
    (lambda m: m.update(density=np.array([0, 7], np.uint8)), "density code 0 .. 2"),
    (lambda m: m.update(b=np.array([5, 1], np.int32)), "location index outside 0 .. 2"),
    (lambda m: m.update(ids=np.frombuffer(b"a\n\nc", np.uint8)), "empty id"),
    (lambda m: m.update(ids=np.frombuffer(b"a\na\nc", np.uint8)), "duplicate location ids"),
])
def test_a_malformed_binary_map_is_one_error_naming_the_member(tmp_path, change, message):
    m = _members(_small(), tmp_path)
    change(m)
    np.savez(tmp_path / "bad.npz", **m)
    with pytest.raises(MapError, match=message) as exc:
        load_map(tmp_path / "bad.npz")
    assert str(exc.value).startswith(str(tmp_path / "bad.npz")) and "\n" not in str(exc.value)


def test_not_a_zip_and_pickles_are_refused(tmp_path):
    (tmp_path / "t.npz").write_text("hello")
    with pytest.raises(MapError, match="not a binary map"):
        load_map(tmp_path / "t.npz")
    m = _members(_small(), tmp_path)
    m["name"] = np.array([object()], dtype=object)
    np.savez(tmp_path / "p.npz", **m)
    with pytest.raises(MapError, match="not a binary map"):
        load_map(tmp_path / "p.npz")


def test_a_compressed_member_that_unpacks_past_the_limit_is_refused_before_it_is_read(tmp_path, monkeypatch):
    monkeypatch.setenv("EXPLAINABLE_NAV_MAX_FILE_MB", "1")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("x.npy", b"\0" * (2 * 2**20))  # 2 MB of zeros: a file of a few kB
    (tmp_path / "bomb.npz").write_bytes(buf.getvalue())
    assert (tmp_path / "bomb.npz").stat().st_size < 2**20
    with pytest.raises(MapError, match="members unpack to 2.0 MB.*EXPLAINABLE_NAV_MAX_FILE_MB"):
        load_map(tmp_path / "bomb.npz")


def test_an_id_with_a_line_break_cannot_be_written(tmp_path):
    nav = NavMap.build([Location("a\nb", 0, 0), Location("c", 1, 0)], [Corridor("a\nb", "c", 1.0)])
    with pytest.raises(MapError, match="line break"):
        dump_npz_map(nav, tmp_path / "x.npz")
