"""How the explainer writes a number: per-QA number formats, half-up rounding on the shortest
decimal form (not ``round()``), and no trailing zeros, like the original implementation.

>>> number_text(rounded(165.5, 0)), number_text(rounded(0.25, 1)), price_text(0.012345)
('166', '0.3', '0.0123')
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import ROUND_HALF_UP, Decimal


@dataclass(frozen=True)
class NumberFormat:
    """How a QA's numbers are written: at most ``decimals`` decimals (trailing zeros dropped,
    like the original's "0" and "1" for collisions), half-up; ``event_decimals`` for level counts."""

    decimals: int = 2
    event_decimals: int = 2


DEFAULT_FORMAT = NumberFormat()


def rounded(x: float, decimals: int, rounding: str = ROUND_HALF_UP) -> Decimal:
    """``x`` rounded to ``decimals`` places, half-up on its shortest decimal form (not round())."""
    if not math.isfinite(x):
        raise ValueError(f"cannot state the non-finite number {x!r}")
    d = Decimal(repr(float(x))).quantize(Decimal(1).scaleb(-decimals), rounding=rounding)
    return d + 0  # turns -0 into 0


def number_text(d: Decimal) -> str:
    """A rounded number without trailing zeros or exponent: 1.0 -> "1", 0.20 -> "0.2"."""
    s = format(d.normalize(), "f")
    return "0" if s in ("-0", "") else s


def is_one(text: str) -> bool:
    """A stated number that takes the singular: "1 second"."""
    return Decimal(text) == 1


def at_most_one(text: str) -> bool:
    """The original's singular: "0 location", "1 location" (the xplanning style)."""
    return Decimal(text) <= 1


def seconds_text(x: float) -> str:
    """A duration in seconds, two decimals at most: "1 second", "2.5 seconds"."""
    text = number_text(rounded(x, 2))
    return f"{text} second" + ("" if is_one(text) else "s")


def price_text(x: float) -> str:
    """A price with three significant digits and no exponent: 4.2, 0.0123, 1250."""
    if x == 0:
        return "0"
    digits = max(0, 2 - int(math.floor(math.log10(abs(x)))))
    return number_text(rounded(x, digits))
