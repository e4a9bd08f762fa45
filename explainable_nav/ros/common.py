"""What both nodes share: topic names, QoS profiles, parameter declaration, recording, spinning."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.executors import Executor, ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from explainable_nav.errors import InputError
from explainable_nav.ros import names
from explainable_nav.ros.guard import failure_reason  # noqa: F401 - the nodes import it from here
from explainable_nav.ros.names import absolute
from explainable_nav.ros.params import descriptor, range_text
from explainable_nav.ros.recording.recorder import McapRecorder
from explainable_nav.ros.services import EXECUTOR_THREADS

RCLError = _rclpy.RCLError

# --- the names as they resolve without a namespace: what a recording of one robot holds, what
# replay looks for. The nodes use the relative names of explainable_nav.ros.names. ---
PLAN_TOPIC = absolute(names.PLAN)  # explainable_nav_msgs/Explanation without text: planner -> explainer
PLAN_CHANGE_TOPIC = absolute(names.PLAN_CHANGE)  # explainable_nav_msgs/PlanChange without text: planner -> explainer
CHANGE_EXPLANATION_TOPIC = absolute(names.CHANGE_EXPLANATION)  # explainable_nav_msgs/PlanChange with its words
CONTEXT_TOPIC = absolute(names.CONTEXT)  # explainable_nav_msgs/Context (old recordings: std_msgs/String JSON)
STATUS_TOPIC = absolute(names.STATUS)  # explainable_nav_msgs/PlannerStatus
EXPLANATION_TOPIC = absolute(names.EXPLANATION)  # explainable_nav_msgs/Explanation
TEXT_TOPIC = absolute(names.TEXT)  # std_msgs/String
MARKERS_TOPIC = absolute(names.MARKERS)  # visualization_msgs/MarkerArray
PARAMETERS_TOPIC = absolute(names.PARAMETERS)  # std_msgs/String JSON: all at start-up, then each change (recorded)
REQUESTS_TOPIC = absolute(names.REQUESTS)  # std_msgs/String JSON: each goal / re-plan the planner took on (recorded)
EXPLAIN_SERVICE = absolute(names.EXPLAIN_SERVICE)
CHECK_PREFERENCE_SERVICE = absolute(names.CHECK_PREFERENCE_SERVICE)

#: nav2 map_server's QoS for /map and the costmap-filter masks; also used for our latched outputs.
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: RViz's tools publish goal_pose / initialpose reliable, volatile, depth 10 (the rclcpp default).
EVENTS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)
#: The planner's goal subscription: EVENTS, with room for a burst. A goal overwritten in this queue
#: never reaches the node and DDS reports no event for it (measured: 260 of 300 overwritten at
#: depth 10, no message_lost event), so the queue is deep; a goal the planner does see and replaces
#: before its plan is published is named in the status ("supersedes plan N").
GOALS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)


def declare(node: Node, name: str, default: Any, description: str, read_only: bool = False,
            constraints: str = "") -> Any:
    """Declare one parameter with its description (and its range, from :mod:`explainable_nav.ros.params`);
    returns its (possibly overridden) value."""
    try:
        return node.declare_parameter(name, default, descriptor(name, description, read_only, constraints)).value
    except InvalidParameterValueException as exc:  # a start-up value out of range: one line, no traceback
        where = range_text(name)
        raise InputError(f"{name}: the value given is refused ({exc})" + (f"; give a number in {where}" if where
                                                                            else "")) from None


class Recording:
    """A node's view of the recorder: record() is a no-op when recording is off."""

    def __init__(self, recorder: McapRecorder | None) -> None:
        self.recorder = recorder

    @classmethod
    def open(cls, enabled: bool, directory: str, prefix: str) -> "Recording":
        if not enabled:
            return cls(None)
        return cls(McapRecorder(Path(os.path.expanduser(directory or ".")), prefix=prefix))

    @property
    def path(self) -> str:
        return str(self.recorder.path) if self.recorder else ""

    def report_errors_to(self, callback: Callable[[str], Any]) -> None:
        """Where a write error goes (once): the first node to ask, the planner in bringup, whose
        status topic says it."""
        if self.recorder is not None and self.recorder.on_error is None:
            self.recorder.on_error = callback

    def record(self, topic: str, msg: Any, qos: Any) -> None:
        if self.recorder is not None:
            self.recorder.record(topic, msg, qos)

    def close(self) -> None:
        if self.recorder is not None:
            self.recorder.close()


def spin(nodes: Sequence[Node], threads: int = EXECUTOR_THREADS, on_exit: Callable[[], None] | None = None) -> None:
    """Spin until Ctrl-C / SIGTERM. ``spin_once`` in a loop, because ``rclpy.spin()`` can lose
    the signal after serving another process's client (see the project's ROS notes)."""
    executor = MultiThreadedExecutor(num_threads=threads)
    for n in nodes:
        executor.add_node(n)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        # Ctrl-C between ok() and the next wait set: rclpy's handler has shut the context down
        if rclpy.ok():
            raise
    finally:
        if on_exit:
            on_exit()
        stop(executor, nodes)


def stop(executor: Executor, nodes: Iterable[Node]) -> None:
    """Stop the executor, destroy the nodes and shut rclpy down (if a signal has not).

    A node is destroyed only once no executor thread runs its callbacks any more: destroying one
    under a callback still blocked in a service call (the explainer asking a planner that is
    stopping too) crashed the process at exit (SIGSEGV, seen once in CI-like runs)."""
    if executor.shutdown(timeout_sec=5.0):
        for n in nodes:
            n.destroy_node()
    if rclpy.ok():
        rclpy.shutdown()


def run_main(make_nodes: Callable[[], Iterable[Node]], args: Sequence[str] | None = None) -> int:
    """``main()`` of a console script: init, build the nodes, spin, shut down cleanly."""
    rclpy.init(args=args)
    try:
        nodes = list(make_nodes())
    except Exception as exc:  # noqa: BLE001 - a bad parameter file must be one line, not a traceback
        print(f"{Path(sys.argv[0]).name}: error: {exc}", file=sys.stderr, flush=True)
        if rclpy.ok():
            rclpy.shutdown()
        return 2
    spin(nodes, on_exit=lambda: [getattr(n, "close", lambda: None)() for n in nodes])
    return 0
