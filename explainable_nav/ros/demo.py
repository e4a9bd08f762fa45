"""The demo: both nodes on the embedded default floor, a goal sent the way RViz sends it.

A third node plays the robot's environment: it publishes the floor as map_server would
(``/map`` plus the two semantic masks, latched; or the planner reads the map file), sets the
start with ``/initialpose`` ("2D Pose Estimate") and sends ``/goal_pose`` ("2D Goal Pose"),
then waits for the explanation.
"""

from __future__ import annotations

import os
import random
import time
from dataclasses import dataclass
from pathlib import Path

import rclpy
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String

from explainable_nav.core.model import ModelError
from explainable_nav.errors import ServiceUnavailable
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.mission import load_mission
from explainable_nav.navigation.map import NavMap
from explainable_nav.navigation.roadmap import rasterize
from explainable_nav.ros.common import EVENTS, LATCHED, STATUS_TOPIC, TEXT_TOPIC, Recording, stop
from explainable_nav.ros.messages import goal_pose, grid_msg
from explainable_nav_msgs.msg import PlannerStatus


def isolate_ros_environment() -> str:
    """A random domain id on localhost unless the user chose a domain: the demo must not talk to
    (or be heard by) a robot on the network. Call before ``rclpy.init()``."""
    if os.environ.get("ROS_DOMAIN_ID"):
        return f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']} (yours)"
    os.environ["ROS_DOMAIN_ID"] = str(random.randint(1, 101))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}, localhost only"


@dataclass(frozen=True)
class DemoResult:
    text: str
    mcap: str
    seconds: float
    start: str
    goal: str


class Environment(Node):
    """Publishes the floor and the poses like map_server and RViz; collects the answer."""

    def __init__(self, nav: NavMap, publish_map: bool, resolution: float) -> None:
        super().__init__("demo_environment")
        self.text: str | None = None
        self.error: str | None = None
        self.roadmap_ready = not publish_map
        if publish_map:
            occ, area, dens = rasterize(nav, resolution=resolution, width=1.2)
            stamp = self.get_clock().now().to_msg()
            for topic, grid in (("/map", occ), ("/explainable_nav/area_mask", area),
                                ("/explainable_nav/density_mask", dens)):
                pub = self.create_publisher(OccupancyGrid, topic, LATCHED)
                pub.publish(grid_msg(grid, stamp))
                setattr(self, f"_pub{topic.replace('/', '_')}", pub)  # keep the latched publisher alive
        self.initialpose = self.create_publisher(PoseWithCovarianceStamped, "/initialpose", EVENTS)
        self.goal = self.create_publisher(PoseStamped, "/goal_pose", EVENTS)
        self.create_subscription(String, TEXT_TOPIC, self._on_text, LATCHED)
        self.create_subscription(PlannerStatus, STATUS_TOPIC, self._on_status, LATCHED)
        self.goal_id = 0
        self.start_set = False

    def _on_text(self, msg: String) -> None:
        if self.goal_id:
            self.text = msg.data

    def _on_status(self, msg: PlannerStatus) -> None:
        if msg.state == PlannerStatus.IDLE and msg.message.startswith("roadmap ready") \
                and "(area_mask, density_mask)" in msg.message:
            self.roadmap_ready = True
        if msg.state == PlannerStatus.IDLE and msg.message.startswith("start set"):
            self.start_set = True
        if msg.state == PlannerStatus.ERROR and self.goal_id:
            self.error = msg.message

    def send_start(self, xy: tuple[float, float]) -> None:
        init = PoseWithCovarianceStamped()
        init.header.frame_id = "map"
        init.header.stamp = self.get_clock().now().to_msg()
        init.pose.pose.position.x, init.pose.pose.position.y = xy
        init.pose.pose.orientation.w = 1.0
        self.initialpose.publish(init)

    def send_goal(self, xy: tuple[float, float]) -> None:
        self.goal_id += 1
        self.goal.publish(goal_pose(*xy, stamp=self.get_clock().now().to_msg()))


def run_demo(mission_path: str | Path | None = None, source: str = "file", style: str = "paper",
             record_dir: str | None = "explainable_nav_logs", timeout: float = 30.0, spacing: float = 1.0) -> DemoResult:
    """Run the demo once and return the explanation text and the MCAP path."""
    from explainable_nav.ros.bringup import make_nodes

    t0 = time.perf_counter()
    mission = load_mission(mission_path)
    if mission.is_patrol or mission.map_path is None:
        raise ModelError(f"{mission.source}: the demo needs a start -> goal mission with a map")
    nav = load_map(mission.map_path)
    start, goal = nav.location(mission.start), nav.location(mission.goal)
    rclpy.init()
    recording = Recording.open(bool(record_dir), record_dir or "", "demo")
    planner_params = [Parameter("snap_tolerance", value=max(0.75, spacing)),
                      Parameter("roadmap.spacing", value=float(spacing))]
    if source == "file":
        planner_params.append(Parameter("map_file", value=str(mission.map_path)))
    executor = MultiThreadedExecutor(num_threads=4)
    nodes = []
    try:
        nodes = make_nodes(recording, planner_params, [Parameter("style", value=style)])
        env = Environment(nav, publish_map=(source == "topics"), resolution=0.1)
        nodes.append(env)
        for n in nodes:
            executor.add_node(n)
        deadline = time.monotonic() + timeout
        start_sent = False
        while rclpy.ok() and time.monotonic() < deadline and env.text is None and env.error is None:
            executor.spin_once(timeout_sec=0.05)
            if not start_sent and env.roadmap_ready and env.initialpose.get_subscription_count() > 0:
                env.send_start((start.x, start.y))
                start_sent = True
            if env.start_set and not env.goal_id and env.goal.get_subscription_count() > 0:
                env.send_goal((goal.x, goal.y))
        if env.error:
            raise ModelError(f"the planner reported: {env.error}")
        if env.text is None:
            raise ServiceUnavailable(f"no explanation within {timeout:g} s; try a larger --timeout")
        return DemoResult(env.text, recording.path, time.perf_counter() - t0, mission.start, mission.goal)
    finally:
        for n in nodes:
            getattr(n, "close", lambda: None)()
        recording.close()
        stop(executor, nodes)
