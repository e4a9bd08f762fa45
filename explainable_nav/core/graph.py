"""Graph analyses of an MDP that only look at which transitions are possible.

These prune the model before any LP/MILP: a row (s, a) that can lead to a state
from which no policy reaches a goal with probability 1 can never be part of a
proper policy, so it is removed instead of being left to big-M constraints.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

if TYPE_CHECKING:  # annotations only: model.py imports this module to check a model's structure
    from explainable_nav.core.model import MDP


def _support(mdp: MDP) -> sp.csr_matrix:
    """Row -> next-state 0/1 structure of P."""
    S = mdp.P.copy()
    S.data = np.ones_like(S.data)
    return S


def _search(n: int, heads: np.ndarray, tails: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """States reached from ``seeds`` (a mask) along edges heads[i] -> tails[i]: one breadth-first
    search from a super-node in csgraph (a layer-by-layer matrix product costs one product per
    layer: hundreds on a building-scale map)."""
    src = np.flatnonzero(seeds)
    ri = np.r_[heads, np.full(src.size, n)]
    rj = np.r_[tails, src]
    G = sp.csr_matrix((np.ones(ri.size), (ri, rj)), shape=(n + 1, n + 1))
    seen = np.zeros(n + 1, dtype=bool)
    seen[breadth_first_order(G, n, directed=True, return_predecessors=False)] = True
    return seen[:n]


def _edges(mdp: MDP, S: sp.csr_matrix, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(state, successor) of every possible transition of ``rows``."""
    sub = S[rows]
    return np.repeat(mdp.sa_state[rows], np.diff(sub.indptr)), sub.indices.astype(np.int64)


def almost_sure_states(mdp: MDP) -> np.ndarray:
    """States from which some policy reaches a goal with probability 1 (Prob1E, de Alfaro 1997).

    >>> from explainable_nav.core.model import QA, build_mdp
    >>> m = build_mdp("total", {"a": 1.0}, [QA("t", "count")], goals=["g"], transitions=[
    ...     ("a", "x", {"g": 0.5, "trap": 0.5}, {}), ("a", "y", {"g": 1.0}, {}),
    ...     ("trap", "stay", {"trap": 1.0}, {})])
    >>> [m.states[i].name for i in np.flatnonzero(almost_sure_states(m))]
    ['g', 'a']
    """
    S = _support(mdp)
    n = mdp.n_states
    U = np.ones(n, dtype=bool)
    while True:
        # rows that stay inside U; R: the states that reach a goal with positive probability
        # along them (backward search from the goals)
        stay = np.flatnonzero(np.asarray(S @ (~U).astype(float)).ravel() == 0)
        state, succ = _edges(mdp, S, stay)
        R = _search(n, succ, state, mdp.goal) | mdp.goal
        if np.array_equal(R, U):
            return U
        U = R


def proper_rows(mdp: MDP) -> np.ndarray:
    """Indices of rows whose successors all lie in :func:`almost_sure_states`.

    Only these rows can be used by a proper policy (total criterion).
    """
    U = almost_sure_states(mdp)
    S = _support(mdp)
    stay = np.asarray(S @ (~U).astype(float)).ravel() == 0
    return np.flatnonzero(stay & U[mdp.sa_state])


def reachable_states(mdp: MDP, rows: np.ndarray | None = None) -> np.ndarray:
    """Boolean mask of states reachable from the initial distribution using ``rows`` (default: all)."""
    S = _support(mdp)
    state, succ = _edges(mdp, S, np.arange(mdp.n_rows) if rows is None else np.asarray(rows))
    return _search(mdp.n_states, state, succ, mdp.initial > 0) | (mdp.initial > 0)