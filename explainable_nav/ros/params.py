"""The ranges of the nodes' numeric parameters, in their descriptors, so that rclpy refuses a value
out of range (NaN and infinities included) when it is set, with the range in the reason, and
``ros2 param describe`` shows it. One table for both nodes; :func:`~explainable_nav.ros.common.declare`
attaches the range of every name listed here.

>>> d = descriptor("cost.collision", "Dollars per expected collision")
>>> (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value)
(0.0, 1000000000000.0)
"""

from __future__ import annotations

import math
from typing import Any, Callable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.parameter import Parameter

from explainable_nav.core.limits import RANGES

def _bounds(kind: str) -> tuple[float, float]:
    """The inclusive bounds of a row of the shared table ``core.limits.RANGES``."""
    r = RANGES[kind]
    return float(r.low), float(r.high)


#: name -> (lowest, highest). Floats are inclusive ranges; rclpy refuses NaN against any range.
#: Where the CLI reads the same kind of number, the bounds are its row of ``core.limits.RANGES``,
#: so a node and the CLI refuse the same values (a mission the CLI explains is a profile_file the
#: planner starts with). The others are the sensible ones for a mobile robot, far from where the
#: numbers break: a price of 1e308 overflows the scalarised cost, a tolerance of inf snaps a pose
#: to any location.
FLOAT_RANGES: dict[str, tuple[float, float]] = {
    # explainer
    "service_timeout": _bounds("service_timeout"),  # seconds
    "markers.line_width": _bounds("marker_size"),  # metres
    "markers.location_size": _bounds("marker_size"),  # metres
    # planner
    "snap_tolerance": _bounds("snap_tolerance"),  # metres
    "off_route_tolerance": (0.0, 1000.0),  # metres; 0 = never re-plan on the pose
    "cost.travel_time": _bounds("price"),  # dollars per second
    "cost.collision": _bounds("price"),  # dollars per expected collision
    "cost.intrusiveness": _bounds("price"),  # dollars per penalty point
    "alternatives.time_limit": (0.001, 86400.0),  # seconds per alternative MILP
    "roadmap.spacing": _bounds("spacing"),  # metres
    "path_resolution": (0.001, 10.0),  # metres between the poses of a path handed to a controller
}
INTEGER_RANGES: dict[str, tuple[int, int]] = {
    # free cells are 0 <= value < threshold: 1 frees only 0, 101 frees every known cell; the
    # roadmap build (RoadmapParams) refuses anything else, so the descriptor must too
    "roadmap.occupied_threshold": (1, 101),
    "roadmap.memory_budget_mb": (1, 1024 * 1024),  # MiB: ~65 lattice locations up to 1 TiB
    "profile_max_bytes": (1, 64 * 1024 * 1024),
}


def range_text(name: str) -> str:
    """The range of ``name`` as a user reads it, or "" when it has none."""
    if name in FLOAT_RANGES:
        lo, hi = FLOAT_RANGES[name]
        return f"{lo:g} .. {hi:g}"
    if name in INTEGER_RANGES:
        lo, hi = INTEGER_RANGES[name]
        return f"{lo} .. {hi}"
    return ""


def range_error(name: str, value: Any) -> str | None:
    """Why ``value`` is outside the range of parameter ``name``, or None (also for unranged names)."""
    bounds = FLOAT_RANGES.get(name) or INTEGER_RANGES.get(name)
    if bounds is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return None  # no range, or a wrong type: rclpy refuses the type itself
    lo, hi = bounds
    if math.isfinite(value) and (lo <= value <= hi or math.isclose(value, lo) or math.isclose(value, hi)):
        return None
    return f"{name}: {value!r} must be a finite number >= {lo:g} and <= {hi:g}"


def report_out_of_range(report: Callable[[str], Any]) -> Callable[[list], list]:
    """A pre-set parameters callback that reports each out-of-range value (the node's ERROR status)
    before rclpy refuses it against the descriptor; it changes nothing."""
    def check(parameters: list) -> list:
        for p in parameters:
            reason = range_error(p.name, p.value)
            if reason:
                report(reason)
        return parameters
    return check


def descriptor(name: str, description: str, read_only: bool = False, constraints: str = "") -> ParameterDescriptor:
    """A parameter descriptor with the parameter's range from the tables above, if it has one."""
    d = ParameterDescriptor(description=description, read_only=read_only,
                            additional_constraints=range_text(name) or constraints)
    if name in FLOAT_RANGES:
        lo, hi = FLOAT_RANGES[name]
        d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    elif name in INTEGER_RANGES:
        lo, hi = INTEGER_RANGES[name]
        d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    return d


def declare_read_only_strings(node: Any, name: str, description: str) -> list[str]:
    """Declare a read-only string-array parameter whose default is empty. rclpy types an empty list
    default as a byte array, so the type is declared and a value not given at start-up stays unset
    (an empty list here)."""
    from rclpy.exceptions import ParameterUninitializedException

    node.declare_parameter(name, Parameter.Type.STRING_ARRAY, descriptor(name, description, True))
    try:
        return list(node.get_parameter(name).value)
    except ParameterUninitializedException:
        return []
