"""Core results <-> ROS messages (no node, no I/O): what the nodes put on or take off the wire.

- core :class:`Contrast` / :class:`Plan` -> ``explainable_nav_msgs`` ``Explanation`` / ``Plan``
  (every figure :func:`~explainable_nav.core.figures.contrast_figures`', computed once);
- ``nav_msgs/OccupancyGrid`` <-> :class:`~explainable_nav.navigation.roadmap.Grid`;
- poses -> map-frame coordinates, with the errors a user can act on.

The words of a message are :mod:`explainable_nav.ros.words`; the problem context's message is
:mod:`explainable_nav.ros.context`.
"""

from __future__ import annotations

import array
import math
from typing import Any, Callable, Mapping

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseStamped
from nav_msgs.msg import OccupancyGrid
from std_msgs.msg import Header

from explainable_nav.core.figures import ContrastFigures, PlanFigures, contrast_figures
from explainable_nav.core.limits import clip
from explainable_nav.core.model import MDP, QA, ModelError, QAKind
from explainable_nav.core.policy import Policy
from explainable_nav.core.results import Contrast, Plan, SkipReason
from explainable_nav.errors import FrameError
from explainable_nav.navigation.roadmap import Grid
from explainable_nav_msgs import msg as xmsg

Position = Callable[[str], "tuple[float, float] | None"]
#: A plan's values as an explanation states them: ``(qa, events)`` (a patrol: per round).
Values = Callable[[Plan], "tuple[Mapping[str, float], Mapping[str, Mapping[str, float]]]"]

# ---------------------------------------------------------------------------- plans


def qa_value_msg(qa: QA, value: float, events: Mapping[str, float] | None = None) -> "xmsg.QAValue":
    """One QA's value with its vocabulary (kind, noun, unit, levels)."""
    m = xmsg.QAValue(name=qa.name, kind=qa.kind.value, noun=qa.event or qa.label, unit=qa.unit or "",
                     value=float(value))
    if qa.kind is QAKind.NONSTANDARD:
        m.event_levels = list(qa.level_names)
        m.event_values = [float((events or {}).get(lv, 0.0)) for lv in qa.level_names]
    return m


def visiting_order(mdp: MDP, policy: Policy) -> list[int]:
    """States the policy reaches from the initial distribution, breadth first, likelier first."""
    start = [int(s) for s in np.argsort(-mdp.initial, kind="stable") if mdp.initial[s] > 0]
    seen = set(start)
    order: list[int] = []
    queue = list(start)
    while queue:
        s = queue.pop(0)
        order.append(s)
        r = int(policy.rows[s])
        if r < 0:
            continue
        row = mdp.P.getrow(r)
        for t in row.indices[np.argsort(-row.data, kind="stable")]:
            if int(t) not in seen:
                seen.add(int(t))
                queue.append(int(t))
    return order


def _location(attrs: Mapping[str, Any]) -> str:
    return str(attrs.get("location", attrs.get("loc", "")))


def policy_steps(mdp: MDP, policy: Policy, position: Position | None = None) -> list["xmsg.PolicyStep"]:
    """The reachable, non-goal steps of a policy in visiting order."""
    steps = []
    for s in visiting_order(mdp, policy):
        r = int(policy.rows[s])
        if r < 0:
            continue
        st, act = mdp.states[s], mdp.actions[r]
        loc = _location(st.attrs)
        a_type = str(act.attrs.get("type", act.name.split("(")[0]))
        speed = st.attrs.get("speed")
        if speed is None:  # a patrol state has no speed: each move chooses its own
            speed = act.attrs.get("speed", 0.0) if a_type == xmsg.PolicyStep.ACTION_MOVE_TO else 0.0
        step = xmsg.PolicyStep(state=st.name, action=act.name, location=loc, speed=float(speed), action_type=a_type)
        if a_type == xmsg.PolicyStep.ACTION_MOVE_TO:
            step.target = str(act.attrs.get("target", ""))
        elif a_type == xmsg.PolicyStep.ACTION_SET_SPEED:
            step.target_speed = float(act.attrs.get("speed", act.attrs.get("target_speed", 0.0)))
        xy = position(loc) if position and loc else None
        if xy is not None:
            step.position = Point(x=float(xy[0]), y=float(xy[1]), z=0.0)
        steps.append(step)
    return steps


def plan_msg(mdp: MDP, plan: Plan, position: Position | None = None, values: Values | None = None,
             cost: Callable[[Plan], float] | None = None) -> "xmsg.Plan":
    """A core :class:`Plan` as a message: policy steps, every QA's exact value, the cost.

    ``values`` / ``cost``: the stated values and cost (a patrol's per round, see
    :meth:`~explainable_nav.navigation.builder.NavProblem.values`); default: the evaluation's.
    """
    qa, events = values(plan) if values else (plan.qa, plan.events)
    return _plan_msg(mdp, plan, PlanFigures(qa, events, float(cost(plan) if cost else plan.cost)), position)


def _plan_msg(mdp: MDP, plan: Plan, figures: PlanFigures, position: Position | None) -> "xmsg.Plan":
    return xmsg.Plan(policy=policy_steps(mdp, plan.policy, position),
                     qa=[qa_value_msg(q, figures.qa[q.name], figures.events.get(q.name)) for q in mdp.qas],
                     cost=figures.cost)


def _qa_dict(mdp: MDP, values: Mapping[str, float]) -> list["xmsg.QAValue"]:
    return [qa_value_msg(mdp.qa(name), v) for name, v in values.items()]


def explanation_msg(contrast: Contrast, *, start: str = "", goal: str = "", plan_id: int = 0,
                    header: Header | None = None, position: Position | None = None, values: Values | None = None,
                    cost: Callable[[Plan], float] | None = None,
                    figures: ContrastFigures | None = None) -> "xmsg.Explanation":
    """The typed explanation of a contrast; ``text`` and ``style`` are left empty for the explainer.

    Every figure (values, gains, losses, θ) is :func:`~explainable_nav.core.figures.contrast_figures`'
    (``figures``, or computed from ``values`` / ``cost``: stated units, e.g. per patrol round), so
    the message states what the text and the CLI's JSON state.
    """
    mdp = contrast.mdp
    f = figures or contrast_figures(contrast, values, cost)
    alternatives = [xmsg.Alternative(plan=_plan_msg(mdp, a.plan, af.plan, position), improves=a.improves,
                                     gains=_qa_dict(mdp, af.gains), losses=_qa_dict(mdp, af.losses),
                                     proven_optimal=af.proven_optimal,
                                     gap=float("inf") if af.gap is None else float(af.gap),
                                     threshold=float(af.threshold))
                    for a, af in zip(contrast.alternatives, f.alternatives)]
    return xmsg.Explanation(
        header=header or Header(frame_id="map"), plan_id=int(plan_id), criterion=mdp.criterion.value,
        start=start, goal=goal, solution=_plan_msg(mdp, contrast.solution, f.solution, position),
        alternatives=alternatives,
        already_best=[s.qa for s in f.skipped if s.reason is SkipReason.ALREADY_BEST],
        skipped=[xmsg.SkippedQA(qa=s.qa, reason=s.reason.value, detail=s.detail,
                                threshold=0.0 if s.threshold is None else float(s.threshold))
                 for s in f.skipped])



def solved_msg(solved: Any, contrast: Contrast | None = None, *, header: Header | None = None,
               position: Position | None = None) -> "xmsg.Explanation":
    """The typed explanation of a :class:`~explainable_nav.ros.planning.Solved` mission (or of
    another ``contrast`` on its problem, e.g. a "why not" answer), values in the units the text
    states: totals, or per round for a patrol (start = the first waypoint, goal empty)."""
    problem = solved.problem
    figures = solved.figures if contrast is None or contrast is solved.contrast else None
    return explanation_msg(contrast or solved.contrast, start=solved.mission.start, goal=solved.mission.goal or "",
                           plan_id=solved.plan_id, header=header, position=position, values=problem.values,
                           cost=problem.cost, figures=figures)



def route(plan: "xmsg.Plan") -> list[str]:
    """Locations a plan visits, in order, the final destination included."""
    locs: list[str] = []
    for step in plan.policy:
        if not locs or locs[-1] != step.location:
            locs.append(step.location)
    moves = [s for s in plan.policy if s.action_type == xmsg.PolicyStep.ACTION_MOVE_TO and s.target]
    if moves and (not locs or locs[-1] != moves[-1].target):
        locs.append(moves[-1].target)
    return locs



# ---------------------------------------------------------------------------- grids and poses


def grid_from_msg(msg: OccupancyGrid, name: str = "map") -> Grid:
    """An OccupancyGrid as a :class:`Grid`; a wrong size or bad geometry raises :class:`ModelError`."""
    info = msg.info
    o = info.origin
    q = o.orientation
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    try:
        return Grid.from_flat(msg.data, int(info.width), int(info.height), float(info.resolution),
                              float(o.position.x), float(o.position.y), yaw, msg.header.frame_id, name=name)
    except ModelError as exc:
        text = str(exc)
        raise ModelError(text if text.startswith(name) else f"{name}: {text}") from None


def grid_msg(grid: Grid, stamp: Time | None = None) -> OccupancyGrid:
    """A :class:`Grid` as the OccupancyGrid map_server would publish (yaw 0)."""
    m = OccupancyGrid()
    m.header = Header(frame_id=grid.frame_id, stamp=stamp or Time())
    m.info.map_load_time = stamp or Time()
    m.info.resolution = float(grid.resolution)
    m.info.width, m.info.height = grid.width, grid.height
    m.info.origin.position.x, m.info.origin.position.y = float(grid.origin_x), float(grid.origin_y)
    m.info.origin.orientation.w = 1.0
    # an array.array is taken as it is; a list is checked item by item (0.5 s for a 1.7 M cell map)
    m.data = array.array("b", np.clip(grid.data, -1, 100).astype(np.int8).tobytes())
    return m


def pose_xy(pose: Pose, frame_id: str, expected_frame: str = "map", name: str = "pose") -> tuple[float, float]:
    """The (x, y) of a pose, after checking its frame and that it is finite."""
    if frame_id.lstrip("/") != expected_frame:
        raise FrameError(f"{name}: frame '{clip(frame_id)}' is not '{expected_frame}'; send the pose in the "
                         f"'{expected_frame}' frame (as RViz does with Fixed Frame = {expected_frame})")
    x, y = float(pose.position.x), float(pose.position.y)
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ModelError(f"{name}: position ({x}, {y}) is not finite; send a real position")
    return x, y


def goal_pose(x: float, y: float, frame_id: str = "map", stamp: Time | None = None) -> PoseStamped:
    """A goal as RViz's "2D Goal Pose" sends it."""
    p = PoseStamped()
    p.header = Header(frame_id=frame_id, stamp=stamp or Time())
    p.pose.position.x, p.pose.position.y = float(x), float(y)
    p.pose.orientation.w = 1.0
    return p
