"""`explainable-nav render` on occupancy-grid map files, as a user runs it: what the picture draws.

The floor is test/floor_plan.py's, written as map_server files (the map, a keep-out mask, a speed
mask) and our roadmap file naming them. The figure the command saves is inspected by its
artists (not pixels of a PNG): the grid is the background in the map frame, the keep-out mask
tints the lab, walls stay black, no location is drawn one by one, and each plan is drawn as one
line through the route the same mission's plan takes when solved here in-process.
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.collections import PathCollection
from matplotlib.colors import to_rgba
from matplotlib.image import AxesImage

from explainable_nav.cli import main
from explainable_nav.cli import render as render_cli
from explainable_nav.navigation import lattice_pictures as lp
from explainable_nav.navigation.builder import build
from explainable_nav.navigation.explanation import explain
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.lattice_facts import route_ids
from explainable_nav.navigation.map_server import write_map_yaml
from explainable_nav.navigation.mission import load_mission
from explainable_nav.navigation.roadmap import Grid, RoadmapParams
from explainable_nav.testing.floor_plan import floor

MISSION = ('mission: goal\nmap: {map}\nstart: "(5, 40)"\ngoal: "(80, 40)"\nprofile:\n  prices:\n'
           "    travel_time: {{cost: 1, per: 1}}\n    collision: {{cost: 10, per: 0.1}}\n"
           "    intrusiveness: {{cost: 3, per: 1}}\n")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("grid_map")
    occ, area, dens = floor(0.25)
    # map_server's trinary files keep -1 / 0 / 100: the offices' 50 (semi-private) is left out
    keepout = Grid(np.where(np.asarray(area.data) == 100, 100, 0).astype(np.int8), area.resolution)
    write_map_yaml(occ, d / "floor.yaml")
    write_map_yaml(keepout, d / "keepout.yaml")
    write_map_yaml(dens, d / "speed.yaml")
    (d / "roadmap.yaml").write_text("roadmap:\n  map: floor.yaml\n  area_mask: keepout.yaml\n"
                                    "  density_mask: speed.yaml\n  spacing: 1.0\n")
    (d / "mission.yaml").write_text(MISSION.format(map="roadmap.yaml"))
    (d / "bare.yaml").write_text(MISSION.format(map="floor.yaml"))
    return d, occ


def _saved(monkeypatch, argv) -> object:
    """Run the command; the figure it saves (its PNG is written as the user gets it)."""
    figs = []
    real = render_cli.save

    def keep(fig, out, dpi=100):
        figs.append(fig)
        return real(fig, out, dpi=dpi)

    monkeypatch.setattr(render_cli, "save", keep)
    assert main(argv) == 0
    (fig,) = figs
    return fig


def _gid(ax, prefix: str) -> list:
    return [a for a in ax.get_children() if (a.get_gid() or "").startswith(prefix)]


def _pixel(img: AxesImage, x: float, y: float) -> np.ndarray:
    arr = np.asarray(img.get_array())
    left, right, bottom, top = img.get_extent()
    return arr[int((y - bottom) / (top - bottom) * arr.shape[0]), int((x - left) / (right - left) * arr.shape[1]), :3]


def _on_leg(pt, a, b, tol=1e-9) -> bool:
    cross = (b[0] - a[0]) * (pt[1] - a[1]) - (b[1] - a[1]) * (pt[0] - a[0])
    dot = (pt[0] - a[0]) * (b[0] - a[0]) + (pt[1] - a[1]) * (b[1] - a[1])
    return abs(cross) <= tol and -tol <= dot <= (b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2 + tol


def test_render_on_a_roadmap_file_draws_the_grid_the_masks_and_each_route(files, monkeypatch, tmp_path, capsys):
    d, occ = files
    png = tmp_path / "plans.png"
    fig = _saved(monkeypatch, ["render", "--mission", str(d / "mission.yaml"), "--overlay", "--out", str(png)])
    assert png.read_bytes().startswith(b"\x89PNG") and capsys.readouterr().out.strip() == str(png)
    # the same mission solved here: the routes the picture must show
    mission = load_mission(d / "mission.yaml")
    problem = build(load_map(d / "roadmap.yaml"), mission)
    ex = explain(problem)
    plans = [ex.contrast.solution] + [a.plan for a in ex.contrast.alternatives]
    assert len(plans) >= 2, "the floor's mission has a tradeoff"
    (ax,) = fig.axes
    (bg,) = _gid(ax, "background")
    assert isinstance(bg, AxesImage) and bg.get_extent()[0] == occ.origin_x and bg.get_extent()[2] == occ.origin_y
    a = lp.OVERLAY_ALPHA
    lab = np.array([255.0] * 3) * (1 - a) + np.array(to_rgba(lp.AREA_OVERLAY["private"])[:3]) * 255 * a
    assert np.allclose(_pixel(bg, 50.5, 40.5), lab, atol=2)  # lab 3, from the keep-out file
    assert np.allclose(_pixel(bg, 0.05, 10.5), [26, 26, 26], atol=1)  # the outer wall, black under every mask
    assert np.allclose(_pixel(bg, 10.5, 10.5), [255, 255, 255], atol=1)  # the store room: free, public, clear
    # no location drawn one by one: the only points are start and goal
    assert sum(len(c.get_offsets()) for c in ax.get_children() if isinstance(c, PathCollection)) == 2
    assert len(problem.nav.locations) > lp.MAX_DRAWN_LOCATIONS
    for k, plan in enumerate(plans):
        (line,) = _gid(ax, f"route-{k}")
        want = [(problem.nav.location(i).x, problem.nav.location(i).y) for i in route_ids(problem.mdp, plan.policy)]
        assert list(zip(*line.get_data())) == want
        assert (line.get_linestyle() == "-") == (k == 0)  # the solution solid, each alternative dashed
        # which way it goes: arrowheads on the route, each pointing along the leg it sits on
        (arrows,) = _gid(ax, f"direction-{k}")
        for (x, y), u, v in zip(arrows.get_offsets(), arrows.U, arrows.V):
            assert any(_on_leg((x, y), p, q) and np.isclose(u * (q[1] - p[1]) - v * (q[0] - p[0]), 0, atol=1e-9)
                       and u * (q[0] - p[0]) + v * (q[1] - p[1]) > 0 for p, q in zip(want, want[1:]))
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "private area" in labels and "dense obstacles" in labels and "semi-private area" not in labels
    assert any(t.startswith("solution") for t in labels) and any(t.startswith("alternative 1") for t in labels)


def test_render_on_a_bare_map_server_yaml_draws_its_grid(files, monkeypatch, tmp_path):
    d, occ = files
    fig = _saved(monkeypatch, ["render", "--mission", str(d / "bare.yaml"), "--solution-only",
                               "--out", str(tmp_path / "bare.svg")])
    (ax,) = fig.axes
    (bg,) = _gid(ax, "background")
    assert np.allclose(_pixel(bg, 50.5, 40.5), [255, 255, 255], atol=1)  # no mask: the lab is plain free space
    assert not _gid(ax, "route-1") and _gid(ax, "route-0")


def test_floor_of_reads_a_grid_map_and_nothing_for_a_map_of_named_locations(files):
    d, occ = files
    got = render_cli.floor_of(d / "roadmap.yaml", RoadmapParams())
    assert np.array_equal(np.asarray(got["grid"].data), np.asarray(occ.data))
    assert got["area_mask"] is not None and got["density_mask"] is not None
    assert render_cli.floor_of(d / "floor.yaml", RoadmapParams())["area_mask"] is None
    default_map = load_mission(None).map_path
    assert render_cli.floor_of(default_map, RoadmapParams()) == {}


def test_render_on_a_route_graph_file_draws_its_map_behind_the_named_route(files, monkeypatch, tmp_path):
    import json

    d, occ = files
    nodes = {"office 1": (10.5, 40.0), "west": (10.5, 25.0), "east": (73.5, 25.0), "office 4": (73.5, 40.0)}
    ids = list(nodes)
    feats = [{"type": "Feature", "properties": {"id": k, "name": n},
              "geometry": {"type": "Point", "coordinates": list(nodes[n])}} for k, n in enumerate(ids)]
    for k, (a, b) in enumerate(zip(range(3), range(1, 4))):
        for s, e in ((a, b), (b, a)):
            feats.append({"type": "Feature", "properties": {"id": 10 + 2 * k + (s > e), "startid": s, "endid": e},
                          "geometry": {"type": "LineString", "coordinates": [list(nodes[ids[s]]), list(nodes[ids[e]])]}})
    (d / "graph.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    (d / "graph.yaml").write_text("route_graph:\n  graph: graph.geojson\n  map: floor.yaml\n  area_mask: keepout.yaml\n")
    (d / "graph_mission.yaml").write_text(MISSION.format(map="graph.yaml").replace('"(5, 40)"', '"office 1"')
                                          .replace('"(80, 40)"', '"office 4"'))
    fig = _saved(monkeypatch, ["render", "--mission", str(d / "graph_mission.yaml"), "--solution-only",
                               "--out", str(tmp_path / "graph.png")])
    (ax,) = fig.axes
    (bg,) = _gid(ax, "background")
    assert bg.get_extent()[0] == occ.origin_x and np.allclose(_pixel(bg, 0.05, 10.5), [26, 26, 26], atol=1)
    (line,) = _gid(ax, "route-0")
    assert list(zip(*line.get_data())) == [nodes[n] for n in ids]  # the only way: through the corridor
