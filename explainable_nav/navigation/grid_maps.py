"""Occupancy-grid map files as roadmaps: a map_server map YAML, or our roadmap file naming one with
its masks and the robot's size. Both are accepted wherever a map file is (``--map``, a mission's
``map``, the planner's ``map_file``).

A bare map_server YAML (``image``, ``resolution``, ``origin``, ...) is built with the caller's
:class:`RoadmapParams` (the CLI's ``--robot-radius``/``--inflation``/``--spacing``, the planner's
``roadmap.*``). Our roadmap file says it all in one place; every key but ``map`` is optional and
overrides the caller's value; paths are relative to the file::

    roadmap:
      map: depot.yaml                 # map_server map YAML (PGM/PNG image)
      area_mask: keepout_mask.yaml    # Nav2 costmap-filter mask as map_server YAML: area kinds
      density_mask: speed_mask.yaml   # ... obstacle density
      spacing: 0.5                    # metres between lattice locations
      refine: 4                       # near obstacles a lattice 4 times finer (1: one lattice)
      robot_radius: 0.22              # metres
      inflation: 0.05                 # metres of margin beyond the radius
      occupied_threshold: 65
      diagonal: true
      knight: true                    # also (1, 2) lattice steps: 16 directions
      area_values: {public: 0, semi-private: 50, private: 100}
      density_values: {clear: 0, sparse: 50, dense: 100}

The default values make the Nav2 costmap-filter masks work as they are: a **keepout** mask
(trinary: keep-out cells 100, the rest 0) marks the keep-out zones ``private`` and the rest
``public``; a **speed** mask (scale mode, Nav2's percent type with base 100 and multiplier -1:
a cell of value v limits the speed to 100 - v %) reads as density, the slower the denser (v near 0
clear, near 50 sparse, near 100 dense; each cell takes the nearest value). A mask of other values
is mapped by giving ``area_values`` / ``density_values``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping

from explainable_nav.core.model import ModelError
from explainable_nav.navigation.domain import read_data
from explainable_nav.navigation.map import MapError, NavMap
from explainable_nav.navigation.map_server import is_map_server_yaml, named_file, read_map_yaml
from explainable_nav.navigation.poses import FreeSpace
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap

KEYS = ("map", "area_mask", "density_mask", "spacing", "refine", "robot_radius", "inflation", "occupied_threshold",
        "diagonal", "knight", "area_values", "density_values", "name")
PARAMS = ("spacing", "refine", "robot_radius", "inflation", "occupied_threshold", "diagonal", "knight", "area_values",
          "density_values")


def is_roadmap_file(data: Any) -> bool:
    """Whether a parsed YAML document is our roadmap file (a ``roadmap`` mapping)."""
    return isinstance(data, Mapping) and isinstance(data.get("roadmap"), Mapping)


def is_grid_map(data: Any) -> bool:
    """Whether a parsed map document is an occupancy-grid map (map_server YAML or our roadmap file)."""
    return is_map_server_yaml(data) or is_roadmap_file(data)


def grids_of(path: Path, data: Mapping, params: RoadmapParams | None = None
             ) -> tuple[Grid, Grid | None, Grid | None, RoadmapParams, str]:
    """(map, area mask, density mask, the roadmap settings, name) of a grid map file."""
    params = params or RoadmapParams()
    if is_map_server_yaml(data):
        return read_map_yaml(path, data), None, None, params, path.stem
    spec = data["roadmap"]
    unknown = sorted(set(spec) - set(KEYS))
    if unknown:
        raise MapError(f"{path}: roadmap.{unknown[0]} is not a roadmap key; known: {', '.join(KEYS)}")
    if "map" not in spec:
        raise MapError(f"{path}: roadmap.map is missing; name the map_server map YAML")
    changes = {k: spec[k] for k in PARAMS if k in spec}
    for k in ("area_values", "density_values"):
        if k in changes and not isinstance(changes[k], Mapping):
            raise MapError(f"{path}: roadmap.{k}: give a mapping class -> mask value, e.g. {{public: 0, private: 100}}")
    for k in ("spacing", "robot_radius", "inflation"):
        if k in changes and isinstance(changes[k], int) and not isinstance(changes[k], bool):
            changes[k] = float(changes[k])
    try:
        params = dataclasses.replace(params, **changes)
    except (ModelError, TypeError, ValueError) as exc:  # RoadmapParams names the field; say which file
        raise MapError(f"{path}: {exc}") from None

    def grid(key: str) -> Grid | None:
        ref = spec.get(key)
        if ref is None:
            return None
        p = named_file(path, f"roadmap.{key}", ref, "a map_server map YAML's file name")
        _, sub = read_data(p)
        if not is_map_server_yaml(sub):
            raise MapError(f"{p}: roadmap.{key} must be a map_server map YAML (image, resolution, origin, ...)")
        return read_map_yaml(p, sub)

    return grid("map"), grid("area_mask"), grid("density_mask"), params, str(spec.get("name", path.stem))


def load_grid_map(path: str | Path, data: Mapping, params: RoadmapParams | None = None) -> NavMap:
    """The roadmap of a grid map file (see the module docstring)."""
    p = Path(path)
    occ, area, density, params, name = grids_of(p, data, params)
    try:
        return build_roadmap(occ, params, area, density, name=name)
    except MapError:
        raise
    except ModelError as exc:  # the roadmap's own message, naming the field; say which file
        raise MapError(f"{p}: {exc}") from None


def free_space_of(path: str | Path, params: RoadmapParams | None = None) -> FreeSpace | None:
    """Where the robot fits on a grid map file's occupancy grid (the file's own robot size winning,
    as for its roadmap), for joining poses to its roadmap; None for a map file that is no grid."""
    p, data = read_data(path)
    if not is_grid_map(data):
        return None
    occ, _, _, params, _ = grids_of(p, data, params)
    return FreeSpace.of(occ, params)
