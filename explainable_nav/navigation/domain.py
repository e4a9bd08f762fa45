"""The navigation domain's constants (``config/domain.yaml``) and where the embedded config lives.

Defaults are the original implementation's values; a YAML file may override any of
them. Unknown keys are errors, so a typo cannot silently leave a default in place.

>>> d = DomainConstants()
>>> d.start_speed, d.collision_probability[Density.DENSE], d.step_offset
(0.35, 0.4, 0.0001)
"""

from __future__ import annotations

import dataclasses
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from explainable_nav.core.documents import read_document
from explainable_nav.core.limits import check_number
from explainable_nav.core.model import ModelError
from explainable_nav.navigation.map import Area, Density, MapError, parse_area, parse_density, suggest

PACKAGE = "explainable_nav"


@dataclass(frozen=True)
class Bump:
    """A stochastic variant: with ``probability`` a moveTo on a corridor of ``density`` gets
    bumped and the robot spends ``seconds`` more (an extra ``recover`` step), at any speed."""

    probability: float = 0.0
    seconds: float = 0.0
    density: Density = Density.DENSE

    @property
    def active(self) -> bool:
        return self.probability > 0 and self.seconds > 0


@dataclass(frozen=True)
class DomainConstants:
    """Every number of the navigation model.

    ``collision_above``: collisions happen only at speeds strictly above it.
    ``levels``: intrusiveness level per area kind, with its penalty.
    ``max_step``: the original's max-step-value (hi) per QA when a profile gives prices;
    ``travel_time`` is not listed: it is the longest corridor / the slowest speed.
    """

    speeds: tuple[float, ...] = (0.35, 0.7)
    start_speed: float = 0.35
    collision_above: float = 0.35
    collision_probability: Mapping[Density, float] = field(default_factory=lambda: {
        Density.CLEAR: 0.0, Density.SPARSE: 0.2, Density.DENSE: 0.4})
    levels: Mapping[Area, tuple[str, float]] = field(default_factory=lambda: {
        Area.PUBLIC: ("non-intrusive", 0.0), Area.SEMI_PRIVATE: ("somewhat-intrusive", 1.0),
        Area.PRIVATE: ("very-intrusive", 3.0)})
    step_offset: float = 1e-4
    max_step: Mapping[str, float] = field(default_factory=lambda: {"collision": 1.0, "intrusiveness": 3.0})
    bump: Bump = Bump()

    def __post_init__(self) -> None:
        where = "domain"
        if len(self.speeds) < 1:
            raise MapError(f"{where}.speeds: give at least one speed (m/s)")
        for i, v in enumerate(self.speeds):
            _checked("speed", v, f"{where}.speeds[{i}]")
        _checked("speed", self.start_speed, f"{where}.start_speed")
        _checked("qa_value", self.collision_above, f"{where}.collision_above")  # 0: every speed collides
        _checked("offset", self.step_offset, f"{where}.step_offset")
        _checked("qa_value", self.bump.seconds, f"{where}.bump.seconds")
        for name, (_, pen) in self.levels.items():
            _checked("weight", pen, f"{where}.intrusiveness.{name.value}.penalty")
        for qa, hi in self.max_step.items():
            if _checked("qa_value", hi, f"{where}.max_step.{qa}") <= 0:
                raise MapError(f"{where}.max_step.{qa}: {hi!r} must be > 0")
        if len(set(self.speeds)) != len(self.speeds):
            raise MapError(f"{where}.speeds: {list(self.speeds)} repeat a speed; list each once")
        if self.start_speed not in self.speeds:
            raise MapError(f"{where}.start_speed: {self.start_speed} is not one of speeds {list(self.speeds)}")
        for d, p in self.collision_probability.items():
            if not 0 <= _checked("qa_value", p, f"{where}.collision_probability.{d.value}") <= 1:
                raise MapError(f"{where}.collision_probability.{d.value}: {p} must be in [0, 1]")
        if set(self.collision_probability) != set(Density):
            missing = [d.value for d in Density if d not in self.collision_probability]
            raise MapError(f"{where}.collision_probability: give a value for {', '.join(missing)}")
        if set(self.levels) != set(Area):
            missing = [a.value for a in Area if a not in self.levels]
            raise MapError(f"{where}.intrusiveness: give a level for {', '.join(missing)}")
        if not 0 <= self.bump.probability <= 1:
            raise MapError(f"{where}.bump.probability: {self.bump.probability} must be in [0, 1]")

    @property
    def slowest(self) -> float:
        return min(self.speeds)

    def level_penalties(self) -> dict[str, float]:
        """Intrusiveness levels in penalty order (non-, somewhat-, very-intrusive)."""
        out: dict[str, float] = {}
        for name, pen in sorted(self.levels.values(), key=lambda lp: lp[1]):
            out.setdefault(name, pen)
        return out

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], where: str = "domain") -> "DomainConstants":
        if not isinstance(data, Mapping):
            raise MapError(f"{where}: expected a mapping of domain constants")
        known = {"speeds", "start_speed", "collision_above", "collision_probability", "intrusiveness",
                 "step_offset", "max_step", "bump"}
        for key in data:
            if key not in known:
                raise MapError(f"{where}: unknown key '{key}'{suggest(key, sorted(known))}; "
                               f"known: {', '.join(sorted(known))}")
        kw: dict[str, Any] = {}
        try:
            if "speeds" in data:
                kw["speeds"] = tuple(float(v) for v in data["speeds"])
            for key in ("start_speed", "collision_above", "step_offset"):
                if key in data:
                    kw[key] = float(data[key])
            if "collision_probability" in data:
                base = dict(cls().collision_probability)
                for k, v in _mapping(data["collision_probability"], f"{where}.collision_probability").items():
                    base[parse_density(k, f"{where}.collision_probability")] = float(v)
                kw["collision_probability"] = base
            if "intrusiveness" in data:
                base = dict(cls().levels)
                for k, v in _mapping(data["intrusiveness"], f"{where}.intrusiveness").items():
                    v = _mapping(v, f"{where}.intrusiveness.{k}")
                    base[parse_area(k, f"{where}.intrusiveness")] = (str(v["level"]), float(v["penalty"]))
                kw["levels"] = base
            if "max_step" in data:
                kw["max_step"] = {**cls().max_step, **{str(k): float(v) for k, v in
                                                      _mapping(data["max_step"], f"{where}.max_step").items()}}
            if "bump" in data:
                b = _mapping(data["bump"], f"{where}.bump")
                extra = set(b) - {"probability", "seconds", "density"}
                if extra:
                    raise MapError(f"{where}.bump: unknown key '{sorted(extra)[0]}'; use probability, seconds, density")
                kw["bump"] = Bump(float(b.get("probability", 0.0)), float(b.get("seconds", 0.0)),
                                  parse_density(b.get("density", "dense"), f"{where}.bump.density"))
        except (TypeError, ValueError, KeyError) as exc:
            if isinstance(exc, MapError):
                raise
            raise MapError(f"{where}: bad value ({exc}); see config/domain.yaml for the expected shape") from None
        try:
            return cls(**kw)
        except MapError as exc:
            raise MapError(f"{where}: {exc}") from None

    @classmethod
    def load(cls, path: str | Path | None = None) -> "DomainConstants":
        """The constants of ``path``; default: the embedded ``config/domain.yaml`` if found."""
        if path is None:
            found = find_config("domain.yaml")
            if found is None:
                return cls()
            path = found
        path, data = read_data(path)
        return cls.from_mapping(data or {}, where=str(path))

    def replace(self, **changes: Any) -> "DomainConstants":
        return dataclasses.replace(self, **changes)


def _checked(kind: str, value: Any, where: str) -> float:
    """A domain number checked by the shared table (limits.RANGES), as a MapError."""
    try:
        return check_number(kind, value, where)
    except MapError:
        raise
    except ModelError as exc:
        raise MapError(str(exc)) from None


def read_data(path: str | Path) -> tuple[Path, Any]:
    """A JSON (``.json``) or YAML (any other suffix) file's plain data; every problem is one MapError line."""
    p = Path(path)
    return p, read_document(p, error=MapError, other_suffix="yaml")


def _mapping(value: Any, where: str) -> Mapping:
    if not isinstance(value, Mapping):
        raise MapError(f"{where}: expected a mapping, got {type(value).__name__}")
    return value


def config_dirs() -> list[Path]:
    """Where the embedded config may live, most specific first.

    ``EXPLAINABLE_NAV_CONFIG`` (a directory), the source checkout's ``config/``, the
    ament share directory (colcon install), and ``<prefix>/share/explainable_nav/config``
    (``pip install .`` puts setup.py's data_files there) for the interpreter's prefix, the
    prefix the package is installed under, and every ``AMENT_PREFIX_PATH`` entry.
    """
    out: list[Path] = []
    env = os.environ.get("EXPLAINABLE_NAV_CONFIG")
    if env:
        out.append(Path(env))
    out.append(Path(__file__).resolve().parents[2] / "config")
    try:  # an ament install; absent in a plain venv
        from ament_index_python.packages import get_package_share_directory

        out.append(Path(get_package_share_directory(PACKAGE)) / "config")
    except Exception:  # noqa: BLE001 - any failure just means "not installed with ament"
        pass
    here = Path(__file__).resolve()
    # <prefix>/lib/pythonX.Y/site-packages/explainable_nav/navigation/domain.py: a --prefix or --user install
    installed = here.parents[5] if len(here.parents) > 5 else None
    prefixes = [sys.prefix, sys.base_prefix, installed, *os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)]
    for prefix in dict.fromkeys(str(p) for p in prefixes if p):
        out.append(Path(prefix) / "share" / PACKAGE / "config")
    return out


def find_config(relative: str) -> Path | None:
    """The first existing ``<config dir>/relative``, or None."""
    for d in config_dirs():
        p = d / relative
        if p.is_file():
            return p
    return None
