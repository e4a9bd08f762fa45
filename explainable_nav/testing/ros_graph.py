"""Helpers for the node tests: a small floor as map_server would publish it, the nodes as separate
processes on the test run's isolated ROS domain, and a client node that plays map_server + RViz."""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid
from nav_msgs.msg import Path as NavPath
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from explainable_nav.navigation.roadmap import Grid
from explainable_nav.ros import messages
from explainable_nav.ros import names
from explainable_nav.ros.common import LATCHED
from explainable_nav.ros.names import absolute
from explainable_nav_msgs.msg import Explanation, PlannerStatus
from explainable_nav_msgs.srv import CheckPreference, Explain

RES = 0.5
START = (0.0, 0.0)
GOAL = (8.0, 0.0)
ISLAND = (4.0, 2.0)
#: A test's subscriptions: every sample kept, latched ones included.
DEEP = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)



@contextlib.contextmanager
def spinning(context: Any, *nodes: Any, threads: int = 6) -> Iterator[MultiThreadedExecutor]:
    """In-process ``nodes`` spun by an executor on a thread of its own until the block ends; then
    the executor is stopped (the nodes stay, for the caller to close and destroy)."""
    executor = MultiThreadedExecutor(num_threads=threads, context=context)
    for n in nodes:
        executor.add_node(n)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set() and context.ok():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield executor
    finally:
        stop.set()
        thread.join(timeout=10)
        executor.shutdown(timeout_sec=1.0)

def floor() -> tuple[Grid, Grid, Grid]:
    """9 m x 5 m: a dense lower corridor y in [0, 1) from x = 0 to 9, a clear semi-private upper
    corridor y in [4, 5), joined at both ends; a free island around (4, 2) that nothing reaches."""
    occ = np.full((10, 18), 100, dtype=np.int8)
    occ[0:2, :] = 0
    occ[8:10, :] = 0
    occ[:, 0:2] = 0
    occ[:, 16:18] = 0
    occ[4:6, 8:10] = 0  # the island
    area = np.full(occ.shape, -1, dtype=np.int8)
    area[8:10, 2:16] = 50  # semi-private upper corridor
    dens = np.full(occ.shape, -1, dtype=np.int8)
    dens[0:2, 2:16] = 100  # dense lower corridor
    return Grid(occ, RES), Grid(area, RES), Grid(dens, RES)


def blocked(grid: Grid, rows: slice, cols: slice) -> Grid:
    """``grid`` with the cells ``[rows, cols]`` occupied (a corridor closed)."""
    occ = np.array(grid.data, copy=True)
    occ[rows, cols] = 100
    return Grid(occ, grid.resolution)


def start_node(module: str, log: Path, env: dict, *params: str, namespace: str = "") -> subprocess.Popen:
    args = [sys.executable, "-m", f"explainable_nav.ros.{module}", "--ros-args"]
    if namespace:
        args += ["-r", f"__ns:={namespace}"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(args, env=env, stdout=log.open("w"), stderr=subprocess.STDOUT)


def start_recording_nodes(tmp_path: Path, env: dict) -> dict[str, subprocess.Popen]:
    """A planner (``snap_tolerance`` 0.75 for the lattice of :func:`floor`) and an explainer, each
    recording to ``tmp_path/mcap``; their logs ``planner.log`` and ``explainer.log`` beside it."""
    record = ("record:=true", f"record_dir:={tmp_path / 'mcap'}")
    # one lattice (roadmap.refine 1): the tests' routes and words are those of floor()'s plain lattice
    return {"planner": start_node("planner_node", tmp_path / "planner.log", env, *record, "snap_tolerance:=0.75",
                                  "roadmap.refine:=1"),
            "explainer": start_node("explainer_node", tmp_path / "explainer.log", env, *record)}


def recorded(tmp_path: Path) -> Any:
    """The two recordings of :func:`start_recording_nodes` (after the nodes stopped), merged."""
    from explainable_nav.ros.recording import replay
    files = sorted((tmp_path / "mcap").glob("*.mcap"))
    assert len(files) == 2, files
    return replay.merge([replay.read_recording(f) for f in files])


def assert_replan_reproduces(rec: Any, explanations: int) -> None:
    """``replay --replan`` re-solves the recording into the same ``explanations`` texts."""
    from explainable_nav.ros.recording import replay
    compared, differences = replay.replan_differences(rec)
    assert compared == explanations and differences == [], replay.format_differences(rec, compared, differences)


def hear_all(node: Any, msg_type: Any, topic: str) -> list:
    """Every message on ``topic`` from now on (and the latched one), in a list that fills as the node spins."""
    out: list = []
    node.create_subscription(msg_type, topic, out.append, DEEP)
    return out


def stop_node(proc: subprocess.Popen, timeout: float = 15.0) -> int:
    """Ctrl-C, as a user would; returns the exit status."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)
            raise AssertionError(f"{proc.args[2]} did not exit within {timeout} s of SIGINT")
    return proc.returncode


def kill(procs) -> None:
    """SIGKILL the node processes still running (after a test that failed before stopping them)."""
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait(5)


def tear_down(procs: dict[str, subprocess.Popen], client: "Client") -> None:
    """Kill the node processes still running and shut the client's rclpy context down."""
    kill(procs.values())
    client.close()


class Client:
    """map_server + RViz + a service user, in the test process; ``namespace``: the robot's."""

    def __init__(self, context: Any, namespace: str = "/") -> None:
        self.namespace = namespace
        ns = lambda name: absolute(name, namespace)  # noqa: E731
        self.node = rclpy.create_node(f"test_client{namespace.replace('/', '_').rstrip('_')}", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.statuses: list[PlannerStatus] = []
        self.explanations: list[Explanation] = []
        self.texts: list[str] = []
        self.paths: list[NavPath] = []
        n = self.node
        n.create_subscription(PlannerStatus, ns(names.STATUS), self.statuses.append, DEEP)
        n.create_subscription(Explanation, ns(names.EXPLANATION), self.explanations.append, DEEP)
        n.create_subscription(String, ns(names.TEXT), lambda m: self.texts.append(m.data), DEEP)
        n.create_subscription(NavPath, ns(names.PATH), self.paths.append, DEEP)
        self.grid_pubs = {t: n.create_publisher(OccupancyGrid, ns(t), LATCHED)
                          for t in (names.MAP, names.AREA_MASK, names.DENSITY_MASK)}
        self.goal_pub = n.create_publisher(PoseStamped, ns(names.GOAL), 10)
        self.initial_pub = n.create_publisher(PoseWithCovarianceStamped, ns(names.INITIALPOSE), 10)
        self.explain = n.create_client(Explain, ns(names.EXPLAIN_SERVICE))
        self.check = n.create_client(CheckPreference, ns(names.CHECK_PREFERENCE_SERVICE))
        self.set_parameters = n.create_client(SetParameters, ns("planner/set_parameters"))

    def close(self) -> None:
        """Destroy the client node and shut its context down."""
        context = self.node.context
        self.node.destroy_node()
        rclpy.shutdown(context=context)

    def spin_until(self, done: Callable[[], Any], timeout: float, what: str) -> Any:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = done()
            if value:
                return value
            self.executor.spin_once(timeout_sec=0.05)
        raise AssertionError(f"timed out after {timeout} s waiting for {what}; statuses: "
                             f"{[(s.state, s.plan_id, s.message) for s in self.statuses[-5:]]}")

    # --- like map_server and RViz --------------------------------------------------------
    def publish_floor(self, grids: tuple[Grid, Grid, Grid]) -> None:
        for pub, grid in zip(self.grid_pubs.values(), grids):
            pub.publish(messages.grid_msg(grid, self.node.get_clock().now().to_msg()))

    def wait_roadmap(self, mark: int = 0, timeout: float = 30.0) -> PlannerStatus:
        """The first "roadmap ready" status after ``mark`` built from the map and both masks."""
        return self.spin_until(lambda: next((s for s in self.statuses[mark:] if s.message.startswith("roadmap ready")
                                             and "(area_mask, density_mask)" in s.message), None), timeout,
                               "the roadmap from the map and both masks")

    def publish_map(self, msg: OccupancyGrid) -> None:
        self.grid_pubs[names.MAP].publish(msg)

    def wait_for_subscribers(self, timeout: float = 20.0, grids: bool = True) -> None:
        self.spin_until(lambda: self.goal_pub.get_subscription_count() and self.initial_pub.get_subscription_count()
                        and (not grids or all(p.get_subscription_count() for p in self.grid_pubs.values())), timeout,
                        "the planner's subscriptions")

    def ready_on_the_floor(self) -> None:
        """The planner subscribed, the small floor published and built into a roadmap, START set."""
        self.wait_for_subscribers()
        self.publish_floor(floor())
        self.wait_roadmap()
        self.set_start(START)

    def set_start(self, xy: tuple[float, float]) -> None:
        m = PoseWithCovarianceStamped()
        m.header.frame_id = "map"
        m.header.stamp = self.node.get_clock().now().to_msg()
        m.pose.pose.position.x, m.pose.pose.position.y = xy
        m.pose.pose.orientation.w = 1.0
        mark = len(self.statuses)
        self.initial_pub.publish(m)
        self.spin_until(lambda: any(s.message.startswith("start set") for s in self.statuses[mark:]), 10,
                        "the planner to take the start")

    def send_goal(self, xy: tuple[float, float], frame: str = "map") -> int:
        """Send a goal and return the index of the first status that follows it."""
        mark = len(self.statuses)
        self.goal_pub.publish(messages.goal_pose(*xy, frame_id=frame, stamp=self.node.get_clock().now().to_msg()))
        return mark

    def next_error(self, mark: int, timeout: float = 20.0) -> PlannerStatus:
        return self.spin_until(lambda: next((s for s in self.statuses[mark:] if s.state == PlannerStatus.ERROR), None),
                               timeout, "an error status")

    def first_plan(self, goal: tuple[float, float], grids: tuple[Grid, Grid, Grid] | None = None,
                   start: tuple[float, float] = START) -> Explanation:
        """The usual start of a DDS test: the nodes found, the floor (default :func:`floor`) published
        and turned into a roadmap, the start set and a goal sent; its explanation."""
        self.wait_for_subscribers()
        self.publish_floor(floor() if grids is None else grids)
        self.wait_roadmap()
        self.set_start(start)
        self.send_goal(goal)
        return self.next_explanation(0)

    def next_cleared_path(self, mark: int, timeout: float = 20.0) -> NavPath:
        """The first empty path (the explainer cleared a stale plan) among the paths from ``mark``."""
        return self.spin_until(lambda: next((p for p in self.paths[mark:] if not p.poses), None),
                               timeout, "the explainer to clear the stale path")

    def next_explanation(self, after_plan_id: int, timeout: float = 60.0) -> Explanation:
        return self.spin_until(lambda: next((e for e in self.explanations if e.plan_id > after_plan_id), None),
                               timeout, f"an explanation of a plan after {after_plan_id}")

    @property
    def last_plan_id(self) -> int:
        return max((e.plan_id for e in self.explanations), default=0)

    # --- services ------------------------------------------------------------------------------
    def call(self, client: Any, request: Any, timeout: float = 60.0) -> Any:
        self.spin_until(lambda: client.service_is_ready(), 20, f"service {client.srv_name}")
        future = client.call_async(request)
        self.spin_until(future.done, timeout, f"the answer of {client.srv_name}")
        return future.result()

    def set_double(self, name: str, value: float) -> Any:
        p = Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value)))
        return self.call(self.set_parameters, SetParameters.Request(parameters=[p])).results[0]

    def set_strings(self, name: str, values: list[str]) -> Any:
        p = Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING_ARRAY,
                                                      string_array_value=list(values)))
        return self.call(self.set_parameters, SetParameters.Request(parameters=[p])).results[0]


def qa(plan: Any) -> dict[str, float]:
    return {v.name: v.value for v in plan.qa}
