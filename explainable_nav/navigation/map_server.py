"""A nav2 map_server map YAML (+ its PGM/PNG image) read as the OccupancyGrid map_server publishes.

The semantics are nav2_map_server's ``loadMapYaml`` / ``loadMapFromFile`` (map_io.cpp), so a file
read here and the same file served by map_server on ``/map`` give the same cells:

- keys: ``image`` (relative to the YAML's folder; a YAML path starting ``~/`` is expanded),
  ``resolution``, ``origin`` ``[x, y, yaw]``, ``free_thresh``, ``occupied_thresh``, ``negate``
  (0/1 or a boolean) are required, as map_server requires them; ``mode`` is ``trinary`` (the
  default), ``scale`` or ``raw``. Other keys are ignored, as map_server ignores them.
- a colour image is taken as grey by its luma (Rec. 709, ImageMagick's grayscale);
  ``trinary``/``scale``: ``p = 1 - grey / 255`` (``p = grey / 255`` when ``negate``), in float32;
  ``p >= occupied_thresh`` is 100, ``p <= free_thresh`` is 0, the rest -1 (``trinary``) or
  ``round(100 (p - free_thresh) / (occupied_thresh - free_thresh))`` (``scale``); a pixel whose
  alpha is below 255 is -1. ``raw``: the grey value itself, values above 100 are -1.
- the image's top row is the grid's last row (row 0 is at ``origin``).

A Nav2 costmap-filter mask (keepout, speed) is a map of the same kind, read the same way.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

from explainable_nav.navigation.map import MapError
from explainable_nav.navigation.roadmap import Grid

MODES = ("trinary", "scale", "raw")
REQUIRED = ("image", "resolution", "origin", "free_thresh", "occupied_thresh", "negate")


def is_map_server_yaml(data: Any) -> bool:
    """Whether a parsed YAML document is a map_server map (it names an ``image`` and a ``resolution``)."""
    return isinstance(data, Mapping) and "image" in data and "resolution" in data


def named_file(document: Path, field: str, value: Any, what: str = "a file name") -> Path:
    """The file a map document names under ``field`` (``roadmap.map``, ``route_graph.graph``):
    relative to the document unless absolute, ``~`` expanded; one :class:`MapError` naming the
    document, the field and the fix when it is not a name or not a file."""
    if not isinstance(value, str) or not value.strip():
        raise MapError(f"{document}: {field}: {value!r} must be {what}")
    q = Path(os.path.expanduser(value))
    q = q if q.is_absolute() else document.parent / q
    if not q.is_file():
        raise MapError(f"{document}: {field}: '{q}' not found; fix the path (relative to this file)")
    return q


def read_map_yaml(path: str | Path, data: Mapping | None = None) -> Grid:
    """The grid map_server would publish for the map YAML at ``path`` (``data``: its parsed content,
    if already read). Every error is one :class:`MapError` naming the file, the key and the fix."""
    text = str(path)
    p = Path(os.path.expanduser(text) if text.startswith("~/") else text)
    if data is None:
        try:
            data = yaml.safe_load(p.read_text(encoding="utf-8"))
        except yaml.YAMLError as exc:
            raise MapError(f"{p}: not valid YAML ({str(exc).splitlines()[0]}); fix the map file") from None
    if not isinstance(data, Mapping):
        raise MapError(f"{p}: expected a map_server map YAML (image, resolution, origin, ...)")
    for key in REQUIRED:
        if key not in data:
            raise MapError(f"{p}: '{key}' is missing; map_server needs {', '.join(REQUIRED)}")
    image = data["image"]
    if not isinstance(image, str) or not image:
        raise MapError(f"{p}: image: {image!r} must be the image file's name (PGM or PNG)")
    image_path = Path(image) if image.startswith("/") else p.parent / image
    resolution = _number(data, "resolution", p)
    origin = data["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise MapError(f"{p}: origin: {origin!r} must be [x, y, yaw] (3 numbers)")
    ox, oy, yaw = (_number({"origin": v}, "origin", p) for v in origin)
    free_t, occ_t = _number(data, "free_thresh", p), _number(data, "occupied_thresh", p)
    negate = data["negate"]
    if isinstance(negate, bool) or negate in (0, 1):
        negate = bool(negate)
    else:
        raise MapError(f"{p}: negate: {negate!r} must be 0 or 1")
    mode = str(data.get("mode", "trinary")).lower()
    if mode not in MODES:
        raise MapError(f"{p}: mode: {data.get('mode')!r} is not a map mode; use {', '.join(MODES)}")
    grey, alpha = _read_image(image_path, p)
    cells = occupancy(grey, alpha, mode, negate, free_t, occ_t)
    try:
        return Grid(np.ascontiguousarray(cells[::-1]), resolution, ox, oy, yaw)
    except MapError:
        raise
    except Exception as exc:  # a ModelError about the geometry: say which file
        raise MapError(f"{p}: {exc}") from None


def occupancy(grey: np.ndarray, alpha: np.ndarray | None, mode: str, negate: bool, free_thresh: float,
              occupied_thresh: float) -> np.ndarray:
    """map_io.cpp's pixel rule on an image's grey values (top row first), as int8 cells -1..100."""
    if mode == "raw":
        out = grey.astype(np.int16)
        return np.where(out > 100, -1, out).astype(np.int8)
    # float32 as map_server computes: the thresholds compared in float too
    norm = grey.astype(np.float32) / np.float32(255.0)
    if not negate:
        norm = np.float32(1.0) - norm
    occ_t, free_t = np.float32(occupied_thresh), np.float32(free_thresh)
    out = np.full(grey.shape, -1, dtype=np.int8)
    out[norm >= occ_t] = 100
    out[norm <= free_t] = 0
    if mode == "scale":
        between = (norm > free_t) & (norm < occ_t)
        scaled = (norm - free_t) / (occ_t - free_t) * np.float32(100.0)
        # std::round: halves away from zero (numpy's rint rounds them to even)
        out[between] = np.floor(scaled[between] + np.float32(0.5)).astype(np.int8)
    if alpha is not None:
        out[alpha < 255] = -1
    return out


def _read_image(image_path: Path, yaml_path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    from PIL import Image  # matplotlib's dependency; only a map file needs it

    try:
        img = Image.open(image_path)
        img.load()
    except FileNotFoundError:
        raise MapError(f"{yaml_path}: image '{image_path}' not found; fix 'image' (relative to the YAML's folder)") \
            from None
    except Exception as exc:
        raise MapError(f"{yaml_path}: image '{image_path}' cannot be read ({exc}); give a PGM or PNG") from None
    alpha = None
    if img.mode in ("RGBA", "LA", "PA") or (img.mode == "P" and "transparency" in img.info):
        alpha = np.asarray(img.convert("RGBA"))[..., 3]
    if img.mode in ("L", "LA"):
        grey = np.asarray(img.getchannel(0))
    elif img.mode in ("I", "I;16", "I;16B", "F"):  # 16-bit PGM: map_server reads it as 8-bit
        grey = np.clip(np.asarray(img, dtype=np.float64) / 257.0, 0, 255).round().astype(np.uint8)
    elif img.mode == "1":
        grey = np.asarray(img.convert("L"))
    else:
        rgb = np.asarray(img.convert("RGB"), dtype=np.float64)
        grey = np.rint(rgb @ np.array([0.2126, 0.7152, 0.0722])).clip(0, 255).astype(np.uint8)
    return grey, alpha


def _number(data: Mapping, key: str, p: Path) -> float:
    v = data[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise MapError(f"{p}: {key}: {v!r} must be a number")
    return float(v)


def write_map_yaml(grid: Grid, path: str | Path, image: str | None = None) -> Path:
    """Write ``grid`` as a trinary map_server map (PGM + YAML) as ``map_saver_cli`` saves one:
    free 254, occupied (>= 65) 0, the rest 205; ``free_thresh`` 0.196 (TurtleBot's maps), so that
    205 (p = 0.19608) reads back unknown and a grid of -1 / 0 / 100 reads back as it was."""
    from PIL import Image

    p = Path(path)
    image = image or p.with_suffix(".pgm").name
    d = np.asarray(grid.data)
    pix = np.full(d.shape, 205, dtype=np.uint8)
    pix[d == 0] = 254
    pix[d >= 65] = 0
    Image.fromarray(np.ascontiguousarray(pix[::-1])).save(p.parent / image)
    p.write_text(yaml.safe_dump({"image": image, "mode": "trinary", "resolution": float(grid.resolution),
                                 "origin": [float(grid.origin_x), float(grid.origin_y), 0.0], "negate": 0,
                                 "occupied_thresh": 0.65, "free_thresh": 0.196}, sort_keys=False))
    return p
