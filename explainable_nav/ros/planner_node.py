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

This class wires ROS to its parts and translates messages; each part has one job:
:mod:`~explainable_nav.ros.planner_params` (the parameters, from the one table),
:mod:`~explainable_nav.ros.planner_map` (grids in, the roadmap), :mod:`~explainable_nav.ros.missions`
(what to plan, the solver's turn; :mod:`~explainable_nav.ros.requests` the lifecycle of each request),
:mod:`~explainable_nav.ros.planner_outputs` (everything published) and
:mod:`~explainable_nav.ros.planner_queries` (the query services).

    ros2 run explainable_nav planner --ros-args --params-file config/planner.yaml
"""

from __future__ import annotations

import copy
import json
import threading
from typing import Any

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from std_msgs.msg import String

from explainable_nav.core.limits import clip
from explainable_nav.errors import FrameError, InputError
from explainable_nav.navigation.change import ReplanReason
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.grid_maps import free_space_of
from explainable_nav.navigation.regions import load_regions
from explainable_nav.ros import localisation, messages, names
from explainable_nav.ros.action import ExplainedPathServer, check_action_goal
from explainable_nav.ros.common import EVENTS, GOALS, LATCHED, Recording, failure_reason, run_main
from explainable_nav.ros.diagnostics import Health
from explainable_nav.ros.guard import guarded
from explainable_nav.ros.lifecycle import ManagedNode
from explainable_nav.ros.missions import Missions, Request
from explainable_nav.ros.params import report_out_of_range
from explainable_nav.ros.path import positions_of, route_msgs
from explainable_nav.ros.questions import PlannerAsk, PlannerView
from explainable_nav.ros.words import explanation_text
from explainable_nav.ros.planner_map import MapInputs
from explainable_nav.ros.planner_outputs import PlannerOutputs
from explainable_nav.ros.planner_params import check_changes, declare_planner, roadmap_of, settings_of
from explainable_nav.ros.planner_queries import PlannerQueries
from explainable_nav.ros.planning import Planning, check_patrol, check_prices_fit, start_param
from explainable_nav.ros.profile_access import ProfileAccess, packaged_profile_dirs
from explainable_nav.ros.requests import INVALID_REQUEST, Outcome, Requests, failing_as
from explainable_nav_msgs.msg import PlannerStatus


class PlannerNode(ManagedNode):
    """A managed node (:mod:`~explainable_nav.ros.lifecycle`): configure reads the parameters and
    the map, activate serves the inputs, the services and the action; ``autostart`` walks both.
    Its parts: ``outputs``, ``maps``, ``missions`` (with ``_requests``, the lifecycle) and ``queries``."""

    def __init__(self, recording: Recording | None = None, **kwargs: Any) -> None:
        super().__init__("planner", **kwargs)
        self._profile_dirs = declare_planner(self)
        self._given_recording = recording
        self._lock = threading.Lock()  # the map's and the missions' state, read together by a re-plan
        self._requests: Requests[Request] = Requests()  # the request lifecycle: pending, solving, waited for
        self._health = Health()
        self.planning: Planning | None = None
        self._action: ExplainedPathServer | None = None
        self._wake: Any = None
        self._active = False
        self.outputs = PlannerOutputs(self, self._p, lambda: self._requests.plan_id, self._health)
        self.maps = MapInputs(self._lock, self.outputs, self._p, lambda: roadmap_of(self._p), self._topic,
                              self._map_source)
        self.missions = Missions(self._lock, self._requests, self.maps, self.outputs, self._p, self._topic,
                                 self._trigger, self.get_logger())
        self.queries = PlannerQueries(self.missions.latest, self.missions.history, self.outputs.explanation, self._p,
                                      self.get_logger().warning, self.context.ok)
        self._forget()
        self.add_pre_set_parameters_callback(report_out_of_range(self.outputs.error))
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._guard(self._parameters_set, "parameters"))
        self.autostart()

    def _forget(self) -> None:
        """The state a configure starts from (and a cleanup returns to)."""
        self.maps.forget()
        self.missions.forget(start_param(self._p("start")), tuple(self._p("patrol")))
        self._pose_errors = localisation.ErrorOnce()
        self._same_pose = localisation.SamePose()

    @property
    def recording(self) -> Recording:
        return self.outputs.recording

    # --- lifecycle ------------------------------------------------------------------------
    def _configure(self) -> None:
        self._forget()
        constants = DomainConstants.load(self._p("domain_file") or None)
        self.queries.profiles = ProfileAccess(packaged_profile_dirs() + self._profile_dirs, self._p("profile_max_bytes"))
        self.planning = Planning(constants, settings_of(self._p))
        self.outputs.regions = load_regions(self._p("regions_file"), "regions_file") if self._p("regions_file") else None
        if self._p("map_file"):
            self.maps.set(load_map(self._p("map_file"), roadmap_of(self._p)),
                          free_space_of(self._p("map_file"), roadmap_of(self._p)))
            check_prices_fit(self.planning.settings, self.maps.navmap, constants)  # as when set later
        # a bad value at start-up: the node does not start
        self.missions.patrol = check_patrol(self.missions.patrol, self.maps.navmap)
        self.missions.planning = self.queries.planning = self.planning
        # Opened once the configuration is known to be good: a bad file leaves no empty recording.
        recording = self._given_recording or Recording.open(self._p("record"), self._p("record_dir"), "planner")
        recording.report_errors_to(self.outputs.error)  # a full disk: one ERROR status, planning goes on
        self._io = ReentrantCallbackGroup()
        self._solver = MutuallyExclusiveCallbackGroup()
        self.outputs.open(recording)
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
        self.queries.serve(self)
        self.serve(PlannerAsk(self, self.queries.group, lambda: PlannerView(
            self.missions.solved, dict(self.maps.grids), roadmap_of(self._p), self.planning,
            float(self._p("snap_tolerance")), self._p("frame_id"), f"send a goal on {self._topic('goal_topic')} first",
            self.maps.navmap, self.missions.start.where)))
        self.serve(self.create_timer(1.0, self._guard(self._heartbeat, "heartbeat"), callback_group=self._io))
        self.serve(self.create_timer(1.0, self._guard(self.outputs.diagnostics, "diagnostics"),
                                     callback_group=self._io))
        self._active = True
        self.outputs.status(PlannerStatus.IDLE,
                            f"waiting for a goal on {self._topic('goal_topic')} (map: {self._map_source()})")
        self.announce(
            f"active: goals on {self._topic('goal_topic')} and the action "
            f"{self.resolve_topic_name(names.COMPUTE_EXPLAINED_PATH)}; plans on {self._topic(names.PLAN)}; "
            f"services {self.resolve_service_name(names.WHY_NOT)}, ~/check_preference, ~/prefer, ~/ask; "
            f"map: {self._map_source()}")
        patrol = self.missions.patrol
        if patrol and self.maps.navmap is not None:
            with self._lock:
                self.missions.new_request(None, f"patrol {', '.join(patrol)}", ReplanReason.PATROL)
            self._trigger()

    def _deactivate(self) -> None:
        self._active = False  # a waiting action goal is aborted; the plan, map and latched outputs stay
        self.outputs.status(PlannerStatus.IDLE, "inactive: not serving goals, poses or queries until activated")

    def _cleanup(self) -> None:
        self._active = False
        self._requests.next_id()  # a running solve stops at its next stage and publishes nothing
        if self._action is not None:
            self._action.destroy()
            self._action = None
        self.outputs.close()
        if self._wake is not None:
            self.destroy_guard_condition(self._wake)
            self._wake = None
        self.planning = self.missions.planning = self.queries.planning = None
        self._forget()

    def _map_source(self) -> str:
        return self._p("map_file") or f"{self._topic('map_topic')} + masks"

    def _p(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _topic(self, name: str) -> str:
        """The resolved name of a topic parameter (or of a name) in this node's namespace."""
        return self.resolve_topic_name(self._p(name) if name.endswith("_topic") else name)

    def _trigger(self) -> None:
        if self._wake is not None:
            self._wake.trigger()

    def _guard(self, callback, what: str):
        """A callback that turns any unexpected exception into an error status: the node keeps
        serving (one raised at shutdown, a publish on a context Ctrl-C closed, is not an error)."""
        return guarded(self.outputs.error, what, callback, self.context.ok)

    # --- parameters -----------------------------------------------------------------------
    def _validate_parameters(self, params: list) -> SetParametersResult:
        nav, snapper = self.maps.current()
        try:
            check_changes({p.name: p.value for p in params}, self._p, nav, snapper,
                          self.planning.constants if self.planning is not None else None)
        except Exception as exc:  # noqa: BLE001 - this callback's one guard: a rejection with its reason, never a crash
            self.outputs.error(failure_reason(exc))
            return SetParametersResult(successful=False, reason=failure_reason(exc))
        return SetParametersResult(successful=True)

    def _parameters_set(self, params: list) -> None:
        if self.planning is None:  # unconfigured: configure reads them
            return
        changes = {p.name: p.value for p in params}
        self.recording.record(self._topic(names.PARAMETERS), String(data=json.dumps(
            {"initial": False, "parameters": changes}, sort_keys=True, default=list)), 10)
        self.planning.settings = settings_of(self._p)
        if self.missions.parameters_set(changes):
            self._trigger()

    # --- inputs: each message translated, then handed on ----------------------------------
    def _grid_callback(self, key: str, topic: str):
        def callback(msg: OccupancyGrid) -> None:
            self.recording.record(topic, msg, LATCHED)
            try:
                grid = messages.grid_from_msg(msg, name=key)
                if grid.frame_id.lstrip("/") != self._p("frame_id"):
                    raise FrameError(f"{key}: frame '{clip(grid.frame_id)}' is not '{self._p('frame_id')}'; "
                                     f"publish the grid in the '{self._p('frame_id')}' frame")
            except InputError as exc:  # a bad grid (ModelError) or one in another frame
                self.outputs.error(str(exc))
                return
            self.maps.add(key, grid)
            self._trigger()
        return callback

    def _on_goal(self, msg: PoseStamped) -> None:
        self.recording.record(self._topic("goal_topic"), msg, EVENTS)
        try:
            xy = messages.pose_xy(msg.pose, msg.header.frame_id, self._p("frame_id"), "goal_pose")
            self.missions.accept_goal(xy)
        except InputError as exc:
            self.outputs.error(str(exc))

    def _submit_action_goal(self, goal: Any, on_end: Any, on_progress: Any) -> int:
        """An action goal, checked (a refusal names the field), through the path of ``goal_pose``."""
        frame = self._p("frame_id")
        with failing_as(INVALID_REQUEST):
            check_action_goal(goal)
            xy = messages.pose_xy(goal.goal.pose, goal.goal.header.frame_id, frame, "goal")
            start = messages.pose_xy(goal.start.pose, goal.start.header.frame_id, frame, "start") \
                if goal.use_start else None
        return self.missions.accept_goal(xy, start, on_end, on_progress).plan_id

    def _fill_result(self, outcome: Outcome, goal: Any, result: Any) -> None:
        """A solved goal's result: the dense path, each leg's speed, the explanation as published
        (with its words when the goal names a style)."""
        solved, msg = outcome.solved, outcome.explanation
        result.path, result.speeds = route_msgs(msg.solution, positions_of(solved.navmap), msg.header, msg.plan_id,
                                                float(self._p("path_resolution")), solved.start_pose, solved.goal_pose)
        if goal.style:
            msg = copy.copy(msg)
            msg.style, msg.text = goal.style, explanation_text(msg, self.outputs.problem_context(solved), goal.style)
        result.explanation = msg

    def _on_initialpose(self, msg: PoseWithCovarianceStamped) -> None:
        topic = self._topic("initialpose_topic")
        self.recording.record(topic, msg, EVENTS)
        try:
            xy = messages.pose_xy(msg.pose.pose, msg.header.frame_id, self._p("frame_id"), "initialpose")
            snapper = self.maps.current()[1]
            if snapper is not None:  # refuse a start off the roadmap now, not at the next goal
                snapper.snap(*xy, float(self._p("snap_tolerance")), "initialpose")
        except InputError as exc:
            self.outputs.error(str(exc))
            return
        with self._lock:
            self.missions.start = localisation.Start(xy, topic)
        self.outputs.status(PlannerStatus.IDLE, f"start set to ({xy[0]:.2f}, {xy[1]:.2f}) from {topic}")

    def _on_pose(self, msg: Any) -> None:
        """The robot's pose: the start of the next goal, and a re-plan of the current one from here
        when the robot left its announced route. Not recorded (it may come at 50 Hz): each
        request's record holds the start it was planned from."""
        if self._same_pose.seen(msg):  # the other pose subscription's copy
            return
        topic = self._topic("pose_topic")
        try:
            xy = messages.pose_xy(*localisation.pose_of(msg), self._p("frame_id"), topic.lstrip("/"))
            localisation.on_roadmap(self.maps.current()[1], xy, float(self._p("snap_tolerance")), topic)
        except InputError as exc:  # the start stays
            if self._pose_errors.first(str(exc)):
                self.outputs.error(str(exc))
            return
        self._pose_errors.first(None)
        self.missions.pose(xy, topic)

    # --- timers and the solver's turn -------------------------------------------------------
    def _heartbeat(self) -> None:
        """While a long constrained solve runs, say every second that the planner is still solving;
        while the first roadmap waits for a mask, say which (and build once mask_wait is over)."""
        if self.maps.mask_wait_status():
            self._trigger()
        self.outputs.still_solving(self._requests.current)

    def _work(self) -> None:
        self.missions.work()

    def close(self) -> None:
        self._requests.close()  # a running solve stops at its next stage and publishes nothing; waiters hear why
        self.recording.close()


def main(args: list[str] | None = None) -> int:
    return run_main(lambda: [PlannerNode()], args)


if __name__ == "__main__":
    raise SystemExit(main())
