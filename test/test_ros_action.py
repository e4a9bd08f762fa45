"""The planner's action ``compute_explained_path`` over DDS: results with the dense path, the leg
speeds and the explanation; Nav2-style error codes; preemption by a newer goal (a burst of 50,
and goal_pose); cancel during a long solve. The planner spins in its own thread, the client in
the test's, each on its own executor, as two nodes of a robot would."""

from __future__ import annotations

import contextlib
import math
import re
import threading
import time
from typing import Any, Callable, Iterator

import pytest
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from explainable_nav.testing import ros_graph
from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.ros import messages, names
from explainable_nav.ros.common import EVENTS
from explainable_nav.ros.planner_node import PlannerNode
from explainable_nav.ros.planning import Superseded
from explainable_nav.ros.services import SERVICE_QOS
from explainable_nav_msgs.action import ComputeExplainedPath

Result = ComputeExplainedPath.Result
FLOOR = find_config("maps/default_floor.yaml")
NAV = load_map(FLOOR)


@contextlib.contextmanager
def running_planner(context: Any, *overrides: Parameter) -> Iterator[tuple[PlannerNode, "Client"]]:
    node = PlannerNode(context=context, parameter_overrides=list(overrides))
    with ros_graph.spinning(context, node):
        client = Client(context)
        try:
            assert client.action.wait_for_server(timeout_sec=20), "the planner's action server never appeared"
            yield node, client
        finally:
            client.close()
            node.close()
    node.destroy_node()


class Client:
    def __init__(self, context: Any) -> None:
        self.node = Node("action_client", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        # a burst needs a client that queues its requests too (rclpy's default keeps the last 10)
        self.action = ActionClient(self.node, ComputeExplainedPath, names.COMPUTE_EXPLAINED_PATH,
                                   goal_service_qos_profile=SERVICE_QOS, result_service_qos_profile=SERVICE_QOS,
                                   cancel_service_qos_profile=SERVICE_QOS)
        self.goal_pub = self.node.create_publisher(PoseStamped, names.GOAL, EVENTS)
        self.feedback: list[Any] = []

    def spin_until(self, what: Callable[[], Any], timeout: float, name: str) -> Any:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            got = what()
            if got:
                return got
            self.executor.spin_once(timeout_sec=0.02)
        raise AssertionError(f"no {name} within {timeout} s")

    def send(self, x: float, y: float, **fields: Any) -> Any:
        goal = ComputeExplainedPath.Goal(goal=messages.goal_pose(x, y))
        for k, v in fields.items():
            setattr(goal, k, v)
        return self.action.send_goal_async(goal, feedback_callback=self.feedback.append)

    def accepted(self, future: Any) -> Any:
        handle = self.spin_until(lambda: future.done() and future.result(), 20, "goal response")
        assert handle.accepted
        return handle

    def result(self, handle: Any, timeout: float = 60) -> Any:
        future = handle.get_result_async()
        return self.spin_until(lambda: future.done() and future.result(), timeout, "result")

    def close(self) -> None:
        self.action.destroy()
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


def at(loc: str) -> tuple[float, float]:
    return NAV.location(loc).x, NAV.location(loc).y


def test_a_goal_returns_the_dense_path_its_leg_speeds_and_the_explanation(rclpy_context):
    with running_planner(rclpy_context, Parameter("map_file", value=str(FLOOR)),
                         Parameter("start", value="lobby")) as (node, client):
        res = client.result(client.accepted(client.send(*at("lab"), style="paper")))
        assert res.status == GoalStatus.STATUS_SUCCEEDED, res.result.error_msg
        r = res.result
        assert r.error_code == Result.NONE and r.error_msg == ""
        assert (r.explanation.start, r.explanation.goal) == ("lobby", "lab")
        assert r.explanation.style == "paper" and r.explanation.text.strip()
        # the route recomputed from the plan's own steps, independently of the path
        route = messages.route(r.explanation.solution)
        assert route[0] == "lobby" and route[-1] == "lab"
        xy = [(p.pose.position.x, p.pose.position.y) for p in r.path.poses]
        assert xy[0] == pytest.approx(at("lobby")) and xy[-1] == pytest.approx(at("lab"))
        gaps = [math.dist(p, q) for p, q in zip(xy, xy[1:])]
        assert max(gaps) <= 0.05 + 1e-9
        assert sum(gaps) == pytest.approx(sum(math.dist(at(a), at(b)) for a, b in zip(route, route[1:])))
        for p, q in zip(r.path.poses, r.path.poses[1:]):  # each pose faces the next one
            yaw = 2 * math.atan2(p.pose.orientation.z, p.pose.orientation.w)
            want = math.atan2(q.pose.position.y - p.pose.position.y, q.pose.position.x - p.pose.position.x)
            assert math.cos(yaw - want) == pytest.approx(1.0)
        moves = [s for s in r.explanation.solution.policy if s.action_type == "moveTo"]
        assert list(r.speeds.speed) == [s.speed for s in moves]
        assert list(zip(r.speeds.from_location, r.speeds.to_location)) == [(s.location, s.target) for s in moves]
        assert r.speeds.start_index[0] == 0 and r.speeds.end_index[-1] == len(r.path.poses) - 1
        assert r.speeds.plan_id == r.explanation.plan_id


@pytest.mark.parametrize("goal, fields, code, words", [
    ((80.0, 80.0), {}, Result.GOAL_OUTSIDE_MAP, "goal_pose: .* more than snap_tolerance"),
    ("lab", {"use_start": True, "start": messages.goal_pose(80.0, 80.0)}, Result.START_OUTSIDE_MAP, "initialpose"),
    ("lab", {"planner_id": "GridBased"}, Result.INVALID_REQUEST, "planner_id: 'GridBased'"),
    ("lab", {"style": "haiku"}, Result.INVALID_REQUEST, "style: 'haiku'"),
    ("lab", {"time_limit": -1.0}, Result.INVALID_REQUEST, "time_limit"),
    ("lobby", {}, Result.NO_VALID_PATH, "snaps to 'lobby', the robot's start"),
])
def test_a_refused_goal_is_aborted_with_its_code_and_the_field_named(rclpy_context, goal, fields, code, words):
    with running_planner(rclpy_context, Parameter("map_file", value=str(FLOOR)),
                         Parameter("start", value="lobby")) as (node, client):
        xy = at(goal) if isinstance(goal, str) else goal
        res = client.result(client.accepted(client.send(*xy, **fields)))
        assert res.status == GoalStatus.STATUS_ABORTED
        assert res.result.error_code == code
        assert re.search(words, res.result.error_msg), res.result.error_msg
        # the node keeps serving: the next goal is planned
        ok = client.result(client.accepted(client.send(*at("lab"))))
        assert ok.status == GoalStatus.STATUS_SUCCEEDED


def test_no_map_and_a_wrong_frame(rclpy_context):
    with running_planner(rclpy_context, Parameter("start", value="0,0")) as (node, client):
        res = client.result(client.accepted(client.send(1.0, 1.0)))
        assert (res.status, res.result.error_code) == (GoalStatus.STATUS_ABORTED, Result.NO_MAP)
        assert res.result.error_msg.startswith("plan 1: no map yet: publish /map")
        goal = ComputeExplainedPath.Goal(goal=messages.goal_pose(1.0, 1.0))
        goal.goal.header.frame_id = "odom"
        res = client.result(client.accepted(client.action.send_goal_async(goal)))
        assert res.result.error_code == Result.INVALID_REQUEST and "'odom'" in res.result.error_msg


def slow_solves(node: PlannerNode, started: threading.Event) -> None:
    """Make every goal's solve long (until it is stopped), reporting progress as a real one does."""
    real = node.planning.solve

    def solve(nav, start, goal, plan_id=0, progress=None, cancelled=None):
        started.set()
        while not cancelled():
            progress(0.4, "computing alternatives (a long constrained solve)")
            time.sleep(0.05)
        raise Superseded("stopped")

    node.planning.solve = solve
    node._real_solve = real


def test_cancel_during_a_long_solve_and_a_new_goal_after_it(rclpy_context):
    with running_planner(rclpy_context, Parameter("map_file", value=str(FLOOR)),
                         Parameter("start", value="lobby")) as (node, client):
        plans = []
        node.outputs.plan_pub.publish = plans.append
        started = threading.Event()
        slow_solves(node, started)
        handle = client.accepted(client.send(*at("lab")))
        client.spin_until(started.is_set, 20, "the solve")
        fb = client.spin_until(lambda: client.feedback, 20, "feedback")[-1].feedback
        assert (fb.stage, fb.progress, fb.plan_id) == ("computing alternatives (a long constrained solve)",
                                                       pytest.approx(0.4), 1)
        cancel = handle.cancel_goal_async()
        client.spin_until(lambda: cancel.done(), 10, "cancel response")
        res = client.result(handle, 10)
        assert res.status == GoalStatus.STATUS_CANCELED
        assert res.result.error_code == Result.CANCELLED
        client.spin_until(lambda: not node._requests.busy, 10, "the solve to stop at its next stage")
        assert plans == []
        node.planning.solve = node._real_solve
        ok = client.result(client.accepted(client.send(*at("lab"))))
        assert ok.status == GoalStatus.STATUS_SUCCEEDED and [p.plan_id for p in plans] == [2]


def test_goal_pose_preempts_an_action_goal(rclpy_context):
    with running_planner(rclpy_context, Parameter("map_file", value=str(FLOOR)),
                         Parameter("start", value="lobby")) as (node, client):
        started = threading.Event()
        slow_solves(node, started)
        handle = client.accepted(client.send(*at("lab")))
        client.spin_until(started.is_set, 20, "the solve")
        node.planning.solve = node._real_solve
        client.spin_until(lambda: client.goal_pub.get_subscription_count(), 20, "the planner on goal_pose")
        client.goal_pub.publish(messages.goal_pose(*at("server_room")))
        res = client.result(handle, 20)
        assert (res.status, res.result.error_code) == (GoalStatus.STATUS_ABORTED, Result.PREEMPTED)
        assert "plan 1" in res.result.error_msg and "plan 2 replaced it" in res.result.error_msg


def test_a_burst_of_50_goals_ends_every_one_and_only_the_last_is_sure_to_be_planned(rclpy_context):
    with running_planner(rclpy_context, Parameter("map_file", value=str(FLOOR)),
                         Parameter("start", value="lobby")) as (node, client):
        plans = []
        # the node's one publishing path, which looks its publisher up at each call
        publish = node.outputs.publish
        node.outputs.publish = lambda pub, m, qos: (plans.append(m.plan_id) if pub is node.outputs.plan_pub else None,
                                             publish(pub, m, qos))
        targets = [loc for loc in NAV.ids if loc != "lobby"]
        futures = [client.send(*at(targets[i % len(targets)])) for i in range(50)]
        handles = [client.accepted(f) for f in futures]
        results = [client.result(h, 120) for h in handles]
        last = results[-1]
        assert last.status == GoalStatus.STATUS_SUCCEEDED
        assert last.result.explanation.goal == targets[49 % len(targets)]
        succeeded = [r for r in results if r.status == GoalStatus.STATUS_SUCCEEDED]
        preempted = [r for r in results if r.result.error_code == Result.PREEMPTED]
        assert len(succeeded) + len(preempted) == 50
        assert all(r.status == GoalStatus.STATUS_ABORTED for r in preempted)
        # a goal succeeds exactly when its plan was published, and plan ids only grow
        assert sorted(r.result.explanation.plan_id for r in succeeded) == plans == sorted(set(plans))
        assert not node._requests.busy
