"""Graph analyses of an MDP that only look at which transitions are possible.

These prune the model before any LP/MILP: a row (s, a) that can lead to a state
from which no policy reaches a goal with probability 1 can never be part of a
proper policy, so it is removed instead of being left to big-M constraints.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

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
    S = _support(mdp)
    n, m = mdp.n_states, mdp.n_rows
    owner = sp.csr_matrix((np.ones(m), (mdp.sa_state, np.arange(m))), shape=(n, m))
    out_deg = np.asarray(S.sum(axis=1)).ravel()
    U = np.ones(n, dtype=bool)
    while True:
        # rows that stay inside U
        stay = np.asarray(S @ (~U).astype(float)).ravel() == 0
        R = mdp.goal.copy()
        while True:
            hits = np.asarray(S @ R.astype(float)).ravel() > 0
            ok_rows = stay & hits & (out_deg > 0)
            new = R | (np.asarray(owner @ ok_rows.astype(float)).ravel() > 0)
            if np.array_equal(new, R):
                break
            R = new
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
    n = mdp.n_states
    use = np.zeros(mdp.n_rows, dtype=bool)
    use[np.arange(mdp.n_rows) if rows is None else rows] = True
    seen = mdp.initial > 0
    frontier = seen.copy()
    while frontier.any():
        row_mask = use & frontier[mdp.sa_state]
        nxt = np.asarray(S.T @ row_mask.astype(float)).ravel() > 0
        frontier = nxt & ~seen
        seen |= nxt
    return seen if n else seen
