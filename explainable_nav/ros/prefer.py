"""The ``Prefer`` service: the user picks an alternative (or a route), the robot adopts priorities.

Two halves, like ``why_not`` and ``check_preference``: the planner answers ``~/prefer`` on its
latest solved plan (:func:`answer`, the inference of :mod:`explainable_nav.core.inverse.infer`), and the
explainer serves :data:`PREFER_SERVICE` (:class:`PreferService`), forwards the request and, when
asked to apply, sets the planner's ``cost.*`` parameters through its ``set_parameters_atomically``
service: the change is then visible with ``ros2 param``, recorded by the planner as a parameter
change, and triggers the planner's own re-plan, whose explanation the explainer publishes as usual.
A refused request changes nothing.
"""

from __future__ import annotations

import math
import threading
from typing import Any, Callable, Mapping, Sequence

from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParametersAtomically

from explainable_nav.core.model import ModelError
from explainable_nav.navigation.correction import correct, prices_of, route_policy
from explainable_nav.ros import names as ros_names
from explainable_nav.ros.common import failure_reason
from explainable_nav.ros.names import absolute
from explainable_nav.ros.planning import Solved
from explainable_nav.ros.guard import guarded_service
from explainable_nav.ros.services import SERVICE_QOS, query_group
from explainable_nav_msgs.msg import PreferAnswer, PreferQuery
from explainable_nav_msgs.srv import Prefer

# The nodes use the relative names (explainable_nav.ros.names); these are what they resolve to without
# a namespace. The service traffic goes out on topics too (PreferQuery / PreferAnswer, paired by
# query_id), so a recording sees every request and its answer, as for CheckPreference.
PREFER_SERVICE = absolute(ros_names.PREFER_SERVICE)
PREFER_ANSWERS_TOPIC = absolute(ros_names.PREFER_ANSWERS)


#: The fields of a Prefer request and of its answer, as PreferQuery and PreferAnswer record them.
REQUEST_FIELDS = ("plan_id", "alternative", "route", "apply", "earlier")
ANSWER_FIELDS = ("success", "message", "status", "qa_names", "prices", "previous_prices", "distance", "applied",
                 "changed_plans", "text", "dominated", "strengths", "rivals", "rival_values", "nearest",
                 "nearest_values", "nearest_prices")


#: How many earlier plans the planner keeps for ``earlier`` (each holds its MDP: a few MB at most).
HISTORY = 20


def planned_prices(solved: Solved) -> dict[str, float]:
    """The prices per unit the plan was solved with."""
    profile = solved.mission.profile
    return {q: float(p.per_unit) for q, p in getattr(profile, "prices", {}).items()}


def stale_prices(solved: Solved, current: Mapping[str, float]) -> str | None:
    """Why a plan can no longer take a Prefer: ``cost.*`` changed since it was solved (by an
    earlier Prefer that applied, or ``ros2 param set``), and its re-plan is not out yet. A second
    change priced against the old plan would silently undo the first, whose caller was told it
    holds; so the second is refused as stale, and the message says what holds now."""
    planned = planned_prices(solved)
    now = {q: float(v) for q, v in current.items()}
    if not planned or all(math.isclose(planned.get(q, 0.0), now.get(q, 0.0), rel_tol=1e-12, abs_tol=0.0)
                          for q in set(planned) | set(now)):
        return None
    holds = ", ".join(f"cost.{q} = {now[q]:.6g}" for q in sorted(now))
    return (f"plan_id: plan {solved.plan_id} is stale: the priorities changed after it was planned (now {holds}) "
            "and it is being re-planned; choose from the new plan's alternatives")


APPLY_OFF = ("apply: this planner does not let Prefer change its priorities (its read-only parameter "
             "prefer_apply is false); ask with apply: false to see what would change")


def answer(solved: Solved | None, request: Any, response: Any, earlier: Sequence[Solved] = (),
           current: Mapping[str, float] | None = None, apply_allowed: bool = True) -> Any:
    """The planner's half: infer the new prices for ``request`` on ``solved`` (the latest plan, or
    None); ``earlier``: the plans solved before it, for ``request.earlier``; ``current``: the
    planner's prices now (a plan solved with others is stale); ``apply_allowed``: the planner's
    ``prefer_apply``. Never applies anything; a bad request gets ``success = False`` and the reason."""
    try:
        if request.apply and not apply_allowed:
            raise ModelError(APPLY_OFF)
        if solved is None:
            raise ModelError("no plan yet; send a goal first")
        if request.plan_id != solved.plan_id:
            if request.plan_id < solved.plan_id:
                raise ModelError(f"plan_id: plan {request.plan_id} is stale; the latest plan is {solved.plan_id}, "
                                 "choose from its alternatives")
            raise ModelError(f"plan_id: unknown plan {request.plan_id}; the latest plan is {solved.plan_id}")
        stale = stale_prices(solved, current) if current is not None else None
        if stale:
            raise ModelError(stale)
        alts = solved.contrast.alternatives
        if request.alternative:
            if request.alternative > len(alts):
                have = f"1..{len(alts)}" if alts else "none"
                raise ModelError(f"alternative: {request.alternative} is out of range; plan {solved.plan_id} has "
                                 f"alternatives {have} (0 = give a route)")
            policy = alts[request.alternative - 1].plan.policy
        elif request.route:
            policy = route_policy(solved.mdp, list(request.route))
        else:
            raise ModelError("alternative: 0 needs a route; give an alternative's number (1 = the first) or a route")
        history = [(e.mdp, e.contrast.solution.policy) for e in earlier] if request.earlier else None
        nc = correct(solved.problem, policy, history, [str(e.plan_id) for e in earlier], applied=bool(request.apply),
                     planned=solved.contrast.solution.policy)
        c = nc.correction
        names = list(solved.mdp.qa_names)
        new, old = prices_of(solved.problem, dict(c.weights)), prices_of(solved.problem, dict(c.previous))
        response.status = c.status
        response.qa_names = names
        response.prices = [float(new[q]) for q in names]
        response.previous_prices = [float(old[q]) for q in names]
        response.distance = float(c.distance)
        response.text = nc.text or c.detail
        response.changed_plans = [int(earlier[i].plan_id) for i in nc.changed or ()]
        why_not(solved, nc, response)
        response.success = True
        response.message = f"plan {solved.plan_id}: {c.status}" + (f" ({c.detail})" if c.detail else "")
    except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back to the caller
        response.success, response.message = False, failure_reason(exc)
    return response


def why_not(solved: Solved, nc: Any, response: Any) -> None:
    """The typed fields of an impossible answer: rivals and the nearest supported plan, their values
    (per round for a patrol, as the explanation states them) and the prices that choose the nearest."""
    c, problem = nc.correction, solved.problem
    if c.status != "impossible":
        return
    names = list(solved.mdp.qa_names)

    def values(plan: Any) -> list[float]:
        v, _ = problem.values(plan)
        return [float(v[q]) for q in names]
    response.dominated = bool(c.dominated)
    response.strengths = list(c.strengths)
    response.rivals = list(nc.rival_names)
    response.rival_values = [x for r in c.rivals for x in values(r)]
    if c.nearest is not None and c.nearest_weights is not None:
        response.nearest = nc.nearest_name or ""
        response.nearest_values = values(c.nearest)
        prices = prices_of(problem, dict(c.nearest_weights))
        response.nearest_prices = [float(prices[q]) for q in names]


def price_parameters(names: list[str], prices: list[float]) -> list[Parameter]:
    """The planner's ``cost.<qa>`` parameters for new prices."""
    return [Parameter(name=f"cost.{q}", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(p)))
            for q, p in zip(names, prices)]


class PreferService:
    """The explainer's half: serves :data:`PREFER_SERVICE` on ``node``; ``call(client, request)``
    calls a planner service from inside a callback (the explainer's own helper). Requests and answers
    are published (and recorded) through ``outputs``, the explainer's
    :class:`~explainable_nav.ros.outputs.Outputs`."""

    def __init__(self, node: Any, planner: str, group: Any, call: Callable[[Any, Any], Any], outputs: Any) -> None:
        self._node, self._call, self._outputs = node, call, outputs
        # From the planner's answer to the parameters set, one request at a time: the next one is
        # then asked against the priorities the last one set (and refused as stale until the re-plan).
        self._serial = threading.Lock()
        # Like the explainer's other queries: every request kept, one computed at a time in its own
        # group, the planner's answers taken on the caller's reentrant group (see ros/services.py).
        self._prefer = node.create_client(Prefer, f"{planner}/prefer", qos_profile=SERVICE_QOS, callback_group=group)
        self._set = node.create_client(SetParametersAtomically, f"{planner}/set_parameters_atomically",
                                       qos_profile=SERVICE_QOS, callback_group=group)
        self._requests = node.create_publisher(PreferQuery, ros_names.PREFER_REQUESTS, 10)
        self._answers = node.create_publisher(PreferAnswer, ros_names.PREFER_ANSWERS, 10)
        self._service = node.create_service(
            Prefer, ros_names.PREFER_SERVICE,
            guarded_service(node.get_logger().warning, "prefer", self._on_prefer, node.context.ok),
            qos_profile=SERVICE_QOS, callback_group=query_group())

    def destroy(self) -> None:
        """Stop serving (the explainer deactivated): the service, its clients and publishers go."""
        node = self._node
        node.destroy_service(self._service)
        node.destroy_client(self._prefer)
        node.destroy_client(self._set)
        node.destroy_publisher(self._requests)
        node.destroy_publisher(self._answers)

    @staticmethod
    def _copy(into: Any, source: Any, fields: Sequence[str]) -> Any:
        for field in fields:
            setattr(into, field, getattr(source, field))
        return into

    def _on_prefer(self, request: Any, response: Any) -> Any:
        out = self._outputs
        query_id = out.next_query_id()
        out.publish(self._requests, self._copy(PreferQuery(header=out.stamp(), query_id=query_id), request,
                                               REQUEST_FIELDS), 10)
        try:
            with self._serial:
                self._forward(request, response)
        except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back to the caller
            response.success, response.applied, response.message = False, False, failure_reason(exc)
        if not response.success:
            self._node.get_logger().warning(f"prefer: {response.message}")
        # Every answer, a refusal too: its message says why, and it pairs with the recorded request.
        out.publish(self._answers, self._copy(PreferAnswer(header=out.stamp(), query_id=query_id), response,
                                              ANSWER_FIELDS), 10)
        return response

    def _forward(self, request: Any, response: Any) -> None:
        """Ask the planner; when asked to apply and the answer is a change, set its prices."""
        got = self._call(self._prefer, request)
        self._copy(response, got, [f for f in ANSWER_FIELDS if f != "applied"])
        response.applied = False
        if got.success and request.apply and got.status == "changed":
            result = self._call(self._set, SetParametersAtomically.Request(
                parameters=price_parameters(list(got.qa_names), list(got.prices)))).result
            if not result.successful:
                raise ModelError(f"the planner refused the new prices: {result.reason}")
            response.applied = True
            response.message += "; cost.* set on the planner, re-planning"
