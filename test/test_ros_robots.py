"""Two robots on one DDS domain, /robot1 and /robot2, each a planner + explainer in its own
namespace (``-r __ns:=...``, nothing else set), each with its own map, start and goal; then the
robot's own pose (amcl_pose) between two goals, and map changes that re-plan.

robot1 builds its roadmap from the small floor on /robot1/map (+ masks), its start from
/robot1/initialpose; robot2 reads the embedded default floor (map_file) and follows
/robot2/amcl_pose. The tests share the four node processes and run in file order.
"""

from __future__ import annotations

import time

import pytest
import rclpy
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Path
from visualization_msgs.msg import Marker, MarkerArray

from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.ros import messages, names
from explainable_nav.ros.common import LATCHED
from explainable_nav.ros.localisation import AMCL_POSE_QOS
from explainable_nav.ros.names import absolute
from explainable_nav_msgs.msg import PlannerStatus
from explainable_nav_msgs.srv import CheckPreference, Explain
from explainable_nav.testing.ros_graph import GOAL, START, Client, blocked, floor, kill, qa, start_node, stop_node

pytestmark = pytest.mark.timeout(180)
FLOOR = find_config("maps/default_floor.yaml")
ROBOTS = ("/robot1", "/robot2")


def _xy(nav, loc: str) -> tuple[float, float]:
    return nav.location(loc).x, nav.location(loc).y


@pytest.fixture(scope="module")
def robots(tmp_path_factory, ros_env):
    tmp = tmp_path_factory.mktemp("robots")
    procs, logs = {}, {}
    # robot1's roadmap: floor()'s plain lattice (roadmap.refine 1), whose routes the tests name
    for ns, planner_params in (("/robot1", ["snap_tolerance:=0.75", "roadmap.refine:=1"]), ("/robot2", [f"map_file:={FLOOR}"])):
        for module in ("planner_node", "explainer_node"):
            key = f"{ns}/{module.split('_')[0]}"
            logs[key] = tmp / f"{key.strip('/').replace('/', '_')}.log"
            params = planner_params if module == "planner_node" else []
            procs[key] = start_node(module, logs[key], ros_env, *params, namespace=ns)
    context = rclpy.context.Context()
    rclpy.init(context=context)
    clients = {ns: Client(context, ns) for ns in ROBOTS}
    for c in clients.values():  # plays AMCL
        c.pose_pub = c.node.create_publisher(PoseWithCovarianceStamped, absolute(names.POSE, c.namespace),
                                             AMCL_POSE_QOS)
    seen: dict[tuple[str, str], list] = {(ns, kind): [] for ns in ROBOTS for kind in ("path", "markers")}
    listener = clients["/robot1"].node  # listens to BOTH robots' paths and markers
    for ns in ROBOTS:
        listener.create_subscription(Path, absolute(names.PATH, ns), seen[(ns, "path")].append, LATCHED)
        listener.create_subscription(MarkerArray, absolute(names.MARKERS, ns), seen[(ns, "markers")].append,
                                     LATCHED)
    state = {"procs": procs, "logs": logs, "clients": clients, "seen": seen, "nav": load_map(FLOOR)}
    try:
        clients["/robot2"].wait_for_subscribers(grids=False)
        clients["/robot1"].ready_on_the_floor()
        yield state
    finally:
        kill(procs.values())
        for c in clients.values():
            c.node.destroy_node()
        rclpy.shutdown(context=context)


def _spin_all(state, done, timeout: float, what: str):
    """Spin both clients until ``done()``."""
    c1, c2 = state["clients"].values()

    def step():
        c2.executor.spin_once(timeout_sec=0.01)
        return done()
    return c1.spin_until(step, timeout, what)


def _spin_for(c: Client, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        c.executor.spin_once(timeout_sec=0.05)


def _set_pose(c: Client, xy: tuple[float, float], frame: str = "map") -> None:
    m = PoseWithCovarianceStamped()
    m.header.frame_id = frame
    m.header.stamp = c.node.get_clock().now().to_msg()
    m.pose.pose.position.x, m.pose.pose.position.y = xy
    m.pose.pose.orientation.w = 1.0
    c.pose_pub.publish(m)


def test_two_robots_each_get_only_their_own_explanation_path_and_markers(robots):
    r1, r2 = robots["clients"].values()
    nav = robots["nav"]
    _set_pose(r2, _xy(nav, "lobby"))
    _spin_all(robots, lambda: r2.pose_pub.get_subscription_count(), 20, "robot2's planner on amcl_pose")
    _spin_for(r2, 1.0)  # the latched pose reaches the planner
    r1.send_goal(GOAL)
    r2.send_goal(_xy(nav, "lab"))
    e1 = _spin_all(robots, lambda: r1.explanations and r1.explanations[-1], 60, "robot1's explanation")
    e2 = _spin_all(robots, lambda: r2.explanations and r2.explanations[-1], 60, "robot2's explanation")
    assert (e1.start, e1.goal) == ("(0, 0)", "(8, 0)")
    assert (e2.start, e2.goal) == ("lobby", "lab")
    # nothing of one robot reached the other's topics
    assert all((e.start, e.goal) == ("(0, 0)", "(8, 0)") for e in r1.explanations)
    assert all(e.goal == "lab" for e in r2.explanations)
    seen = robots["seen"]
    path1 = _spin_all(robots, lambda: seen[("/robot1", "path")] and seen[("/robot1", "path")][-1], 10, "path 1")
    path2 = _spin_all(robots, lambda: seen[("/robot2", "path")] and seen[("/robot2", "path")][-1], 10, "path 2")
    assert [(p.pose.position.x, p.pose.position.y) for p in (path1.poses[0], path1.poses[-1])] == [START, GOAL]
    assert [(p.pose.position.x, p.pose.position.y) for p in (path2.poses[0], path2.poses[-1])] == \
        [_xy(nav, "lobby"), _xy(nav, "lab")]
    markers = {ns: _spin_all(robots, lambda: seen[(ns, "markers")] and seen[(ns, "markers")][-1], 10,
                             f"{ns}'s markers") for ns in ROBOTS}
    areas1 = next(m for m in markers["/robot1"].markers if m.ns == "areas")
    areas2 = [m for m in markers["/robot2"].markers if m.ns == "areas"]
    assert max(p.x for p in areas1.points) <= 9 and max(p.x for m in areas2 for p in m.points) == 40.0
    # the status says where the start came from
    done2 = next(s for s in reversed(r2.statuses) if s.state == PlannerStatus.DONE)
    assert f"start: ({_xy(nav, 'lobby')[0]:.2f}, {_xy(nav, 'lobby')[1]:.2f}) from /robot2/amcl_pose" in done2.message
    done1 = next(s for s in reversed(r1.statuses) if s.state == PlannerStatus.DONE)
    assert "from /robot1/initialpose" in done1.message


def test_both_robots_answer_why_not_and_check_preference_about_their_own_plan(robots):
    for c, start in zip(robots["clients"].values(), ("(0, 0)", "lobby")):
        why = c.call(c.explain, Explain.Request(why_not_qa="travel_time", why_not_amount=1.0))
        assert why.success, why.message
        assert why.explanation.start == start
        for alt in why.explanation.alternatives:
            assert qa(why.explanation.solution)["travel_time"] - qa(alt.plan)["travel_time"] >= 1.0 - 1e-6
        check = c.call(c.check, CheckPreference.Request(qa_names=["travel_time", "collision", "intrusiveness"],
                                                        weights=[10.0, 0.0, 0.0]))
        assert check.success, check.message
        assert check.robot.policy[0].location == start
        assert qa(check.best)["travel_time"] <= qa(check.robot)["travel_time"] + 1e-6


def test_the_next_goal_starts_where_the_robot_is(robots):
    r2 = robots["clients"]["/robot2"]
    nav = robots["nav"]
    last = r2.last_plan_id
    _set_pose(r2, (nav.location("lab").x + 0.3, nav.location("lab").y - 0.2))  # the robot arrived, roughly
    _spin_for(r2, 1.0)  # a pose does not re-plan; it is where the next goal starts
    r2.send_goal(_xy(nav, "east_stairs"))
    ex = r2.next_explanation(last)
    assert (ex.start, ex.goal) == ("lab", "east_stairs")
    assert ex.solution.policy[0].location == "lab"
    # a pose in another frame is refused once, with the frame named, and the start stays
    mark = len(r2.statuses)
    for _ in range(5):
        _set_pose(r2, _xy(nav, "lobby"), frame="odom")
    err = r2.next_error(mark)
    assert "frame 'odom' is not 'map'" in err.message
    last = r2.last_plan_id
    r2.send_goal(_xy(nav, "cafe"))
    assert r2.next_explanation(last).start == "lab"
    assert sum("frame 'odom'" in s.message for s in r2.statuses[mark:]) == 1


def test_a_new_map_replans_the_active_goal_and_an_unreachable_goal_clears_the_path(robots):
    r1 = robots["clients"]["/robot1"]
    seen = robots["seen"]
    before = r1.explanations[-1]
    assert qa(before.solution)["travel_time"] == pytest.approx(8 / 0.35)  # the dense lower corridor
    occ = floor()[0]
    lower_blocked = blocked(occ, slice(0, 2), slice(6, 8))
    r1.publish_map(messages.grid_msg(lower_blocked, r1.node.get_clock().now().to_msg()))
    after = r1.next_explanation(before.plan_id)
    assert (after.start, after.goal) == ("(0, 0)", "(8, 0)")
    route = [s.location for s in after.solution.policy]
    assert "(4, 4)" in route and "(4, 0)" not in route  # round by the clear upper corridor now
    done = r1.spin_until(lambda: next((s for s in r1.statuses if s.state == PlannerStatus.DONE
                                       and s.plan_id == after.plan_id), None), 10, "the re-plan's status")
    assert "re-planned: the map changed" in done.message
    path = _spin_all(robots, lambda: next((p for p in reversed(seen[("/robot1", "path")])
                                           if any(q.pose.position.y == 4.0 for q in p.poses)), None), 10,
                     "the new path")
    assert (path.poses[-1].pose.position.x, path.poses[-1].pose.position.y) == GOAL

    mark = len(r1.statuses)
    _spin_all(robots, lambda: len(seen[("/robot1", "markers")]) == len(seen[("/robot1", "path")]), 10,
              "the new path's markers")  # the explainer sends them in pairs
    n_paths, n_markers = len(seen[("/robot1", "path")]), len(seen[("/robot1", "markers")])
    both_blocked = blocked(lower_blocked, slice(8, 10), slice(6, 8))
    r1.publish_map(messages.grid_msg(both_blocked, r1.node.get_clock().now().to_msg()))
    err = r1.next_error(mark)
    assert "goal (8.00, 0.00) on the new roadmap" in err.message and "is not reachable" in err.message
    cleared = _spin_all(robots, lambda: len(seen[("/robot1", "path")]) > n_paths and seen[("/robot1", "path")][-1],
                        10, "the stale path cleared")
    assert cleared.poses == []
    # the markers are sent again when a change of plan is said after its plan: wait for the clear itself
    markers = _spin_all(robots, lambda: next((m for m in seen[("/robot1", "markers")][n_markers:]
                                              if [k.action for k in m.markers] == [Marker.DELETEALL]), None),
                        10, "the stale markers deleted")
    assert seen[("/robot1", "markers")][-1] is markers  # and nothing drawn after it
    stale = r1.call(r1.explain, Explain.Request(why_not_qa="travel_time", why_not_amount=1.0))
    assert not stale.success and "no plan yet" in stale.message
    # the map opens again: the goal is re-planned
    r1.publish_map(messages.grid_msg(occ, r1.node.get_clock().now().to_msg()))
    back = r1.next_explanation(after.plan_id)
    assert qa(back.solution)["travel_time"] == pytest.approx(8 / 0.35)


def test_stop_all_four_nodes_with_ctrl_c(robots):
    for key, proc in robots["procs"].items():
        assert stop_node(proc) == 0, robots["logs"][key].read_text()[-2000:]
