"""The run report's data: plain values, one robot's run at a time, nothing to decode any more.

Every figure the page shows is computed here or by the reader once and passed on; the HTML
writer only formats.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field

#: Timeline event kinds, in the words of the page's legend.
GOAL, PLAN, REPLAN, QUESTION, ANSWER, PREFERENCE, ERROR, STATUS, END = (
    "goal", "plan", "re-plan", "question", "answer", "preference", "error", "status", "end")


@dataclass(frozen=True)
class MapData:
    """A roadmap as the planner's context gave it: what a map picture needs."""

    locations: tuple[tuple[str, float, float, str], ...]  # id, x, y, area
    corridors: tuple[tuple[str, str, float, str], ...]  # a, b, length (m), density
    lattice: bool = False

    @property
    def key(self) -> str:
        """Equal maps have equal keys: a map re-sent with every plan is drawn once."""
        cached = self.__dict__.get("_key")
        if cached is None:
            text = json.dumps([self.locations, self.corridors, self.lattice])
            cached = hashlib.sha1(text.encode()).hexdigest()[:12]
            object.__setattr__(self, "_key", cached)
        return cached

    def length(self, a: str, b: str) -> float | None:
        """The corridor's length between two locations (either way), None when there is none."""
        return self._lengths().get((a, b))

    def _lengths(self) -> dict[tuple[str, str], float]:
        cached = self.__dict__.get("_length_cache")
        if cached is None:
            cached = {}
            for a, b, length, _ in self.corridors:
                cached[(a, b)] = cached[(b, a)] = length
            object.__setattr__(self, "_length_cache", cached)
        return cached

    def position(self, location: str) -> tuple[float, float] | None:
        cached = self.__dict__.get("_position_cache")
        if cached is None:
            cached = {i: (x, y) for i, x, y, _ in self.locations}
            object.__setattr__(self, "_position_cache", cached)
        return cached.get(location)


@dataclass(frozen=True)
class Segment:
    """One drawn leg in map coordinates; ``fast``: at the top speed (drawn dark blue)."""

    x0: float
    y0: float
    x1: float
    y1: float
    fast: bool = True


@dataclass(frozen=True)
class RouteView:
    """One panel of a plan: the robot's plan or an alternative."""

    name: str  # "plan 3" / "alternative 1: improves collision"
    route: str  # "lobby => h1 => lab"
    segments: tuple[Segment, ...]
    proven: bool = True  # an alternative the solver proved optimal (a plan always is)
    gap: float = 0.0


@dataclass(frozen=True)
class PlanView:
    """An explained plan: its map, its panels, its words, its QA table."""

    plan_id: int
    stamp_ns: int
    start: str
    goal: str
    criterion: str
    map_key: str | None  # None: no context was recorded before it (no picture)
    text: str
    routes: tuple[RouteView, ...]  # the plan first, then each alternative
    qa_names: tuple[str, ...]  # table rows
    qa_values: tuple[tuple[str, ...], ...]  # per row, one formatted value per route
    distance: float | None  # metres along the plan's route (None: a corridor is not in the map)
    ends: tuple[tuple[str, float, float], ...] = ()  # ("Start"|"Goal"|"1".., x, y) marks
    notes: tuple[str, ...] = ()  # already best, skipped QAs
    answer: bool = False  # an Explain service answer, not a published plan

    @property
    def anchor(self) -> str:
        return f"answer-{self.plan_id}-{self.stamp_ns}" if self.answer else f"plan-{self.plan_id}"

    @property
    def unproven(self) -> int:
        return sum(not r.proven for r in self.routes)


@dataclass(frozen=True)
class ChangeView:
    """A re-plan that changed the plan: the old route beside the new one."""

    stamp_ns: int
    previous_plan_id: int
    new_plan_id: int
    reason: str
    text: str
    old_route: str
    new_route: str
    old_map_key: str | None
    new_map_key: str | None
    old_segments: tuple[Segment, ...]
    new_segments: tuple[Segment, ...]
    changed: tuple[Segment, ...]  # the corridors that changed on the old route

    @property
    def anchor(self) -> str:
        return f"change-{self.previous_plan_id}-{self.new_plan_id}"


@dataclass(frozen=True)
class Event:
    """One line of the timeline."""

    stamp_ns: int
    kind: str
    text: str
    anchor: str = ""  # the section of the page it links to


@dataclass(frozen=True)
class Summary:
    goals: int
    distance: float  # metres: each goal's last plan's route
    explanations: int
    changes: int
    corrections: int  # Prefer answers that set new priorities
    unproven: int  # alternatives (in plans and answers) not proven optimal
    errors: int


@dataclass
class Run:
    """One robot's run: the recordings it came from and everything the page says about it."""

    name: str  # the namespace ("/" for none) or a file's name
    files: tuple[str, ...]
    start_ns: int
    end_ns: int
    messages: int
    truncated: bool  # a file had no summary (cut off): these are the messages written before
    ending: str  # where and how the recording ends, in words
    events: list[Event] = field(default_factory=list)
    plans: list[PlanView] = field(default_factory=list)
    changes: list[ChangeView] = field(default_factory=list)
    maps: dict[str, MapData] = field(default_factory=dict)
    summary: Summary | None = None
