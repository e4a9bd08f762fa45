"""The planner and the explainer of one robot (what ``explainable-nav bringup`` runs in one process).

    ros2 launch explainable_nav explainable_nav.launch.py namespace:=robot1 \\
        map_file:=/path/to/floor.yaml record:=true

Every topic and service name of the nodes is relative, so ``namespace`` moves all of them
(``/robot1/goal_pose``, ``/robot1/explainable_nav/explanation``, ...), and the explainer
finds the planner of its own namespace. The arguments are the options of ``explainable-nav
bringup`` (``params_file`` is ``--params-file``, ...); test/test_launch.py keeps them in step.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = "explainable_nav"


def _nodes(context, config: str) -> list:
    """Both nodes with the arguments' values (an empty map_file leaves params_file's in force)."""
    def value(name: str) -> str:
        return LaunchConfiguration(name).perform(context)

    def flag(name: str) -> bool:
        return value(name).strip().lower() in ("true", "1", "yes", "on")

    common = {"use_sim_time": flag("use_sim_time"), "record": flag("record"), "record_dir": value("record_dir"),
              "autostart": flag("autostart")}
    planner_overrides = {**common, **({"map_file": value("map_file")} if value("map_file") else {})}
    namespace = value("namespace")
    return [
        Node(package=PACKAGE, executable="planner", name="planner", namespace=namespace, output="screen",
             parameters=[os.path.join(config, "planner.yaml"), value("params_file"), planner_overrides]),
        Node(package=PACKAGE, executable="explainer", name="explainer", namespace=namespace, output="screen",
             parameters=[os.path.join(config, "explainer.yaml"), value("params_file"), common]),
    ]


def generate_launch_description() -> LaunchDescription:
    config = os.path.join(get_package_share_directory(PACKAGE), "config")
    return LaunchDescription([
        DeclareLaunchArgument("params_file", default_value=os.path.join(config, "planner.yaml"),
                              description="ROS parameters file for both nodes (sections /**/planner, "
                              "/**/explainer), applied over config/planner.yaml and config/explainer.yaml"),
        DeclareLaunchArgument("namespace", default_value="", description="The robot's namespace, e.g. robot1"),
        DeclareLaunchArgument("use_sim_time", default_value="false", description="Take time from /clock"),
        DeclareLaunchArgument("map_file", default_value="",
                              description="The planner's map file; empty: params_file's, else the map topic + masks"),
        DeclareLaunchArgument("record", default_value="false", description="Record both nodes to MCAP"),
        DeclareLaunchArgument("autostart", default_value="true",
                              description="Both managed nodes configure and activate themselves; false: a "
                              "lifecycle manager does it (change_state)"),
        DeclareLaunchArgument("record_dir", default_value="explainable_nav_logs",
                              description="Where the MCAP files go"),
        OpaqueFunction(function=_nodes, args=[config]),
    ])
