"""A plan message's route as Nav2 drives it: a dense ``nav_msgs/Path`` and its ``LegSpeeds``.

The planner's action result and the explainer's ``explainable_nav/path`` both come from
:func:`route_msgs`, so what RViz shows is what a controller is handed.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from std_msgs.msg import Header

from explainable_nav.navigation.drive import DEFAULT_RESOLUTION, Move, dense_route, joined_moves, yaw_quaternion
from explainable_nav_msgs.msg import LegSpeeds, PolicyStep


def positions_of(nav: Any) -> dict[str, tuple[float, float]]:
    """Every location's (x, y) of a :class:`~explainable_nav.navigation.map.NavMap`."""
    return {loc.id: (loc.x, loc.y) for loc in nav.locations}


def moves(plan: Any, positions: Mapping[str, Sequence[float]]) -> list[Move]:
    """The plan's moves in the order they are driven (a move to or from an unknown position is left out)."""
    return [(positions[s.location], positions[s.target], float(s.speed), s.location, s.target)
            for s in plan.policy
            if s.action_type == PolicyStep.ACTION_MOVE_TO and s.location in positions and s.target in positions]


def route_msgs(plan: Any, positions: Mapping[str, Sequence[float]], header: Header, plan_id: int = 0,
               resolution: float = DEFAULT_RESOLUTION, start: Sequence[float] | None = None,
               goal: Sequence[float] | None = None) -> tuple[Path, LegSpeeds]:
    """The plan's route, a pose every ``resolution`` m facing along it, and each leg's speed; from the
    ``start`` pose and to the ``goal`` pose when given (the joins the planner checked)."""
    route = dense_route(joined_moves(moves(plan, positions), start, goal), resolution)
    path = Path(header=header)
    for x, y, yaw in route.poses:
        p = PoseStamped(header=header)
        p.pose.position.x, p.pose.position.y = x, y
        q = p.pose.orientation
        q.x, q.y, q.z, q.w = yaw_quaternion(yaw)
        path.poses.append(p)
    speeds = LegSpeeds(header=header, plan_id=int(plan_id),
                       start_index=[leg.start_index for leg in route.legs],
                       end_index=[leg.end_index for leg in route.legs],
                       speed=[leg.speed for leg in route.legs],
                       from_location=[leg.source for leg in route.legs],
                       to_location=[leg.target for leg in route.legs])
    return path, speeds
