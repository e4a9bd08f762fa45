"""Map files: the original's JSON and our YAML (missions and profiles: :mod:`~explainable_nav.navigation.mission`).

Our YAML map::

    name: my floor
    scale: 1.0                      # metres per coordinate unit (the original's "mur")
    locations:
      - {id: lobby, x: 0.0, y: 0.0, area: public}       # area: public | semi-private | private
      - {id: office, x: 4.0, y: 3.0, area: private}
    corridors:
      - {from: lobby, to: office, density: sparse}      # density: clear | sparse | dense
      - {from: office, to: lab, length: 7.5}            # length in metres; default: distance x scale

The compact layout of the same map, which :func:`dump_yaml_map` writes: each list a block of
text, one location or corridor per line, comma-separated (csv quoting: ``"a, b"``; a ``#`` line
is a comment). A building of 10,000 locations is then a handful of YAML values instead of
~400,000, which libyaml turns into Python objects at ~150,000 a second::

    name: my floor
    locations: |
      # id, x, y, area                  (area optional: public)
      lobby, 0.0, 0.0, public
      office, 4.0, 3.0, private
    corridors: |
      # from, to, length, density       (length optional or '-': distance x scale; density: clear)
      lobby, office, -, sparse
      office, lab, 7.5

The binary layout (a ``.npz`` file, :func:`dump_npz_map`): the same map as numpy arrays, for
maps of 10^5-10^6 locations, which it loads in a fraction of a second (no text to parse, no
object per location): ``format`` ("explainable_nav map 1"), ``name``, ``ids`` (the ids' UTF-8,
one per line), ``x``, ``y``, ``area`` (codes: 0 public, 1 semi-private, 2 private), ``a``, ``b``
(corridor ends, indices into the ids), ``length`` (metres) and ``density`` (0 clear, 1 sparse,
2 dense). It is read with numpy's loader without pickles, and is refused up front, before any
member is read, if its members would unpack to more than ``EXPLAINABLE_NAV_MAX_FILE_MB``.

Every error is one :class:`~explainable_nav.navigation.map.MapError` line naming the
file, the field and the fix.
"""

from __future__ import annotations

import csv
import io
import math
import re
import zipfile
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

from explainable_nav.core.documents import read_bytes
from explainable_nav.core.gcpause import paused_gc
from explainable_nav.core.limits import clip, limit, over_limit
from explainable_nav.core.model import MAX_MAGNITUDE
from explainable_nav.navigation.domain import read_data
from explainable_nav.navigation.grid_maps import is_grid_map, load_grid_map
from explainable_nav.navigation.roadmap import RoadmapParams
from explainable_nav.navigation.route_graph import is_route_graph, load_route_graph
from explainable_nav.navigation.map import (Area, Corridor, Density, Location, MapError, NavMap, suggest, parse_area,
                                            parse_density)



# --- reading files ---------------------------------------------------------------
def require(data: Mapping, key: str, where: str, what: str) -> Any:
    """``data[key]``, or one line naming ``where``, the missing key and ``what`` to add."""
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
@paused_gc()  # many small acyclic objects: see core/gcpause.py
def load_map(path: str | Path, roadmap: RoadmapParams | None = None) -> NavMap:
    """A map in the original's JSON (``"map"`` + ``"obstacles"``), our YAML (``locations``), or an
    occupancy grid (a map_server map YAML, or our roadmap file: :mod:`.grid_maps`), whose lattice
    roadmap is built with ``roadmap`` (default :class:`RoadmapParams`), or a Nav2 route graph
    (GeoJSON, or our route-graph file with its map: :mod:`.route_graph`), or our binary map
    (``.npz``: :func:`dump_npz_map`)."""
    if Path(path).suffix.lower() == ".npz":
        return npz_map(path)
    p, data = read_data(path)
    if not isinstance(data, Mapping):
        raise MapError(f"{p}: expected a mapping at the top; see the map format in the README")
    if is_grid_map(data):
        return load_grid_map(p, data, roadmap)
    if is_route_graph(data):
        grid = roadmap or RoadmapParams()
        return load_route_graph(p, data, grid.robot_radius, grid.inflation).nav
    if "map" in data:
        return original_map(data, str(p), name=p.stem)
    if "locations" in data:
        return yaml_map(data, str(p), name=str(data.get("name", p.stem)))
    raise MapError(f"{p}: neither 'locations' (our YAML map), 'map' (the original's JSON), 'image' (a map_server "
                   "map YAML), 'roadmap' (our roadmap file), 'route_graph' (our route-graph file) nor a GeoJSON "
                   "FeatureCollection (a Nav2 route graph); add one")


def original_map(data: Mapping, where: str, name: str = "map") -> NavMap:
    mur = _num(data.get("mur", 1.0), f"{where}: mur")
    nodes = require(data, "map", where, "the list of locations")
    if not isinstance(nodes, list):
        raise MapError(f"{where}: 'map' must be a list of locations")
    locs, links = [], []
    for i, nd in enumerate(nodes):
        w = f"{where}: map[{i}]"
        if not isinstance(nd, Mapping):
            raise MapError(f"{w}: expected a mapping with node-id, coords, connected-to")
        nid = require(nd, "node-id", w, "the location's id")
        coords = require(nd, "coords", w, "coords: {x, y}")
        if not isinstance(coords, Mapping):
            raise MapError(f"{w}.coords: expected {{x, y}}")
        locs.append(Location(str(nid), _num(require(coords, "x", f"{w}.coords", "x"), f"{w}.coords.x"),
                             _num(require(coords, "y", f"{w}.coords", "y"), f"{w}.coords.y"),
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
        a = str(require(ob, "from-id", w, "the corridor's first location"))
        b = str(require(ob, "to-id", w, "the corridor's second location"))
        density[frozenset((a, b))] = parse_density(require(ob, "occlusion", w, "OCCLUDED or PARTIALLY_OCCLUDED"),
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


@paused_gc()  # many small acyclic objects: see core/gcpause.py
def yaml_map(data: Mapping, where: str, name: str = "map") -> NavMap:
    known = {"name", "scale", "locations", "corridors", "description"}
    unknown = set(data) - known
    if unknown:
        raise MapError(f"{where}: unknown key '{sorted(unknown)[0]}'; known: {', '.join(sorted(known))}")
    scale = _num(data.get("scale", 1.0), f"{where}: scale")
    tables = [isinstance(data.get(k), str) for k in ("locations", "corridors")]
    if any(tables):
        if isinstance(data.get("locations"), list) or (isinstance(data.get("corridors"), list) and data["corridors"]):
            raise MapError(f"{where}: one of 'locations' and 'corridors' is a table and the other a list; "
                           "write both as tables (the compact layout) or both as lists")
        return table_map(data, where, name, scale)
    locs = []
    for i, nd in enumerate(_list(require(data, "locations", where, "a list of locations") or [],
                                 f"{where}: locations", "locations {id, x, y, area} (or a table of 'id x y area' lines)")):
        w = f"{where}: locations[{i}]"
        if not isinstance(nd, Mapping):
            raise MapError(f"{w}: expected {{id, x, y, area}}")
        extra = set(nd) - {"id", "x", "y", "area", "label"}
        if extra:
            raise MapError(f"{w}: unknown key '{sorted(extra)[0]}'; use id, x, y, area")
        locs.append(Location(str(require(nd, "id", w, "an id")), _num(require(nd, "x", w, "x"), f"{w}.x"),
                             _num(require(nd, "y", w, "y"), f"{w}.y"), parse_area(nd.get("area", "public"), f"{w}.area")))
    pos = {loc.id: loc for loc in locs}
    cors = []
    for i, c in enumerate(_list(data.get("corridors") or [], f"{where}: corridors",
                                "corridors {from, to, density} (or a table of 'from to length density' lines)")):
        w = f"{where}: corridors[{i}]"
        if not isinstance(c, Mapping):
            raise MapError(f"{w}: expected {{from, to, density, length}}")
        extra = set(c) - {"from", "to", "density", "length"}
        if extra:
            raise MapError(f"{w}: unknown key '{sorted(extra)[0]}'; use from, to, density, length")
        a, b = str(require(c, "from", w, "a location id")), str(require(c, "to", w, "a location id"))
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


LOCATION_COLUMNS = "id, x, y, area"
CORRIDOR_COLUMNS = "from, to, length, density"
_COMMENT_LINE = re.compile(r"^[ \t]*#.*$", re.M)
_LEADING_SPACE = re.compile(r"^[ \t]+", re.M)


def _table(value: Any, where: str, columns: str, least: int) -> list[tuple[int, list[str]]]:
    """(row index, fields) per data line of a compact table: comma-separated values (csv's
    quoting, so an id may hold a comma or a space), blank and '#' lines skipped, fields stripped."""
    most = len(columns.split(","))
    if not isinstance(value, str):
        raise MapError(f"{where}: expected a list or a table of '{columns}' lines, got {type(value).__name__} "
                       f"{value!r:.40}")
    # comment lines go (a quoted "#id" starts with a quote, not '#'), and indentation
    text = _LEADING_SPACE.sub("", _COMMENT_LINE.sub("", value))
    try:
        rows = [r for r in csv.reader(text.splitlines(), skipinitialspace=True, strict=True) if r]
    except csv.Error as exc:
        raise MapError(f"{where}: not a table of '{columns}' lines ({exc}); quote a field with a comma "
                       "as \"a, b\" (its comma right after the closing quote) and a quote in it as \"\"") from None
    if re.search(r"[ \t],|[ \t]$", text, re.M):  # spaces before a comma or at a line's end
        rows = [[f.strip() for f in r] for r in rows]
    sizes = np.fromiter(map(len, rows), dtype=np.int64, count=len(rows))
    bad = np.flatnonzero((sizes < least) | (sizes > most))
    if bad.size:
        i = int(bad[0])
        raise MapError(f"{where}[{i}]: {', '.join(rows[i])!r:.60} has {len(rows[i])} fields; write '{columns}' "
                       f"(at least {least})")
    return list(enumerate(rows))


def _numbers(texts: list[str], where: str, field: str, rows: list[int]) -> np.ndarray:
    """Finite numbers of magnitude <= MAX_MAGNITUDE, converted at once; an error names the row."""
    try:
        v = np.array(texts, dtype=float)
        ok = np.isfinite(v) & (np.abs(v) <= MAX_MAGNITUDE)
    except ValueError:
        v, ok = None, np.array([_is_number(t) for t in texts], dtype=bool)
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        raise MapError(f"{where}[{rows[i]}].{field}: {texts[i]!r} must be a finite number between "
                       f"-{MAX_MAGNITUDE:g} and {MAX_MAGNITUDE:g}")
    return v


def _is_number(text: str) -> bool:
    try:
        v = float(text)
    except ValueError:
        return False
    return math.isfinite(v) and abs(v) <= MAX_MAGNITUDE


def _codes(texts: list[str], parse: Any, where: str, field: str, rows: list[int], members: list) -> np.ndarray:
    """Enum codes (index into ``members``) of area/density names: each distinct name parsed once."""
    code: dict[str, int] = {}
    for t in dict.fromkeys(texts):
        try:
            code[t] = members.index(parse(t, field))
        except MapError as exc:
            i = texts.index(t)
            raise MapError(f"{where}[{rows[i]}].{exc}") from None
    return np.array([code[t] for t in texts], dtype=np.int64)


def table_map(data: Mapping, where: str, name: str, scale: float) -> NavMap:
    """A map in the compact layout (see the module docstring), built from arrays: the same NavMap
    as the list layout gives, with the same checks, each naming its table row."""
    lw, cw = f"{where}: locations", f"{where}: corridors"
    locs = _table(require(data, "locations", where, "the locations"), lw, LOCATION_COLUMNS, 3)
    cors = _table(data.get("corridors") or "", cw, CORRIDOR_COLUMNS, 2)
    if not locs:
        raise MapError(f"{where}: no locations; add at least two")
    ids = [f[0] for _, f in locs]
    pos = {v: i for i, v in enumerate(ids)}
    if len(pos) < len(ids):
        seen: set[str] = set()
        i = next(i for i, v in enumerate(ids) if v in seen or seen.add(v))
        raise MapError(f"{lw}[{i}]: duplicate location id '{ids[i]}'; give every location its own id")
    rows = list(range(len(locs)))
    x = _numbers([f[1] for _, f in locs], lw, "x", rows)
    y = _numbers([f[2] for _, f in locs], lw, "y", rows)
    area = _codes([f[3] if len(f) > 3 else "public" for _, f in locs], parse_area, lw, "area", rows, list(Area))
    crow = [i for i, _ in cors]
    ends = []
    for end in (0, 1):
        idx = np.array([pos.get(f[end], -1) for _, f in cors], dtype=np.int64)
        if np.any(idx < 0):
            i = int(np.flatnonzero(idx < 0)[0])
            f = cors[i][1]
            raise MapError(f"{cw}[{i}]: corridor {f[0]}-{f[1]} names unknown location '{f[end]}'"
                           f"{suggest(f[end], ids)}; add it to the locations or fix the id")
        ends.append(idx)
    a, b = ends
    same = np.flatnonzero(a == b)
    if same.size:
        f = cors[int(same[0])][1]
        raise MapError(f"{cw}[{int(same[0])}]: corridor {f[0]}-{f[1]} connects a location to itself; remove it")
    pair = np.minimum(a, b) * len(ids) + np.maximum(a, b)
    _, first, count = np.unique(pair, return_index=True, return_counts=True)
    if np.any(count > 1):
        twice = pair == pair[first[np.flatnonzero(count > 1)[0]]]
        i = int(np.flatnonzero(twice)[1])
        f = cors[i][1]
        raise MapError(f"{cw}[{i}]: corridor {f[0]}-{f[1]} is given twice; list each corridor once")
    given = np.array([len(f) > 2 and f[2] != "-" for _, f in cors], dtype=bool)
    length = np.hypot(x[a] - x[b], y[a] - y[b]) * scale
    if given.any():
        at = np.flatnonzero(given)
        length[at] = _numbers([cors[i][1][2] for i in at], cw, "length", [crow[i] for i in at])
    bad = np.flatnonzero(~(length > 0))
    if bad.size:
        i = int(bad[0])
        f = cors[i][1]
        raise MapError(f"{cw}[{i}]: corridor {f[0]}-{f[1]} length {float(length[i])!r} must be a number > 0 (metres)")
    density = _codes([f[3] if len(f) > 3 else "clear" for _, f in cors], parse_density, cw, "density", crow,
                     list(Density))
    return NavMap.from_arrays(ids, x, y, area, a, b, length, density, name=name)


def _field(text: str) -> str:
    """A table field as csv would write it, quoted when it holds a comma, a quote or starts '#'."""
    if "," in text or '"' in text or text.startswith("#"):
        return '"' + text.replace('"', '""') + '"'
    return text


def dump_yaml_map(nav: NavMap) -> str:
    """Our YAML for a map (lengths written out exactly, so any scale round-trips): the compact layout,
    or the list layout when an id cannot be a table field (empty, padded with spaces, or with a
    character a YAML text block cannot hold, such as a line break)."""
    locs, cors = nav.locations, nav.corridors
    if not all(loc.id and loc.id.isprintable() and loc.id == loc.id.strip() for loc in locs):
        data = {"name": nav.name,
                "locations": [{"id": loc.id, "x": loc.x, "y": loc.y, "area": loc.area.value} for loc in locs],
                "corridors": [{"from": c.a, "to": c.b, "length": float(c.length), "density": c.density.value}
                              for c in cors]}
        return yaml.safe_dump(data, sort_keys=False)
    ids = {loc.id: _field(loc.id) for loc in locs}
    # repr(float) round-trips exactly; a literal block keeps the lines as they are
    out = [yaml.safe_dump({"name": nav.name}, sort_keys=False, width=10**9).rstrip("\n"),
           "locations: |", f"  # {LOCATION_COLUMNS}"]
    out += [f"  {ids[loc.id]}, {float(loc.x)!r}, {float(loc.y)!r}, {loc.area.value}" for loc in locs]
    out += ["corridors: |", f"  # {CORRIDOR_COLUMNS}"]
    out += [f"  {ids[c.a]}, {ids[c.b]}, {float(c.length)!r}, {c.density.value}" for c in cors]
    return "\n".join(out) + "\n"


NPZ_FORMAT = "explainable_nav map 1"
_NPZ_MEMBERS = {"format": "U", "name": "U", "ids": "u", "x": "f", "y": "f", "area": "iu", "a": "iu", "b": "iu",
                "length": "f", "density": "iu"}


def dump_npz_map(nav: NavMap, path: str | Path) -> None:
    """Write ``nav`` in the binary layout (see the module docstring), uncompressed: loading it is
    then a copy of each member, with no inflating."""
    ids = nav.arrays().ids
    if not all(v and "\n" not in v and "\r" not in v for v in ids):
        raise MapError(f"{nav.name}: a location id is empty or holds a line break, which the binary layout "
                       "cannot store; rename it or write the YAML map (dump_yaml_map)")
    x, y = nav.coordinates()
    a, b, length, density = nav.corridor_arrays()
    small = np.int32 if len(ids) < 2**31 else np.int64
    with open(path, "wb") as f:
        np.savez(f, format=np.array(NPZ_FORMAT), name=np.array(nav.name),
                 ids=np.frombuffer("\n".join(ids).encode(), dtype=np.uint8), x=x, y=y,
                 area=nav.arrays().area.astype(np.uint8), a=a.astype(small), b=b.astype(small),
                 length=length, density=density.astype(np.uint8))


@paused_gc()  # a million id strings: see core/gcpause.py
def npz_map(path: str | Path) -> NavMap:
    """A map in the binary layout; every problem is one MapError line naming the file and the member."""
    p = Path(path)
    data = read_bytes(p, error=MapError)  # the file's own size limit, regular files only
    max_bytes = limit("max_file_mb") * 1024 * 1024
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            unpacked = sum(i.file_size for i in z.infolist())
        if unpacked > max_bytes:  # a compressed member may unpack to far more than the file: refuse before
            raise MapError(f"{p}: its members unpack to {unpacked / 2**20:.1f} MB: "
                           + over_limit("max_file_mb", "the map"))
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            missing = [k for k in _NPZ_MEMBERS if k not in z.files]
            if missing:
                raise MapError(f"{p}: missing member '{missing[0]}'; write the map with dump_npz_map")
            m = {k: z[k] for k in _NPZ_MEMBERS}
    except MapError:
        raise
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise MapError(f"{p}: not a binary map ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__}); "
                       "write the map with dump_npz_map") from None
    if str(m["format"]) != NPZ_FORMAT:
        raise MapError(f"{p}: format {clip(str(m['format']))!r} is not '{NPZ_FORMAT}'; write the map with dump_npz_map")
    for k, kinds in _NPZ_MEMBERS.items():
        if m[k].dtype.kind not in kinds or m[k].ndim != (0 if k in ("format", "name") else 1):
            raise MapError(f"{p}: member '{k}' is {m[k].dtype} with {m[k].ndim} dimensions; expected a "
                           f"{'string' if kinds == 'U' else 'one-dimensional array'}; write the map with dump_npz_map")
    raw = m["ids"].tobytes()
    try:
        ids = raw.decode().split("\n") if raw else []
    except UnicodeDecodeError:
        raise MapError(f"{p}: member 'ids' is not UTF-8 text; write the map with dump_npz_map") from None
    if raw.startswith(b"\n") or raw.endswith(b"\n") or b"\n\n" in raw:
        raise MapError(f"{p}: location {ids.index('')} has an empty id; give every location an id")
    n, n_c = len(ids), m["a"].size
    for k, size in (("x", n), ("y", n), ("area", n), ("b", n_c), ("length", n_c), ("density", n_c)):
        if m[k].size != size:
            raise MapError(f"{p}: member '{k}' has {m[k].size} entries, not {size} (one per "
                           f"{'location' if size == n and k in ('x', 'y', 'area') else 'corridor'})")
    for k in ("x", "y", "length"):
        bad = np.flatnonzero(~(np.abs(m[k]) <= MAX_MAGNITUDE))
        if bad.size:
            raise MapError(f"{p}: {k}[{int(bad[0])}] = {float(m[k][bad[0]])!r} must be a finite number between "
                           f"-{MAX_MAGNITUDE:g} and {MAX_MAGNITUDE:g}")
    name = str(m["name"]) or p.stem
    try:
        return NavMap.from_arrays(ids, m["x"], m["y"], m["area"].astype(np.int64), m["a"], m["b"], m["length"],
                                  m["density"].astype(np.int64), name=name)
    except MapError as exc:  # the same check as for a roadmap's arrays, named by the file
        raise MapError(f"{p}: {str(exc)[len(name) + 2:]}") from None


__all__ = ["NPZ_FORMAT", "dump_npz_map", "dump_yaml_map", "load_map", "npz_map", "require"]
