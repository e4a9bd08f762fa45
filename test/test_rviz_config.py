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
    displays = [d for d in manager["Displays"] if "Topic" in d]
    shown = {(d["Class"], d["Topic"]["Value"]) for d in displays}
    want = {("rviz_default_plugins/Map", absolute(names.MAP)), ("rviz_default_plugins/Path", absolute(names.PATH)),
            ("rviz_default_plugins/MarkerArray", absolute(names.MARKERS)),
            ("rviz_default_plugins/Map", absolute(names.AREA_MASK)),
            ("rviz_default_plugins/Map", absolute(names.DENSITY_MASK))}
    assert shown == want
    # the masks are drawn translucently over the map, not in its place
    masks = [d for d in displays if d["Topic"]["Value"] in (absolute(names.AREA_MASK), absolute(names.DENSITY_MASK))]
    assert all(0 < d["Alpha"] < 1 and d["Draw Behind"] is False for d in masks)
    # all are latched by their publishers: a transient-local reader gets them when it joins
    assert all(d["Topic"]["Durability Policy"] == "Transient Local" and d["Topic"]["Reliability Policy"] == "Reliable"
               for d in displays)
    tools = {t["Class"]: t.get("Topic", {}).get("Value") for t in manager["Tools"]}
    assert tools["rviz_default_plugins/SetGoal"] == absolute(names.GOAL)
    assert tools["rviz_default_plugins/SetInitialPose"] == absolute(names.INITIALPOSE)
