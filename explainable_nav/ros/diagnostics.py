"""The planner's health on ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``), as Nav2 and
``rqt_robot_monitor`` read it: map age, the last solve's time, whether its alternatives are
proven optimal, the last error.

:class:`Health` is updated by the node where each fact arises (the map set, a plan published,
an error); :func:`status_of` turns it into one ``DiagnosticStatus``: OK, WARN (no map yet, or
alternatives not proven optimal) or ERROR (the last request failed).

>>> h = Health()
>>> h.map_set(10.0, "default_floor")
>>> h.solved(11.0, plan_id=3, seconds=0.25, proven=True)
>>> s = status_of(h, 12.5, name="planner")
>>> s.level == DiagnosticStatus.OK, s.message, {v.key: v.value for v in s.values}["map age (s)"]
(True, 'plan 3 solved in 250 ms, proven optimal', '2.5')
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

#: The topic every ROS diagnostics tool reads (absolute, as diagnostic_aggregator expects it).
DIAGNOSTICS = "/diagnostics"


@dataclass
class Health:
    """What the planner last did; the times are the node clock's seconds."""

    map_name: str = ""
    map_time: float | None = None
    plan_id: int = 0
    solve_seconds: float | None = None
    solved_time: float | None = None
    proven: bool | None = None
    error: str = ""
    error_time: float | None = None
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def map_set(self, now: float, name: str) -> None:
        with self._lock:
            self.map_name, self.map_time = name, now

    def solved(self, now: float, plan_id: int, seconds: float, proven: bool) -> None:
        with self._lock:
            self.plan_id, self.solve_seconds, self.solved_time, self.proven = plan_id, seconds, now, proven
            self.error, self.error_time = "", None  # the last request succeeded

    def failed(self, now: float, message: str) -> None:
        with self._lock:
            self.error, self.error_time = message, now


def status_of(health: Health, now: float, name: str = "planner", hardware_id: str = "") -> DiagnosticStatus:
    """The planner's one ``DiagnosticStatus`` now."""
    with health._lock:
        h = Health(health.map_name, health.map_time, health.plan_id, health.solve_seconds, health.solved_time,
                   health.proven, health.error, health.error_time)
    values = {
        "map": h.map_name or "(none)",
        "map age (s)": "" if h.map_time is None else f"{now - h.map_time:.1f}",
        "last plan id": str(h.plan_id) if h.solve_seconds is not None else "",
        "last solve time (s)": "" if h.solve_seconds is None else f"{h.solve_seconds:.3f}",
        "proven optimal": "" if h.proven is None else str(h.proven).lower(),
        "last error": h.error,
    }
    if h.error:
        level, message = DiagnosticStatus.ERROR, h.error
    elif h.map_time is None:
        level, message = DiagnosticStatus.WARN, "no map yet"
    elif h.solve_seconds is None:
        level, message = DiagnosticStatus.OK, "map ready, no plan yet"
    else:
        proven = "proven optimal" if h.proven else "alternatives not proven optimal (time limit)"
        level = DiagnosticStatus.OK if h.proven else DiagnosticStatus.WARN
        message = f"plan {h.plan_id} solved in {h.solve_seconds * 1000:.0f} ms, {proven}"
    return DiagnosticStatus(level=level, name=f"explainable_nav: {name}", message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=k, value=v) for k, v in values.items()])
