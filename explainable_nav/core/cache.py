"""Per-MDP cache of weight-independent analyses (an MDP is immutable): proper rows, graph
layouts, best values. Entries go with the MDP (weak keys)."""

from __future__ import annotations

import weakref
from typing import Any, Callable

from explainable_nav.core.model import MDP

_memo: "weakref.WeakKeyDictionary[MDP, dict]" = weakref.WeakKeyDictionary()


def memo(mdp: MDP, key: Any, fn: Callable[[], Any]) -> Any:
    """``fn()`` computed once per (MDP, key)."""
    store = _memo.setdefault(mdp, {})
    if key not in store:
        store[key] = fn()
    return store[key]
