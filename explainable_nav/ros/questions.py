"""The ``Ask`` service: "why not via X / avoiding Y / this way?", "why can't you get there?",
"what are my options?" (issue 25) over DDS.

Two halves, like ``why_not`` and ``prefer``: the planner answers ``~/ask`` (:class:`PlannerAsk`)
on its latest solved plan and its map, so the problem lives in one place and every figure and
word is computed there once (:func:`answer`, the ROS-free answers of
:mod:`explainable_nav.navigation.questions` and :mod:`explainable_nav.navigation.unreachable_answer`,
translated into messages); the explainer serves :data:`ASK_SERVICE` (:class:`AskService`),
forwards each request and publishes every answer, refusals too, on :data:`QUESTION_ANSWERS`
(``explainable_nav_msgs/QuestionAnswer``: the question with its answer), which the explainer's
recording holds and ``explainable-nav replay`` shows. Both sides use the query QoS and groups of
:mod:`explainable_nav.ros.services`: concurrent calls are queued and all answered.

Named like navigation/questions.py: the same questions at two levels, that one the answers, this
one their service.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Mapping

from explainable_nav.core.limits import clip
from explainable_nav.core.model import ModelError
from explainable_nav.core.results import Plan
from explainable_nav.errors import ServiceUnavailable
from explainable_nav.navigation.builder import NavProblem
from explainable_nav.navigation.map import NavMap
from explainable_nav.navigation.questions import (Question, answer_text, ask, match_route, matching_options,
                                                  options)
from explainable_nav.navigation.roadmap import RoadmapParams
from explainable_nav.navigation.unreachable_answer import (UnreachableAnswer, element_names, failed_goal_words,
                                                           unreachable_text, why_unreachable_grid)
from explainable_nav.ros import messages
from explainable_nav.ros.common import failure_reason
from explainable_nav.ros.guard import guarded_service
from explainable_nav.ros.names import absolute
from explainable_nav.ros.planning import Planning, Snapper, Solved
from explainable_nav.ros.requests import NO_VALID_PATH, kind_of
from explainable_nav.ros.services import SERVICE_QOS, query_group
from explainable_nav_msgs.msg import OptionPoint, QuestionAnswer
from explainable_nav_msgs.srv import Ask

#: Relative names (see explainable_nav.ros.names); the planner's is its own (``/planner/ask``).
ASK = "explainable_nav/ask"  # explainable_nav_msgs/srv/Ask, the explainer's
PLANNER_ASK = "~/ask"
QUESTION_ANSWERS = "explainable_nav/question_answers"  # explainable_nav_msgs/QuestionAnswer, every answer
ASK_SERVICE, QUESTION_ANSWERS_TOPIC = absolute(ASK), absolute(QUESTION_ANSWERS)

KINDS = (QuestionAnswer.KIND_WHY_NOT, QuestionAnswer.KIND_WHY_UNREACHABLE, QuestionAnswer.KIND_OPTIONS)
#: ``max_points`` 0 means this many; more than :data:`MAX_POINTS` is refused (each point is a
#: route in the answer, and the front of a large map can hold very many).
DEFAULT_POINTS, MAX_POINTS = 50, 1000


@dataclass(frozen=True)
class PlannerView:
    """What the planner holds that a question needs, read once per request: the latest plan, the
    occupancy grids it built its roadmap from (empty for a map file), its roadmap parameters and
    snap tolerance, its planning (prices and domain constants), and for "why can't you get there?"
    after a goal failed (which leaves no plan) the roadmap and the start as they are now."""

    solved: Solved | None
    grids: Mapping[str, Any]
    params: RoadmapParams | None
    planning: Planning
    tolerance: float
    frame_id: str = "map"
    no_plan_hint: str = "send a goal first"
    navmap: NavMap | None = None  # the roadmap now (a failed goal leaves no plan, the roadmap stays)
    start: str | tuple[float, float] | None = None  # the robot's start now: a location id or a pose


def _latest(view: PlannerView) -> Solved:
    if view.solved is None:
        raise ServiceUnavailable(f"no plan yet; {view.no_plan_hint}")
    return view.solved


def _plan_msg(problem: NavProblem, plan: Plan) -> Any:
    nav = problem.nav

    def position(loc: str) -> tuple[float, float] | None:
        return (nav.location(loc).x, nav.location(loc).y) if loc in nav.graph else None
    return messages.plan_msg(problem.mdp, plan, position, problem.values, problem.cost)


def drawn_route(solved: Solved, path: Any, tolerance: float) -> tuple[str, ...]:
    """A ``nav_msgs/Path`` drawn in RViz as a route of the plan's roadmap (each pose snapped to
    its nearest location within ``tolerance``, then joined along corridors)."""
    snapper = Snapper(solved.navmap)
    snapped = [snapper.snap(float(p.pose.position.x), float(p.pose.position.y), tolerance, f"path.poses[{i}]")
               for i, p in enumerate(path.poses)]
    return match_route(solved.navmap, snapped)


def _why_not(view: PlannerView, request: Any, out: Any) -> None:
    solved = _latest(view)
    route = tuple(request.route)
    if request.path.poses:
        if route:
            raise ModelError("path: give the route as route (locations) or as path (a drawn path), not both")
        if request.path.header.frame_id and request.path.header.frame_id.lstrip("/") != view.frame_id:
            raise ModelError(f"path: frame '{clip(request.path.header.frame_id)}' is not "
                             f"'{view.frame_id}'; draw the path in the '{view.frame_id}' frame")
        route = drawn_route(solved, request.path, view.tolerance)
    question = Question(via=tuple(request.via), avoid=tuple(request.avoid), route=route)
    problem = solved.problem
    got = ask(problem, question, solution=solved.contrast.solution)
    out.via, out.avoid, out.route = list(question.via), list(question.avoid), list(question.route)
    out.status, out.reason = got.status, got.reason
    out.text = answer_text(problem, got)
    out.plan = _plan_msg(problem, got.solution)
    names = list(problem.mdp.qa_names)
    out.qa_names = names
    if got.plan is not None and got.problem is not None:
        out.asked = _plan_msg(got.problem, got.plan)
        out.gains = [float(got.gains.get(q, 0.0)) for q in names]
        out.losses = [float(got.losses.get(q, 0.0)) for q in names]
        out.extra_cost = float(got.extra_cost)
    out.message = f"plan {solved.plan_id}: why not {question.words()}: {got.status}"


def _unreachable(view: PlannerView, request: Any, out: Any) -> None:
    grid = view.grids.get("map")
    if grid is None or view.params is None:
        raise ModelError("why_unreachable: this planner's map is a file, with no occupancy grid to search; ask "
                         "`explainable-nav why-unreachable --map MAP --before OLD_MAP`")
    solved = view.solved
    nav = view.navmap if view.navmap is not None else (solved.navmap if solved is not None else None)
    if nav is None:
        raise ModelError("why_unreachable: no roadmap yet; publish the map first")
    snapper = Snapper(nav)
    start = request.start or view.start or (solved.mission.start if solved is not None else "")
    if isinstance(start, tuple):
        start = snapper.snap(float(start[0]), float(start[1]), view.tolerance, "start")
    if not start:
        raise ModelError("start: no start yet; give start (a location id) or send initialpose")
    goal = request.goal
    if not goal:
        p = request.goal_position
        goal = snapper.snap(float(p.x), float(p.y), view.tolerance, "goal_position")
    got = why_unreachable_grid(grid, view.params, view.planning.mission(start, goal), view.grids.get("area_mask"),
                               view.grids.get("density_mask"), view.planning.constants)
    fill_unreachable(got, out)
    out.message = f"why can't I get to {goal} from {start}: {got.status}"


def fill_unreachable(got: UnreachableAnswer, out: Any) -> None:
    """The typed fields of a why-unreachable answer."""
    out.goal = got.mission.goal or ""
    out.status, out.text, out.exact = got.status, unreachable_text(got), bool(got.exact)
    out.blocking = element_names(got)
    out.blocking_kinds = [e.kind for e in got.elements]
    if got.plan is not None and got.problem is not None:
        out.asked = _plan_msg(got.problem, got.plan)
        out.qa_names = list(got.problem.mdp.qa_names)


def _options(view: PlannerView, request: Any, out: Any) -> None:
    solved = _latest(view)
    problem = solved.problem
    names = list(problem.mdp.qa_names)
    axes = list(request.axes) or names[:2]
    if len(axes) != 2 or len(set(axes)) != 2:
        raise ModelError(f"axes: name two different QAs, e.g. travel_time, intrusiveness (got {clip(str(axes))})")
    for q in axes:
        if q not in names:
            raise ModelError(f"axes: unknown QA '{clip(q)}'; known: {', '.join(names)}")
    n = int(request.max_points) or DEFAULT_POINTS
    if n > MAX_POINTS:
        raise ModelError(f"max_points: {n} is more than {MAX_POINTS}; ask for fewer")
    opts = options(problem, max_points=n, solution=solved.contrast.solution)
    alts = {id(o) for o in matching_options(problem, opts, [a.plan for a in solved.contrast.alternatives])
            if o is not None}
    out.qa_names, out.axes, out.status = names, axes, "front"
    out.plan = _plan_msg(problem, solved.contrast.solution)
    out.points = [OptionPoint(values=[float(o.values[q]) for q in names], cost=float(o.cost), route=o.route,
                              adds=list(o.adds), drops=list(o.drops), is_plan=bool(o.is_plan),
                              is_alternative=id(o) in alts) for o in opts]
    per = f" per {problem.per}" if problem.per else ""
    out.text = f"{len(opts)} route(s) no other route beats on every QA{per}" + (
        f" (the first {n}; ask with a larger max_points for more)" if len(opts) == n else "")
    out.message = f"plan {solved.plan_id}: {len(opts)} option(s)"


_ANSWERS: dict[str, Callable[[PlannerView, Any, Any], None]] = {
    QuestionAnswer.KIND_WHY_NOT: _why_not, QuestionAnswer.KIND_WHY_UNREACHABLE: _unreachable,
    QuestionAnswer.KIND_OPTIONS: _options}


def answer(view: PlannerView, request: Any, response: Any) -> Any:
    """The planner's half: ``response.answer`` for ``request`` on ``view``; a bad request gets
    ``success = False`` and the reason (the field and the fix), never an exception."""
    out = response.answer
    _question_of(request, out)
    try:
        if request.kind not in _ANSWERS:
            raise ModelError(f"kind: '{clip(request.kind)}' is not one of {', '.join(KINDS)}")
        if view.solved is not None:
            out.plan_id = int(view.solved.plan_id)
        _ANSWERS[request.kind](view, request, out)
        out.success = True
    except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back to the caller
        out.success, out.message = False, failure_reason(exc)
    response.success, response.message = out.success, out.message
    return response


@contextlib.contextmanager
def saying_why_unreachable(grids: Mapping[str, Any], params: RoadmapParams | None, planning: Planning,
                           start: str, goal: str) -> Iterator[None]:
    """Around a goal's solve: when it fails for want of a path (``no_valid_path``), its error (the
    planner's ERROR status and the action's result) also says what blocks the way on the grid the
    roadmap was built from, and the plan once it is clear ("why can't you get there?")."""
    try:
        yield
    except Exception as exc:
        if kind_of(exc) == NO_VALID_PATH and exc.args:
            why = failed_goal_words(grids.get("map"), params, planning.mission(start, goal), grids.get("area_mask"),
                                    grids.get("density_mask"), planning.constants)
            if why:
                exc.args = (f"{exc.args[0]} {why}", *exc.args[1:])
        raise


class PlannerAsk:
    """Serves :data:`PLANNER_ASK` on the planner ``node`` in its query ``group``; ``view()`` reads
    the planner's state for one request."""

    def __init__(self, node: Any, group: Any, view: Callable[[], PlannerView]) -> None:
        self._node, self._view = node, view
        self._service = node.create_service(
            Ask, PLANNER_ASK, guarded_service(node.get_logger().warning, "ask", self._on_ask, node.context.ok),
            qos_profile=SERVICE_QOS, callback_group=group)

    def destroy(self) -> None:
        self._node.destroy_service(self._service)

    def _on_ask(self, request: Any, response: Any) -> Any:
        answer(self._view(), request, response)
        if not response.success:
            self._node.get_logger().warning(f"ask: {response.message}")
        return response


def _question_of(request: Any, out: Any) -> None:
    """The question as asked, on an answer that the planner did not fill (a refusal before it)."""
    out.kind = request.kind
    out.via, out.avoid = list(request.via), list(request.avoid)
    out.route, out.goal = list(request.route), request.goal


class AskService:
    """The explainer's half: serves :data:`ASK` on ``node`` and forwards to ``planner``'s ``~/ask``
    with ``call(client, request)`` (the explainer's helper for a planner service inside a callback);
    every answer goes out on :data:`QUESTION_ANSWERS` with the node's ``_publish`` (and so is recorded)."""

    def __init__(self, node: Any, planner: str, group: Any, call: Callable[[Any, Any], Any],
                 publish: Callable[[Any, Any, Any], None], stamp: Callable[[], Any],
                 next_id: Callable[[], int]) -> None:
        self._node, self._call, self._publish, self._stamp, self._next_id = node, call, publish, stamp, next_id
        self._ask = node.create_client(Ask, f"{planner}/ask", qos_profile=SERVICE_QOS, callback_group=group)
        self._answers = node.create_publisher(QuestionAnswer, QUESTION_ANSWERS, 10)
        self._service = node.create_service(
            Ask, ASK, guarded_service(node.get_logger().warning, "ask", self._on_ask, node.context.ok),
            qos_profile=SERVICE_QOS, callback_group=query_group())

    def destroy(self) -> None:
        node = self._node
        node.destroy_service(self._service)
        node.destroy_client(self._ask)
        node.destroy_publisher(self._answers)

    def _on_ask(self, request: Any, response: Any) -> Any:
        query_id = self._next_id()
        try:
            got = self._call(self._ask, request)
            response.success, response.message, response.answer = got.success, got.message, got.answer
        except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back to the caller
            response.success, response.message = False, failure_reason(exc)
            response.answer.success, response.answer.message = False, response.message
        if not response.answer.kind:  # refused before the planner saw it
            _question_of(request, response.answer)
        if not response.success:
            self._node.get_logger().warning(f"ask: {response.message}")
        response.answer.header, response.answer.query_id = self._stamp(), query_id
        # Every answer, a refusal too: the recording holds the question with what was said.
        self._publish(self._answers, response.answer, 10)
        return response
