"""Pictures: what is drawn (artists per plan, legend entries), and that PNG / SVG files come out.

Not pixel equality: the tests count the artists the renderer tags with a ``gid``.
"""

from __future__ import annotations

import pytest
from matplotlib.lines import Line2D

from explainable_nav.core.model import QA
from explainable_nav.explain.facts import AlternativeFacts, ExplanationFacts, PlanFacts
from explainable_nav.navigation.pictures import DrawnPlan, Leg, drawn_plans, legs_from_steps, render, save
from explainable_nav.navigation.map import Area, Corridor, Density, Location, NavMap


@pytest.fixture
def small_map() -> NavMap:
    #  a(public) -- b(semi-private) -- d(private)
    #      \______ c(public) _______/        a-b sparse, c-d dense
    locs = [Location("a", 0, 0), Location("b", 2, 0, Area.SEMI_PRIVATE), Location("c", 1, -1.5),
            Location("d", 4, 0, Area.PRIVATE)]
    cors = [Corridor("a", "b", 2.0, Density.SPARSE), Corridor("b", "d", 2.0), Corridor("a", "c", 1.8),
            Corridor("c", "d", 3.4, Density.DENSE)]
    return NavMap.build(locs, cors)


SOLUTION = DrawnPlan("solution", (Leg("a", "b", 0.35), Leg("b", "d", 0.7)), "travel time 9 seconds")
ALTERNATIVE = DrawnPlan("alternative 1", (Leg("a", "c", 0.7), Leg("c", "d", 0.7)), "travel time 7 seconds")


def _gids(ax, prefix: str) -> list:
    return [a for a in ax.get_children() if (a.get_gid() or "").startswith(prefix)]


def test_a_panel_per_plan_with_its_legs_speeds_and_title(small_map):
    fig = render(small_map, [SOLUTION, ALTERNATIVE], start="a", goal="d")
    assert len(fig.axes) == 2
    sol, alt = fig.axes
    assert len(_gids(sol, "leg-full")) == 1 and len(_gids(sol, "leg-slow")) == 1
    assert len(_gids(alt, "leg-full")) == 2 and len(_gids(alt, "leg-slow")) == 0
    full, = _gids(sol, "leg-full")
    slow, = _gids(sol, "leg-slow")
    assert full.get_color() != slow.get_color()  # full vs half speed is visibly different
    for ax in (sol, alt):
        assert len(_gids(ax, "corridor")) == 4
        assert len(_gids(ax, "obstacle")) == 2 + 4  # bars: two on the sparse corridor, four on the dense one
        assert len(_gids(ax, "end-start")) == 1 and len(_gids(ax, "end-goal")) == 1
        assert {g.get_gid() for g in _gids(ax, "area-")} == {"area-public", "area-semi-private", "area-private"}
    assert sol.get_title(loc="left") == "solution\ntravel time 9 seconds"
    assert alt.get_title(loc="left") == "alternative 1\ntravel time 7 seconds"


def test_legend_names_areas_obstacles_and_speeds(small_map):
    fig = render(small_map, [SOLUTION, ALTERNATIVE], start="a", goal="d")
    legend, = fig.legends
    labels = [t.get_text() for t in legend.get_texts() if t.get_text().strip()]
    assert labels == ["public area", "semi-private area", "private area", "sparse obstacles", "dense obstacles",
                      "full speed (0.7 m/s)", "half speed (0.35 m/s)"]


def test_overlay_draws_every_plan_on_one_map_with_a_colour_each(small_map):
    fig = render(small_map, [SOLUTION, ALTERNATIVE], start="a", goal="d", overlay=True)
    ax, = fig.axes
    legs = _gids(ax, "leg-")
    assert len(legs) == 4
    assert len({leg.get_color() for leg in legs}) == 2
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "solution\ntravel time 9 seconds" in labels and "alternative 1\ntravel time 7 seconds" in labels


def test_patrol_waypoints_are_numbered(small_map):
    loop = DrawnPlan("solution", (Leg("a", "b", 0.7), Leg("b", "d", 0.7), Leg("d", "c", 0.7), Leg("c", "a", 0.7)))
    fig = render(small_map, [loop], waypoints=["a", "d"])
    ax, = fig.axes
    assert len(_gids(ax, "end-waypoint")) == 2 and not _gids(ax, "end-goal")
    assert {t.get_text() for t in ax.texts} >= {"1", "2"}


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml")])
def test_saves_png_and_svg(small_map, tmp_path, suffix, magic):
    out = save(render(small_map, [SOLUTION, ALTERNATIVE], start="a", goal="d"), tmp_path / f"plans{suffix}")
    data = out.read_bytes()
    assert data.startswith(magic) and len(data) > 5000
    if suffix == ".svg":
        assert b"<svg" in data


def test_bad_inputs_are_clear_errors(small_map, tmp_path):
    with pytest.raises(ValueError, match="must end in .png or .svg"):
        save(render(small_map, [SOLUTION]), tmp_path / "plans.jpg")
    with pytest.raises(ValueError, match="plan 'x': leg a->zz names unknown location 'zz'"):
        render(small_map, [DrawnPlan("x", (Leg("a", "zz", 0.7),))])
    with pytest.raises(ValueError, match="goal: unknown location 'q'"):
        render(small_map, [SOLUTION], goal="q")
    with pytest.raises(ValueError, match="nothing to draw"):
        render(small_map, [])


def test_panels_from_facts_are_named_and_captioned_by_the_verbaliser():
    qas = (QA("travel_time", "standard", unit="second"), QA("collision", "count", event="collision"))
    sol = PlanFacts({"travel_time": 9.2, "collision": 0.0})
    alt = PlanFacts({"travel_time": 7.0, "collision": 0.4})
    facts = ExplanationFacts("total", qas, sol, (AlternativeFacts("travel_time", alt, {"travel_time": 2.2},
                                                                  {"collision": 0.4}),))
    steps = [{"location": "a", "speed": 0.35, "action": "setSpeed", "target": 0.7},
             {"location": "a", "speed": 0.7, "action": "moveTo", "target": "b"}]
    legs = legs_from_steps(steps)
    assert legs == (Leg("a", "b", 0.7),)
    panels = drawn_plans(facts, [legs, legs])
    assert [(p.name, p.caption) for p in panels] == [
        ("solution", "travel time 9 seconds, 0 collisions"),
        ("alternative 1: lower expected travel time", "travel time 7 seconds, 0.4 collisions")]
    with pytest.raises(ValueError, match="1 routes for 2 plans"):
        drawn_plans(facts, [legs])


def test_legend_handles_are_real_artists(small_map):
    # The obstacle proxies draw through a custom handler; the speed entries are plain lines.
    fig = render(small_map, [SOLUTION], start="a", goal="d")
    speed_lines = [h for h in fig.legends[0].legend_handles if isinstance(h, Line2D) and h.get_linewidth() > 3]
    assert len(speed_lines) == 2


# --- the command line ---------------------------------------------------------------------

MAP_YAML = """\
name: tiny
locations:
  - {id: a, x: 0, y: 0, area: public}
  - {id: b, x: 10, y: 0, area: public}
  - {id: c, x: 5, y: 4, area: semi-private}
  - {id: d, x: 15, y: 0, area: private}
corridors:
  - {from: a, to: b, density: dense}
  - {from: a, to: c}
  - {from: c, to: b}
  - {from: b, to: d, density: sparse}
"""
MISSION_YAML = """\
mission: goal
map: tiny.yaml
start: a
goal: d
profile:
  prices:
    travel_time: {cost: 1, per: 1}
    collision: {cost: 10, per: 0.1}
    intrusiveness: {cost: 11, per: 1}
"""


@pytest.fixture
def mission_file(tmp_path):
    (tmp_path / "tiny.yaml").write_text(MAP_YAML)
    path = tmp_path / "mission.yaml"
    path.write_text(MISSION_YAML)
    return path


def _png_size(path) -> tuple[int, int]:
    import struct

    data = path.read_bytes()
    assert data.startswith(b"\x89PNG")
    return struct.unpack(">II", data[16:24])


def test_cli_renders_panels_overlay_and_svg(mission_file, tmp_path, capsys):
    from explainable_nav.cli import main

    panels, overlay, svg = tmp_path / "p.png", tmp_path / "o.png", tmp_path / "p.svg"
    assert main(["render", "--mission", str(mission_file), "--out", str(panels)]) == 0
    assert capsys.readouterr().out.strip() == str(panels)
    assert main(["render", "--mission", str(mission_file), "--out", str(overlay), "--overlay"]) == 0
    assert main(["render", "--mission", str(mission_file), "--out", str(svg)]) == 0
    # A wide map with two plans: two stacked panels, so about twice the overlay's map height.
    assert _png_size(panels)[1] > 1.4 * _png_size(overlay)[1]
    assert b"<svg" in svg.read_bytes()


def test_cli_bad_output_is_one_clear_line(mission_file, tmp_path, capsys):
    from explainable_nav.cli import main

    assert main(["render", "--mission", str(mission_file), "--out", str(tmp_path / "x.jpg")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out" in err and "must end in .png or .svg" in err
    assert main(["render", "--mission", str(mission_file), "--out", str(tmp_path / "no" / "x.png")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["render", "--mission", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "x.png")]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_tall_maps_sit_side_by_side_and_wide_maps_are_stacked(small_map):
    wide = render(small_map, [SOLUTION, ALTERNATIVE], start="a", goal="d")
    top, bottom = (ax.get_position() for ax in wide.axes)
    assert top.y0 > bottom.y1 and abs(top.x0 - bottom.x0) < 1e-9
    tall_map = NavMap.build([Location(loc.id, loc.y, loc.x, loc.area) for loc in small_map.locations],
                            small_map.corridors)
    tall = render(tall_map, [SOLUTION, ALTERNATIVE], start="a", goal="d")
    left, right = (ax.get_position() for ax in tall.axes)
    assert right.x0 > left.x1 and abs(left.y0 - right.y0) < 1e-9
