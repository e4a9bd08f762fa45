"""Cost profiles: how much the user minds each QA.

Two equivalent forms:

- :class:`CostProfile` — the original's ``preference-info``: per QA a scaling constant
  ``k``, a min and max step value ``lo``/``hi``; a moveTo costs ``k (v - lo) / (hi - lo)``
  per QA. On the engine's :class:`~explainable_nav.core.model.QA` this is ``weight = k``
  and ``scale = hi - lo``; ``lo != 0`` adds ``-k lo / (hi - lo)`` to every moveTo's offset.
- :class:`PriceProfile` — hand-writable "price per unit", like the study's
  ``simpleCostStructure.json``: dollars per second, per 0.1 expected collision, per
  intrusiveness point. It becomes a CostProfile once ``hi`` is known (``k = price x (hi - lo)``).

The profile's order is the default QA exploration order for alternatives.

>>> p = PriceProfile({"travel_time": Price(1, 1), "collision": Price(10, 0.1), "intrusiveness": Price(11, 1)})
>>> c = p.to_cost_profile({"travel_time": 34.4, "collision": 1.0, "intrusiveness": 3.0})
>>> [round(o.k, 6) for o in c.objectives]
[34.4, 100.0, 33.0]
>>> c.to_prices().prices["collision"].cost
10.0
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from explainable_nav.core.limits import clip
from explainable_nav.core.model import MAX_MAGNITUDE
from explainable_nav.navigation.map import MapError

QA_NAMES = ("travel_time", "collision", "intrusiveness")
# the original's objective names
ORIGINAL_NAMES = {"travelTime": "travel_time", "collision": "collision", "intrusiveness": "intrusiveness"}
TO_ORIGINAL = {v: k for k, v in ORIGINAL_NAMES.items()}
# the amount a price is quoted per, as in simpleCostStructure.json
DEFAULT_PER = {"travel_time": 1.0, "collision": 0.1, "intrusiveness": 1.0}


def qa_name(name: Any, where: str) -> str:
    """Our QA name for ours or the original's spelling."""
    text = str(name)
    if text in QA_NAMES:
        return text
    if text in ORIGINAL_NAMES:
        return ORIGINAL_NAMES[text]
    alias = text.replace("-", "_").replace(" ", "_").lower()
    if alias in QA_NAMES:
        return alias
    raise MapError(f"{where}: unknown QA '{clip(name)}'; use one of {', '.join(QA_NAMES)}")


def _number(value: Any, where: str, positive: bool = False, minimum: float | None = 0.0) -> float:
    """A number of a profile (a quoted number is accepted, as the study's files quote some)."""
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise MapError(f"{where}: {value!r:.40} is not a number; write a number") from None
    low = f"{'>' if positive else '>='} {minimum:g} and " if minimum is not None else ""
    if (not math.isfinite(v) or abs(v) > MAX_MAGNITUDE or (minimum is not None and v < minimum)
            or (positive and v == 0)):
        raise MapError(f"{where}: {value!r:.40} must be a finite number {low}<= {MAX_MAGNITUDE:g}")
    return v


@dataclass(frozen=True)
class Objective:
    """One QA of the original's preference-info. ``hi`` None: the domain's max step value."""

    qa: str
    k: float
    lo: float = 0.0
    hi: float | None = None

    @property
    def scale(self) -> float:
        assert self.hi is not None, "resolve the profile against a map first"
        return self.hi - self.lo

    @property
    def moveto_offset(self) -> float:
        """The constant ``-k lo / (hi - lo)`` every moveTo pays for this QA."""
        return -self.k * self.lo / self.scale if self.lo else 0.0


def _not_all_zero(values: Sequence[float], where: str, what: str) -> None:
    """Every plan would cost 0, so there would be nothing to choose or explain."""
    if values and not any(values):
        raise MapError(f"{where}: every {what} is 0; give at least one QA a {what} > 0")


def _check_order(names: Sequence[str], where: str) -> None:
    if len(set(names)) != len(names):
        raise MapError(f"{where}: a QA is listed twice in {list(names)}; list each once")
    missing = [q for q in QA_NAMES if q not in names]
    if missing:
        raise MapError(f"{where}: no entry for {', '.join(missing)}; give one per QA ({', '.join(QA_NAMES)})")


@dataclass(frozen=True)
class CostProfile:
    """The original's preference-info; ``objectives`` order = exploration order."""

    objectives: tuple[Objective, ...]
    name: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "objectives", tuple(self.objectives))
        _check_order([o.qa for o in self.objectives], f"profile {self.name}".strip())
        _not_all_zero([o.k for o in self.objectives], f"profile {self.name}".strip(), "scaling-const")
        for o in self.objectives:
            if o.hi is not None and not o.hi > o.lo:
                raise MapError(f"profile {self.name}: {o.qa} max-step-value {o.hi} must be > min-step-value {o.lo}")
            if o.lo > 0:
                raise MapError(f"profile {self.name}: {o.qa} min-step-value {o.lo} > 0 would make a moveTo's "
                               "cost offset negative; use 0 (the original's value)")

    @property
    def order(self) -> tuple[str, ...]:
        return tuple(o.qa for o in self.objectives)

    def objective(self, qa: str) -> Objective:
        return next(o for o in self.objectives if o.qa == qa)

    def resolve(self, max_step: Mapping[str, float]) -> "CostProfile":
        """Fill every missing ``hi`` from ``max_step`` (the domain's values for the map)."""
        objs = tuple(o if o.hi is not None else Objective(o.qa, o.k, o.lo, float(max_step[o.qa]))
                     for o in self.objectives)
        return CostProfile(objs, self.name)

    def moveto_offset(self) -> float:
        return sum(o.moveto_offset for o in self.objectives)

    @classmethod
    def from_preference_info(cls, items: Any, where: str = "preference-info", name: str = "") -> "CostProfile":
        """From the original's list of ``{objective, scaling-const, min-step-value, max-step-value}``."""
        if not isinstance(items, list) or not items:
            raise MapError(f"{where}: expected a list with one entry per QA ({', '.join(TO_ORIGINAL.values())})")
        objs = []
        for i, it in enumerate(items):
            w = f"{where}[{i}]"
            if not isinstance(it, Mapping):
                raise MapError(f"{w}: expected a mapping with objective, scaling-const, min-step-value, max-step-value")
            for key in ("objective", "scaling-const"):
                if key not in it:
                    raise MapError(f"{w}: missing '{key}'")
            hi = it.get("max-step-value")
            objs.append(Objective(qa_name(it["objective"], f"{w}.objective"),
                                  _number(it["scaling-const"], f"{w}.scaling-const"),
                                  _number(it.get("min-step-value", 0.0), f"{w}.min-step-value", minimum=None),
                                  None if hi is None else _number(hi, f"{w}.max-step-value", positive=True)))
        _check_order([o.qa for o in objs], where)
        _not_all_zero([o.k for o in objs], where, "scaling-const")
        return cls(tuple(objs), name)

    def to_preference_info(self) -> list[dict]:
        return [{"objective": TO_ORIGINAL[o.qa], "scaling-const": o.k, "min-step-value": o.lo,
                 "max-step-value": o.hi} for o in self.objectives]

    def to_prices(self) -> "PriceProfile":
        """Dollars per ``DEFAULT_PER`` units of each QA (needs every ``hi``)."""
        return PriceProfile({o.qa: Price(o.k / o.scale * DEFAULT_PER[o.qa], DEFAULT_PER[o.qa])
                             for o in self.objectives}, self.name)


@dataclass(frozen=True)
class Price:
    """``cost`` dollars per ``per`` units of a QA (e.g. 10 dollars per 0.1 expected collision)."""

    cost: float
    per: float = 1.0

    @property
    def per_unit(self) -> float:
        return self.cost / self.per


@dataclass(frozen=True)
class PriceProfile:
    """Price per unit of each QA; mapping order = exploration order."""

    prices: Mapping[str, Price] = field(default_factory=dict)
    name: str = ""

    def __post_init__(self) -> None:
        _check_order(list(self.prices), f"profile {self.name}".strip())
        _not_all_zero([p.cost for p in self.prices.values()], f"profile {self.name}".strip(), "cost")

    @property
    def order(self) -> tuple[str, ...]:
        return tuple(self.prices)

    def to_cost_profile(self, max_step: Mapping[str, float]) -> CostProfile:
        """``k = price per unit x hi`` with ``lo = 0``, ``hi`` from ``max_step``."""
        return CostProfile(tuple(Objective(q, p.per_unit * float(max_step[q]), 0.0, float(max_step[q]))
                                 for q, p in self.prices.items()), self.name)

    @classmethod
    def from_mapping(cls, data: Any, where: str = "prices", name: str = "") -> "PriceProfile":
        """``{qa: {cost, per}}`` (ours) or ``{qa: {cost, unit: "0.1 expected collision"}}``
        (simpleCostStructure.json); a bare number is dollars per unit."""
        if not isinstance(data, Mapping):
            raise MapError(f"{where}: expected a mapping QA -> {{cost, per}}")
        prices: dict[str, Price] = {}
        for key, val in data.items():
            w = f"{where}.{key}"
            q = qa_name(key, w)
            if isinstance(val, Mapping):
                if "cost" not in val:
                    raise MapError(f"{w}: missing 'cost' (dollars per 'per' units)")
                if "per" in val:
                    per = _number(val["per"], f"{w}.per", positive=True)
                elif "unit" in val:
                    m = re.match(r"\s*([0-9]*\.?[0-9]+)", str(val["unit"]))
                    per = float(m.group(1)) if m else 1.0
                else:
                    per = 1.0
                prices[q] = Price(_number(val["cost"], f"{w}.cost"), per)
            else:
                prices[q] = Price(_number(val, w), 1.0)
        _check_order(list(prices), where)
        _not_all_zero([p.cost for p in prices.values()], where, "cost")
        return cls(prices, name)


Profile = CostProfile | PriceProfile


def profile_from_mapping(data: Any, where: str, name: str = "") -> Profile:
    """A profile block of our YAML: ``{prices: {...}}`` or ``{preference: [...]}`` plus optional
    ``order`` (the exploration order, overriding the listing order)."""
    if not isinstance(data, Mapping):
        raise MapError(f"{where}: expected a mapping with 'prices' or 'preference'")
    unknown = set(data) - {"prices", "preference", "preference-info", "order", "name"}
    if unknown:
        raise MapError(f"{where}: unknown key '{sorted(unknown)[0]}'; use prices, preference, order")
    name = str(data.get("name", name))
    if "prices" in data:
        prof: Profile = PriceProfile.from_mapping(data["prices"], f"{where}.prices", name)
    elif "preference" in data or "preference-info" in data:
        key = "preference" if "preference" in data else "preference-info"
        prof = CostProfile.from_preference_info([_our_keys(x) for x in data[key]] if isinstance(data[key], list)
                                                else data[key], f"{where}.{key}", name)
    else:
        raise MapError(f"{where}: give 'prices' (dollars per unit) or 'preference' (k, lo, hi per QA)")
    if "order" in data:
        prof = reorder(prof, data["order"], f"{where}.order")
    return prof


def _our_keys(item: Any) -> Any:
    """Our YAML spelling ``{qa, k, lo, hi}`` as the original's keys."""
    if not isinstance(item, Mapping):
        return item
    ren = {"qa": "objective", "k": "scaling-const", "lo": "min-step-value", "hi": "max-step-value"}
    return {ren.get(k, k): v for k, v in item.items()}


def parse_order(text: Any, where: str = "--order") -> tuple[str, ...]:
    if not isinstance(text, (str, list, tuple)):
        raise MapError(f"{where}: {text!r:.40} is not a list of QA names; give e.g. "
                       f"[{', '.join(QA_NAMES)}] or \"{','.join(QA_NAMES)}\"")
    items = text.split(",") if isinstance(text, str) else list(text)
    names = tuple(qa_name(x.strip() if isinstance(x, str) else x, where) for x in items if str(x).strip())
    _check_order(names, where)
    return names


def reorder(profile: Profile, order: Any, where: str = "order") -> Profile:
    names = parse_order(order, where)
    if isinstance(profile, PriceProfile):
        return PriceProfile({q: profile.prices[q] for q in names}, profile.name)
    return CostProfile(tuple(profile.objective(q) for q in names), profile.name)
