"""rviz/explainable_nav.rviz shows what the nodes publish, with QoS that matches them."""

from __future__ import annotations

from pathlib import Path

import yaml

from explainable_nav.ros import names
from explainable_nav.ros.names import absolute

RVIZ = Path(__file__).resolve().parents[1] / "rviz" / "explainable_nav.rviz"


def test_the_rviz_view_shows_the_map_path_and_markers_and_sends_goals():
    config = yaml.safe_load(RVIZ.read_text())
    manager = config["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == "map"
    shown = {d["Class"]: d["Topic"] for d in manager["Displays"] if "Topic" in d}
    want = {"rviz_default_plugins/Map": absolute(names.MAP), "rviz_default_plugins/Path": absolute(names.PATH),
            "rviz_default_plugins/MarkerArray": absolute(names.MARKERS)}
    assert {k: v["Value"] for k, v in shown.items()} == want
    # all three are latched by their publishers: a transient-local reader gets them when it joins
    assert all(v["Durability Policy"] == "Transient Local" and v["Reliability Policy"] == "Reliable"
               for v in shown.values())
    tools = {t["Class"]: t.get("Topic", {}).get("Value") for t in manager["Tools"]}
    assert tools["rviz_default_plugins/SetGoal"] == absolute(names.GOAL)
    assert tools["rviz_default_plugins/SetInitialPose"] == absolute(names.INITIALPOSE)
