"""Map, mission and profile files: the original's JSON and our YAML.

Our YAML map::

    name: my floor
    scale: 1.0                      # metres per coordinate unit (the original's "mur")
    locations:
      - {id: lobby, x: 0.0, y: 0.0, area: public}       # area: public | semi-private | private
      - {id: office, x: 4.0, y: 3.0, area: private}
    corridors:
      - {from: lobby, to: office, density: sparse}      # density: clear | sparse | dense
      - {from: office, to: lab, length: 7.5}            # length in metres; default: distance x scale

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

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import yaml

from explainable_nav.core.model import MAX_MAGNITUDE
from explainable_nav.navigation.domain import _read, find_config
from explainable_nav.navigation.map import (Corridor, Density, Location, MapError, NavMap, suggest, parse_area,
                                            parse_density)
from explainable_nav.navigation.profiles import CostProfile, PriceProfile, Profile, profile_from_mapping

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


# --- reading files ---------------------------------------------------------------
def _require(data: Mapping, key: str, where: str, what: str) -> Any:
    if key not in data:
        raise MapError(f"{where}: missing '{key}'; add {what}")
    return data[key]


def _num(value: Any, where: str) -> float:
    if (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
            or abs(value) > MAX_MAGNITUDE):
        raise MapError(f"{where}: {value!r} must be a finite number between -{MAX_MAGNITUDE:g} and {MAX_MAGNITUDE:g}")
    return float(value)


def _list(value: Any, where: str, what: str) -> list:
    """A field that must be a list (the original's JSON has no schema, so say which shape is wanted)."""
    if not isinstance(value, list):
        raise MapError(f"{where}: expected a list of {what}, got {type(value).__name__} {value!r:.40}")
    return value


def _obj(value: Any, where: str, what: str) -> Mapping:
    if not isinstance(value, Mapping):
        raise MapError(f"{where}: expected {{{what}}}, got {type(value).__name__} {value!r:.40}")
    return value


# --- maps -------------------------------------------------------------------------
def load_map(path: str | Path) -> NavMap:
    """A map in the original's JSON (``"map"`` + ``"obstacles"``) or our YAML (``locations``)."""
    p, data = _read(path)
    if not isinstance(data, Mapping):
        raise MapError(f"{p}: expected a mapping at the top; see the map format in the README")
    if "map" in data:
        return original_map(data, str(p), name=p.stem)
    if "locations" in data:
        return yaml_map(data, str(p), name=str(data.get("name", p.stem)))
    raise MapError(f"{p}: neither 'locations' (our YAML map) nor 'map' (the original's JSON); add one")


def original_map(data: Mapping, where: str, name: str = "map") -> NavMap:
    mur = _num(data.get("mur", 1.0), f"{where}: mur")
    nodes = _require(data, "map", where, "the list of locations")
    if not isinstance(nodes, list):
        raise MapError(f"{where}: 'map' must be a list of locations")
    locs, links = [], []
    for i, nd in enumerate(nodes):
        w = f"{where}: map[{i}]"
        if not isinstance(nd, Mapping):
            raise MapError(f"{w}: expected a mapping with node-id, coords, connected-to")
        nid = _require(nd, "node-id", w, "the location's id")
        coords = _require(nd, "coords", w, "coords: {x, y}")
        if not isinstance(coords, Mapping):
            raise MapError(f"{w}.coords: expected {{x, y}}")
        locs.append(Location(str(nid), _num(_require(coords, "x", f"{w}.coords", "x"), f"{w}.coords.x"),
                             _num(_require(coords, "y", f"{w}.coords", "y"), f"{w}.coords.y"),
                             parse_area(nd.get("area", "PUBLIC"), f"{w}.area")))
        for other in _list(nd.get("connected-to", []), f"{w}.connected-to", "location ids"):
            links.append((str(nid), str(other), f"{w}.connected-to"))
    by_id: dict[str, Location] = {}
    for loc in locs:
        if loc.id in by_id:
            raise MapError(f"{where}: duplicate node-id '{loc.id}'; give every location its own id")
        by_id[loc.id] = loc
    density: dict[frozenset, Density] = {}
    for i, ob in enumerate(_list(data.get("obstacles", []), f"{where}: obstacles", "obstacles")):
        w = f"{where}: obstacles[{i}]"
        ob = _obj(ob, w, "from-id, to-id, occlusion")
        a = str(_require(ob, "from-id", w, "the corridor's first location"))
        b = str(_require(ob, "to-id", w, "the corridor's second location"))
        density[frozenset((a, b))] = parse_density(_require(ob, "occlusion", w, "OCCLUDED or PARTIALLY_OCCLUDED"),
                                                   f"{w}.occlusion")
    corridors: dict[frozenset, Corridor] = {}
    for a, b, w in links:
        if b not in by_id:
            raise MapError(f"{w}: unknown location '{b}'{suggest(b, by_id)}; fix the id or add the location")
        key = frozenset((a, b))
        if key not in corridors and a != b:
            la, lb = by_id[a], by_id[b]
            corridors[key] = Corridor(a, b, math.hypot(la.x - lb.x, la.y - lb.y) * mur,
                                      density.get(key, Density.CLEAR))
    for key in density:
        if key not in corridors:
            a, b = sorted(key)
            raise MapError(f"{where}: obstacles name corridor {a}-{b}, which no 'connected-to' lists; "
                           "add it to 'connected-to' or remove the obstacle")
    return NavMap.build(locs, corridors.values(), name=name, where=where)


def yaml_map(data: Mapping, where: str, name: str = "map") -> NavMap:
    known = {"name", "scale", "locations", "corridors", "description"}
    unknown = set(data) - known
    if unknown:
        raise MapError(f"{where}: unknown key '{sorted(unknown)[0]}'; known: {', '.join(sorted(known))}")
    scale = _num(data.get("scale", 1.0), f"{where}: scale")
    locs = []
    for i, nd in enumerate(_list(_require(data, "locations", where, "a list of locations") or [],
                                 f"{where}: locations", "locations {id, x, y, area}")):
        w = f"{where}: locations[{i}]"
        if not isinstance(nd, Mapping):
            raise MapError(f"{w}: expected {{id, x, y, area}}")
        extra = set(nd) - {"id", "x", "y", "area", "label"}
        if extra:
            raise MapError(f"{w}: unknown key '{sorted(extra)[0]}'; use id, x, y, area")
        locs.append(Location(str(_require(nd, "id", w, "an id")), _num(_require(nd, "x", w, "x"), f"{w}.x"),
                             _num(_require(nd, "y", w, "y"), f"{w}.y"), parse_area(nd.get("area", "public"), f"{w}.area")))
    pos = {loc.id: loc for loc in locs}
    cors = []
    for i, c in enumerate(_list(data.get("corridors") or [], f"{where}: corridors", "corridors {from, to, density}")):
        w = f"{where}: corridors[{i}]"
        if not isinstance(c, Mapping):
            raise MapError(f"{w}: expected {{from, to, density, length}}")
        extra = set(c) - {"from", "to", "density", "length"}
        if extra:
            raise MapError(f"{w}: unknown key '{sorted(extra)[0]}'; use from, to, density, length")
        a, b = str(_require(c, "from", w, "a location id")), str(_require(c, "to", w, "a location id"))
        if "length" in c:
            length = c["length"]
            if isinstance(length, bool) or not isinstance(length, (int, float)) or not abs(length) <= MAX_MAGNITUDE:
                raise MapError(f"{w}.length: {length!r} must be a number > 0 and <= {MAX_MAGNITUDE:g} (metres)")
        elif a in pos and b in pos:
            length = math.hypot(pos[a].x - pos[b].x, pos[a].y - pos[b].y) * scale
        else:
            length = 1.0  # NavMap.build reports the unknown id
        cors.append(Corridor(a, b, float(length), parse_density(c.get("density", "clear"), f"{w}.density")))
    return NavMap.build(locs, cors, name=name, where=where)


def dump_yaml_map(nav: NavMap) -> str:
    """Our YAML for a map (lengths written out, so any scale round-trips)."""
    data = {"name": nav.name,
            "locations": [{"id": loc.id, "x": loc.x, "y": loc.y, "area": loc.area.value} for loc in nav.locations],
            "corridors": [{"from": c.a, "to": c.b, "length": round(c.length, 6), "density": c.density.value}
                          for c in nav.corridors]}
    return yaml.safe_dump(data, sort_keys=False)


# --- missions and profiles --------------------------------------------------------
def load_mission(path: str | Path | None = None) -> Mission:
    """A mission in the original's JSON or our YAML; None: the embedded default mission."""
    if path is None:
        found = find_config(DEFAULT_MISSION)
        if found is None:
            raise MapError(f"--mission: not given and no embedded {DEFAULT_MISSION} found; pass --mission FILE")
        path = found
    p, data = _read(path)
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
    prof = CostProfile.from_preference_info(_require(data, "preference-info", w, "the cost profile"),
                                            f"{w}: preference-info", name=p.stem)
    map_file = data.get("map-file")
    return Mission("goal", prof, str(_require(data, "start-id", w, "the start location")),
                   str(_require(data, "goal-id", w, "the goal location")),
                   map_path=_locate(p, str(map_file)) if map_file else None, name=p.stem, source=p)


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
    prof = profile_from_mapping(_require(data, "profile", w, "a profile: {prices: ...}"), f"{w}: profile",
                                name=name)
    map_path = _locate(p, str(data["map"])) if "map" in data else None
    if kind == "goal":
        if "waypoints" in data:
            raise MapError(f"{w}: waypoints: only a patrol mission has waypoints; set 'mission: patrol' or remove them")
        return Mission("goal", prof, str(_require(data, "start", w, "the start location id")),
                       str(_require(data, "goal", w, "the goal location id")), map_path=map_path, name=name, source=p)
    wps = check_waypoints(_require(data, "waypoints", w, "the list of locations to patrol"), f"{w}: waypoints")
    if "goal" in data:
        raise MapError(f"{w}: goal: a patrol has no goal; remove it (waypoints repeat forever)")
    msr = data.get("max_steps_per_round")
    if msr is not None and (isinstance(msr, bool) or not isinstance(msr, int) or msr < 1):
        raise MapError(f"{w}: max_steps_per_round: {msr!r} must be a whole number >= 1")

    return Mission("patrol", prof, str(data.get("start", wps[0])), None, wps, map_path=map_path, name=name,
                   source=p, max_steps_per_round=msr)


def _locate(mission_path: Path, ref: str) -> Path:
    """A map file named by a mission: relative to the mission, else in a ``maps/`` folder
    beside one of its parent folders (the original's study layout), else as given."""
    direct = mission_path.parent / ref
    if direct.exists():
        return direct
    for parent in list(mission_path.parents)[:4]:
        cand = parent / "maps" / ref
        if cand.exists():
            return cand
    return direct


def load_mission_and_map(mission: str | Path | None, map_path: str | Path | None = None) -> tuple[Mission, NavMap]:
    """The mission and its map (``map_path`` overrides the mission's own reference)."""
    m = load_mission(mission)
    if map_path is None:
        if m.map_path is None:
            raise MapError(f"{m.source}: names no map; pass --map MAP or add 'map: FILE' to the mission")
        if not m.map_path.exists():
            raise MapError(f"{m.source}: map file '{m.map_path}' not found; fix the mission's map reference or pass --map")
        map_path = m.map_path
    return m, load_map(map_path)


def load_profile(path: str | Path) -> Profile:
    """A user profile: our YAML (``prices`` / ``preference``, or a mission with a ``profile``),
    the original's mission JSON (``preference-info``) or ``simpleCostStructure.json``."""
    p, data = _read(path)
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


__all__ = ["Mission", "load_map", "load_mission", "load_mission_and_map", "load_profile", "dump_yaml_map"]
