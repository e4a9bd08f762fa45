"""Where a plan starts: the robot's pose from its localisation, RViz's "2D Pose Estimate", or
the ``start`` parameter, whichever said it last.

The planner follows a pose topic the way Nav2 components do: ``amcl_pose``
(``geometry_msgs/PoseWithCovarianceStamped``, as AMCL publishes it: reliable, transient local,
depth 1, so the last pose is there for a planner started later) by default, or a
``nav_msgs/Odometry`` topic (taken best effort, which any publisher matches). A pose does not
re-plan (the robot moves along its plan all the time): the next goal starts from it.

>>> start = Start((1.0, 2.5), "/amcl_pose")
>>> start.describe()
'(1.00, 2.50) from /amcl_pose'
>>> Start("lobby", START_PARAMETER).describe()
"'lobby' from the start parameter"
>>> pose_type("Odometry")[0].__name__
'Odometry'
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

from geometry_msgs.msg import Pose, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from explainable_nav.errors import OptionError

START_PARAMETER = "the start parameter"

#: AMCL's ``amcl_pose`` QoS (nav2_amcl): the latest pose is latched. A subscription with this QoS
#: gets AMCL's last pose when it joins (a robot standing still publishes no other), but it never
#: matches a publisher with rclpy's default QoS (volatile): ``VOLATILE_POSE_QOS`` beside it does.
AMCL_POSE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Matches AMCL and a default-QoS publisher alike, but misses a pose latched before it joined.
VOLATILE_POSE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.VOLATILE)
#: Odometry comes fast and often best effort; a best-effort subscription matches either kind.
ODOMETRY_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.VOLATILE)

POSE_TYPES = {"PoseWithCovarianceStamped": (PoseWithCovarianceStamped, AMCL_POSE_QOS),
              "Odometry": (Odometry, ODOMETRY_QOS)}


@dataclass(frozen=True)
class Start:
    """A plan's start as given (a location id, an ``(x, y)`` in the map frame, or None) and
    where it came from (a resolved topic name or :data:`START_PARAMETER`)."""

    where: str | tuple[float, float] | None
    source: str = START_PARAMETER

    def describe(self) -> str:
        if self.where is None:
            return "no start yet"
        if isinstance(self.where, str):
            return f"'{self.where}' from {self.source}"
        return f"({self.where[0]:.2f}, {self.where[1]:.2f}) from {self.source}"


def pose_type(name: str) -> tuple[type, QoSProfile]:
    """The message class and subscription QoS of the ``pose_type`` parameter's value."""
    try:
        return POSE_TYPES[str(name).split("/")[-1]]
    except KeyError:
        raise OptionError(f"pose_type: '{name}' is not one of {', '.join(POSE_TYPES)}; use "
                         "PoseWithCovarianceStamped (AMCL's amcl_pose) or Odometry (nav_msgs)") from None


def subscription_qos(qos: QoSProfile) -> tuple[QoSProfile, ...]:
    """The QoS of the pose subscriptions for a ``pose_type``'s QoS: AMCL's latched pose and a
    volatile publisher's both reach the node (the pair sees AMCL's poses twice: see
    :class:`SamePose`)."""
    return (qos, VOLATILE_POSE_QOS) if qos is AMCL_POSE_QOS else (qos,)


class SamePose:
    """The same message seen by both pose subscriptions is taken once (by its stamp and pose)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._last: tuple | None = None

    def seen(self, msg: Any) -> bool:
        pose, frame = pose_of(msg)
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec, frame, pose.position.x, pose.position.y,
               pose.orientation.z, pose.orientation.w)
        with self._lock:
            again, self._last = key == self._last, key
        return again


def pose_of(msg: Any) -> tuple[Pose, str]:
    """The pose of a ``PoseWithCovarianceStamped`` or ``Odometry`` and the frame it is in."""
    return msg.pose.pose, msg.header.frame_id


class ErrorOnce:
    """A pose stream says a wrong frame many times a second: report each distinct error once."""

    def __init__(self) -> None:
        self._last: str | None = None

    def first(self, message: str | None) -> bool:
        """Note the latest outcome (None: fine); True when ``message`` is new and must be reported."""
        new = message is not None and message != self._last
        self._last = message
        return new


def on_roadmap(snapper: Any, xy: tuple[float, float], tolerance: float, topic: str) -> None:
    """Refuse a pose farther than ``tolerance`` from every location, naming the topic it came
    on (a :class:`ModelError`): taken as the start, it would fail each later goal under another
    name. No roadmap yet (``snapper`` None): nothing to check against, it is kept."""
    if snapper is not None:
        snapper.snap(*xy, tolerance, topic.lstrip("/"))
