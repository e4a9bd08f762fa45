"""A pause of Python's cyclic garbage collector while a large structure is built.

Building a map or an MDP makes hundreds of thousands of small objects that are never garbage
(locations, corridors, networkx's per-node and per-edge dicts, state names). Each young
generation filling up starts a collection that walks them all again; at 100,000 locations
that was a quarter to a third of the map's build. The objects hold no reference cycles, so
nothing is lost by collecting once, after the build, instead of during it.

>>> import gc
>>> with paused_gc():
...     gc.isenabled()
False
>>> gc.isenabled()
True
"""

from __future__ import annotations

import gc
from contextlib import contextmanager
from typing import Iterator


@contextmanager
def paused_gc() -> Iterator[None]:
    """Disable the cyclic collector for the block; restore what it was (a caller that turned it off
    keeps it off), also when the block raises."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()
