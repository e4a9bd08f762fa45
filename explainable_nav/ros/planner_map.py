"""The planner's map: the grids received (floor map and the two masks), when to build the roadmap
from them (the first one waits ``mask_wait`` for its masks), the build, and the roadmap and
snapper every request is planned on. A map file sets the roadmap once, at configure.

The state is guarded by the node's lock, which the request lifecycle shares (a re-plan on a new
roadmap reads both): methods marked "caller holds the lock" expect it held.
"""

from __future__ import annotations

import threading
import time
from typing import Any, Callable

from explainable_nav.errors import ExplainableNavError
from explainable_nav.navigation.map import NavMap
from explainable_nav.navigation.roadmap import RoadmapParams, build_roadmap
from explainable_nav.ros.common import failure_reason
from explainable_nav.ros.planner_outputs import PlannerOutputs
from explainable_nav.navigation.poses import FreeSpace
from explainable_nav.ros.planning import Snapper
from explainable_nav_msgs.msg import PlannerStatus

MASKS = ("area_mask", "density_mask")


class MapInputs:
    """``param(name)`` the node's parameters, ``roadmap()`` its roadmap parameters, ``topic(name)``
    a resolved topic name, ``source()`` where the map comes from (for the status)."""

    def __init__(self, lock: threading.Lock, outputs: PlannerOutputs, param: Callable[[str], Any],
                 roadmap: Callable[[], RoadmapParams], topic: Callable[[str], str], source: Callable[[], str]) -> None:
        self._lock, self._out, self._p, self._roadmap, self._topic, self._source = \
            lock, outputs, param, roadmap, topic, source
        self.forget()

    def forget(self) -> None:
        """The state a configure starts from (and a cleanup returns to)."""
        self.grids: dict[str, Any] = {}
        self.dirty = False  # build the roadmap at the next turn of the solver
        self.rebuilding = False  # a new roadmap is built and not yet compared: its re-plan may follow
        self.changed: set[str] = set()  # grids received since the last rebuild
        self._map_since: float | None = None  # when the map came while masks were still awaited (mask_wait)
        self.navmap: NavMap | None = None
        self.snapper: Snapper | None = None

    def current(self) -> tuple[NavMap | None, Snapper | None]:
        with self._lock:
            return self.navmap, self.snapper

    def add(self, key: str, grid: Any) -> None:
        """A grid received (checked by the caller): a rebuild is due once the grids are ready."""
        with self._lock:
            self.grids[key] = grid
            self.changed.add(key)
            self.dirty = self.ready()

    def missing_masks(self) -> list[str]:
        """Caller holds the lock. The masks not received yet."""
        return [k for k in MASKS if k not in self.grids]

    def ready(self) -> bool:
        """Caller holds the lock. Whether to build the roadmap now: the map is here and, for the
        first roadmap, every mask too or ``mask_wait`` seconds have passed since the map came (one
        build with every mask, not one per grid, and no goal planned without a mask on its way)."""
        if "map" not in self.grids:
            return False
        if self.navmap is not None or not self.missing_masks() or float(self._p("mask_wait")) <= 0:
            return True
        if self._map_since is None:
            self._map_since = time.monotonic()
        return time.monotonic() - self._map_since >= float(self._p("mask_wait"))

    def waiting_for_masks(self) -> bool:
        """Caller holds the lock. The first roadmap is held back for a mask (mask_wait)."""
        return self.navmap is None and "map" in self.grids and not self.dirty and not self.ready()

    def take_rebuild(self) -> tuple[bool, set[str], dict[str, Any], NavMap | None]:
        """Caller holds the lock. For the solver's turn: whether to rebuild, the grids changed since
        the last build, the grids, and the roadmap before."""
        rebuild, self.dirty = self.dirty, False
        self.rebuilding = rebuild
        changed, self.changed = self.changed, set()
        return rebuild, changed, dict(self.grids), self.navmap

    def mask_wait_status(self) -> bool:
        """While the first roadmap waits for masks: True once the wait is over (build now), else
        the status says which masks it waits for."""
        with self._lock:
            if self.navmap is not None or "map" not in self.grids or self.dirty:
                return False
            missing = self.missing_masks()
            ready = self.ready()
            if ready:
                self.dirty = True
            left = float(self._p("mask_wait")) - (time.monotonic() - (self._map_since or time.monotonic()))
        if not ready and missing:
            topics = ", ".join(f"{k} on {self._topic(k + '_topic')}" for k in missing)
            self._out.status(PlannerStatus.IDLE, f"waiting for {topics} before building the roadmap "
                             f"({max(left, 0.0):.0f} s more, then without it: mask_wait)")
        return ready

    def rebuild(self, grids: dict[str, Any]) -> bool:
        """Build the roadmap from ``grids``; False (an ERROR status said why) if it cannot be."""
        try:
            params = self._roadmap()
            nav = build_roadmap(grids["map"], params, grids.get("area_mask"), grids.get("density_mask"),
                                name="roadmap", memory_budget=int(self._p("roadmap.memory_budget_mb")) * 2 ** 20,
                                budget_name="roadmap.memory_budget_mb")
        except Exception as exc:  # noqa: BLE001 - an absurd grid (resolution 1e30) is an ERROR status, not an exit
            self._out.error(failure_reason(exc) if isinstance(exc, ExplainableNavError)
                            else f"roadmap: {failure_reason(exc)}")
            return False
        self.set(nav, FreeSpace.of(grids["map"], params))
        masks = ", ".join(k for k in MASKS if k in grids) or "no masks"
        self._out.status(PlannerStatus.IDLE, f"roadmap ready: {len(nav.ids)} locations, "
                         f"{nav.graph.number_of_edges()} corridors ({masks})", 0.0)
        return True

    def set(self, nav: NavMap, space: FreeSpace | None = None) -> None:
        """Plan on ``nav`` from now on; ``space``: the free space poses are joined through (None:
        a hand-made map, poses snap to the nearest location)."""
        with self._lock:
            self.navmap, self.snapper = nav, Snapper(nav, space)
        self._out.health.map_set(self._out.now(), self._source())
