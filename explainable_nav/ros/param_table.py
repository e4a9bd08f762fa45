"""Every parameter of both nodes in one table, without ROS: name, type, default, range,
description, read-only, and whether setting it re-plans. The nodes declare from it
(:func:`~explainable_nav.ros.params.declare_from_table`), the descriptors carry its ranges, and
a test checks ``config/planner.yaml`` and ``config/explainer.yaml`` against it, so a default is
written in one place and a yaml that drifts is caught.

A default that depends on the installation (the embedded profile's prices, the package's
profile folder) is :data:`COMPUTED`: the node fills it in at start-up, and the yaml may hold
any value of the right type.

>>> row = PARAMETERS["planner"]["cost.collision"]
>>> (row.type, row.read_only, row.replans, row.range)
('double', False, True, (0.0, 1000000000000.0))
>>> check_value("planner", "snap_tolerance", 0.0)
'snap_tolerance: 0.0 must be a finite number >= 0.001 and <= 1000'
>>> check_value("explainer", "style", 3)
'style: 3 is a int; give a string'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from explainable_nav.core.limits import RANGES
from explainable_nav.navigation.drive import DEFAULT_RESOLUTION
from explainable_nav.navigation.roadmap import DEFAULT_AREA_VALUES, DEFAULT_DENSITY_VALUES, DEFAULT_MEMORY_BUDGET
from explainable_nav.ros import names
from explainable_nav.ros.profile_access import MAX_PROFILE_BYTES

#: A default the node computes at start-up (from the installed config).
COMPUTED = object()

TYPES = {"string": str, "bool": bool, "int": int, "double": float, "string[]": list, "int[]": list}


def _bounds(kind: str) -> tuple[float, float]:
    r = RANGES[kind]
    return float(r.low), float(r.high)


@dataclass(frozen=True)
class Param:
    """One row of the table; ``range`` is inclusive (lowest, highest), for numbers only."""

    name: str
    type: str
    default: Any
    description: str
    read_only: bool = False
    replans: bool = False
    range: tuple[float, float] | None = None


def _rows(*rows: Param) -> dict[str, Param]:
    return {r.name: r for r in rows}


PARAMETERS: dict[str, dict[str, Param]] = {
    "planner": _rows(
        Param('map_file', 'string', '',
              "Map file (our YAML, the original's JSON, a map_server map YAML, our roadmap file with its masks or a "
              "Nav2 route graph: grids built with roadmap.*); empty: build a roadmap from map_topic + the two mask "
              'topics',
              read_only=True),
        Param('map_topic', 'string', names.MAP,
              'nav_msgs/OccupancyGrid of the floor (map_server QoS)',
              read_only=True),
        Param('area_mask_topic', 'string', names.AREA_MASK,
              'Nav2-style mask OccupancyGrid of area kinds (values: roadmap.area_values)',
              read_only=True),
        Param('density_mask_topic', 'string', names.DENSITY_MASK,
              'Nav2-style mask OccupancyGrid of obstacle density (values: roadmap.density_values)',
              read_only=True),
        Param('goal_topic', 'string', names.GOAL,
              'geometry_msgs/PoseStamped goals (RViz 2D Goal Pose)',
              read_only=True),
        Param('initialpose_topic', 'string', names.INITIALPOSE,
              'geometry_msgs/PoseWithCovarianceStamped start (RViz 2D Pose Estimate)',
              read_only=True),
        Param('pose_topic', 'string', names.POSE,
              "The robot's pose from its localisation, followed so that each new goal starts where the robot is "
              "(AMCL's amcl_pose; or an odometry topic with pose_type Odometry); empty: follow none",
              read_only=True),
        Param('pose_type', 'string', 'PoseWithCovarianceStamped',
              'Message type on pose_topic: PoseWithCovarianceStamped | Odometry',
              read_only=True),
        Param('off_route_tolerance', 'double', 0.25,
              'Metres: a followed pose this close to a location the announced goal route does not pass (and this '
              'far from its corridors) re-plans the goal from there: the robot was pushed off its route; at most '
              'snap_tolerance counts; 0: never',
              range=(0.0, 1000.0)),
        Param('frame_id', 'string', 'map', 'Frame every pose must be in', read_only=True),
        Param('start', 'string', '',
              "Start: a location id or 'x,y' in the map frame; empty: the robot's pose (pose_topic) or initialpose, "
              'whichever came last (setting it overrides them until the next pose)',
              replans=True),
        Param('patrol', 'string[]', [],
              'Patrol: location ids visited in order forever, planned under the long-run average cost and explained '
              'per round (starts at the first; goals are refused meanwhile); empty: goal missions',
              replans=True),
        Param('mask_wait', 'double', 0.0,
              'Seconds the first roadmap waits, after the map, for a mask not yet received (the status names it), '
              'so that it is built once with every mask and no goal is planned without one; 0: build on the map '
              'alone and again as each mask comes',
              range=(0.0, 3600.0)),
        Param('snap_tolerance', 'double', 1.5,
              'Metres: farthest a pose may be from its nearest location',
              replans=True, range=_bounds("snap_tolerance")),
        Param('roadmap.spacing', 'double', 1.0,
              'Metres between roadmap locations on the free-space lattice',
              replans=True, range=_bounds("spacing")),
        Param('roadmap.occupied_threshold', 'int', 65,
              'Map cells >= this (1..101) are obstacles; -1 is unknown',
              replans=True, range=(1, 101)),
        Param('roadmap.diagonal', 'bool', True, 'Also join diagonal lattice neighbours', replans=True),
        Param('roadmap.knight', 'bool', True,
              "Also join lattice points a knight's move (1, 2) apart: 16 directions, routes in the open within "
              '2.7 % of the straight line (8 directions: 8.2 %)', replans=True),
        Param('roadmap.refine', 'int', 4,
              'Near obstacles the lattice is this many times finer (4: 0.25 m at a 1 m spacing), so passages '
              'narrower than the spacing are kept and routes stay within 5 % of the shortest; 1: one lattice',
              replans=True, range=(1, 16)),
        Param('roadmap.robot_radius', 'double', 0.0,
              "Metres: a corridor exists only where the robot's disc swept along it stays on free cells (unknown "
              'is not free)', replans=True, range=(0.0, 100.0)),
        Param('roadmap.inflation', 'double', 0.0,
              "Metres of margin kept beyond robot_radius (Nav2's inflation layer, as a hard clearance)",
              replans=True, range=(0.0, 100.0)),
        Param('roadmap.memory_budget_mb', 'int', DEFAULT_MEMORY_BUDGET // 2 ** 20,
              'MiB a roadmap and its MDP may take; a finer lattice is refused before it is built',
              replans=True, range=(1, 1024 * 1024)),
        Param('roadmap.area_kinds', 'string[]', list(DEFAULT_AREA_VALUES),
              'Area kinds, in the order of area_values',
              replans=True),
        Param('roadmap.area_values', 'int[]', list(DEFAULT_AREA_VALUES.values()),
              'Area mask value (0..100) of each area kind; a cell takes the nearest; -1: the first kind',
              replans=True),
        Param('roadmap.density_kinds', 'string[]', list(DEFAULT_DENSITY_VALUES),
              'Densities, in the order of density_values',
              replans=True),
        Param('roadmap.density_values', 'int[]', list(DEFAULT_DENSITY_VALUES.values()),
              'Density mask value (0..100) of each density; a cell takes the nearest; -1: the first',
              replans=True),
        Param('regions_file', 'string', '',
              'Regions file (named polygons or a label mask, docs/regions.md): routes on a lattice told by the regions '
              'they pass; empty: none',
              read_only=True),
        Param('domain_file', 'string', '',
              'Domain constants YAML (speeds, collision probabilities, penalties); empty: the embedded '
              'config/domain.yaml',
              read_only=True),
        Param('profile_file', 'string', '',
              'Cost profile file (our YAML, a mission, preference-info JSON or simpleCostStructure.json); sets the '
              'cost.* defaults and the exploration order',
              read_only=True),
        Param('cost.travel_time', 'double', COMPUTED,
              'Dollars per unit of travel_time (second / expected collision / penalty point); setting it re-plans',
              replans=True, range=_bounds("price")),
        Param('cost.collision', 'double', COMPUTED,
              'Dollars per unit of collision (second / expected collision / penalty point); setting it re-plans',
              replans=True, range=_bounds("price")),
        Param('cost.intrusiveness', 'double', COMPUTED,
              'Dollars per unit of intrusiveness (second / expected collision / penalty point); setting it re-plans',
              replans=True, range=_bounds("price")),
        Param('alternatives.order', 'string', COMPUTED,
              "QA exploration order for alternatives, comma separated; empty: the profile's order",
              replans=True),
        Param('alternatives.time_limit', 'double', 30.0,
              "Seconds per alternative's constrained solve",
              replans=True, range=(0.001, 86400.0)),
        Param('profile_dirs', 'string[]', COMPUTED,
              "Directories from which a CheckPreference request may name a profile_file (the package's "
              'config/profiles always; its path is the default, so a parameter dump has a value)',
              read_only=True),
        Param('prefer_apply', 'bool', True,
              'Whether a Prefer request with apply: true may set cost.* (anyone on the DDS domain may call it; '
              'false: Prefer only says what would change)',
              read_only=True),
        Param('profile_max_bytes', 'int', MAX_PROFILE_BYTES,
              'Largest profile file a CheckPreference request may name, in bytes',
              read_only=True, range=(1, 64 * 1024 * 1024)),
        Param('path_resolution', 'double', DEFAULT_RESOLUTION,
              "Metres between the poses of the action result's path (Nav2's planners: 0.05)",
              range=(0.001, 10.0)),
        Param('autostart', 'bool', True,
              "Configure and activate at start-up; false: wait for a lifecycle manager's change_state "
              "(configure, activate)", read_only=True),
        Param('record', 'bool', False, 'Record inputs and outputs to MCAP', read_only=True),
        Param('record_dir', 'string', 'explainable_nav_logs',
              'Directory of the MCAP files (one per run)',
              read_only=True),
    ),
    "explainer": _rows(
        Param('style', 'string', 'paper', 'Wording of the explanations: paper | xplanning'),
        Param('planner', 'string', names.PLANNER_NODE,
              'Name of the planner node whose ~/why_not and ~/check_preference services solve the queries; '
              "relative: the planner in this node's namespace",
              read_only=True),
        Param('service_timeout', 'double', 60.0,
              "Seconds to wait for the planner's answer to a query",
              range=_bounds("service_timeout")),
        Param('markers.line_width', 'double', 0.15,
              'Width in metres of a full-speed leg in the plan markers',
              range=_bounds("marker_size")),
        Param('markers.location_size', 'double', 0.3,
              "Size in metres of a location's area-kind shape",
              range=_bounds("marker_size")),
        Param('path_resolution', 'double', DEFAULT_RESOLUTION,
              "Metres between the poses of explainable_nav/path (Nav2's planners: 0.05)",
              range=(0.001, 10.0)),
        Param('autostart', 'bool', True,
              "Configure and activate at start-up; false: wait for a lifecycle manager's change_state "
              "(configure, activate)", read_only=True),
        Param('record', 'bool', False, 'Record inputs and outputs to MCAP', read_only=True),
        Param('record_dir', 'string', 'explainable_nav_logs',
              'Directory of the MCAP files (one per run)',
              read_only=True),
    ),
}


def ranges(type_: str) -> dict[str, tuple[float, float]]:
    """name -> (lowest, highest) of every ranged parameter of ``type_`` ("double" or "int"), both nodes."""
    return {r.name: r.range for rows in PARAMETERS.values() for r in rows.values()
            if r.type == type_ and r.range is not None}


def check_value(node: str, name: str, value: Any) -> str | None:
    """Why ``value`` cannot be parameter ``name`` of ``node`` (unknown, wrong type, out of
    range), or None. One message per bad value, the same words as the nodes' refusals."""
    row = PARAMETERS[node].get(name)
    if row is None:
        return f"{name}: not a parameter of the {node}; known: {', '.join(sorted(PARAMETERS[node]))}"
    want = TYPES[row.type]
    ok = isinstance(value, want) and not (want in (int, float) and isinstance(value, bool))
    if row.type == "double" and isinstance(value, int) and not isinstance(value, bool):
        ok = True  # a yaml 1 for 1.0: rcl types it int; the planner's files write 1.0
    if ok and row.type.endswith("[]"):
        item = str if row.type == "string[]" else int
        ok = all(isinstance(v, item) and not isinstance(v, bool) for v in value)
    if not ok:
        return f"{name}: {value!r} is a {type(value).__name__}; give a {row.type}"
    return out_of_range(row, value)


def out_of_range(row: Param, value: Any) -> str | None:
    """Why the number ``value`` is outside ``row``'s range, or None (also for a row without one,
    or a value that is no number: its type is refused elsewhere). The one wording of a range
    refusal, for a yaml file, a start-up value and a value set at run time alike."""
    if row.range is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    lo, hi = row.range
    # a bound written in decimal may come back from a yaml or a CLI a rounding away from itself
    if math.isfinite(value) and (lo <= value <= hi or math.isclose(value, lo) or math.isclose(value, hi)):
        return None
    return f"{row.name}: {value!r} must be a finite number >= {lo:g} and <= {hi:g}"
