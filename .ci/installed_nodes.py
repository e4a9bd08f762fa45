"""Run the planner and explainer executables of a colcon install space once: the robot's pose
on amcl_pose, a goal on goal_pose, and the typed explanation back (.ci/colcon.sh calls this).

    python .ci/installed_nodes.py INSTALL_PREFIX   # after `source INSTALL_PREFIX/setup.bash`
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from explainable_nav_msgs.msg import Explanation

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
START, GOAL = (0.0, 10.0), (40.0, 10.0)  # lobby and east_stairs of config/maps/default_floor.yaml


def main(prefix: Path) -> int:
    os.environ["ROS_DOMAIN_ID"] = str(random.randint(1, 101))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    lib = prefix / "explainable_nav" / "lib" / "explainable_nav"
    floor = prefix / "explainable_nav" / "share" / "explainable_nav" / "config" / "maps" / "default_floor.yaml"
    procs = [subprocess.Popen([str(lib / "planner"), "--ros-args", "-p", f"map_file:={floor}"]),
             subprocess.Popen([str(lib / "explainer")])]
    rclpy.init()
    node = rclpy.create_node("ci_installed_nodes")
    got: list[Explanation] = []
    node.create_subscription(Explanation, "explainable_nav/explanation", got.append, LATCHED)
    pose_pub = node.create_publisher(PoseWithCovarianceStamped, "amcl_pose", LATCHED)
    goal_pub = node.create_publisher(PoseStamped, "goal_pose", 10)
    pose = PoseWithCovarianceStamped()
    pose.header.frame_id = "map"
    pose.pose.pose.position.x, pose.pose.pose.position.y = START
    pose.pose.pose.orientation.w = 1.0
    pose_pub.publish(pose)
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < 60 and not goal_pub.get_subscription_count():
            rclpy.spin_once(node, timeout_sec=0.1)
        time.sleep(0.5)  # the latched pose reaches the planner's subscription
        rclpy.spin_once(node, timeout_sec=0.5)
        goal = PoseStamped()
        goal.header.frame_id = "map"
        goal.pose.position.x, goal.pose.position.y = GOAL
        goal.pose.orientation.w = 1.0
        goal_pub.publish(goal)
        while time.monotonic() - t0 < 120 and not (got and got[-1].text):
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        for p in procs:
            p.send_signal(signal.SIGINT)
        codes = [p.wait(20) for p in procs]
        node.destroy_node()
        rclpy.shutdown()
    if not (got and got[-1].text):
        print("ci: FAILED: no explanation from the installed nodes within 120 s", file=sys.stderr)
        return 1
    ex = got[-1]
    print(f"ci: installed nodes: {type(ex).__module__}.{type(ex).__name__} for {ex.start} -> {ex.goal}, "
          f"{len(ex.alternatives)} alternatives, {time.monotonic() - t0:.1f} s; exit codes {codes}")
    print(ex.text)
    if (ex.start, ex.goal) != ("lobby", "east_stairs") or any(codes):
        print("ci: FAILED: wrong start/goal or a node did not exit cleanly", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1])))
