"""Missions and profiles: what the robot must do, and how much its user minds each QA.

Our YAML mission (``map`` is relative to the mission file)::

    mission: goal                   # or: patrol
    map: ../maps/default_floor.yaml
    start: lobby
    goal: office                    # patrol: waypoints: [a, b, c] (start defaults to the first)
    profile:
      prices:                       # dollars per 'per' units; listing order = exploration order
        travel_time: {cost: 1, per: 1}
        collision: {cost: 10, per: 0.1}
        intrusiveness: {cost: 11, per: 1}

Every error is one :class:`~explainable_nav.navigation.map.MapError` line naming the
file, the field and the fix.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from explainable_nav.core.documents import exists
from explainable_nav.navigation.domain import find_config, read_data
from explainable_nav.navigation.formats import load_map, require
from explainable_nav.navigation.map import MapError, NavMap
from explainable_nav.navigation.profiles import CostProfile, PriceProfile, Profile, profile_from_mapping
from explainable_nav.navigation.roadmap import RoadmapParams

DEFAULT_MISSION = "missions/default.yaml"


@dataclass(frozen=True)
class Mission:
    """What the robot must do and how much the user minds each QA.

    ``kind`` "goal": ``start`` -> ``goal`` (expected total cost). ``kind`` "patrol": visit
    ``waypoints`` in order, forever (long-run average cost), starting at ``start``.
    ``max_steps_per_round`` (patrol): every round is padded to this many steps with
    zero-cost waits (None: the builder's default), see :mod:`~explainable_nav.navigation.builder`.
    """

    kind: str
    profile: Profile
    start: str
    goal: str | None = None
    waypoints: tuple[str, ...] = ()
    map_path: Path | None = None
    name: str = ""
    source: Path | None = None
    max_steps_per_round: int | None = None

    @property
    def is_patrol(self) -> bool:
        return self.kind == "patrol"


def check_waypoints(waypoints: Any, where: str = "waypoints") -> tuple[str, ...]:
    """A patrol's waypoints: a list of at least two location ids, none following itself (the
    list repeats forever, so the last must not be the first either); errors name ``where``."""
    if not isinstance(waypoints, (list, tuple)) or len(waypoints) < 2:
        raise MapError(f"{where}: give a list of at least two locations to patrol")
    wps = tuple(str(x) for x in waypoints)
    for i in range(len(wps)):
        if wps[i] == wps[(i + 1) % len(wps)]:
            raise MapError(f"{where}: '{wps[i]}' follows itself (the list repeats forever); remove the repeat")
    return wps


def load_mission(path: str | Path | None = None) -> Mission:
    """A mission in the original's JSON or our YAML; None: the embedded default mission."""
    if path is None:
        found = find_config(DEFAULT_MISSION)
        if found is None:
            raise MapError(f"--mission: not given and no embedded {DEFAULT_MISSION} found; pass --mission FILE")
        path = found
    p, data = read_data(path)
    if not isinstance(data, Mapping):
        raise MapError(f"{p}: expected a mapping at the top; see the mission format in the README")
    if "preference-info" in data and "start-id" in data:
        return original_mission(data, p)
    if "mission" in data or "start" in data or "waypoints" in data:
        return yaml_mission(data, p)
    raise MapError(f"{p}: not a mission: add 'mission: goal|patrol' (our YAML) or "
                   "'start-id'/'goal-id'/'preference-info' (the original's JSON)")


def original_mission(data: Mapping, p: Path) -> Mission:
    w = str(p)
    prof = CostProfile.from_preference_info(require(data, "preference-info", w, "the cost profile"),
                                            f"{w}: preference-info", name=p.stem)
    map_file = data.get("map-file")
    return Mission("goal", prof, str(require(data, "start-id", w, "the start location")),
                   str(require(data, "goal-id", w, "the goal location")),
                   map_path=_locate(p, _map_ref(map_file, f"{w}: map-file")) if map_file else None,
                   name=p.stem, source=p)


def yaml_mission(data: Mapping, p: Path) -> Mission:
    w = str(p)
    known = {"mission", "map", "start", "goal", "waypoints", "profile", "name", "description",
             "max_steps_per_round"}
    unknown = set(data) - known
    if unknown:
        raise MapError(f"{w}: unknown key '{sorted(unknown)[0]}'; known: {', '.join(sorted(known))}")
    kind = str(data.get("mission", "goal"))
    if kind not in ("goal", "patrol"):
        raise MapError(f"{w}: mission: '{kind}' is not a mission kind; use goal or patrol")
    name = str(data.get("name", p.stem))
    prof = profile_from_mapping(require(data, "profile", w, "a profile: {prices: ...}"), f"{w}: profile",
                                name=name)
    map_path = _locate(p, _map_ref(data["map"], f"{w}: map")) if "map" in data else None
    if kind == "goal":
        if "waypoints" in data:
            raise MapError(f"{w}: waypoints: only a patrol mission has waypoints; set 'mission: patrol' or remove them")
        return Mission("goal", prof, str(require(data, "start", w, "the start location id")),
                       str(require(data, "goal", w, "the goal location id")), map_path=map_path, name=name, source=p)
    wps = check_waypoints(require(data, "waypoints", w, "the list of locations to patrol"), f"{w}: waypoints")
    if "goal" in data:
        raise MapError(f"{w}: goal: a patrol has no goal; remove it (waypoints repeat forever)")
    msr = data.get("max_steps_per_round")
    if msr is not None and (isinstance(msr, bool) or not isinstance(msr, int) or msr < 1):
        raise MapError(f"{w}: max_steps_per_round: {msr!r} must be a whole number >= 1")

    return Mission("patrol", prof, str(data.get("start", wps[0])), None, wps, map_path=map_path, name=name,
                   source=p, max_steps_per_round=msr)


def _map_ref(ref: object, where: str) -> str:
    """A mission's map reference: a file name, nothing else."""
    if not isinstance(ref, str) or not ref.strip():
        raise MapError(f"{where}: {type(ref).__name__} {ref!r:.40} is not a file name; "
                       "give the map file's path as a string")
    return ref


def _locate(mission_path: Path, ref: str) -> Path:
    """A map file named by a mission: relative to the mission, else in a ``maps/`` folder
    beside one of its parent folders (the original's study layout), else as given."""
    direct = mission_path.parent / ref
    if exists(direct):
        return direct
    for parent in list(mission_path.parents)[:4]:
        cand = parent / "maps" / ref
        if exists(cand):
            return cand
    return direct


def load_mission_and_map(mission: str | Path | None, map_path: str | Path | None = None,
                         roadmap: RoadmapParams | None = None) -> tuple[Mission, NavMap]:
    """The mission and its map (``map_path`` overrides the mission's own reference); ``roadmap``:
    how an occupancy-grid map becomes a roadmap."""
    m = load_mission(mission)
    if map_path is None:
        if m.map_path is None:
            raise MapError(f"{m.source}: names no map; pass --map MAP or add 'map: FILE' to the mission")
        if not exists(m.map_path):
            raise MapError(f"{m.source}: map file '{m.map_path}' not found; fix the mission's map reference or pass --map")
        map_path = m.map_path
    return m, load_map(map_path, roadmap)


def load_profile(path: str | Path) -> Profile:
    """A user profile: our YAML (``prices`` / ``preference``, or a mission with a ``profile``),
    the original's mission JSON (``preference-info``) or ``simpleCostStructure.json``."""
    p, data = read_data(path)
    if not isinstance(data, Mapping):
        raise MapError(f"{p}: expected a mapping; see the profile format in the README")
    if "preference-info" in data and "start-id" in data:
        return original_mission(data, p).profile
    if "profile" in data:
        return profile_from_mapping(data["profile"], f"{p}: profile", name=p.stem)
    if "prices" in data or "preference" in data or "preference-info" in data:
        return profile_from_mapping(data, str(p), name=p.stem)
    if any(k in data for k in ("travelTime", "travel_time")):
        return PriceProfile.from_mapping(data, str(p), name=p.stem)
    raise MapError(f"{p}: not a profile; give 'prices: {{travel_time: {{cost, per}}, ...}}' or 'preference: [...]'")


__all__ = ["DEFAULT_MISSION", "Mission", "check_waypoints", "load_mission", "load_mission_and_map", "load_profile"]
