"""What the explainer sends: its public door for publishing (each message also recorded), the
stamps and query ids of its service records, and the marker array of a plan shown.

:class:`~explainable_nav.ros.prefer.PreferService` publishes through the same door
(:class:`Outputs`), so its requests and answers are recorded like the explainer's own.
"""

from __future__ import annotations

import threading
from typing import Any

from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from explainable_nav.navigation.problem_context import ProblemContext
from explainable_nav.ros import markers
from explainable_nav.ros.plan_change import change_markers


class Outputs:
    """Publish-and-record, stamps and query ids for ``node`` (its ``recording`` is read at each
    publish: a configure opens a new one)."""

    def __init__(self, node: Any) -> None:
        self._node = node
        self._lock = threading.Lock()
        self._query_id = 0

    def publish(self, pub: Any, msg: Any, qos: Any) -> None:
        pub.publish(msg)
        self._node.recording.record(pub.topic_name, msg, qos)  # resolved: the namespace is in the recording

    def stamp(self) -> Header:
        """A header stamped now (the service records' time)."""
        return Header(stamp=self._node.get_clock().now().to_msg())

    def next_query_id(self) -> int:
        """The id that pairs a recorded request with its answer (CheckPreference and Prefer)."""
        with self._lock:
            self._query_id += 1
            return self._query_id


def explanation_markers(out: Any, context: ProblemContext, change: Any, width: float,
                        location_size: float) -> MarkerArray:
    """The plans and area kinds of a shown explanation; with a change of plan, the old route greyed
    and the corridors that changed on it highlighted (one array: the plan markers start with
    DELETEALL)."""
    header = Header(frame_id=out.header.frame_id or "map", stamp=out.header.stamp)
    arr = markers.explanation_markers(out, context.positions, context.locations, header, width, location_size)
    if change is not None and not change.same_plan:
        arr.markers += change_markers(change, width, lambda: header).markers
    return arr
