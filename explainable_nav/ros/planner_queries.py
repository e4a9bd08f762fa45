"""The planner's query services: ``~/why_not``, ``~/check_preference`` and ``~/prefer``, on the
latest plan. Each handler translates its request, asks the ROS-free planning code
(:class:`~explainable_nav.ros.planning.Planning`, :mod:`~explainable_nav.ros.prefer`) and fills
the response; a refusal is raised and :func:`~explainable_nav.ros.guard.guarded_service`, the one
guard around each service, answers ``success = False`` with its reason.
"""

from __future__ import annotations

from typing import Any, Callable

from explainable_nav.ros import messages, names, prefer
from explainable_nav.ros.guard import guarded_service
from explainable_nav.ros.planner_outputs import positions
from explainable_nav.ros.planning import Planning, Solved, user_profile
from explainable_nav.ros.profile_access import ProfileAccess
from explainable_nav.ros.services import SERVICE_QOS, query_group
from explainable_nav_msgs.srv import CheckPreference, Explain, Prefer


class PlannerQueries:
    """``latest()`` the plan the queries are about (raises while there is none), ``earlier()`` the
    latest plan and those before it (for Prefer), ``explanation(solved, contrast)`` a typed answer,
    ``param(name)`` the node's parameters; ``planning`` and ``profiles`` are set when the node is
    configured. ``on_why_not``, ``on_check_preference`` and ``on_prefer`` are the guarded handlers
    the services run: they always answer (``warn`` logs a refusal unless ``alive()`` is False)."""

    def __init__(self, latest: Callable[[], Solved], earlier: Callable[[], tuple[Solved | None, list[Solved]]],
                 explanation: Callable[[Solved, Any], Any], param: Callable[[str], Any],
                 warn: Callable[[str], Any], alive: Callable[[], bool]) -> None:
        self._latest, self._earlier, self._explanation, self._p = latest, earlier, explanation, param
        self.planning: Planning | None = None
        self.profiles: ProfileAccess | None = None
        self.on_why_not = guarded_service(warn, "why_not", self.why_not, alive)
        self.on_check_preference = guarded_service(warn, "check_preference", self.check_preference, alive)
        self.on_prefer = guarded_service(warn, "prefer", self.prefer, alive)

    def serve(self, node: Any) -> None:
        """Create the three services on ``node`` (served while it is active)."""
        queries = self.group = query_group()  # one query computes at a time; the others wait their turn, none is dropped
        for srv, name, handler in ((Explain, names.WHY_NOT, self.on_why_not),
                                   (CheckPreference, names.PLANNER_CHECK_PREFERENCE, self.on_check_preference),
                                   (Prefer, names.PLANNER_PREFER, self.on_prefer)):
            node.serve(node.create_service(srv, name, handler, qos_profile=SERVICE_QOS, callback_group=queries))

    def why_not(self, request: Any, response: Any) -> Any:
        solved = self._latest()
        contrast, result = self.planning.why_not(solved, request.why_not_qa, float(request.why_not_amount))
        response.explanation = self._explanation(solved, contrast)
        response.success = True
        response.message = f"why not {request.why_not_qa} -{request.why_not_amount:g}: {result.status.value}"
        return response

    def check_preference(self, request: Any, response: Any) -> Any:
        solved = self._latest()
        # a caller names a file: only a regular, small one in an allowed directory is read
        profile_file = str(self.profiles.resolve(request.profile_file)) if request.profile_file else ""
        profile = user_profile(list(request.qa_names), list(request.weights), profile_file)
        check = self.planning.check_preference(solved, profile)
        position = positions(solved.navmap)
        user = check.user  # costs and values in stated units: totals, or per round for a patrol
        response.aligned = bool(check.aligned)
        response.score = float(user.cost(check.robot))
        response.gain = max(0.0, float(check.gain["cost"]))
        response.best = messages.plan_msg(user.mdp, check.best, position, user.values, user.cost)
        response.robot = messages.plan_msg(user.mdp, check.robot, position, user.values, user.cost)
        response.success = True
        response.message = (f"{'aligned' if check.aligned else 'not aligned'}: best cost / robot plan's cost "
                            f"= {check.score:.6g} under the user's profile")
        return response

    def prefer(self, request: Any, response: Any) -> Any:
        solved, earlier = self._earlier()
        return prefer.answer(solved, request, response, earlier, current=dict(self.planning.settings.prices),
                             apply_allowed=bool(self._p("prefer_apply")))
