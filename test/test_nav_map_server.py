"""map_server map YAML + PGM/PNG in (navigation/map_server.py, navigation/grid_maps.py): nav2's pixel
rule checked pixel by pixel, and a file read in-process equals the same map as a /map message."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.map import Area, Density, MapError
from explainable_nav.navigation.map_server import read_map_yaml, write_map_yaml
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap


def write(tmp: Path, pixels: np.ndarray, name: str = "map", image_mode: str | None = None, **keys) -> Path:
    suffix = keys.pop("suffix", ".pgm")
    Image.fromarray(pixels, mode=image_mode).save(tmp / f"{name}{suffix}")
    doc = {"image": f"{name}{suffix}", "resolution": 0.05, "origin": [-1.0, 2.0, 0.0], "negate": 0,
           "occupied_thresh": 0.65, "free_thresh": 0.196, **keys}
    (tmp / f"{name}.yaml").write_text(yaml.safe_dump(doc))
    return tmp / f"{name}.yaml"


def expected(grey: int, mode: str, negate: bool, free_t: float, occ_t: float, alpha: int = 255) -> int:
    """map_io.cpp's rule for one pixel, written out on its own (float32 like map_server)."""
    if mode == "raw":
        return grey if grey <= 100 else -1
    if alpha < 255:
        return -1
    p = np.float32(grey) / np.float32(255.0)
    if not negate:
        p = np.float32(1.0) - p
    if p >= np.float32(occ_t):
        return 100
    if p <= np.float32(free_t):
        return 0
    if mode == "trinary":
        return -1
    v = (p - np.float32(free_t)) / (np.float32(occ_t) - np.float32(free_t)) * np.float32(100.0)
    return int(math.floor(float(v) + 0.5))


@pytest.mark.parametrize("mode", ["trinary", "scale", "raw"])
@pytest.mark.parametrize("negate", [0, 1, False, True])
def test_every_grey_value_is_read_as_map_server_reads_it(tmp_path, mode, negate):
    grey = np.arange(256, dtype=np.uint8).reshape(16, 16)
    path = write(tmp_path, grey, mode=mode, negate=negate)
    g = read_map_yaml(path)
    assert (g.width, g.height) == (16, 16)
    assert (g.origin_x, g.origin_y) == (-1.0, 2.0)
    assert g.resolution == float(np.float32(0.05))
    for r in range(16):
        for c in range(16):
            # the image's top row is the grid's last row
            assert g.data[15 - r, c] == expected(int(grey[r, c]), mode, bool(negate), 0.196, 0.65), (r, c)


def test_alpha_below_255_is_unknown_and_colour_is_taken_by_luma(tmp_path):
    rgba = np.zeros((2, 3, 4), dtype=np.uint8)
    rgba[..., :3] = 255
    rgba[..., 3] = 255
    rgba[0, 0, 3] = 254  # translucent white
    rgba[1, 2, :3] = (0, 0, 0)
    rgba[1, 1, :3] = (255, 0, 0)  # red: luma 54 -> p = 0.79 -> occupied
    g = read_map_yaml(write(tmp_path, rgba, image_mode="RGBA", suffix=".png"))
    assert g.data.tolist() == [[0, 100, 100], [-1, 0, 0]]


@pytest.mark.parametrize("change,field", [({"mode": "bayer"}, "mode"), ({"origin": [0, 0]}, "origin"),
                                          ({"negate": 2}, "negate"), ({"resolution": "fine"}, "resolution"),
                                          ({"image": "gone.pgm"}, "image")])
def test_bad_map_yaml_is_one_line_naming_the_key(tmp_path, change, field):
    path = write(tmp_path, np.zeros((4, 4), dtype=np.uint8), **change)
    with pytest.raises(MapError, match=field) as e:
        read_map_yaml(path)
    assert "\n" not in str(e.value)


def test_missing_threshold_is_refused_as_map_server_refuses_it(tmp_path):
    path = write(tmp_path, np.zeros((4, 4), dtype=np.uint8))
    doc = yaml.safe_load(path.read_text())
    del doc["free_thresh"]
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(MapError, match="free_thresh"):
        read_map_yaml(path)


def floor_grid(ox: float = 35.0, oy: float = 40.0) -> Grid:
    """A floor from x = 35 m: rooms, a wall with a door, some unknown -- where float32 resolution mattered."""
    d = np.zeros((120, 500), dtype=np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = 100
    d[:, 200] = 100
    d[30:90, 200] = 0  # a door
    d[80:90, 300:320] = -1
    for r in range(60):
        d[r, 400 + r] = 100  # a diagonal wall, open in the north
    return Grid(d, 0.05, ox, oy)


def test_write_then_read_is_the_same_grid(tmp_path):
    g = floor_grid()
    back = read_map_yaml(write_map_yaml(g, tmp_path / "floor.yaml"))
    assert np.array_equal(back.data, g.data)
    assert (back.resolution, back.origin_x, back.origin_y) == (g.resolution, g.origin_x, g.origin_y)


def mission(tmp: Path, nav, name: str = "m.yaml", map_ref: str = "floor.yaml") -> Path:
    ids = sorted(nav.ids, key=lambda n: (nav.location(n).x, nav.location(n).y))
    (tmp / name).write_text(yaml.safe_dump({
        "mission": "goal", "map": map_ref, "start": ids[0], "goal": ids[-1],
        "profile": {"prices": {"travel_time": {"cost": 1, "per": 1}, "collision": {"cost": 10, "per": 0.1},
                               "intrusiveness": {"cost": 11, "per": 1}}}}))
    return tmp / name


def test_map_yaml_from_file_and_as_a_map_message_give_one_roadmap_and_one_explanation(tmp_path):
    messages = pytest.importorskip("explainable_nav.ros.messages")
    from explainable_nav.navigation.builder import build
    from explainable_nav.navigation.domain import DomainConstants
    from explainable_nav.navigation.explanation import explain
    from explainable_nav.navigation.mission import load_mission

    path = write_map_yaml(floor_grid(), tmp_path / "floor.yaml")
    params = RoadmapParams(spacing=0.5, robot_radius=0.15)
    from_file = load_map(path, params)
    msg = messages.grid_msg(read_map_yaml(path))  # what map_server publishes: resolution as float32
    received = messages.grid_from_msg(msg)
    assert msg.info.resolution != 0.05 and received.resolution == msg.info.resolution
    over_ros = build_roadmap(received, params, name=from_file.name)
    assert from_file.ids == over_ros.ids
    assert [(c.a, c.b, c.length, c.density) for c in from_file.corridors] == \
        [(c.a, c.b, c.length, c.density) for c in over_ros.corridors]
    assert all(35.0 <= from_file.location(n).x <= 60.0 for n in from_file.ids)
    m = load_mission(mission(tmp_path, from_file))
    constants = DomainConstants.load(None)
    a, b = explain(build(from_file, m, constants)), explain(build(over_ros, m, constants))
    assert a.text and a.text == b.text


def test_roadmap_file_reads_keepout_and_speed_masks(tmp_path):
    occ = np.zeros((60, 60), dtype=np.int8)
    keep = np.zeros((60, 60), dtype=np.int8)
    keep[:, 30:] = 100  # keep-out: the east half
    speed = np.zeros((60, 60), dtype=np.int8)
    speed[30:, :] = 100  # slowest: the north half
    for name, g in (("floor", occ), ("keepout", keep), ("speed", speed)):
        write_map_yaml(Grid(g, 0.1), tmp_path / f"{name}.yaml")
    (tmp_path / "roadmap.yaml").write_text(yaml.safe_dump({"roadmap": {
        "map": "floor.yaml", "area_mask": "keepout.yaml", "density_mask": "speed.yaml", "spacing": 1.0,
        "robot_radius": 0.2}}))
    nav = load_map(tmp_path / "roadmap.yaml")
    assert nav.location("(1, 1)").area is Area.PUBLIC and nav.location("(4, 1)").area is Area.PRIVATE
    assert nav.corridor("(1, 1)", "(2, 1)").density is Density.CLEAR
    assert nav.corridor("(1, 4)", "(2, 4)").density is Density.DENSE
    assert "(0, 0)" not in nav.ids  # within the radius of the grid's edge
    # the file's own values win over the caller's
    assert "(1, 1)" in load_map(tmp_path / "roadmap.yaml", RoadmapParams(robot_radius=5.0)).ids


@pytest.mark.parametrize("change,field", [({"spacing": -1}, "spacing"), ({"robot_radius": "big"}, "robot_radius"),
                                          ({"colour": 1}, "colour"), ({"area_mask": "nope.yaml"}, "area_mask")])
def test_bad_roadmap_file_names_the_key(tmp_path, change, field):
    write_map_yaml(Grid(np.zeros((10, 10), dtype=np.int8), 0.1), tmp_path / "floor.yaml")
    (tmp_path / "roadmap.yaml").write_text(yaml.safe_dump({"roadmap": {"map": "floor.yaml", **change}}))
    with pytest.raises(MapError, match=field):
        load_map(tmp_path / "roadmap.yaml")


@pytest.mark.parametrize("command", ["explain", "render", "prefer", "explain-change", "check-preference"])
def test_every_command_taking_map_takes_a_map_server_yaml(tmp_path, command, capsys):
    from explainable_nav.cli import main

    floor = floor_grid(0.0, 0.0)
    write_map_yaml(floor, tmp_path / "floor.yaml")
    dense = np.zeros(floor.data.shape, dtype=np.int8)
    dense[:60, :] = 100  # the south half is crowded: a faster and a safer route, so there are alternatives
    write_map_yaml(Grid(dense, 0.05), tmp_path / "crowd.yaml")
    path = tmp_path / "roadmap.yaml"
    path.write_text(yaml.safe_dump({"roadmap": {"map": "floor.yaml", "density_mask": "crowd.yaml"}}))
    nav = load_map(path, RoadmapParams(spacing=2.0, robot_radius=0.1))
    m = mission(tmp_path, nav)
    args = {"explain": [], "render": ["--out", str(tmp_path / "p.png")], "prefer": ["--choose", "1"],
            "explain-change": ["--new-map", str(path)], "check-preference": ["--profile", str(m)]}[command]
    code = main([command, "--map", str(path), "--mission", str(m), "--spacing", "2", "--robot-radius", "0.1", *args])
    out = capsys.readouterr()
    # prefer exits 1 when no weights make the chosen plan optimal: an answer, not an error
    assert code == 0 or (command == "prefer" and code == 1), out.err
    assert out.out.strip() and not out.err


def test_cli_radius_is_checked_naming_the_flag(tmp_path, capsys):
    from explainable_nav.cli import main

    path = write_map_yaml(floor_grid(0.0, 0.0), tmp_path / "floor.yaml")
    m = mission(tmp_path, load_map(path, RoadmapParams(spacing=2.0)))
    assert main(["explain", "--map", str(path), "--mission", str(m), "--robot-radius", "-1"]) == 2
    err = capsys.readouterr().err
    assert "--robot-radius" in err and len(err.strip().splitlines()) == 1
