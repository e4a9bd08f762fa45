"""The planner node: map (+ semantic masks) and goals in, the typed plan with its alternatives out.

Inputs (relative names, see :mod:`~explainable_nav.ros.names`): ``map`` and two Nav2-style mask
grids (area kinds, obstacle density) as map_server publishes them, or a map file (``map_file``);
``goal_pose`` as RViz's "2D Goal Pose" sends it; the start of each new goal from the robot's
latest pose (``amcl_pose``, or an Odometry topic), ``initialpose`` ("2D Pose Estimate") or the
``start`` parameter, whichever came last (:mod:`~explainable_nav.ros.localisation`). Outputs:
the typed result ``explainable_nav/plan`` (an ``Explanation`` without text), the typed problem
context for the explainer (``explainable_nav/context``) and the status. A new map or mask while
a goal or patrol is active re-plans it when the roadmap really changed, and so does a followed
pose at a location off the announced goal route (the robot was pushed off it); each request carries its
:class:`~explainable_nav.navigation.change.ReplanReason` to where its plan is published, and a
re-plan of the same mission also publishes why the plan changed (``explainable_nav/plan_change``).

The solve runs in its own callback group, off the threads that serve subscriptions and
services; a newer goal supersedes an older one (only the latest result is published).
The planner is the one source of truth for the problem: it also serves the explainer's
"why not", preference and prefer queries on ``~/why_not``, ``~/check_preference`` and ``~/prefer``.

    ros2 run explainable_nav planner --ros-args --params-file config/planner.yaml
"""

from __future__ import annotations

import collections
import copy
import json
import threading
import time
import traceback
from dataclasses import dataclass
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from std_msgs.msg import Header, String

from explainable_nav.core.limits import clip
from explainable_nav.core.model import ModelError
from explainable_nav.errors import ExplainableNavError, FrameError, InputError, ServiceUnavailable
from explainable_nav.core.results import Contrast
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.mission import load_profile
from explainable_nav.navigation.map import NavMap
from explainable_nav.navigation.profiles import QA_NAMES
from explainable_nav.navigation.roadmap import RoadmapParams, build_roadmap
from explainable_nav.navigation.change import AnnouncedRoute, ReplanReason, Whereabouts, same_map
from explainable_nav.ros import convert, localisation, names, prefer
from explainable_nav.ros.questions import PlannerAsk, PlannerView, saying_why_unreachable
from explainable_nav.ros.common import EVENTS, GOALS, LATCHED, Recording, failure_reason, run_main
from explainable_nav.ros.context import context_msg
from explainable_nav.ros.diagnostics import DIAGNOSTICS, Health, status_of
from explainable_nav.ros.guard import MESSAGE_LIMIT, guarded, guarded_service
from explainable_nav.ros.lifecycle import ManagedNode
from explainable_nav.ros.localisation import START_PARAMETER, Start
from explainable_nav.ros.param_table import COMPUTED, PARAMETERS
from explainable_nav.ros.params import declare_row, report_out_of_range
from explainable_nav.ros.action import ExplainedPathServer, check_action_goal
from explainable_nav.ros.path import positions_of, route_msgs
from explainable_nav.ros.plan_change import plan_change_msg
from explainable_nav.ros.planning import (ROADMAP_PARAMETERS, Planning, Settings, Snapper, Solved, Superseded,
                                          check_patrol, check_prices_fit, check_settings, default_prices,
                                          default_profile, parameter_replan_reason, plan_change_of, roadmap_params,
                                          start_param, user_profile)
from explainable_nav.ros.profile_access import ProfileAccess, packaged_profile_dirs
from explainable_nav.ros.requests import (DONE, FAILED, INVALID_REQUEST, PREEMPTED, UNKNOWN, Outcome, Requests,
                                          failing_as, kind_of)
from explainable_nav.ros.services import SERVICE_QOS, query_group
from explainable_nav_msgs.msg import PlannerStatus
from explainable_nav_msgs.srv import CheckPreference, Explain, Prefer

REPLAN_PREFIXES = ("cost.", "alternatives.", "roadmap.", "snap_tolerance")
ACTION_START = "the action goal's start"  # the start source of an action goal with use_start


@dataclass(frozen=True)
class Request:
    """One thing to solve: the latest goal (or a re-plan of it) with the start as given, or the
    patrol (``patrol`` set: its waypoints; then there is no goal and the start is the first)."""

    plan_id: int
    goal_xy: tuple[float, float] | None
    start: str | tuple[float, float] | None
    reason: str
    patrol: tuple[str, ...] = ()
    why: ReplanReason = ReplanReason.GOAL  # a new mission, or why the same one is planned again
    start_source: str = START_PARAMETER
    supersedes: int | None = None  # the plan id this request replaced before its plan was published


class PlannerNode(ManagedNode):
    """A managed node (:mod:`~explainable_nav.ros.lifecycle`): configure reads the parameters and
    the map, activate serves the inputs, the services and the action; ``autostart`` walks both."""

    def __init__(self, recording: Recording | None = None, **kwargs: Any) -> None:
        super().__init__("planner", **kwargs)
        self._declare_parameters()
        self._given_recording = recording
        self._lock = threading.Lock()
        self._requests: Requests[Request] = Requests()  # the request lifecycle: pending, solving, waited for
        self._last_status: PlannerStatus | None = None
        self._status_lock = threading.RLock()
        self.recording = Recording(None)  # nothing is recorded until configured
        self.planning: Planning | None = None
        self._status_pub: Any = None
        self._action: ExplainedPathServer | None = None
        self._active = False
        self._health = Health()
        self._forget()
        self.add_pre_set_parameters_callback(report_out_of_range(self._error))
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._guard(self._parameters_set, "parameters"))
        self.autostart()

    def _forget(self) -> None:
        """The state a configure starts from (and a cleanup returns to)."""
        self._grids: dict[str, Any] = {}
        self._roadmap_dirty = False
        self._rebuilding = False  # a new roadmap is built and not yet compared: its re-plan may follow
        self._changed_grids: set[str] = set()  # grids received since the last rebuild
        self._map_since: float | None = None  # when the map came while masks were still awaited (mask_wait)
        self._navmap: NavMap | None = None
        self._snapper: Snapper | None = None
        self._start = Start(self._start_param(self._p("start")))
        self._pose_errors = localisation.ErrorOnce()
        self._same_pose = localisation.SamePose()
        self._goal: tuple[float, float] | None = None
        self._patrol: tuple[str, ...] = tuple(self._p("patrol"))
        self._solved: Solved | None = None
        self._route: AnnouncedRoute | None = None  # where the announced goal plan may take the robot
        self._arrived = False  # a followed pose reached the goal: the mission is done, poses re-plan nothing
        self._earlier: collections.deque[Solved] = collections.deque(maxlen=prefer.HISTORY)  # for Prefer.earlier
        self._context_key: Any = None

    # --- lifecycle ------------------------------------------------------------------------
    def _configure(self) -> None:
        self._forget()
        constants = DomainConstants.load(self._p("domain_file") or None)
        self._profiles = ProfileAccess(packaged_profile_dirs() + self._profile_dirs, self._p("profile_max_bytes"))
        self.planning = Planning(constants, self._settings_from_params())
        if self._p("map_file"):
            self._set_navmap(load_map(self._p("map_file"), self._roadmap_params()))
            check_prices_fit(self.planning.settings, self._navmap, constants)  # as when set later
        self._patrol = check_patrol(self._patrol, self._navmap)  # a bad value at start-up: the node does not start
        # Opened once the configuration is known to be good: a bad file leaves no empty recording.
        self.recording = self._given_recording or Recording.open(self._p("record"), self._p("record_dir"), "planner")
        self.recording.report_errors_to(self._error)  # a full disk: one ERROR status, planning goes on

        self._io = ReentrantCallbackGroup()
        self._solver = MutuallyExclusiveCallbackGroup()
        self._status_pub = self.create_publisher(PlannerStatus, names.STATUS, LATCHED)
        self._plan_pub = self.create_publisher(convert.xmsg.Explanation, names.PLAN, LATCHED)
        self._change_pub = self.create_publisher(convert.xmsg.PlanChange, names.PLAN_CHANGE, LATCHED)
        self._context_pub = self.create_publisher(convert.xmsg.Context, names.CONTEXT, LATCHED)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS, 10)
        self._wake = self.create_guard_condition(self._guard(self._work, "planning"), callback_group=self._solver)
        # Made here, served only while active (Nav2's planner server does the same): goals sent
        # to an inactive planner are refused, not lost.
        self._action = ExplainedPathServer(self, self._submit_action_goal, self._requests.cancel, self._fill_result,
                                           lambda: self._active and self.context.ok(), self._io)
        self.recording.record(self._topic(names.PARAMETERS), String(data=json.dumps(
            {"initial": True, "parameters": {n: p.value for n, p in self.get_parameters_by_prefix("").items()}},
            sort_keys=True, default=list)), 10)
        self.get_logger().debug(f"configured (map: {self._map_source()}); not serving until activated")
        if self.recording.path:
            self.get_logger().info(f"recording to {self.recording.path}")

    def _activate(self) -> None:
        if not self._p("map_file"):
            for key, topic in (("map", "map_topic"), ("area_mask", "area_mask_topic"),
                               ("density_mask", "density_mask_topic")):
                self.serve(self.create_subscription(OccupancyGrid, self._p(topic),
                                                    self._guard(self._grid_callback(key, self._topic(topic)), key),
                                                    LATCHED, callback_group=self._io))
        self.serve(self.create_subscription(PoseStamped, self._p("goal_topic"), self._guard(self._on_goal, "goal_pose"),
                                            GOALS, callback_group=self._io))
        self.serve(self.create_subscription(PoseWithCovarianceStamped, self._p("initialpose_topic"),
                                            self._guard(self._on_initialpose, "initialpose"), EVENTS,
                                            callback_group=self._io))
        if self._p("pose_topic"):
            pose_class, pose_qos = localisation.pose_type(self._p("pose_type"))
            # AMCL's latched pose and a default-QoS publisher's both reach the node; the
            # transient-local one's "incompatible QoS" with the latter is expected, not logged.
            quiet = SubscriptionEventCallbacks(incompatible_qos=lambda event: None)
            for qos in localisation.subscription_qos(pose_qos):
                self.serve(self.create_subscription(pose_class, self._p("pose_topic"),
                                                    self._guard(self._on_pose, "pose"), qos,
                                                    callback_group=self._io, event_callbacks=quiet))
        queries = query_group()  # one query computes at a time; the others wait their turn, none is dropped
        warn, alive = self.get_logger().warning, self.context.ok
        for srv, name, what, handler in ((Explain, names.WHY_NOT, "why_not", self._on_why_not),
                                         (CheckPreference, names.PLANNER_CHECK_PREFERENCE, "check_preference",
                                          self._on_check_preference),
                                         (Prefer, names.PLANNER_PREFER, "prefer", self._on_prefer)):
            self.serve(self.create_service(srv, name, guarded_service(warn, what, handler, alive),
                                           qos_profile=SERVICE_QOS, callback_group=queries))
        self.serve(PlannerAsk(self, queries, lambda: PlannerView(
            self._solved, dict(self._grids), self._roadmap_params(), self.planning, float(self._p("snap_tolerance")),
            self._p("frame_id"), f"send a goal on {self._topic('goal_topic')} first", self._navmap, self._start.where)))
        self.serve(self.create_timer(1.0, self._guard(self._heartbeat, "heartbeat"), callback_group=self._io))
        self.serve(self.create_timer(1.0, self._guard(self._publish_diagnostics, "diagnostics"),
                                     callback_group=self._io))
        self._active = True
        self._status(PlannerStatus.IDLE, f"waiting for a goal on {self._topic('goal_topic')} (map: {self._map_source()})")
        self.announce(
            f"active: goals on {self._topic('goal_topic')} and the action "
            f"{self.resolve_topic_name(names.COMPUTE_EXPLAINED_PATH)}; plans on {self._topic(names.PLAN)}; "
            f"services {self.resolve_service_name(names.WHY_NOT)}, ~/check_preference, ~/prefer, ~/ask; "
            f"map: {self._map_source()}")
        if self._patrol and self._navmap is not None:
            with self._lock:
                self._new_request(None, f"patrol {', '.join(self._patrol)}", ReplanReason.PATROL)
            self._wake.trigger()

    def _deactivate(self) -> None:
        self._active = False  # a waiting action goal is aborted; the plan, map and latched outputs stay
        self._status(PlannerStatus.IDLE, "inactive: not serving goals, poses or queries until activated")

    def _cleanup(self) -> None:
        self._active = False
        self._requests.next_id()  # a running solve stops at its next stage and publishes nothing
        if self._action is not None:
            self._action.destroy()
            self._action = None
        for name in ("_status_pub", "_plan_pub", "_change_pub", "_context_pub", "_diagnostics_pub"):
            pub = getattr(self, name, None)
            if pub is not None:
                self.destroy_publisher(pub)
                setattr(self, name, None)
        if getattr(self, "_wake", None) is not None:
            self.destroy_guard_condition(self._wake)
            self._wake = None
        self.recording.close()
        self.recording, self.planning = Recording(None), None
        self._forget()

    def _map_source(self) -> str:
        return self._p("map_file") or f"{self._topic('map_topic')} + masks"

    # --- parameters ---------------------------------------------------------------------
    def _declare_parameters(self) -> None:
        """Every parameter from the one table (ros/param_table.py); only the defaults that depend on
        the installation are computed here: the profile's prices and order, the profile folders."""
        profile: Any = None
        self._profile_dirs: list[str] = []
        for name, row in PARAMETERS["planner"].items():
            if row.default is not COMPUTED:
                declare_row(self, "planner", name)
                continue
            if profile is None:  # profile_file comes before these rows
                profile = (load_profile(self._p("profile_file")) if self._p("profile_file") else default_profile()) \
                    or False
            if name.startswith("cost."):
                default = float(default_prices(profile or None).get(name.split(".", 1)[1], 0.0))
            elif name == "alternatives.order":
                default = ",".join(profile.order) if profile else ""
            else:  # profile_dirs: the packaged folder's path, so that a parameter dump has a value
                self._profile_dirs = declare_row(self, "planner", name, [str(d) for d in packaged_profile_dirs()])
                continue
            declare_row(self, "planner", name, default)

    def _p(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _settings_from_params(self, overrides: dict[str, Any] | None = None) -> Settings:
        v = {n: self._p(n) for n in [f"cost.{q}" for q in QA_NAMES] + ["alternatives.order", "alternatives.time_limit"]}
        v.update(overrides or {})
        return check_settings({q: v[f"cost.{q}"] for q in QA_NAMES}, v["alternatives.order"],
                              v["alternatives.time_limit"])

    def _roadmap_params(self, overrides: dict[str, Any] | None = None) -> RoadmapParams:
        v = {n: self._p(n) for n in ROADMAP_PARAMETERS}
        v.update(overrides or {})
        return roadmap_params(v)

    _start_param = staticmethod(start_param)

    def _validate_parameters(self, params: list) -> SetParametersResult:
        changes = {p.name: p.value for p in params}
        try:
            settings = self._settings_from_params(changes)
            with self._lock:
                nav = self._navmap
            if nav is not None:  # the whole set of prices on this map, not each alone
                check_prices_fit(settings, nav, self.planning.constants)
            if any(n.startswith("roadmap.") for n in changes):
                self._roadmap_params(changes)
            if "snap_tolerance" in changes:
                tol = changes["snap_tolerance"]
                if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not tol > 0:
                    raise ModelError(f"snap_tolerance: {tol!r} must be a number of metres > 0")
            if "patrol" in changes:
                with self._lock:
                    nav = self._navmap
                check_patrol(changes["patrol"], nav)
            if "start" in changes:
                start = self._start_param(changes["start"])
                if isinstance(start, str) and self._navmap is not None:
                    self._navmap.require(start, "start")
                elif isinstance(start, tuple) and self._snapper is not None:
                    tolerance = float(changes.get("snap_tolerance", self._p("snap_tolerance")))
                    self._snapper.snap(*start, tolerance, "start")
        except Exception as exc:  # noqa: BLE001 - any bad value is a rejection with its reason, never a crash
            self._error(failure_reason(exc))
            return SetParametersResult(successful=False, reason=failure_reason(exc))
        return SetParametersResult(successful=True)

    def _parameters_set(self, params: list) -> None:
        if self.planning is None:  # unconfigured: configure reads them
            return
        changes = {p.name: p.value for p in params}
        self.recording.record(self._topic(names.PARAMETERS), String(data=json.dumps(
            {"initial": False, "parameters": changes}, sort_keys=True, default=list)), 10)
        self.planning.settings = self._settings_from_params()
        with self._lock:
            if "start" in changes:
                start = Start(self._start_param(changes["start"]))
                if start.where is not None or self._start.source == START_PARAMETER:
                    self._start = start  # an emptied start keeps the pose that came after it
            if "patrol" in changes:
                self._patrol = tuple(changes["patrol"])
            if any(n.startswith("roadmap.") for n in changes) and self._grids:
                self._roadmap_dirty = True
            mission = self._patrol or self._goal is not None
            replan = mission and any(n.startswith(REPLAN_PREFIXES) or n in ("start", "patrol") for n in changes)
            if replan:
                self._new_request(self._goal, f"re-plan after setting {', '.join(sorted(changes))}",
                                  parameter_replan_reason(changes, bool(self._patrol)))
            elif "patrol" in changes:
                self._requests.next_id()  # a patrol still being solved is not published any more
                self._status(PlannerStatus.IDLE, f"patrol cleared: waiting for a goal on {self._topic('goal_topic')}")
        if replan or self._roadmap_dirty:
            self._wake.trigger()

    # --- inputs ---------------------------------------------------------------------------
    def _guard(self, callback, what: str):
        """A callback that turns any unexpected exception into an error status: the node keeps
        serving (one raised at shutdown, a publish on a context Ctrl-C closed, is not an error)."""
        return guarded(self._error, what, callback, self.context.ok)

    def _grid_callback(self, key: str, topic: str):
        def callback(msg: OccupancyGrid) -> None:
            self.recording.record(topic, msg, LATCHED)
            try:
                grid = convert.grid_from_msg(msg, name=key)
                if grid.frame_id.lstrip("/") != self._p("frame_id"):
                    raise FrameError(f"{key}: frame '{clip(grid.frame_id)}' is not '{self._p('frame_id')}'; "
                                     f"publish the grid in the '{self._p('frame_id')}' frame")
            except InputError as exc:  # a bad grid (ModelError) or one in another frame
                self._error(str(exc))
                return
            with self._lock:
                self._grids[key] = grid
                self._changed_grids.add(key)
                self._roadmap_dirty = self._grids_ready()
            self._wake.trigger()
        return callback

    def _missing_masks(self) -> list[str]:
        """Caller holds the lock. The masks not received yet."""
        return [k for k in ("area_mask", "density_mask") if k not in self._grids]

    def _grids_ready(self) -> bool:
        """Caller holds the lock. Whether to build the roadmap now: the map is here and, for the
        first roadmap, every mask too or ``mask_wait`` seconds have passed since the map came (one
        build with every mask, not one per grid, and no goal planned without a mask on its way)."""
        if "map" not in self._grids:
            return False
        if self._navmap is not None or not self._missing_masks() or float(self._p("mask_wait")) <= 0:
            return True
        if self._map_since is None:
            self._map_since = time.monotonic()
        return time.monotonic() - self._map_since >= float(self._p("mask_wait"))

    def _waiting_for_masks(self) -> bool:
        """Caller holds the lock. The first roadmap is held back for a mask (mask_wait)."""
        return self._navmap is None and "map" in self._grids and not self._roadmap_dirty and not self._grids_ready()

    def _mask_wait_status(self) -> None:
        """While the first roadmap waits for masks: build once the wait is over, else say which masks."""
        with self._lock:
            if self._navmap is not None or "map" not in self._grids or self._roadmap_dirty:
                return
            missing = self._missing_masks()
            ready = self._grids_ready()
            if ready:
                self._roadmap_dirty = True
            left = float(self._p("mask_wait")) - (time.monotonic() - (self._map_since or time.monotonic()))
        if ready:
            self._wake.trigger()
        elif missing:
            topics = ", ".join(f"{k} on {self._topic(k + '_topic')}" for k in missing)
            self._status(PlannerStatus.IDLE, f"waiting for {topics} before building the roadmap "
                         f"({max(left, 0.0):.0f} s more, then without it: mask_wait)")

    def _topic(self, name: str) -> str:
        """The resolved name of a topic parameter (or of a name) in this node's namespace."""
        return self.resolve_topic_name(self._p(name) if name.endswith("_topic") else name)

    def _on_goal(self, msg: PoseStamped) -> None:
        self.recording.record(self._topic("goal_topic"), msg, EVENTS)
        try:
            xy = convert.pose_xy(msg.pose, msg.header.frame_id, self._p("frame_id"), "goal_pose")
        except InputError as exc:
            self._error(str(exc))
            return
        try:
            self._accept_goal(xy)
        except ModelError as exc:
            self._error(str(exc))

    def _accept_goal(self, xy: tuple[float, float], start: tuple[float, float] | None = None,
                     on_end: Any = None, on_progress: Any = None) -> Request:
        """A goal from ``goal_pose`` or the action: the new request (it supersedes the one before);
        ``start`` for this goal only (else the latest start); refused while on a patrol."""
        with self._lock:
            patrol = self._patrol
            if not patrol:
                self._goal, self._arrived = xy, False
                req = self._new_request(xy, f"goal ({xy[0]:.2f}, {xy[1]:.2f})", ReplanReason.GOAL, start,
                                        on_end, on_progress)
        if patrol:
            with failing_as(INVALID_REQUEST):
                raise ModelError(f"goal_pose: the planner is on a patrol ({', '.join(patrol)}); set the parameter "
                                 "patrol to [] to send goals")
        # A burst of goals: say which plan this one replaces before it was published.
        note = f"; supersedes plan {req.supersedes} (not published)" if req.supersedes else ""
        self._status(PlannerStatus.SOLVING, f"received {req.reason}; start: {self._start_of(req).describe()}{note}",
                     0.0, req.plan_id)
        self._wake.trigger()
        return req

    def _submit_action_goal(self, goal: Any, on_end: Any, on_progress: Any) -> int:
        """An action goal, checked (a refusal names the field), through the path of ``goal_pose``."""
        frame = self._p("frame_id")
        with failing_as(INVALID_REQUEST):
            check_action_goal(goal)
            xy = convert.pose_xy(goal.goal.pose, goal.goal.header.frame_id, frame, "goal")
            start = convert.pose_xy(goal.start.pose, goal.start.header.frame_id, frame, "start") \
                if goal.use_start else None
        return self._accept_goal(xy, start, on_end, on_progress).plan_id

    def _fill_result(self, outcome: Outcome, goal: Any, result: Any) -> None:
        """A solved goal's result: the dense path, each leg's speed, the explanation as published
        (with its words when the goal names a style)."""
        solved, msg = outcome.solved, outcome.explanation
        header = msg.header
        result.path, result.speeds = route_msgs(msg.solution, positions_of(solved.navmap), header, msg.plan_id,
                                                float(self._p("path_resolution")))
        if goal.style:
            context = convert.parse_context(json.loads(convert.context_of(solved, self._p("frame_id"),
                                                                          lattice=not self._p("map_file"))))
            msg = copy.copy(msg)
            msg.style, msg.text = goal.style, convert.explanation_text(msg, context, goal.style)
        result.explanation = msg

    def _on_initialpose(self, msg: PoseWithCovarianceStamped) -> None:
        topic = self._topic("initialpose_topic")
        self.recording.record(topic, msg, EVENTS)
        try:
            xy = convert.pose_xy(msg.pose.pose, msg.header.frame_id, self._p("frame_id"), "initialpose")
            with self._lock:
                snapper = self._snapper
            if snapper is not None:  # refuse a start off the roadmap now, not at the next goal
                snapper.snap(*xy, float(self._p("snap_tolerance")), "initialpose")
        except InputError as exc:
            self._error(str(exc))
            return
        with self._lock:
            self._start = Start(xy, topic)
        self._status(PlannerStatus.IDLE, f"start set to ({xy[0]:.2f}, {xy[1]:.2f}) from {topic}")

    def _on_pose(self, msg: Any) -> None:
        """The robot's pose: the start of the next goal, and a re-plan of the current one from here
        when the robot left its announced route (:meth:`_off_route`). Not recorded (it may come at
        50 Hz): each request's record holds the start it was planned from."""
        if self._same_pose.seen(msg):  # the other pose subscription's copy
            return
        topic = self._topic("pose_topic")
        try:
            xy = convert.pose_xy(*localisation.pose_of(msg), self._p("frame_id"), topic.lstrip("/"))
            with self._lock:
                snapper = self._snapper
            localisation.on_roadmap(snapper, xy, float(self._p("snap_tolerance")), topic)  # the start stays
        except InputError as exc:
            if self._pose_errors.first(str(exc)):
                self._error(str(exc))
            return
        self._pose_errors.first(None)
        with self._lock:
            self._start = Start(xy, topic)
            off = self._off_route(xy)
            req = None if off is None else self._new_request(
                self._goal, f"re-plan from {off}, off the announced route", ReplanReason.POSE)
        if req is not None:
            self._status(PlannerStatus.SOLVING, f"received {req.reason}; start: {self._start_of(req).describe()}",
                         0.0, req.plan_id)
            self._wake.trigger()

    def _off_route(self, xy: tuple[float, float]) -> str | None:
        """Caller holds the lock. The location the robot is at when it left the announced goal route
        (pushed off it), else None. Only the route announced for the current goal and roadmap
        counts: nothing re-plans on a patrol, while a request waits or is solved (the route being
        planned is not announced yet: one re-plan per excursion), before a pending rebuild, or once
        the robot reached the goal. The re-plan's own route starts here, so the poses after it are on it."""
        tolerance = min(float(self._p("off_route_tolerance")), float(self._p("snap_tolerance")))
        route, solved = self._route, self._solved
        if (tolerance <= 0 or route is None or solved is None or self._patrol or self._goal is None
                or self._arrived or self._requests.busy
                or self._roadmap_dirty or self._rebuilding):
            return None
        where, here = route.locate(*xy, tolerance)
        if where is Whereabouts.AT_GOAL:
            self._arrived = True
        return here if where is Whereabouts.OFF_ROUTE else None

    @staticmethod
    def _start_of(req: Request) -> Start:
        return Start(req.start, req.start_source)

    def _new_request(self, goal: tuple[float, float] | None, reason: str, why: ReplanReason,
                     start: tuple[float, float] | None = None, on_end: Any = None, on_progress: Any = None) -> Request:
        """Caller holds the lock. A new plan id supersedes whatever is being solved; while a patrol
        is set, the request is the patrol. Each request starts from ``start`` or else the latest
        start; ``why``: a new mission, or why the same one is planned again."""
        where, source = (start, ACTION_START) if start is not None else (self._start.where, self._start.source)
        r = self._requests.submit(lambda plan_id, superseded: Request(
            plan_id, None if self._patrol else goal, where, reason, self._patrol, why, source,
            supersedes=superseded), on_end, on_progress)
        self.recording.record(self._topic(names.REQUESTS), String(data=json.dumps(
            {"plan_id": r.plan_id, "goal": list(r.goal_xy) if r.goal_xy else None, "start": r.start,
             "start_source": r.start_source, "patrol": list(r.patrol), "reason": reason, "why": why.value,
             "replan": why.value if why.is_replan else ""})), 10)
        return r

    # --- solving (the solver callback group) -----------------------------------------------
    def _work(self) -> None:
        with self._lock:
            rebuild, self._roadmap_dirty = self._roadmap_dirty, False
            self._rebuilding = rebuild
            changed, self._changed_grids = self._changed_grids, set()
            grids = dict(self._grids)
            had_map = self._navmap
            if not rebuild and self._requests.peek() is not None and self._waiting_for_masks():
                req = None  # left pending: planned once the masks (or the end of mask_wait) build the roadmap
            else:
                req = self._requests.take()
        replan = None
        if rebuild and self._rebuild(grids) and req is None:
            with self._lock:
                if not self._requests.pending():
                    req = replan = self._replan_on_new_roadmap(had_map, changed)
                    self._requests.take()  # taken here, not by the next _work
        if rebuild:
            with self._lock:
                self._rebuilding = False
        if replan is not None:
            self._status(PlannerStatus.SOLVING, f"re-planning {req.reason}", 0.0, req.plan_id)
        if req is not None:
            self._solve(req)

    def _replan_on_new_roadmap(self, before: NavMap | None, changed: set[str]) -> Request | None:
        """Caller holds the lock. The active mission (a patrol, or the last goal) planned again on a
        roadmap that really differs from ``before`` (a republished identical map re-plans nothing).
        On the first roadmap it is planned anew (a goal that came before any map failed), not a re-plan."""
        if not self._patrol and self._goal is None:
            return None
        if before is not None and same_map(before, self._navmap):
            return None
        what = f"patrol {', '.join(self._patrol)}" if self._patrol else \
            f"goal ({self._goal[0]:.2f}, {self._goal[1]:.2f})"
        if before is None:
            why = ReplanReason.PATROL if self._patrol else ReplanReason.GOAL
        else:
            # only masks received: a mask change; the floor map (or a rebuild with no new grid): the map
            why = ReplanReason.MASK if changed and "map" not in changed else ReplanReason.MAP
        return self._new_request(self._goal, f"{what} on the new roadmap", why)

    def _rebuild(self, grids: dict[str, Any]) -> bool:
        try:
            nav = build_roadmap(grids["map"], self._roadmap_params(), grids.get("area_mask"), grids.get("density_mask"),
                                name="roadmap", memory_budget=int(self._p("roadmap.memory_budget_mb")) * 2 ** 20,
                                budget_name="roadmap.memory_budget_mb")
        except Exception as exc:  # noqa: BLE001 - an absurd grid (resolution 1e30) is an ERROR status, not an exit
            self._error(failure_reason(exc) if isinstance(exc, ExplainableNavError) else f"roadmap: {failure_reason(exc)}")
            return False
        self._set_navmap(nav)
        masks = ", ".join(k for k in ("area_mask", "density_mask") if k in grids) or "no masks"
        self._status(PlannerStatus.IDLE, f"roadmap ready: {len(nav.ids)} locations, "
                     f"{nav.graph.number_of_edges()} corridors ({masks})", 0.0, self._requests.plan_id)
        return True

    def _set_navmap(self, nav: NavMap) -> None:
        with self._lock:
            self._navmap, self._snapper = nav, Snapper(nav)
        self._health.map_set(self._now(), self._map_source())

    def _current(self, plan_id: int) -> bool:
        return self._requests.current(plan_id)

    def _solve(self, req: Request) -> None:
        """Solve ``req`` and publish its plan; whatever happens, its waiter hears the outcome."""
        outcome = Outcome(PREEMPTED, req.plan_id, "a newer request replaced it")
        try:
            outcome = self._solve_and_publish(req)
        finally:
            self._requests.finish(req.plan_id, outcome)

    def _solve_and_publish(self, req: Request) -> Outcome:
        with self._lock:
            nav, snapper = self._navmap, self._snapper

        def progress(fraction: float, text: str) -> None:
            self._status(PlannerStatus.SOLVING, text, fraction, req.plan_id)
            self._requests.progress(req.plan_id, fraction, text)

        def cancelled() -> bool:
            return not self._current(req.plan_id)

        stopped = Outcome(PREEMPTED, req.plan_id, "a newer request replaced it")
        try:
            if nav is None:
                raise ServiceUnavailable(f"no map yet: publish {self._topic('map_topic')} (and the masks) or set map_file")
            if req.patrol:
                solved = self.planning.solve_patrol(nav, req.patrol, req.plan_id, progress, cancelled)
                what = "patrol " + " -> ".join(req.patrol + req.patrol[:1])
            else:
                solved = self._solve_goal(nav, snapper, req, progress, cancelled)
                what = f"{solved.mission.start} -> {solved.mission.goal}"
        except Superseded:
            return stopped
        except ExplainableNavError as exc:
            self._failed(req, str(exc))
            return Outcome(FAILED, req.plan_id, str(exc), kind_of(exc))
        except Exception as exc:  # noqa: BLE001 - the node must keep serving; one line says what broke
            self.get_logger().debug(traceback.format_exc())
            message = f"internal error while planning: {type(exc).__name__}: {exc}"
            self._failed(req, message)
            return Outcome(FAILED, req.plan_id, message, UNKNOWN)
        if not self._current(req.plan_id):
            return stopped
        route = None if req.patrol else self._announced_route(solved)
        with self._lock:
            if self._solved is not None:
                self._earlier.append(self._solved)
            announced, self._solved, self._route = self._solved, solved, route
        if req.why.is_replan and announced is not None:
            self._publish_change(announced, solved, req.why)
        msg = self._publish_plan(solved, req, what)
        return Outcome(DONE, req.plan_id, solved=solved, explanation=msg)

    def _announced_route(self, solved: Solved) -> AnnouncedRoute | None:
        """Where the plan may take the robot, for :meth:`_off_route`; None (no pose re-plans) if it
        cannot be told: the plan is published all the same."""
        try:
            return AnnouncedRoute.of(solved.problem, solved.contrast.solution)
        except Exception as exc:  # noqa: BLE001 - a plan without this check still is a plan
            self.get_logger().error(f"plan {solved.plan_id}: its route cannot be followed for poses off it, "
                                    f"so none re-plans: {failure_reason(exc)}")
            return None

    def _failed(self, req: Request, message: str) -> None:
        """The current request has no plan: the last one is stale (the explainer clears its path on
        this ERROR, whose plan id is newer than the plan it shows)."""
        if not self._current(req.plan_id):
            return
        with self._lock:
            self._solved, self._route = None, None
        self._error(f"{req.reason}: {message}" if req.why in (ReplanReason.MAP, ReplanReason.MASK) else message,
                    req.plan_id)

    def _publish_plan(self, solved: Solved, req: Request, what: str) -> Any:
        """Publish a solved request (and return its explanation); ``req.why`` says whether it is a
        new goal or a re-plan, and why."""
        self._publish_context(solved)
        msg = self._explanation(solved, solved.contrast)
        self._publish(self._plan_pub, msg, LATCHED)
        c = solved.contrast
        self._health.solved(self._now(), solved.plan_id, solved.seconds, all(a.proven_optimal for a in c.alternatives))
        replanned = f" (re-planned: {req.why.says})" if req.why.is_replan else ""
        self._status(PlannerStatus.DONE, f"{what}: {len(c.alternatives)} alternatives in "
                     f"{solved.seconds * 1000:.0f} ms; start: {self._start_of(req).describe()}{replanned}", 1.0,
                     req.plan_id)
        return msg

    def _solve_goal(self, nav: NavMap, snapper: Snapper, req: Request, progress: Any, cancelled: Any) -> Solved:
        start, goal = snapper.endpoints(req.start, req.goal_xy, float(self._p("snap_tolerance")),
                                        self._topic("initialpose_topic"))
        with saying_why_unreachable(dict(self._grids), self._roadmap_params(), self.planning, start, goal):
            return self.planning.solve(nav, start, goal, req.plan_id, progress, cancelled=cancelled)

    def _publish_change(self, announced: Solved, solved: Solved, reason: ReplanReason) -> None:
        """Why the plan changed, when the same mission was re-planned (a new goal is explained anew).
        Published before the new plan and delivered first: the two come on separate topics, whose
        order DDS does not keep, and a change that came after a newer plan would be said late."""
        try:
            change = plan_change_of(announced, solved, reason, lattice=not self._p("map_file"))
        except Exception as exc:  # noqa: BLE001 - the new plan is out; a failed contrast is one log line
            self.get_logger().error(f"plan {solved.plan_id}: cannot contrast it with plan {announced.plan_id}: "
                                    f"{failure_reason(exc)}")
            return
        if change is None:
            return
        header = Header(frame_id=self._p("frame_id"), stamp=self.get_clock().now().to_msg())
        msg = plan_change_msg(change, solved.mdp.qas, announced.navmap, solved.navmap,
                              criterion=solved.mdp.criterion.value, per=solved.problem.per, header=header)
        self._publish(self._change_pub, msg, LATCHED)
        self._change_pub.wait_for_all_acked(Duration(seconds=2.0))

    @staticmethod
    def _position(nav: NavMap):
        def position(loc: str):
            return (nav.location(loc).x, nav.location(loc).y) if loc in nav.graph else None
        return position

    def _explanation(self, solved: Solved, contrast: Contrast) -> Any:
        position = self._position(solved.navmap)
        header = Header(frame_id=self._p("frame_id"), stamp=self.get_clock().now().to_msg())
        return convert.solved_msg(solved, contrast, header=header, position=position)

    def _publish_context(self, solved: Solved) -> None:
        """Publish the context when it differs from the last one (it changes with the map or settings)."""
        data = json.loads(convert.context_of(solved, self._p("frame_id"), lattice=not self._p("map_file")))
        key = {k: v for k, v in data.items() if k != "plan_id"}
        if key == self._context_key:
            return
        header = Header(frame_id=self._p("frame_id"), stamp=self.get_clock().now().to_msg())
        self._publish(self._context_pub, context_msg(data, header), LATCHED)
        self._context_key = key
        # The plan that follows needs this context: let it reach the subscribers first.
        self._context_pub.wait_for_all_acked(Duration(seconds=2.0))

    # --- queries (served on the io group, beside a running solve) -----------------------------
    def _latest(self) -> Solved:
        with self._lock:
            solved = self._solved
        if solved is None:
            raise ServiceUnavailable(f"no plan yet; send a goal on {self._topic('goal_topic')} first")
        return solved

    def _on_why_not(self, request: Any, response: Any) -> Any:
        try:
            solved = self._latest()
            contrast, result = self.planning.why_not(solved, request.why_not_qa, float(request.why_not_amount))
            status = result.status.value
            response.explanation = self._explanation(solved, contrast)
            response.success = True
            response.message = f"why not {request.why_not_qa} -{request.why_not_amount:g}: {status}"
        except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back to the caller
            response.success, response.message = False, failure_reason(exc)
            self.get_logger().warning(f"why_not: {response.message}")
        return response

    def _on_check_preference(self, request: Any, response: Any) -> Any:
        try:
            solved = self._latest()
            # a caller names a file: only a regular, small one in an allowed directory is read
            profile_file = str(self._profiles.resolve(request.profile_file)) if request.profile_file else ""
            profile = user_profile(list(request.qa_names), list(request.weights), profile_file)
            check = self.planning.check_preference(solved, profile)
            position = self._position(solved.navmap)
            user = check.user  # costs and values in stated units: totals, or per round for a patrol
            response.aligned = bool(check.aligned)
            response.score = float(user.cost(check.robot))
            response.gain = max(0.0, float(check.gain["cost"]))
            response.best = convert.plan_msg(user.mdp, check.best, position, user.values, user.cost)
            response.robot = convert.plan_msg(user.mdp, check.robot, position, user.values, user.cost)
            response.success = True
            response.message = (f"{'aligned' if check.aligned else 'not aligned'}: best cost / robot plan's cost "
                                f"= {check.score:.6g} under the user's profile")
        except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back to the caller
            response.success, response.message = False, failure_reason(exc)
            self.get_logger().warning(f"check_preference: {response.message}")
        return response

    def _on_prefer(self, request: Any, response: Any) -> Any:
        with self._lock:
            solved, earlier = self._solved, list(self._earlier)
        return prefer.answer(solved, request, response, earlier, current=dict(self.planning.settings.prices),
                             apply_allowed=bool(self._p("prefer_apply")))

    # --- outputs ----------------------------------------------------------------------------
    def _publish(self, pub: Any, msg: Any, qos: Any) -> None:
        pub.publish(msg)
        self.recording.record(pub.topic_name, msg, qos)  # resolved: the namespace is in the recording

    def _status(self, state: int, message: str, progress: float = 0.0, plan_id: int | None = None) -> None:
        if self._status_pub is None:  # unconfigured: the log has it
            return
        msg = PlannerStatus(header=Header(frame_id=self._p("frame_id"), stamp=self.get_clock().now().to_msg()),
                            state=state, progress=float(progress),
                            plan_id=self._requests.plan_id if plan_id is None else int(plan_id), message=message)
        with self._status_lock:  # the heartbeat must not repeat a SOLVING after its DONE
            self._last_status = msg
            self._publish(self._status_pub, msg, LATCHED)
        if state in (PlannerStatus.DONE, PlannerStatus.ERROR):
            # The latched writer keeps one sample: a client that reacts at once (the next goal's
            # SOLVING) would replace an outcome a slower reader, the explainer, has not taken yet.
            self._status_pub.wait_for_all_acked(Duration(seconds=1.0))

    def _heartbeat(self) -> None:
        """While a long constrained solve runs, say every second that the planner is still solving;
        while the first roadmap waits for a mask, say which (and build once mask_wait is over)."""
        self._mask_wait_status()
        with self._status_lock:
            last = self._last_status
            if last is not None and last.state == PlannerStatus.SOLVING and self._current(last.plan_id):
                self._status(PlannerStatus.SOLVING, last.message, last.progress, last.plan_id)

    def _error(self, message: str, plan_id: int | None = None) -> None:
        message = clip(message, MESSAGE_LIMIT)  # an echoed 1 MB name is not a 1 MB status
        self.get_logger().error(message)
        self._health.failed(self._now(), message)
        self._status(PlannerStatus.ERROR, message, 0.0, plan_id)

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _publish_diagnostics(self) -> None:
        header = Header(stamp=self.get_clock().now().to_msg())
        status = status_of(self._health, self._now(), self.get_fully_qualified_name())
        self._diagnostics_pub.publish(DiagnosticArray(header=header, status=[status]))

    def close(self) -> None:
        self._requests.close()  # a running solve stops at its next stage and publishes nothing; waiters hear why
        self.recording.close()


def main(args: list[str] | None = None) -> int:
    return run_main(lambda: [PlannerNode()], args)


if __name__ == "__main__":
    raise SystemExit(main())
