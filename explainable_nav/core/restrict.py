"""Restrictions of a model, compiled as models (Krarup et al., "Contrastive Explanations of Plans
Through Model Restrictions", JAIR 2021): the cheapest plan that satisfies a user's question is
the optimum of the restricted model, found by the same exact solvers as the plan itself.

- :func:`without_rows`: some actions are forbidden (a place to avoid, moves off a route). States
  left with no usable way on are removed, so every remaining state keeps at least one row and
  the model stays valid under both criteria.
- :func:`via_product`: the plan must pass states of each of ``k`` groups. Each state is paired
  with the set of groups passed so far (``2**k`` copies at most); only the copies of a goal with
  every group passed are goals. This is the product with a small automaton, exact for
  stochastic models too.

>>> from explainable_nav.core.model import QA, build_mdp
>>> from explainable_nav.core.solve import optimal_plan
>>> m = build_mdp("total", {"s": 1.0}, [QA("t", "standard")], goals=["g"], transitions=[
...     ("s", "direct", {"g": 1.0}, {"t": 1.0}), ("s", "detour", {"x": 1.0}, {"t": 1.0}),
...     ("x", "on", {"g": 1.0}, {"t": 2.0})])
>>> optimal_plan(m).qa["t"], optimal_plan(via_product(m, [np.array([False, False, True])])).qa["t"]
(1.0, 3.0)
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np
import scipy.sparse as sp

from explainable_nav.core.model import MDP, Criterion, State
from explainable_nav.errors import ExplainableNavError

#: Groups a plan may be asked to pass at once: the product has 2**k copies of the model.
MAX_VIA = 4


#: Why "via" is refused on a patrol: under the long-run average criterion passing a place once
#: changes no figure per round, and "every round passes it" needs a per-round automaton.
PATROL_VIA = ("via: a patrol is judged per round in the long run, where passing a place once changes nothing, "
              "and 'every round passes it' is not compiled; ask with avoid, or give the round as a route")


class RestrictionError(ExplainableNavError, ValueError):
    """A restriction that cannot be compiled (too many places to pass)."""


def _rebuild(mdp: MDP, states: Sequence[State], keep_rows: np.ndarray, row_state: np.ndarray,
             P: sp.csr_matrix, initial: np.ndarray, goal: np.ndarray) -> MDP:
    """An MDP over ``states`` from the rows ``keep_rows`` of ``mdp`` (row_state: their new states,
    grouped; P: their transitions over the new states)."""
    n = len(states)
    sa_start = np.searchsorted(row_state, np.arange(n + 1)).astype(np.int64)
    actions = tuple(mdp.actions[int(r)] for r in keep_rows)
    events = {name: np.asarray(e)[keep_rows] for name, e in mdp.events.items()}
    return dataclasses.replace(
        mdp, states=tuple(states), initial=initial, goal=goal, sa_state=row_state.astype(np.int64),
        sa_start=sa_start, actions=actions, P=P.tocsr(), qa_values=np.asarray(mdp.qa_values)[keep_rows],
        events=events, offset=np.asarray(mdp.offset)[keep_rows], _index={s.name: i for i, s in enumerate(states)})


def without_rows(mdp: MDP, forbidden: np.ndarray) -> MDP | None:
    """``mdp`` without the rows where ``forbidden`` (m,) is True, and without the states that are
    then left with no row whose successors all remain (goals always remain); None when the start
    goes too. States keep their names and attributes; rows keep their order."""
    keep_state = np.ones(mdp.n_states, dtype=bool)
    ok_row = ~np.asarray(forbidden, dtype=bool)
    S = mdp.P.copy()
    S.data = np.ones_like(S.data)
    while True:
        # a row stays when all its successors stay; a non-goal state stays when a row of it stays
        leaves = np.asarray(S @ (~keep_state).astype(float)).ravel() > 0
        row_ok = ok_row & ~leaves & keep_state[mdp.sa_state]
        has = np.bincount(mdp.sa_state[row_ok], minlength=mdp.n_states) > 0
        new = keep_state & (has | mdp.goal)
        if np.array_equal(new, keep_state):
            break
        keep_state = new
    if not np.all(keep_state[mdp.initial > 0]):
        return None
    idx = np.flatnonzero(keep_state)
    renum = np.full(mdp.n_states, -1, dtype=np.int64)
    renum[idx] = np.arange(idx.size)
    rows = np.flatnonzero(row_ok)
    P = mdp.P[rows].tocsc()[:, idx].tocsr()
    return _rebuild(mdp, [mdp.states[i] for i in idx], rows, renum[mdp.sa_state[rows]], P,
                    np.asarray(mdp.initial)[idx], np.asarray(mdp.goal)[idx])


def via_product(mdp: MDP, groups: Sequence[np.ndarray]) -> MDP:
    """The product of ``mdp`` with "each of ``groups`` (boolean state masks) passed": states
    ``(s, passed)``, named ``"s|passed bits"`` with the attribute ``passed``; goals only with
    every group passed (total criterion)."""
    k = len(groups)
    if k == 0:
        return mdp
    if k > MAX_VIA:
        raise RestrictionError(f"via: at most {MAX_VIA} places to pass at once ({k} given); ask about fewer")
    if mdp.criterion is not Criterion.TOTAL:
        raise RestrictionError(PATROL_VIA)
    B = 1 << k
    full = B - 1
    n = mdp.n_states
    bits = np.zeros(n, dtype=np.int64)
    for j, g in enumerate(groups):
        bits |= np.asarray(g, dtype=bool).astype(np.int64) << j
    # copies (s, b) with b containing s's own groups are the only reachable ones
    s_all = np.repeat(np.arange(n), B)
    b_all = np.tile(np.arange(B), n)
    live = (b_all & bits[s_all]) == bits[s_all]
    s_of, b_of = s_all[live], b_all[live]
    index = np.full(n * B, -1, dtype=np.int64)
    index[s_of * B + b_of] = np.arange(s_of.size)
    # rows: each row of s, once per live copy of s, in copy order (so rows stay grouped by state)
    rows_per_state = np.diff(mdp.sa_start)
    copy_rows = rows_per_state[s_of]
    keep_rows = np.repeat(mdp.sa_start[:-1][s_of], copy_rows) + _ranges(copy_rows)
    row_b = np.repeat(b_of, copy_rows)
    row_state = np.repeat(np.arange(s_of.size), copy_rows)
    Pk = mdp.P[keep_rows].tocsr()
    col = Pk.indices.astype(np.int64)
    nb = np.repeat(row_b, np.diff(Pk.indptr)) | bits[col]
    P = sp.csr_matrix((Pk.data, index[col * B + nb], Pk.indptr), shape=(keep_rows.size, s_of.size))
    goal = np.asarray(mdp.goal)[s_of] & (b_of == full)
    # a goal reached before every group is passed ends the run there: it is kept as a state with no
    # way on, which no proper plan enters
    initial = np.zeros(s_of.size)
    starts = np.flatnonzero(np.asarray(mdp.initial) > 0)
    initial[index[starts * B + bits[starts]]] = np.asarray(mdp.initial)[starts]
    states = [State(f"{mdp.states[s].name}|{b:0{k}b}", {**mdp.states[s].attrs, "passed": int(b)})
              for s, b in zip(s_of.tolist(), b_of.tolist())]
    return _rebuild(mdp, states, keep_rows, row_state, P, initial, goal)


def _ranges(counts: np.ndarray) -> np.ndarray:
    """0..c-1 for each c of ``counts``, concatenated."""
    total = int(counts.sum())
    starts = np.repeat(np.cumsum(counts) - counts, counts)
    return np.arange(total) - starts
