"""Plan with explainable_nav, say why, and let Nav2 drive the route (where Nav2 is installed).

    python3 docs/examples/nav2_follow.py 8.0 0.0            # goal x y in the map frame
    python3 docs/examples/nav2_follow.py 8.0 0.0 --namespace robot1

Needs a running Nav2 stack (nav2_bringup: controller_server, bt_navigator, ...) and the
explainable_nav planner (``explainable-nav bringup`` or the launch file) on the same domain.
The planner's action ``compute_explained_path`` returns a dense path (a pose every
``path_resolution`` m, facing along the route, as Nav2's planners produce) with the
explanation; ``BasicNavigator.followPath`` hands the path to Nav2's controller server. The
speed of each leg (``result.speeds``) is sent to Nav2's speed filter topic ``speed_limit``
as the robot reaches each leg, so the half-speed legs the plan chose stay half speed.
"""

from __future__ import annotations

import argparse
import math

import rclpy
from nav2_msgs.msg import SpeedLimit
from nav2_simple_commander.robot_navigator import BasicNavigator, TaskResult
from rclpy.action import ActionClient

from explainable_nav_msgs.action import ComputeExplainedPath


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("x", type=float)
    ap.add_argument("y", type=float)
    ap.add_argument("--namespace", default="")
    ap.add_argument("--style", default="paper")
    args = ap.parse_args()
    rclpy.init()
    nav = BasicNavigator(namespace=args.namespace)
    nav.waitUntilNav2Active()
    planner = ActionClient(nav, ComputeExplainedPath, "compute_explained_path")
    planner.wait_for_server()
    goal = ComputeExplainedPath.Goal(style=args.style)
    goal.goal.header.frame_id = "map"
    goal.goal.pose.position.x, goal.goal.pose.position.y = args.x, args.y
    goal.goal.pose.orientation.w = 1.0
    sent = planner.send_goal_async(goal)
    rclpy.spin_until_future_complete(nav, sent)
    handle = sent.result()
    done = handle.get_result_async()
    rclpy.spin_until_future_complete(nav, done)
    result = done.result().result
    if result.error_code != ComputeExplainedPath.Result.NONE:
        print(f"no plan ({result.error_code}): {result.error_msg}")
        return 1
    print(result.explanation.text)

    limits = nav.create_publisher(SpeedLimit, "speed_limit", 10)
    speeds = result.speeds
    nav.followPath(result.path)
    leg = -1
    while not nav.isTaskComplete():
        feedback = nav.getFeedback()
        if feedback is None:
            continue
        # FollowPath's feedback says how far is left; the leg there sets the speed limit
        index = index_at_remaining(result.path, feedback.distance_to_goal)
        now = next((i for i, end in enumerate(speeds.end_index) if index <= end), len(speeds.speed) - 1)
        if now != leg:
            leg = now
            limits.publish(SpeedLimit(percentage=False, speed_limit=float(speeds.speed[leg])))
    print("arrived" if nav.getResult() == TaskResult.SUCCEEDED else f"not arrived: {nav.getResult()}")
    return 0


def index_at_remaining(path, remaining: float) -> int:
    """Index of the pose from which ``remaining`` metres of the path are left."""
    poses, left = path.poses, 0.0
    for i in range(len(poses) - 1, 0, -1):
        a, b = poses[i - 1].pose.position, poses[i].pose.position
        left += math.hypot(b.x - a.x, b.y - a.y)
        if left >= remaining:
            return i - 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
