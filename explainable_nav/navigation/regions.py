"""Named places of a map: the regions layer that route words are told in ("through the east corridor").

A regions file is YAML, in the map frame (metres), in one of two forms (docs/regions.md):

- polygons: ``regions:`` a list of ``{name, polygon: [[x, y], ...]}`` (at least three corners);
  a point in two polygons is in the first one listed (list a room before the wing around it);
- a label mask: ``label_mask:`` an image file (PGM / PNG, beside the YAML) whose pixel values are
  labels, with ``resolution`` (metres per pixel) and ``origin`` ``[x, y, yaw]`` of its lower-left
  pixel as in a map_server YAML, and ``names:`` label -> name (label 0 and unnamed labels are no
  region). The image's top row is the map's far (+y) edge, as map_server reads a map image.

>>> r = Regions.from_data({"regions": [{"name": "lab 3", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]]}]})
>>> r.name_at(1, 1), r.name_at(5, 1)
('lab 3', None)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from matplotlib.path import Path as Polygon

from explainable_nav.navigation.map import MapError

FORMAT_HINT = "see docs/regions.md"


@dataclass(frozen=True, eq=False)
class Regions:
    """Named polygons, or a label grid with names; :meth:`names_at` answers for many points at once."""

    names: tuple[str, ...]
    polygons: tuple[Polygon, ...] = ()
    labels: Any = None  # a roadmap.Grid of labels (label mask form)
    label_names: Mapping[int, str] | None = None

    @classmethod
    def from_data(cls, data: Any, where: str = "regions", base: Path | None = None) -> "Regions":
        """Regions from a parsed regions file (``base``: the folder a label mask is read from)."""
        if not isinstance(data, Mapping):
            raise MapError(f"{where}: expected a mapping with 'regions' or 'label_mask'; {FORMAT_HINT}")
        if "label_mask" in data:
            return cls._from_mask(data, where, base or Path("."))
        items = data.get("regions")
        if not isinstance(items, list) or not items:
            raise MapError(f"{where}.regions: give a list of {{name, polygon}} entries; {FORMAT_HINT}")
        names, polys = [], []
        for i, item in enumerate(items):
            at = f"{where}.regions[{i}]"
            if not isinstance(item, Mapping) or not isinstance(item.get("name"), str) or not item["name"].strip():
                raise MapError(f"{at}.name: give each region a non-empty name")
            pts = item.get("polygon")
            try:
                arr = np.asarray(pts, dtype=float)
            except (TypeError, ValueError):
                arr = np.zeros((0,))
            if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 3 or not np.all(np.isfinite(arr)):
                raise MapError(f"{at}.polygon: '{item['name']}' needs a list of at least three [x, y] corners "
                               f"in metres (map frame)")
            names.append(item["name"].strip())
            polys.append(Polygon(np.vstack([arr, arr[:1]]), closed=True))
        return cls(tuple(names), tuple(polys))

    @classmethod
    def _from_mask(cls, data: Mapping[str, Any], where: str, base: Path) -> "Regions":
        from PIL import Image

        from explainable_nav.navigation.roadmap import Grid

        path = base / str(data["label_mask"])
        if not path.is_file():
            raise MapError(f"{where}.label_mask: no file '{path}'; give the label image's path relative to the "
                           f"regions file")
        res, origin, names = data.get("resolution"), data.get("origin", [0.0, 0.0, 0.0]), data.get("names")
        if isinstance(res, bool) or not isinstance(res, (int, float)) or not res > 0:
            raise MapError(f"{where}.resolution: {res!r} must be the label image's metres per pixel (> 0)")
        if not (isinstance(origin, list) and len(origin) in (2, 3)
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in origin)):
            raise MapError(f"{where}.origin: {origin!r} must be [x, y] or [x, y, yaw] of the lower-left pixel")
        if not isinstance(names, Mapping) or not names:
            raise MapError(f"{where}.names: give label -> name for the labels that are places, e.g. {{1: lab 3}}")
        try:
            table = {int(k): str(v).strip() for k, v in names.items()}
        except (TypeError, ValueError):
            raise MapError(f"{where}.names: labels must be whole numbers (pixel values)") from None
        try:
            img = np.asarray(Image.open(path).convert("L"), dtype=np.int16)
        except OSError as exc:
            raise MapError(f"{where}.label_mask: cannot read '{path}' as an image ({exc})") from None
        grid = Grid(np.flipud(img), float(res), float(origin[0]), float(origin[1]),
                    float(origin[2]) if len(origin) == 3 else 0.0)
        return cls(tuple(table.values()), labels=grid, label_names=table)

    def names_at(self, xs: Sequence[float], ys: Sequence[float]) -> list[str | None]:
        """The region name at each point (None: in no region)."""
        xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
        if self.labels is not None:
            vals = self.labels.values_at(xs, ys)
            return [self.label_names.get(int(v)) for v in vals]
        out: list[str | None] = [None] * xs.size
        pts = np.column_stack([xs, ys])
        for name, poly in zip(self.names, self.polygons):
            inside = poly.contains_points(pts)
            for i in np.flatnonzero(inside):
                if out[i] is None:
                    out[i] = name
        return out

    def name_at(self, x: float, y: float) -> str | None:
        return self.names_at([x], [y])[0]


def load_regions(path: str | Path, field: str = "--regions") -> Regions:
    """A regions file (see the module docstring); errors name ``field`` and the fix."""
    import yaml

    path = Path(path)
    if not path.is_file():
        raise MapError(f"{field}: no regions file '{path}'; give a YAML file of named polygons ({FORMAT_HINT})")
    try:
        data = yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise MapError(f"{field}: '{path}' is not YAML ({str(exc).splitlines()[0]})") from None
    return Regions.from_data(data, field, path.parent)
