"""The picture of a change of plan (issue 11): the old route greyed, changed corridors highlighted,
locations the new map lost crossed; counted by the artists' ``gid`` tags, not pixels."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pytest

from explainable_nav.cli import main
from explainable_nav.navigation.pictures import DrawnPlan, Leg, render
from explainable_nav.navigation.formats import dump_yaml_map
from explainable_nav.navigation.map import Density
from test_nav_change import FAST, floor
from test_nav_change_cli import MISSION


def _gids(ax, prefix: str) -> list:
    return [a for a in ax.get_children() if (a.get_gid() or "").startswith(prefix)]


def test_old_route_greyed_and_the_changed_corridor_highlighted():
    old = DrawnPlan("old plan", (Leg("h2", "h3", FAST), Leg("h3", "h4", FAST)))
    new = DrawnPlan("new plan", (Leg("h2", "h3", FAST), Leg("h3", "h4", 0.35)), "slower on h3-h4")
    fig = render(floor({"h3-h4": Density.DENSE}), [new], greyed=[old], highlight=[("h3", "h4")], start="h2",
                 goal="h4")
    ax, = fig.axes
    assert len(_gids(ax, "old-route")) == 2 and len(_gids(ax, "changed-corridor")) == 1
    assert len(_gids(ax, "leg-full")) == 1 and len(_gids(ax, "leg-slow")) == 1
    assert not _gids(ax, "gone-location")
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "old route (before the change)" in labels and "changed on the old route" in labels
    plt.close(fig)


def test_a_lost_location_is_crossed_and_the_old_route_still_drawn():
    old_map, new_map = floor(), floor(drop_loc="h3")
    old = DrawnPlan("old plan", (Leg("h2", "h3", FAST), Leg("h3", "h4", FAST)))
    new = DrawnPlan("new plan", (Leg("h2", "s1", FAST), Leg("s1", "s2", FAST), Leg("s2", "h4", FAST)))
    fig = render(new_map, [new], greyed=[old], highlight=[("h2", "h3"), ("h3", "h4")], gone=old_map,
                 start="h2", goal="h4")
    ax, = fig.axes
    assert len(_gids(ax, "gone-location")) == 1 and len(_gids(ax, "changed-corridor")) == 2
    plt.close(fig)
    with pytest.raises(ValueError, match="unknown location 'h3'"):
        render(new_map, [new], greyed=[old], start="h2", goal="h4")  # without the old map h3 has no place


def test_render_cli_draws_a_change_of_plan(tmp_path, capsys):
    (tmp_path / "old.yaml").write_text(dump_yaml_map(floor()))
    (tmp_path / "new.yaml").write_text(dump_yaml_map(floor({"h3-h4": Density.DENSE})))
    (tmp_path / "m.yaml").write_text(MISSION.format(collision=100))
    out = tmp_path / "change.png"
    assert main(["render", "--mission", str(tmp_path / "m.yaml"), "--new-map", str(tmp_path / "new.yaml"),
                 "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    capsys.readouterr()
    assert main(["render", "--mission", str(tmp_path / "m.yaml"), "--new-map", str(tmp_path / "new.yaml"),
                 "--overlay", "--out", str(out)]) == 2
    assert "do not apply to a change of plan" in capsys.readouterr().err
