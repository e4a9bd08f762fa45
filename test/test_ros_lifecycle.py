"""Both nodes are managed (lifecycle) nodes: every transition driven through the standard
``change_state`` / ``get_state`` services, as Nav2's lifecycle manager does. Inactive, a node
serves nothing and keeps its state; cleanup releases it; a bad configuration refuses configure."""

from __future__ import annotations

import contextlib
import time
from typing import Any, Callable, Iterator

from geometry_msgs.msg import PoseStamped
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String

from explainable_nav.testing import ros_graph
from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.ros import messages, names
from explainable_nav.ros.common import EVENTS
from explainable_nav.ros.explainer_node import TEXT_QOS, ExplainerNode
from explainable_nav.ros.planner_node import PlannerNode
from explainable_nav_msgs.srv import Explain

FLOOR = find_config("maps/default_floor.yaml")
NAV = load_map(FLOOR)


@contextlib.contextmanager
def spinning(context: Any, nodes: list[Any]) -> Iterator[None]:
    with ros_graph.spinning(context, *nodes):
        try:
            yield
        finally:
            for n in nodes:
                n.close()
    for n in nodes:
        n.destroy_node()


class Manager:
    """What Nav2's lifecycle manager does to a node: change_state and get_state calls."""

    def __init__(self, context: Any) -> None:
        self.node = Node("lifecycle_manager", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.texts: list[str] = []

    def spin_until(self, what: Callable[[], Any], timeout: float, name: str) -> Any:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            got = what()
            if got:
                return got
            self.executor.spin_once(timeout_sec=0.02)
        raise AssertionError(f"no {name} within {timeout} s")

    def call(self, srv: Any, name: str, request: Any) -> Any:
        client = self.node.create_client(srv, name)
        try:
            assert client.wait_for_service(timeout_sec=20), f"{name} never appeared"
            future = client.call_async(request)
            return self.spin_until(lambda: future.done() and future.result(), 20, f"answer of {name}")
        finally:
            self.node.destroy_client(client)

    def state(self, node: str) -> str:
        return self.call(GetState, f"/{node}/get_state", GetState.Request()).current_state.label

    def change(self, node: str, transition: int) -> bool:
        return self.call(ChangeState, f"/{node}/change_state",
                         ChangeState.Request(transition=Transition(id=transition))).success

    def count(self, what: Callable[[], int], want: int, name: str) -> None:
        self.spin_until(lambda: what() == want, 20, f"{name} == {want}")

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


def test_every_transition_of_both_nodes_through_the_lifecycle_services(rclpy_context):
    no_autostart = Parameter("autostart", value=False)
    planner = PlannerNode(context=rclpy_context, parameter_overrides=[
        Parameter("map_file", value=str(FLOOR)), Parameter("start", value="lobby"), no_autostart])
    explainer = ExplainerNode(context=rclpy_context, parameter_overrides=[no_autostart])
    m = Manager(rclpy_context)
    goal = "/" + names.GOAL
    with spinning(rclpy_context, [planner, explainer]):
        try:
            for node in ("planner", "explainer"):
                assert m.state(node) == "unconfigured"
            assert m.node.count_subscribers(goal) == 0
            for node in ("planner", "explainer"):
                assert m.change(node, Transition.TRANSITION_CONFIGURE) and m.state(node) == "inactive"
            # inactive: the outputs exist, nothing is served
            assert m.node.count_publishers("/" + names.PLAN) == 1 and m.node.count_subscribers(goal) == 0
            assert m.node.count_publishers("/" + names.TEXT) == 1
            assert m.node.count_subscribers("/" + names.PLAN) == 0
            for node in ("planner", "explainer"):
                assert m.change(node, Transition.TRANSITION_ACTIVATE) and m.state(node) == "active"
            m.count(lambda: m.node.count_subscribers(goal), 1, "goal_pose subscriptions")
            texts = []
            m.node.create_subscription(String, "/" + names.TEXT, lambda msg: texts.append(msg.data), TEXT_QOS)
            pub = m.node.create_publisher(PoseStamped, goal, EVENTS)
            m.count(lambda: pub.get_subscription_count(), 1, "the planner on goal_pose")
            lab = NAV.location("lab")
            pub.publish(messages.goal_pose(lab.x, lab.y))
            first = m.spin_until(lambda: texts[:1], 60, "the plan's words")[0]
            for node in ("explainer", "planner"):
                assert m.change(node, Transition.TRANSITION_DEACTIVATE) and m.state(node) == "inactive"
            m.count(lambda: m.node.count_subscribers(goal), 0, "goal_pose subscriptions")
            assert planner.missions.solved is not None and explainer._latest is not None  # state kept
            for node in ("planner", "explainer"):
                assert m.change(node, Transition.TRANSITION_ACTIVATE) and m.state(node) == "active"
            answer = m.call(Explain, "/" + names.EXPLAIN_SERVICE, Explain.Request())
            assert answer.success and answer.explanation.text == first  # the plan before deactivating
            for node in ("explainer", "planner"):
                assert m.change(node, Transition.TRANSITION_DEACTIVATE)
                assert m.change(node, Transition.TRANSITION_CLEANUP) and m.state(node) == "unconfigured"
            assert planner.missions.solved is None and planner.planning is None and explainer._latest is None
            m.count(lambda: m.node.count_publishers("/" + names.PLAN), 0, "plan publishers")
            # configured again, from scratch
            assert m.change("planner", Transition.TRANSITION_CONFIGURE) and m.state("planner") == "inactive"
            assert planner.maps.navmap is not None
            for node, t in (("planner", Transition.TRANSITION_INACTIVE_SHUTDOWN),
                            ("explainer", Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)):
                assert m.change(node, t) and m.state(node) == "finalized"
        finally:
            m.close()


def test_a_bad_configuration_refuses_configure_and_autostart_raises_it(rclpy_context):
    bad = [Parameter("map_file", value="/nonexistent/floor.yaml")]
    try:
        PlannerNode(context=rclpy_context, parameter_overrides=bad)
    except Exception as exc:  # noqa: BLE001 - the reason is what the test reads
        assert "/nonexistent/floor.yaml" in str(exc)
    else:
        raise AssertionError("a planner with a missing map file started")
    planner = PlannerNode(context=rclpy_context, parameter_overrides=bad + [Parameter("autostart", value=False)])
    m = Manager(rclpy_context)
    with spinning(rclpy_context, [planner]):
        try:
            assert not m.change("planner", Transition.TRANSITION_CONFIGURE)
            assert m.state("planner") == "unconfigured"
        finally:
            m.close()
