"""The ranges of the nodes' numeric parameters, in their descriptors, so that rclpy refuses a value
out of range (NaN and infinities included) when it is set, with the range in the reason, and
``ros2 param describe`` shows it. One table for both nodes; :func:`~explainable_nav.ros.common.declare`
attaches the range of every name listed here.

>>> d = descriptor("cost.collision", "Dollars per expected collision")
>>> (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value)
(0.0, 1000000000000.0)
"""

from __future__ import annotations

from typing import Any, Callable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter

from explainable_nav.ros.param_table import COMPUTED, PARAMETERS, out_of_range, ranges


#: name -> (lowest, highest), from the one table (:mod:`~explainable_nav.ros.param_table`). Floats
#: are inclusive ranges; rclpy refuses NaN against any range. Where the CLI reads the same kind
#: of number, the bounds are its row of ``core.limits.RANGES``, so a node and the CLI refuse the
#: same values (a mission the CLI explains is a profile_file the planner starts with). The others
#: are the sensible ones for a mobile robot, far from where the numbers break: a price of 1e308
#: overflows the scalarised cost, a tolerance of inf snaps a pose to any location.
FLOAT_RANGES: dict[str, tuple[float, float]] = {n: (float(lo), float(hi)) for n, (lo, hi) in ranges("double").items()}
INTEGER_RANGES: dict[str, tuple[int, int]] = {n: (int(lo), int(hi)) for n, (lo, hi) in ranges("int").items()}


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
    """Why ``value`` is outside the range of parameter ``name`` of either node, or None (also for
    unranged names), in the table's one wording (:func:`~explainable_nav.ros.param_table.out_of_range`)."""
    for rows in PARAMETERS.values():
        if name in rows:
            reason = out_of_range(rows[name], value)
            if reason:
                return reason
    return None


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


def declare_read_only_strings(node: Any, name: str, description: str, default: list[str] | None = None) -> list[str]:
    """Declare a read-only string-array parameter. A non-empty ``default`` is its value, so
    GetParameters can return it (an unset parameter makes rclpy answer a dump of every name with
    nothing). rclpy types an empty list default as a byte array, so without one the type is
    declared and a value not given at start-up stays unset (an empty list here)."""
    if default:
        # A params file's `[]` is an override with no value (rcl cannot type an empty list): it
        # would leave the parameter unset. It means "nothing besides the default", so it is ignored.
        override = getattr(node, "_parameter_overrides", {}).get(name)
        empty = override is not None and override.type_ == Parameter.Type.NOT_SET
        return list(node.declare_parameter(name, list(default), descriptor(name, description, True),
                                           ignore_override=empty).value or [])
    node.declare_parameter(name, Parameter.Type.STRING_ARRAY, descriptor(name, description, True))
    try:
        return list(node.get_parameter(name).value)
    except ParameterUninitializedException:
        return []


def declare_row(node: Any, kind: str, name: str, default: Any = COMPUTED) -> Any:
    """Declare parameter ``name`` of ``kind`` ("planner" or "explainer") as the table says:
    type, description, read-only and range; ``default`` only for a :data:`COMPUTED` one.
    Returns its (possibly overridden) value; a start-up value out of range is one line."""
    from explainable_nav.ros.common import declare

    row = PARAMETERS[kind][name]
    if node.has_parameter(name):  # declared by a base class (ManagedNode: autostart) before the node's loop
        return node.get_parameter(name).value
    value = row.default if default is COMPUTED else default
    if value is COMPUTED:
        raise TypeError(f"{name}: its default is computed at start-up; pass it")
    if row.type == "string[]" and not value:
        if row.read_only:
            return declare_read_only_strings(node, name, row.description)
        # rclpy types an empty list default as a byte array: declare the type, then the empty default
        node.declare_parameter(name, Parameter.Type.STRING_ARRAY, descriptor(name, row.description))
        try:
            return list(node.get_parameter(name).value)
        except ParameterUninitializedException:  # not set by an override or a params file
            node.set_parameters([Parameter(name, Parameter.Type.STRING_ARRAY, [])])
            return []
    if row.type == "string[]" and row.read_only:
        return declare_read_only_strings(node, name, row.description, default=list(value))
    return declare(node, name, value, row.description, row.read_only)
