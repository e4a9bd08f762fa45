"""Every limit on an input and every numeric range, in one table that the CLI and the nodes share.

Limits bound what a file may make the program do (read, nest, expand, build); each has a
default and an environment variable that changes it, and each refusal names that variable.
Ranges say which numbers an option or a file field accepts; :func:`check_number` applies
one, so the CLI and a node refuse the same values with the same words.

>>> limit("max_depth")
64
>>> check_number("price", 2, "cost.travel_time")
2.0
>>> check_number("time_limit", 0, "--time-limit")
Traceback (most recent call last):
...
explainable_nav.errors.ModelError: --time-limit: 0 must be a finite number > 0 and <= 1e+06 (seconds)
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Mapping

from explainable_nav.core.model import MAX_MAGNITUDE, MIN_PROBABILITY
from explainable_nav.errors import ModelError

#: The smallest positive scale: dividing by less makes costs of ordinary values exceed MAX_MAGNITUDE.
MIN_POSITIVE = MIN_PROBABILITY


@dataclass(frozen=True)
class Limit:
    """A bound on an input, changed by the environment variable ``env``."""

    default: int
    env: str
    what: str

    def value(self) -> int:
        text = os.environ.get(self.env)
        if text is None or not text.strip():
            return self.default
        try:
            v = int(text)
        except ValueError:
            v = 0
        if v < 1:
            raise ModelError(f"{self.env}: {text!r} must be a whole number >= 1 ({self.what}); "
                             f"unset it for the default {self.default}")
        return v


LIMITS: dict[str, Limit] = {
    "max_file_mb": Limit(64, "EXPLAINABLE_NAV_MAX_FILE_MB", "megabytes a JSON or YAML file may hold"),
    "max_depth": Limit(64, "EXPLAINABLE_NAV_MAX_DEPTH", "levels of nested lists and objects in a file"),
    "max_alias_nodes": Limit(10_000, "EXPLAINABLE_NAV_MAX_ALIAS_NODES",
                             "values a YAML file's aliases (*name) may add when expanded"),
    "max_pieces": Limit(1_000, "EXPLAINABLE_NAV_MAX_PIECES", "linear pieces of a soft constraint's penalty"),
    "max_steps_per_round": Limit(200, "EXPLAINABLE_NAV_MAX_STEPS_PER_ROUND", "moves of one patrol round"),
}


def limit(name: str) -> int:
    """The current value of a limit of :data:`LIMITS` (its environment variable, else the default)."""
    return LIMITS[name].value()


def over_limit(name: str, amount: Any) -> str:
    """The end of a refusal: the limit, and how to raise it."""
    lim = LIMITS[name]
    return f"{amount} is more than the limit of {lim.value()} {lim.what}; raise it with {lim.env}=N"


@dataclass(frozen=True)
class Range:
    """The numbers a field accepts: finite, within [low, high] (``low_open``: > low), whole if ``integer``."""

    low: float | None = 0.0
    high: float | None = MAX_MAGNITUDE
    low_open: bool = False
    integer: bool = False
    unit: str = ""

    def describe(self) -> str:
        parts = []
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {self.low:g}")
        if self.high is not None:
            parts.append(f"<= {self.high:g}")
        text = " and ".join(parts)
        return f"{text} ({self.unit})" if self.unit else text


#: One row per kind of number; the CLI, the file readers and the nodes look their checks up here.
RANGES: dict[str, Range] = {
    "price": Range(unit="dollars per unit"),
    "weight": Range(),
    "qa_value": Range(),
    "offset": Range(),
    "scale": Range(low=MIN_POSITIVE),
    "probability": Range(high=1.0 + 1e-6),
    "coordinate": Range(low=-MAX_MAGNITUDE),
    "length": Range(low=0.0, low_open=True, unit="metres"),
    "speed": Range(low=1e-3, high=1e3, unit="m/s"),
    "time_limit": Range(low=0.0, high=1e6, low_open=True, unit="seconds"),
    # the nodes' parameters (ros/params.py puts these in their descriptors: closed ranges)
    "service_timeout": Range(low=0.1, high=3600.0, unit="seconds"),
    "snap_tolerance": Range(low=1e-3, high=1e3, unit="metres"),
    "spacing": Range(low=1e-2, high=1e3, unit="metres"),
    "marker_size": Range(low=1e-3, high=100.0, unit="metres"),
    "dpi": Range(low=10, high=1000, unit="pixels per inch"),
    "relative_improvement": Range(low=0.0, high=1.0),
}


def check_number(kind: str, value: Any, name: str) -> float:
    """``value`` as a float if it is in ``RANGES[kind]``, else a one-line :class:`ModelError` naming ``name``."""
    r = RANGES[kind]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ModelError(f"{name}: {value!r} is not a number; give a number {r.describe()}")
    try:
        v = float(value)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        raise ModelError(f"{name}: {value!r} is not a finite number; give a number {r.describe()}")
    if ((r.low is not None and (v < r.low or (r.low_open and v == r.low)))
            or (r.high is not None and v > r.high)):
        raise ModelError(f"{name}: {value!r} must be a finite number {r.describe()}")
    if r.integer and v != int(v):
        raise ModelError(f"{name}: {value!r} must be a whole number {r.describe()}")
    return v


def check_prices(prices: Mapping[str, Any], where: str = "cost") -> dict[str, float]:
    """Prices per QA: each finite, >= 0 and at most :data:`MAX_MAGNITUDE`, and not all zero
    (all-zero prices make every plan equally good, so there is nothing to explain)."""
    checked = {q: check_number("price", v, f"{where}.{q}") for q, v in prices.items()}
    if checked and not any(checked.values()):
        raise ModelError(f"{where}: every price is 0; give at least one QA a price > 0")
    return checked


#: The most characters of a client's string (a frame id, a QA or profile name, a style) an error
#: echoes: a 1 MB name must not come back as a 1 MB log line, status or reply.
ECHO_LIMIT = 80


def clip(text: object, limit: int = ECHO_LIMIT) -> str:
    """``text`` as given when short, else its first ``limit`` characters and its true length.

    >>> clip("map")
    'map'
    >>> clip("x" * 1_000_000)
    'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx... (1000000 characters in all)'
    """
    s = text if isinstance(text, str) else str(text)
    return s if len(s) <= limit else f"{s[:limit]}... ({len(s)} characters in all)"


__all__ = ["LIMITS", "RANGES", "MAX_MAGNITUDE", "MIN_POSITIVE", "ECHO_LIMIT", "Limit", "Range", "limit",
           "over_limit", "check_number", "check_prices", "clip"]
