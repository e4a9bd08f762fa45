"""Long-run average cost by iteration, at a model checker's speed, with an exact check.

Value iteration on the aperiodic transform (P' = (P + I) / 2: same optimal policies, half the
gains) gives a greedy policy; multichain policy iteration (Puterman 1994, section 9.2) then
improves it, each policy evaluated exactly (gains from the recurrent classes' stationary
distributions and the absorption probabilities, a bias from one sparse solve). The answer is
returned only when (g, h) satisfies both multichain optimality equations,

    min_a P_a g = g,    min over the a attaining it of  c_a + P_a h = g + h,

which makes g the optimal gain (Puterman, Theorem 9.1.2) whatever the iterations did; otherwise
None, and the caller solves the LP. Why: HiGHS needs minutes for the dual LP on the public
``pow`` benchmark (10,812 states) that this settles in seconds.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from explainable_nav.core.model import MDP
from explainable_nav.core.policy import stationary

TOL = 1e-9  # relative slack of the optimality check (round-off of the sparse solves)


def _evaluate(mdp: MDP, rows: np.ndarray, cost: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Per-state gain g and a bias h (0 at one state per recurrent class) of the policy ``rows``."""
    n = mdp.n_states
    Pp = mdp.P[rows].tocsr()
    c = cost[rows]
    n_comp, label = connected_components(Pp, directed=True, connection="strong")
    coo = Pp.tocoo()
    leaves = np.zeros(n_comp, dtype=bool)
    leaves[label[coo.row][label[coo.row] != label[coo.col]]] = True
    rec = ~leaves[label]
    g = np.zeros(n)
    reps = []
    for comp in np.flatnonzero(~leaves):
        idx = np.flatnonzero(label == comp)
        pi = stationary(Pp[idx][:, idx])
        g[idx] = pi @ c[idx]
        reps.append(idx[0])
    T = np.flatnonzero(~rec)
    if T.size:  # transient states: the expected gain of the class they end in
        A = (sp.identity(T.size, format="csc") - Pp[T][:, T].tocsc())
        g[T] = spla.spsolve(A, Pp[T][:, np.flatnonzero(rec)] @ g[rec]) if T.size > 1 else \
            (Pp[T][:, np.flatnonzero(rec)] @ g[rec]) / A.toarray()[0, 0]
    keep = np.ones(n, dtype=bool)
    keep[reps] = False
    K = np.flatnonzero(keep)
    h = np.zeros(n)
    if K.size:
        A = (sp.identity(K.size, format="csc") - Pp[K][:, K].tocsc())
        h[K] = spla.spsolve(A, c[K] - g[K]) if K.size > 1 else (c[K] - g[K]) / A.toarray()[0, 0]
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(h))):
        return None
    return g, h


def _greedy(mdp: MDP, q: np.ndarray, current: np.ndarray, tol: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per state the row minimising q (the current row kept when within ``tol``, per row, of the
    minimum), and the minimum."""
    starts = mdp.sa_start[:-1]
    best = np.minimum.reduceat(q, starts)
    st = mdp.sa_state
    keep = q[current] <= best + tol[current]
    is_min = np.flatnonzero(q <= best[st] + tol)
    first = is_min[np.searchsorted(is_min, starts)]
    return np.where(keep, current, first), best


def optimal_average(mdp: MDP, cost: np.ndarray, time_limit: float | None = None,
                    secondary: np.ndarray | None = None, sweeps: int = 5000, steady: int = 50,
                    rounds: int = 100) -> np.ndarray | None:
    """Rows of an optimal deterministic policy for the long-run average of ``cost`` (every state
    has a row), or None when it could not be certified within the limits. With ``secondary``,
    a second pass minimises its average over the rows that satisfy both optimality equations of
    the first (every policy using only those rows is optimal: its gain is g*)."""
    t0 = time.perf_counter()
    first = _iterate(mdp, np.asarray(cost, dtype=float), None, t0, time_limit, sweeps, steady, rounds)
    if first is None or secondary is None:
        return None if first is None else first[0]
    second = _iterate(mdp, np.asarray(secondary, dtype=float), first[1], t0, time_limit, sweeps, steady, rounds)
    return first[0] if second is None else second[0]


def _iterate(mdp: MDP, cost: np.ndarray, allowed: np.ndarray | None, t0: float, time_limit: float | None,
             sweeps: int, steady: int, rounds: int) -> tuple[np.ndarray, np.ndarray] | None:
    """(optimal rows among ``allowed`` (a row mask; None: all), the mask of rows satisfying both
    optimality equations), or None."""
    deadline = None if time_limit is None else t0 + time_limit
    P = mdp.P
    starts = mdp.sa_start[:-1]
    barred = np.zeros(mdp.n_rows) if allowed is None else np.where(allowed, 0.0, np.inf)
    cost = cost + barred
    v = np.zeros(mdp.n_states)
    policy = _greedy(mdp, barred, starts, np.zeros(mdp.n_rows))[0]
    same = 0
    for k in range(sweeps):
        q = cost + P @ v
        new, best = _greedy(mdp, q, policy, 1e-12 * (1.0 + np.abs(q)))
        same = same + 1 if np.array_equal(new, policy) else 0
        policy = new
        v = 0.5 * v + 0.5 * best
        v -= v.min()  # keeps the numbers bounded; greedy choices do not change
        if same >= steady or (deadline is not None and not k % 64 and time.perf_counter() > deadline):
            break
    for _ in range(rounds):
        if deadline is not None and time.perf_counter() > deadline:
            return None
        ev = _evaluate(mdp, policy, cost)
        if ev is None:
            return None
        g, h = ev
        scale = 1.0 + np.abs(g) + np.abs(h)
        Pg = P @ g
        new, gmin = _greedy(mdp, Pg + barred, policy, TOL * scale[mdp.sa_state])
        if np.any(gmin < g - TOL * scale):
            policy = new
            continue
        ok = Pg <= g[mdp.sa_state] + TOL * scale[mdp.sa_state]  # rows attaining the gain equation
        q = np.where(ok, cost + P @ h, np.inf)
        new, qmin = _greedy(mdp, q, policy, TOL * scale[mdp.sa_state])
        if np.any(qmin < g + h - TOL * scale):
            policy = new
            continue
        # both optimality equations hold; the rows attaining both (for a second objective)
        return policy, q <= (g + h + TOL * scale)[mdp.sa_state]
    return None
