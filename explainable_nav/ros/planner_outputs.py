"""What the planner node publishes: its status (and heartbeat), the typed plan, the problem
context, why a re-planned plan changed, and its diagnostics; every one through :meth:`publish`,
which also records it. The planner's other parts say what to publish; this class knows the
publishers, their order (a context and a change before the plan they belong to) and the acks.
"""

from __future__ import annotations

import threading
from typing import Any, Callable

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.duration import Duration
from std_msgs.msg import Header

from explainable_nav.core.limits import clip
from explainable_nav.core.results import Contrast
from explainable_nav.navigation.change import ReplanReason
from explainable_nav.navigation.map import NavMap
from explainable_nav.ros import messages, names
from explainable_nav.ros.common import LATCHED, Recording, failure_reason
from explainable_nav.navigation.lattice_facts import is_lattice
from explainable_nav.navigation.problem_context import ProblemContext
from explainable_nav.navigation.regions import Regions
from explainable_nav.ros.context import context_of, to_msg
from explainable_nav.ros.diagnostics import DIAGNOSTICS, Health, status_of
from explainable_nav.ros.guard import MESSAGE_LIMIT
from explainable_nav.ros.plan_change import plan_change_msg
from explainable_nav.ros.planning import Solved, plan_change_of
from explainable_nav_msgs.msg import PlannerStatus


def positions(nav: NavMap) -> Callable[[str], tuple[float, float] | None]:
    """Where each location of ``nav`` is, for the messages (None: not on this map)."""
    def position(loc: str) -> tuple[float, float] | None:
        return (nav.location(loc).x, nav.location(loc).y) if loc in nav.graph else None
    return position


class PlannerOutputs:
    """The planner's publishers (made at configure, released at cleanup) and what goes out on them.
    ``param(name)`` reads the node's parameters; ``plan_id()`` the latest plan id given out."""

    def __init__(self, node: Any, param: Callable[[str], Any], plan_id: Callable[[], int], health: Health) -> None:
        self.node, self._p, self._plan_id, self.health = node, param, plan_id, health
        self.recording = Recording(None)  # nothing is recorded until configured
        self.status_pub: Any = None
        self.plan_pub: Any = None
        self.change_pub: Any = None
        self.context_pub: Any = None
        self.diagnostics_pub: Any = None
        self._last_status: PlannerStatus | None = None
        self._status_lock = threading.RLock()
        self._context_key: ProblemContext | None = None
        self.regions: Regions | None = None  # the planner's regions_file, read at configure
        self._lattice_of: tuple[Any, bool] | None = None  # (roadmap, whether it is a lattice)

    def open(self, recording: Recording) -> None:
        self.recording, self._context_key = recording, None
        make = self.node.create_publisher
        self.status_pub = make(PlannerStatus, names.STATUS, LATCHED)
        self.plan_pub = make(messages.xmsg.Explanation, names.PLAN, LATCHED)
        self.change_pub = make(messages.xmsg.PlanChange, names.PLAN_CHANGE, LATCHED)
        self.context_pub = make(messages.xmsg.Context, names.CONTEXT, LATCHED)
        self.diagnostics_pub = make(DiagnosticArray, DIAGNOSTICS, 10)

    def close(self) -> None:
        for name in ("status_pub", "plan_pub", "change_pub", "context_pub", "diagnostics_pub"):
            pub = getattr(self, name)
            if pub is not None:
                self.node.destroy_publisher(pub)
                setattr(self, name, None)
        self.recording.close()
        self.recording, self._context_key = Recording(None), None

    def lattice(self, navmap: Any) -> bool:
        """The roadmap is a lattice built from grids (routes are told by their straight runs): one
        built from /map, or a ``map_file`` that is a grid map (a map_server YAML, a roadmap file);
        a hand-made map's named locations are told by name. Found once per roadmap."""
        if not self._p("map_file"):
            return True
        if self._lattice_of is None or self._lattice_of[0] is not navmap:
            self._lattice_of = (navmap, is_lattice(navmap))
        return self._lattice_of[1]

    def header(self) -> Header:
        return Header(frame_id=self._p("frame_id"), stamp=self.node.get_clock().now().to_msg())

    def now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def publish(self, pub: Any, msg: Any, qos: Any) -> None:
        pub.publish(msg)
        self.recording.record(pub.topic_name, msg, qos)  # resolved: the namespace is in the recording

    # --- the status ---------------------------------------------------------------------------
    def status(self, state: int, message: str, progress: float = 0.0, plan_id: int | None = None) -> None:
        if self.status_pub is None:  # unconfigured: the log has it
            return
        msg = PlannerStatus(header=self.header(), state=state, progress=float(progress),
                            plan_id=self._plan_id() if plan_id is None else int(plan_id), message=message)
        with self._status_lock:  # the heartbeat must not repeat a SOLVING after its DONE
            self._last_status = msg
            self.publish(self.status_pub, msg, LATCHED)
        if state in (PlannerStatus.DONE, PlannerStatus.ERROR):
            # The latched writer keeps one sample: a client that reacts at once (the next goal's
            # SOLVING) would replace an outcome a slower reader, the explainer, has not taken yet.
            self.status_pub.wait_for_all_acked(Duration(seconds=1.0))

    def error(self, message: str, plan_id: int | None = None) -> None:
        message = clip(message, MESSAGE_LIMIT)  # an echoed 1 MB name is not a 1 MB status
        self.node.get_logger().error(message)
        self.health.failed(self.now(), message)
        self.status(PlannerStatus.ERROR, message, 0.0, plan_id)

    def still_solving(self, current: Callable[[int], bool]) -> None:
        """While a long constrained solve runs, say again that the planner is solving it."""
        with self._status_lock:
            last = self._last_status
            if last is not None and last.state == PlannerStatus.SOLVING and current(last.plan_id):
                self.status(PlannerStatus.SOLVING, last.message, last.progress, last.plan_id)

    def diagnostics(self) -> None:
        status = status_of(self.health, self.now(), self.node.get_fully_qualified_name())
        self.diagnostics_pub.publish(DiagnosticArray(header=Header(stamp=self.node.get_clock().now().to_msg()),
                                                     status=[status]))

    # --- a solved request -------------------------------------------------------------------
    def explanation(self, solved: Solved, contrast: Contrast) -> Any:
        """The typed explanation of ``contrast`` (the plan's, or a "why not" answer's), without words."""
        return messages.solved_msg(solved, contrast, header=self.header(), position=positions(solved.navmap))

    def plan(self, solved: Solved, status: str) -> Any:
        """Publish a solved request's context (when new) and plan, then the DONE status; returns
        the explanation as published."""
        self.context(solved)
        msg = self.explanation(solved, solved.contrast)
        self.publish(self.plan_pub, msg, LATCHED)
        c = solved.contrast
        self.health.solved(self.now(), solved.plan_id, solved.seconds, all(a.proven_optimal for a in c.alternatives))
        self.status(PlannerStatus.DONE, status, 1.0, solved.plan_id)
        return msg

    def problem_context(self, solved: Solved) -> ProblemContext:
        """The context of ``solved`` as the explainer reads it (each location's region found once here)."""
        return context_of(solved, self._p("frame_id"), lattice=self.lattice(solved.navmap), regions=self.regions)

    def context(self, solved: Solved) -> None:
        """Publish the context when it differs from the last one (it changes with the map or settings)."""
        context = self.problem_context(solved)
        if context.same_as(self._context_key):
            return
        self.publish(self.context_pub, to_msg(context, self.header()), LATCHED)
        self._context_key = context
        # The plan that follows needs this context: let it reach the subscribers first.
        self.context_pub.wait_for_all_acked(Duration(seconds=2.0))

    def change(self, announced: Solved, solved: Solved, reason: ReplanReason) -> None:
        """Why the plan changed, when the same mission was re-planned (a new goal is explained anew).
        Published before the new plan and delivered first: the two come on separate topics, whose
        order DDS does not keep, and a change that came after a newer plan would be said late."""
        try:
            change = plan_change_of(announced, solved, reason, lattice=self.lattice(solved.navmap))
        except Exception as exc:  # noqa: BLE001 - the new plan goes out; a failed contrast is one log line
            self.node.get_logger().error(f"plan {solved.plan_id}: cannot contrast it with plan {announced.plan_id}: "
                                         f"{failure_reason(exc)}")
            return
        if change is None:
            return
        msg = plan_change_msg(change, solved.mdp.qas, announced.navmap, solved.navmap,
                              criterion=solved.mdp.criterion.value, per=solved.problem.per, header=self.header())
        self.publish(self.change_pub, msg, LATCHED)
        self.change_pub.wait_for_all_acked(Duration(seconds=2.0))
