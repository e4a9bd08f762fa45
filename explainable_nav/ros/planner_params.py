"""The planner's parameters, from the one table (:mod:`~explainable_nav.ros.param_table`): declared
with the defaults that depend on the installation filled in, read into the planner's settings
and roadmap parameters, and a set of changes checked as a whole against the map (prices that fit
it, a start and patrol on it) before rclpy applies them. Whether a change re-plans is the table's
``replans`` column.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

from explainable_nav.navigation.map import NavMap
from explainable_nav.navigation.mission import load_profile
from explainable_nav.navigation.profiles import QA_NAMES
from explainable_nav.navigation.roadmap import RoadmapParams
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.ros.param_table import COMPUTED, PARAMETERS
from explainable_nav.ros.params import declare_row
from explainable_nav.ros.planning import (ROADMAP_PARAMETERS, Settings, Snapper, check_patrol, check_prices_fit,
                                          check_settings, default_prices, default_profile, roadmap_params,
                                          start_param)
from explainable_nav.ros.profile_access import packaged_profile_dirs

SETTINGS_PARAMETERS = tuple(f"cost.{q}" for q in QA_NAMES) + ("alternatives.order", "alternatives.time_limit")


def declare_planner(node: Any) -> list[str]:
    """Declare every planner parameter from the table; only the defaults that depend on the
    installation are computed here: the profile's prices and order, the profile folders (returned)."""
    profile: Any = None
    profile_dirs: list[str] = []
    for name, row in PARAMETERS["planner"].items():
        if row.default is not COMPUTED:
            declare_row(node, "planner", name)
            continue
        if profile is None:  # profile_file comes before these rows
            profile_file = node.get_parameter("profile_file").value
            profile = (load_profile(profile_file) if profile_file else default_profile()) or False
        if name.startswith("cost."):
            default = float(default_prices(profile or None).get(name.split(".", 1)[1], 0.0))
        elif name == "alternatives.order":
            default = ",".join(profile.order) if profile else ""
        else:  # profile_dirs: the packaged folder's path, so that a parameter dump has a value
            profile_dirs = declare_row(node, "planner", name, [str(d) for d in packaged_profile_dirs()])
            continue
        declare_row(node, "planner", name, default)
    return profile_dirs


def settings_of(param: Callable[[str], Any], changes: Mapping[str, Any] | None = None) -> Settings:
    """The planner's settings from its parameters, with ``changes`` over them."""
    v = {n: param(n) for n in SETTINGS_PARAMETERS} | dict(changes or {})
    return check_settings({q: v[f"cost.{q}"] for q in QA_NAMES}, v["alternatives.order"],
                          v["alternatives.time_limit"])


def roadmap_of(param: Callable[[str], Any], changes: Mapping[str, Any] | None = None) -> RoadmapParams:
    """The roadmap parameters, with ``changes`` over them."""
    return roadmap_params({n: param(n) for n in ROADMAP_PARAMETERS} | dict(changes or {}))


def replans(changes: Mapping[str, Any]) -> bool:
    """Setting these re-plans the current mission (the table's ``replans`` column)."""
    return any(PARAMETERS["planner"][n].replans for n in changes if n in PARAMETERS["planner"])


def check_changes(changes: Mapping[str, Any], param: Callable[[str], Any], nav: NavMap | None,
                  snapper: Snapper | None, constants: DomainConstants | None) -> None:
    """Raise the one error (naming the parameter and the fix) that refuses these changes together:
    each value's type and range rclpy checked against the table's descriptors already."""
    settings = settings_of(param, changes)
    if nav is not None and constants is not None:  # the whole set of prices on this map, not each alone
        check_prices_fit(settings, nav, constants)
    if any(n.startswith("roadmap.") for n in changes):
        roadmap_of(param, changes)
    if "patrol" in changes:
        check_patrol(changes["patrol"], nav)
    if "start" in changes:
        start = start_param(changes["start"])
        if isinstance(start, str) and nav is not None:
            nav.require(start, "start")
        elif isinstance(start, tuple) and snapper is not None:
            snapper.snap(*start, float(changes.get("snap_tolerance", param("snap_tolerance"))), "start")
