"""Graph analyses of an MDP that only look at which transitions are possible.

These prune the model before any LP/MILP: a row (s, a) that can lead to a state
from which no policy reaches a goal with probability 1 can never be part of a
proper policy, so it is removed instead of being left to big-M constraints.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

if TYPE_CHECKING:  # annotations only: model.py imports this module to check a model's structure
    from explainable_nav.core.model import MDP


def _support(mdp: MDP) -> sp.csr_matrix:
    """Row -> next-state 0/1 structure of P."""
    S = mdp.P.copy()
    S.data = np.ones_like(S.data)
    return S


def almost_sure_states(mdp: MDP) -> np.ndarray:
    """States from which some policy reaches a goal with probability 1 (Prob1E, de Alfaro 1997).

    >>> from explainable_nav.core.model import QA, build_mdp
    >>> m = build_mdp("total", {"a": 1.0}, [QA("t", "count")], goals=["g"], transitions=[
    ...     ("a", "x", {"g": 0.5, "trap": 0.5}, {}), ("a", "y", {"g": 1.0}, {}),
    ...     ("trap", "stay", {"trap": 1.0}, {})])
    >>> [m.states[i].name for i in np.flatnonzero(almost_sure_states(m))]
    ['g', 'a']
    """
    S = _support(mdp).tocsr()
    n = mdp.n_states
    out_deg = np.diff(S.indptr)
    U = np.ones(n, dtype=bool)
    while True:
        # rows that stay inside U; R = the states that reach a goal through such rows (a
        # backward search from the goals, in linear time: a chain of 60,000 states is one pass)
        stay = (np.asarray(S @ (~U).astype(float)).ravel() == 0) & (out_deg > 0)
        R = reach(S[stay], mdp.sa_state[stay], mdp.goal, backward=True)
        if np.array_equal(R, U):
            return U
        U = R


def reach(S: sp.csr_matrix, owners: np.ndarray, sources: np.ndarray, backward: bool) -> np.ndarray:
    """States reachable from ``sources`` over rows ``S`` (owner state -> successors); ``backward``
    follows them from successor to owner."""
    n = sources.size
    coo = S.tocoo()
    a, b = owners[coo.row], coo.col
    src, dst = (b, a) if backward else (a, b)
    # one extra node, n, linked to every source, so one breadth-first search covers them all
    start = np.flatnonzero(sources)
    G = sp.csr_matrix((np.ones(src.size + start.size), (np.concatenate([src, np.full(start.size, n)]),
                                                          np.concatenate([dst, start]))), shape=(n + 1, n + 1))
    order = csgraph.breadth_first_order(G, n, directed=True, return_predecessors=False)
    seen = np.zeros(n + 1, dtype=bool)
    seen[order] = True
    return seen[:n]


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
    S = _support(mdp).tocsr()
    mask = np.zeros(mdp.n_rows, dtype=bool)
    mask[np.arange(mdp.n_rows) if rows is None else rows] = True
    use = np.flatnonzero(mask)
    return reach(S[use], mdp.sa_state[use], mdp.initial > 0, backward=False)


def hop_distances(G: sp.csr_matrix, source: int) -> np.ndarray:
    """Edges from ``source`` to every node (inf where unreachable): one breadth-first search,
    then the depth in its tree by pointer doubling (log2(depth) vector steps): about half the
    time of csgraph's unweighted Dijkstra on the benchmark models, same numbers."""
    n = G.shape[0]
    _, pred = csgraph.breadth_first_order(G, source, directed=True, return_predecessors=True)
    reached = pred >= 0
    reached[source] = True
    ptr = np.where(pred >= 0, pred, source)
    depth = (pred >= 0).astype(np.int64)  # one hop to the parent, 0 at the source and unreached
    while np.any(ptr != source):
        depth += depth[ptr]
        ptr = ptr[ptr]
    out = np.full(n, np.inf)
    out[reached] = depth[reached]
    return out
