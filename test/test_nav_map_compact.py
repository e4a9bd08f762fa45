"""The compact map layout (one csv line per location / corridor): it round-trips through
dump_yaml_map, gives the same NavMap as the list layout, and every mistake is one MapError
naming the table row and field."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest

from explainable_nav.navigation.formats import dump_yaml_map, load_map
from explainable_nav.navigation.map import Area, Density, MapError, NavMap
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap

REPO = Path(__file__).resolve().parents[1]

LIST_MAP = """\
name: tiny
scale: 2.0
locations:
  - {id: a, x: 0, y: 0}
  - {id: "b, west", x: 3, y: 4, area: semi-private}
  - {id: '#c "the lab"', x: 3, y: 0, area: SEMI_PRIVATE}
corridors:
  - {from: a, to: "b, west", density: dense}
  - {from: "b, west", to: '#c "the lab"', length: 2.5}
  - {from: '#c "the lab"', to: a, density: PARTIALLY_OCCLUDED}
"""

COMPACT_MAP = '''\
name: tiny
scale: 2.0
locations: |
  # id, x, y, area
  a, 0, 0
  "b, west", 3, 4, semi-private

    "#c ""the lab""",  3 , 0.0, SEMI_PRIVATE
corridors: |
  # from, to, length, density
  a, "b, west", -, dense
  "b, west", "#c ""the lab""", 2.5
  "#c ""the lab""", a, -, PARTIALLY_OCCLUDED
'''


def write(tmp: Path, name: str, text: str) -> Path:
    p = tmp / name
    p.write_text(textwrap.dedent(text))
    return p


def same_map(m: NavMap, other: NavMap) -> None:
    assert list(m.graph.nodes) == list(other.graph.nodes)
    assert [m.location(i) for i in m.ids] == [other.location(i) for i in other.ids]
    assert [(c.a, c.b, c.length, c.density) for c in m.corridors] == \
        [(c.a, c.b, c.length, c.density) for c in other.corridors]
    assert [list(m.graph.adj[v]) for v in m.ids] == [list(other.graph.adj[v]) for v in other.ids]
    A, B = m.arrays(), other.arrays()
    for f in ("ids", "area", "ptr", "dst", "length", "density"):
        assert np.array_equal(np.asarray(getattr(A, f)), np.asarray(getattr(B, f))), f


def test_compact_layout_gives_the_same_map_as_the_list_layout(tmp_path):
    """Quoted ids with commas, quotes and a leading '#', spaces around fields, comment and
    blank lines, the defaults (area public, length = distance x scale, density clear), aliases."""
    compact = load_map(write(tmp_path, "c.yaml", COMPACT_MAP))
    same_map(compact, load_map(write(tmp_path, "l.yaml", LIST_MAP)))
    assert compact.corridor("a", "b, west").length == pytest.approx(10.0)  # 5 x scale 2
    assert compact.corridor("a", "b, west").density is Density.DENSE
    assert compact.location('#c "the lab"').area is Area.SEMI_PRIVATE
    assert compact.location("a").area is Area.PUBLIC
    assert compact.corridor("a", '#c "the lab"').density is Density.SPARSE


def test_dump_writes_the_compact_layout_and_it_round_trips(tmp_path):
    m = load_map(write(tmp_path, "l.yaml", LIST_MAP))
    text = dump_yaml_map(m)
    assert "locations: |" in text and "corridors: |" in text
    again = load_map(write(tmp_path, "again.yaml", text))
    assert [(c.a, c.b, round(c.length, 6), c.density) for c in again.corridors] == \
        [(c.a, c.b, round(c.length, 6), c.density) for c in m.corridors]
    assert [again.location(i) for i in again.ids] == [m.location(i) for i in m.ids]


def list_layout(nav: NavMap) -> str:
    """The map in the list layout (JSON), locations and corridors in the order dump_yaml_map writes."""
    return json.dumps({"name": nav.name,
                       "locations": [{"id": v.id, "x": v.x, "y": v.y, "area": v.area.value} for v in nav.locations],
                       "corridors": [{"from": c.a, "to": c.b, "length": c.length, "density": c.density.value}
                                     for c in nav.corridors]})


def test_a_roadmap_round_trips_exactly_and_equals_its_list_layout(tmp_path):
    occ = np.zeros((80, 80), np.int8)
    occ[30:33, 10:70] = 100
    nav = build_roadmap(Grid(occ, 0.05), RoadmapParams(spacing=0.5))
    compact = load_map(write(tmp_path, "c.yaml", dump_yaml_map(nav)))
    assert compact.graph.number_of_nodes() > 20
    same_map(compact, load_map(write(tmp_path, "l.json", list_layout(nav))))
    assert [compact.location(i) for i in compact.ids] == [nav.location(i) for i in nav.ids]
    assert {(c.a, c.b, c.length, c.density) for c in compact.corridors} == \
        {(c.a, c.b, c.length, c.density) for c in nav.corridors}


def test_ids_a_text_block_cannot_hold_keep_the_list_layout(tmp_path):
    m = NavMap.from_arrays(["a", " padded ", "line\nbreak"], np.zeros(3), np.arange(3.0), np.zeros(3, int),
                           np.array([0, 1]), np.array([1, 2]), np.ones(2), np.zeros(2, int))
    text = dump_yaml_map(m)
    assert "locations: |" not in text
    same_map(load_map(write(tmp_path, "m.yaml", text)), m)


def test_the_embedded_floor_written_compact_equals_its_list_layout(tmp_path):
    floor = load_map(REPO / "config" / "maps" / "default_floor.yaml")
    compact = load_map(write(tmp_path, "f.yaml", dump_yaml_map(floor)))
    same_map(compact, load_map(write(tmp_path, "f.json", list_layout(floor))))
    assert {(c.a, c.b, c.length, c.density) for c in compact.corridors} == \
        {(c.a, c.b, c.length, c.density) for c in floor.corridors}


@pytest.mark.parametrize("locations, corridors, parts", [
    ("a, 0, 0\nb, 1, zero\n", "a, b\n", ["locations[1].y", "'zero'", "finite number"]),
    ("a, 0, nan\nb, 1, 1\n", "a, b\n", ["locations[0].y", "'nan'"]),
    ("a, 0, 1e13\nb, 1, 1\n", "a, b\n", ["locations[0].y", "1e+12"]),
    ("a, 0, 0\nb, 1, 1, privat\n", "a, b\n", ["locations[1].area", "unknown name 'privat'", "private"]),
    ("a, 0\nb, 1, 1\n", "a, b\n", ["locations[0]", "2 fields", "id, x, y, area"]),
    ("a, 0, 0\na, 1, 1\n", "a, a\n", ["locations[1]", "duplicate location id 'a'"]),
    ("a, 0, 0\nb, 1, 1\n", "a, b\na, lab\n", ["corridors[1]", "unknown location 'lab'"]),
    ("a, 0, 0\nb, 1, 1\n", "a, b\nb, b\n", ["corridors[1]", "connects a location to itself"]),
    ("a, 0, 0\nb, 1, 1\n", "a, b\nb, a\n", ["corridors[1]", "given twice"]),
    ("a, 0, 0\nb, 1, 1\n", "a, b, -1\n", ["corridors[0]", "length -1.0", "> 0"]),
    ("a, 0, 0\nb, 1, 1\n", "a, b, long\n", ["corridors[0].length", "'long'"]),
    ("a, 0, 0\nb, 0, 0\n", "a, b\n", ["corridors[0]", "length 0.0"]),
    ("a, 0, 0\nb, 1, 1\n", "a, b, 1, dence\n", ["corridors[0].density", "did you mean 'dense'"]),
    ("a, 0, 0\nb, 1, 1\n", "a, b, 1, clear, extra\n", ["corridors[0]", "5 fields"]),
    ('"a, 0, 0\nb, 1, 1\n', "a, b\n", ["locations", "not a table", "quote"]),
    ('"a" , 0, 0\nb, 1, 1\n', "a, b\n", ["locations", "not a table", "right after the closing quote"]),
    ("# only a comment\n", "", ["no locations"]),
])
def test_a_malformed_compact_map_is_one_error_naming_the_field(tmp_path, locations, corridors, parts):
    data = {"name": "bad", "locations": locations, "corridors": corridors}
    for suffix in (".json", ".yaml"):
        p = tmp_path / f"bad{suffix}"
        p.write_text(json.dumps(data))  # JSON is YAML too
        with pytest.raises(MapError) as exc:
            load_map(p)
        msg = str(exc.value)
        assert "\n" not in msg and str(p) in msg
        for part in parts:
            assert part in msg, msg


def test_a_number_where_a_table_or_list_belongs_is_refused(tmp_path):
    p = tmp_path / "m.json"
    p.write_text(json.dumps({"locations": "a, 0, 0\nb, 1, 1", "corridors": 5}))
    with pytest.raises(MapError, match=r"corridors: expected a list or a table"):
        load_map(p)


@pytest.mark.parametrize("data", [
    {"locations": "a, 0, 0\nb, 1, 1", "corridors": [{"from": "a", "to": "b"}]},
    {"locations": [{"id": "a", "x": 0, "y": 0}, {"id": "b", "x": 1, "y": 1}], "corridors": "a, b"},
])
def test_a_table_beside_a_list_is_refused_with_the_fix(tmp_path, data):
    p = tmp_path / "m.json"
    p.write_text(json.dumps(data))
    with pytest.raises(MapError, match=r"one of 'locations' and 'corridors' is a table and the other a list"):
        load_map(p)


def test_a_table_of_locations_without_corridors_loads(tmp_path):
    for corridors in ("", None, []):
        p = tmp_path / "m.json"
        p.write_text(json.dumps({"locations": "a, 0, 0\nb, 1, 1", "corridors": corridors}))
        assert load_map(p).graph.number_of_nodes() == 2
