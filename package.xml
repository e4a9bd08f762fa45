<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>explainable_nav</name>
  <version>0.1.0</version>
  <description>Tradeoff-focused contrastive explanations of a mobile robot's navigation plans (multi-objective MDP, HiGHS MILP alternatives).</description>
  <maintainer email="dev@explainable-nav.invalid">explainable_nav developers</maintainer>
  <license>BSD-3-Clause</license>

  <!-- The one list of dependencies is requirements.txt (+ requirements-test.txt); setup.py reads
       it, test/test_packaging.py checks this file against it and against the imports. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>explainable_nav_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-networkx</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <!-- These have no rosdep key: `pip install -r requirements.txt -r requirements-test.txt`. -->
  <!-- pip-exec: highspy mcap -->
  <!-- pip-test: rosbags mcap-ros2-support vulture -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
