"""The pose source, in process: an Odometry topic instead of AMCL's pose, the frame check, a bad
pose_type, and which source a start came from (over DDS: test_ros_robots.py)."""

from __future__ import annotations

import pytest
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter

from explainable_nav.errors import OptionError
from explainable_nav.navigation.domain import find_config
from explainable_nav.ros.localisation import START_PARAMETER, Start, pose_type
from explainable_nav.ros.planner_node import PlannerNode

FLOOR = str(find_config("maps/default_floor.yaml"))


def _odometry(x: float, y: float, frame: str = "map") -> Odometry:
    m = Odometry()
    m.header.frame_id = frame
    m.pose.pose.position.x, m.pose.pose.position.y = x, y
    m.pose.pose.orientation.w = 1.0
    return m


def test_odometry_as_the_pose_source_sets_the_next_start_and_checks_its_frame(rclpy_context):
    node = PlannerNode(context=rclpy_context, parameter_overrides=[
        Parameter("map_file", value=FLOOR), Parameter("start", value="lobby"),
        Parameter("pose_topic", value="odometry/filtered"), Parameter("pose_type", value="Odometry")])
    try:
        statuses = []
        node.outputs.status_pub.publish = statuses.append
        assert node.missions.start == Start("lobby", START_PARAMETER)
        node._on_pose(_odometry(20.2, 9.8))
        assert node.missions.start == Start((20.2, 9.8), "/odometry/filtered")
        for _ in range(3):  # a stream in the wrong frame: one ERROR, and the start stays
            node._on_pose(_odometry(0.0, 0.0, frame="odom"))
        errors = [s.message for s in statuses if s.state == 3]
        assert len(errors) == 1 and "frame 'odom' is not 'map'" in errors[0]
        assert node.missions.start.where == (20.2, 9.8)
        node._on_goal(_goal(35.0, 10.0))
        request = node._requests.peek()
        assert (request.start, request.start_source) == ((20.2, 9.8), "/odometry/filtered")
        node._work()
        done = [s.message for s in statuses if s.state == 2]
        assert done and "h4 -> h7" in done[-1] and "start: (20.20, 9.80) from /odometry/filtered" in done[-1]
    finally:
        node.close()
        node.destroy_node()


def _goal(x: float, y: float):
    from explainable_nav.ros import messages

    return messages.goal_pose(x, y, frame_id="map")


def test_a_bad_pose_type_is_refused_naming_the_parameter():
    with pytest.raises(OptionError, match="pose_type: 'Twist' is not one of PoseWithCovarianceStamped, Odometry"):
        pose_type("Twist")
    assert pose_type("nav_msgs/msg/Odometry")[0] is Odometry
