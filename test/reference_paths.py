"""The label search of core/constrained/paths.py before issue 9 (pure-Python labels, A* on cost with Dijkstra
bounds, no Lagrangian bound): the reference the new search must agree with on random graphs."""
from __future__ import annotations

import heapq

import numpy as np

from explainable_nav.core.model import MDP
from explainable_nav.core.constrained.paths import to_goal

INFEASIBLE = "infeasible"
LABEL_CAP = 200_000


def constrained_path(mdp: MDP, rows: np.ndarray, cost: np.ndarray, res: np.ndarray,
                     theta: np.ndarray) -> np.ndarray | str | None:
    """Rows of a cheapest start-to-goal path with ``res`` sums <= ``theta``.

    ``rows``: the usable MDP rows (each with exactly one successor); ``cost`` (len(rows),)
    and ``res`` (k, len(rows)) per usable row, all >= 0. Returns the path's rows (in order),
    :data:`INFEASIBLE`, or None when the search exceeds :data:`LABEL_CAP` labels.
    """
    start = int(np.flatnonzero(mdp.initial > 0)[0])
    src = mdp.sa_state[rows]
    dst = mdp.P[rows].indices
    k = res.shape[0]
    h = to_goal(mdp, src, dst, cost)
    h_res = np.array([to_goal(mdp, src, dst, res[i]) for i in range(k)]).reshape(k, mdp.n_states)
    tol = 1e-9 * (1.0 + np.abs(theta))
    if mdp.goal[start]:
        return np.zeros(0, dtype=np.int64)
    if not np.isfinite(h[start]) or np.any(h_res[:, start] > theta + tol):
        return INFEASIBLE
    order = np.argsort(src, kind="stable")
    seg = np.searchsorted(src[order], np.arange(mdp.n_states + 1))
    # label = (cost, resources, state, predecessor label, row index into `rows`)
    lab_cost: list[float] = [0.0]
    lab_res: list[np.ndarray] = [np.zeros(k)]
    lab_state: list[int] = [start]
    lab_pred: list[int] = [-1]
    lab_row: list[int] = [-1]
    dead: list[bool] = [False]
    at: dict[int, list[int]] = {start: [0]}
    heap = [(h[start], 0.0, 0)]
    while heap:
        _, c, li = heapq.heappop(heap)
        if dead[li]:
            continue
        v = lab_state[li]
        if mdp.goal[v]:
            path = []
            while lab_pred[li] >= 0:
                path.append(rows[lab_row[li]])
                li = lab_pred[li]
            return np.array(path[::-1], dtype=np.int64)
        for j in order[seg[v]:seg[v + 1]]:
            t = int(dst[j])
            nc = c + cost[j]
            nr = lab_res[li] + res[:, j]
            if not np.isfinite(h[t]) or np.any(nr + h_res[:, t] > theta + tol):
                continue
            others = at.setdefault(t, [])
            if any(lab_cost[o] <= nc and np.all(lab_res[o] <= nr) for o in others if not dead[o]):
                continue
            for o in others:  # the new label may dominate older ones
                if not dead[o] and nc <= lab_cost[o] and np.all(nr <= lab_res[o]):
                    dead[o] = True
            lab_cost.append(nc)
            lab_res.append(nr)
            lab_state.append(t)
            lab_pred.append(li)
            lab_row.append(int(j))
            dead.append(False)
            others.append(len(lab_cost) - 1)
            heapq.heappush(heap, (nc + h[t], nc, len(lab_cost) - 1))
            if len(lab_cost) > LABEL_CAP:
                return None
    return INFEASIBLE
