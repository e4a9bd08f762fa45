"""A Nav2 route server graph (GeoJSON) as a roadmap: its nodes are the locations, its edges the corridors.

The file is what nav2_route's GeoJSON loader reads: a ``FeatureCollection`` whose ``Point``
features are nodes (``properties.id``) and whose ``LineString`` / ``MultiLineString`` features
are edges (``properties.startid`` / ``endid``; the geometry is the path the robot drives). Edges
are directed in Nav2; a corridor here is two-way, so an edge and its reverse are one corridor (the
shorter geometry), and an edge with no reverse is used both ways and reported.

Metadata (``properties.metadata``, or a key directly in ``properties``) maps as follows:

=====================  =====  ===============================================================
key                    on     read as
=====================  =====  ===============================================================
``name``               node   the location's id, used in the words (default: the node ``id``)
``class`` / ``area``   node   area kind when it is one (public, semi-private, private; or
                              ``keepout`` -> private)
``class`` / ``density`` edge  density when it is one (clear, sparse, dense)
``speed_limit``        edge   percent of full speed (a value <= 1 is a fraction, as in
                              nav2_route's sample graph): >= 80 % clear, >= 40 % sparse,
                              else dense -- the slower the denser, as a speed mask
``abs_speed_limit``    edge   m/s, as a fraction of ``full_speed`` (the domain's 0.7 m/s)
``penalty``            edge   > 0: at least sparse; >= 10: dense
=====================  =====  ===============================================================

With a map (our route-graph file, below), what the metadata does not say is taken from the map
and its masks along each edge's geometry as a lattice corridor takes it: a node's area kind from
the area mask at its position, an edge's density the densest class the density mask holds under
its geometry, and every edge is checked with the robot's swept disc
(:mod:`~explainable_nav.navigation.clearance`): an edge that does not fit is **dropped and
reported**, never silently used. Nav2's own bringup graphs (depot, warehouse, TurtleBot3) carry
only ids, so on them everything comes from the map::

    route_graph:
      graph: depot_graph.geojson      # paths relative to this file
      map: depot.yaml                 # optional: map_server map YAML
      area_mask: depot_keepout.yaml   # optional
      density_mask: depot_speed.yaml  # optional
      robot_radius: 0.22
      inflation: 0.0
      full_speed: 0.7

Problems found are in :attr:`RouteGraph.report` and logged as warnings (one line each).
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from explainable_nav.core.model import ModelError
from explainable_nav.navigation.clearance import segments_clear, summed_area
from explainable_nav.navigation.map import Area, Corridor, Density, Location, MapError, NavMap, parse_area
from explainable_nav.navigation.roadmap import DEFAULT_AREA_VALUES, DEFAULT_DENSITY_VALUES, Grid, classify

LOG = logging.getLogger("explainable_nav.route_graph")
KEYS = ("graph", "map", "area_mask", "density_mask", "robot_radius", "inflation", "occupied_threshold", "full_speed",
        "area_values", "density_values", "name")
AREA_ALIASES = {"keepout": Area.PRIVATE, "keep-out": Area.PRIVATE, "keep_out": Area.PRIVATE}
_DENSITY_RANK = list(Density)


@dataclass
class RouteGraph:
    """The roadmap of a route graph and what was found wrong on the way (one line each)."""

    nav: NavMap
    report: list[str] = field(default_factory=list)
    dropped: list[tuple[str, str]] = field(default_factory=list)  # edges that do not fit, as (from, to)


def is_route_graph(data: Any) -> bool:
    """A GeoJSON FeatureCollection (a route graph), or our route-graph file."""
    return isinstance(data, Mapping) and (data.get("type") == "FeatureCollection"
                                          or isinstance(data.get("route_graph"), Mapping))


def _meta(props: Mapping, key: str) -> Any:
    meta = props.get("metadata")
    if isinstance(meta, Mapping) and key in meta:
        return meta[key]
    return props.get(key)


def _points(geom: Mapping, where: str) -> list[list[tuple[float, float]]]:
    kind, coords = geom.get("type"), geom.get("coordinates")
    try:
        if kind == "LineString":
            lines = [coords]
        elif kind == "MultiLineString":
            lines = list(coords)
        else:
            raise TypeError
        out = [[(float(p[0]), float(p[1])) for p in line] for line in lines]
    except (TypeError, ValueError, IndexError, KeyError):
        raise MapError(f"{where}: geometry must be a LineString or MultiLineString of [x, y] points") from None
    if not out or any(len(line) < 2 for line in out):
        raise MapError(f"{where}: geometry needs at least two points per line")
    if not all(math.isfinite(v) for line in out for p in line for v in p):
        raise MapError(f"{where}: geometry coordinates must be finite numbers")
    return out


def density_of_speed(fraction: float) -> Density:
    """A speed limit as a fraction of full speed -> the density a speed mask would give it."""
    return Density.CLEAR if fraction >= 0.8 else Density.SPARSE if fraction >= 0.4 else Density.DENSE


def _edge_density(props: Mapping, full_speed: float, where: str) -> Density | None:
    """What the edge's metadata says of its density (None: nothing); the densest of its keys."""
    found: list[Density] = []
    for key in ("class", "density"):
        v = _meta(props, key)
        if isinstance(v, str) and v.strip().lower() in {d.value for d in Density}:
            found.append(Density(v.strip().lower()))
    for key, scale in (("speed_limit", None), ("abs_speed_limit", full_speed)):
        v = _meta(props, key)
        if v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise MapError(f"{where}: {key}: {v!r} must be a number >= 0")
        frac = v / scale if scale else (v if v <= 1 else v / 100.0)
        found.append(density_of_speed(frac))
    v = _meta(props, "penalty")
    if v is not None:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise MapError(f"{where}: penalty: {v!r} must be a number")
        if v > 0:
            found.append(Density.DENSE if v >= 10 else Density.SPARSE)
    return max(found, key=_DENSITY_RANK.index) if found else None


def _node_area(props: Mapping) -> Area | None:
    for key in ("class", "area"):
        v = _meta(props, key)
        if isinstance(v, str):
            text = v.strip().lower()
            if text in AREA_ALIASES:
                return AREA_ALIASES[text]
            try:
                return parse_area(text)
            except MapError:
                continue
    return None


def route_graph(doc: Mapping, where: str, occ: Grid | None = None, area_mask: Grid | None = None,
                density_mask: Grid | None = None, robot_radius: float = 0.0, inflation: float = 0.0,
                occupied_threshold: int = 65, full_speed: float = 0.7,
                area_values: Mapping[str, int] = DEFAULT_AREA_VALUES,
                density_values: Mapping[str, int] = DEFAULT_DENSITY_VALUES, name: str = "route graph") -> RouteGraph:
    """The roadmap of a parsed route-graph GeoJSON (see the module docstring)."""
    feats = doc.get("features")
    if not isinstance(feats, list):
        raise MapError(f"{where}: 'features' must be a list of GeoJSON features")
    report: list[str] = []
    nodes: dict[Any, tuple[str, float, float, Mapping]] = {}
    edges: list[tuple[Any, Any, list[list[tuple[float, float]]], Mapping, str]] = []
    for k, f in enumerate(feats):
        w = f"{where}: features[{k}]"
        if not isinstance(f, Mapping) or not isinstance(f.get("geometry"), Mapping):
            raise MapError(f"{w}: a feature needs 'geometry' and 'properties'")
        props = f.get("properties") or {}
        geom = f["geometry"]
        if geom.get("type") == "Point":
            if "id" not in props:
                raise MapError(f"{w}: properties.id is missing; every node needs its id")
            try:
                x, y = (float(v) for v in geom["coordinates"][:2])
            except (TypeError, ValueError, KeyError, IndexError):
                raise MapError(f"{w}: coordinates must be [x, y]") from None
            if not (math.isfinite(x) and math.isfinite(y)):
                raise MapError(f"{w}: coordinates must be finite")
            nid = props["id"]
            if nid in nodes:
                raise MapError(f"{w}: node id {nid!r} appears twice; give each node its own id")
            label = _meta(props, "name")
            nodes[nid] = (str(label) if isinstance(label, str) and label.strip() else str(nid), x, y, props)
        elif geom.get("type") in ("LineString", "MultiLineString"):
            for key in ("startid", "endid"):
                if key not in props:
                    raise MapError(f"{w}: properties.{key} is missing; every edge needs startid and endid")
            edges.append((props["startid"], props["endid"], _points(geom, w), props, w))
    if not nodes or not edges:
        raise MapError(f"{where}: the graph has no nodes or no edges (Point and LineString features)")
    labels = [v[0] for v in nodes.values()]
    if len(set(labels)) != len(labels):
        dup = next(lb for lb in labels if labels.count(lb) > 1)
        raise MapError(f"{where}: node name '{dup}' is given to two nodes; names are location ids, make them unique")

    clearance = float(robot_radius) + float(inflation)
    blocked = sat = None
    if occ is not None:
        blocked = ~((occ.data >= 0) & (occ.data < int(occupied_threshold)))
        sat = summed_area(blocked)
    area_codes = [parse_area(k) for k in area_values]
    dens_codes = [Density(k) if k in {d.value for d in Density} else None for k in density_values]

    locations: dict[str, Location] = {}
    for nid, (label, x, y, props) in nodes.items():
        area = _node_area(props)
        if area is None and area_mask is not None:
            area = area_codes[int(classify(area_mask.values_at(np.array([x]), np.array([y])), area_values)[0])]
        locations[label] = Location(label, x, y, area or Area.PUBLIC)

    best: dict[frozenset, tuple[float, Density, str, str]] = {}
    directions: dict[frozenset, set] = {}
    dropped: list[tuple[str, str]] = []
    for s, e, lines, props, w in edges:
        if s not in nodes or e not in nodes:
            missing = s if s not in nodes else e
            raise MapError(f"{w}: {'startid' if missing == s else 'endid'} {missing!r} is not a node id")
        a, b = nodes[s][0], nodes[e][0]
        if a == b:
            report.append(f"{w}: edge from '{a}' to itself skipped")
            continue
        px = np.array([p[0] for line in lines for p in line[:-1]])
        py = np.array([p[1] for line in lines for p in line[:-1]])
        qx = np.array([p[0] for line in lines for p in line[1:]])
        qy = np.array([p[1] for line in lines for p in line[1:]])
        length = float(np.hypot(qx - px, qy - py).sum())
        if not length > 0:
            raise MapError(f"{w}: edge '{a}' -> '{b}' has length 0; give it a geometry")
        if blocked is not None:
            ok = segments_clear(blocked, occ.resolution, occ.origin_x, occ.origin_y, px, py, qx, qy, clearance, sat)
            if not ok.all():
                k = int(np.argmin(ok))
                report.append(f"{w}: edge '{a}' -> '{b}' dropped: the robot's disc ({clearance:g} m) meets a non-free "
                              f"cell on its segment ({px[k]:.2f}, {py[k]:.2f}) -> ({qx[k]:.2f}, {qy[k]:.2f})")
                dropped.append((a, b))
                continue
        density = _edge_density(props, full_speed, w)
        if density is None and density_mask is not None:
            sx, sy = _samples(px, py, qx, qy, density_mask.resolution / 2)
            cls = classify(density_mask.values_at(sx, sy), density_values)
            found = [dens_codes[int(c)] for c in np.unique(cls) if dens_codes[int(c)] is not None]
            density = max(found, key=_DENSITY_RANK.index) if found else None
        density = density or Density.CLEAR
        key = frozenset((a, b))
        directions.setdefault(key, set()).add((a, b))
        old = best.get(key)
        if old is None or length < old[0] or (length == old[0] and _DENSITY_RANK.index(density) >
                                              _DENSITY_RANK.index(old[1])):
            best[key] = (length, density, a, b)
    one_way = [next(iter(dirs)) for dirs in directions.values() if len(dirs) == 1]
    if one_way:
        (a, b) = one_way[0]
        report.append(f"{where}: {len(one_way)} edge(s) have no reverse edge (first: '{a}' -> '{b}'); a corridor "
                      "is two-way, so they are used both ways")
    corridors = [Corridor(a, b, length, density) for length, density, a, b in best.values()]
    for line in report:
        LOG.warning(line)
    nav = NavMap.build(list(locations.values()), corridors, name=name, where=where)
    return RouteGraph(nav, report, dropped)


def _samples(px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray, step: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """Points along the segments at most ``step`` apart, ends included."""
    xs, ys = [], []
    for x0, y0, x1, y1 in zip(px, py, qx, qy):
        n = max(int(math.ceil(math.hypot(x1 - x0, y1 - y0) / step)), 1)
        t = np.linspace(0.0, 1.0, n + 1)
        xs.append(x0 + t * (x1 - x0))
        ys.append(y0 + t * (y1 - y0))
    return np.concatenate(xs), np.concatenate(ys)


def load_route_graph(path: str | Path, data: Mapping | None = None, robot_radius: float = 0.0,
                     inflation: float = 0.0) -> RouteGraph:
    """A route graph GeoJSON, or our route-graph file naming one with its map (module docstring);
    ``robot_radius`` / ``inflation``: the caller's (the file's own win)."""
    from explainable_nav.navigation.domain import read_data
    from explainable_nav.navigation.map_server import named_file, read_map_yaml

    p = Path(path)
    if data is None:
        _, data = read_data(p)
    if data.get("type") == "FeatureCollection":
        return route_graph(data, str(p), name=str(data.get("name") or p.stem))
    spec = data["route_graph"]
    unknown = sorted(set(spec) - set(KEYS))
    if unknown:
        raise MapError(f"{p}: route_graph.{unknown[0]} is not a route-graph key; known: {', '.join(KEYS)}")

    def ref(key: str) -> Path | None:
        v = spec.get(key)
        return None if v is None else named_file(p, f"route_graph.{key}", v)

    graph = ref("graph")
    if graph is None:
        raise MapError(f"{p}: route_graph.graph is missing; name the route graph GeoJSON")
    try:
        doc = json.loads(graph.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise MapError(f"{graph}: not valid GeoJSON ({exc}); fix the route graph") from None
    if not isinstance(doc, Mapping):
        raise MapError(f"{graph}: expected a GeoJSON FeatureCollection")
    grids = {k: (read_map_yaml(q) if (q := ref(k)) else None) for k in ("map", "area_mask", "density_mask")}
    nums = {"robot_radius": float(robot_radius), "inflation": float(inflation)}
    for key, low in (("robot_radius", 0.0), ("inflation", 0.0), ("full_speed", 1e-9)):
        if key in spec:
            v = spec[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < low:
                raise MapError(f"{p}: route_graph.{key}: {v!r} must be a finite number of metres (m/s) >= {low:g}")
            nums[key] = float(v)
    try:
        return route_graph(doc, str(graph), grids["map"], grids["area_mask"], grids["density_mask"],
                           occupied_threshold=int(spec.get("occupied_threshold", 65)),
                           area_values=spec.get("area_values", DEFAULT_AREA_VALUES),
                           density_values=spec.get("density_values", DEFAULT_DENSITY_VALUES),
                           name=str(spec.get("name", p.stem)), **nums)
    except MapError:
        raise
    except ModelError as exc:
        raise MapError(f"{p}: {exc}") from None
