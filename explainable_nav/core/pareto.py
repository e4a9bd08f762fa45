"""The exact Pareto front of deterministic plans on a model whose moves are deterministic.

On such a model (every usable row has one successor, total criterion) a deterministic proper
policy followed from the start is a simple path to a goal, and its QA values are the sums of
its rows' values. The non-dominated paths are found by multi-objective label setting (Martins
1984): labels are popped in lexicographic order of their QA sums, a popped label that no
permanent label of its state dominates becomes permanent and is extended. With costs >= 0 a
popped lexicographic minimum is never dominated later, so the permanent labels of the goals
are exactly the front: supported points (optimal for some weighting) and unsupported ones (in
a dent of the curve, optimal for none) alike. Among paths with equal QA sums the one with the
lowest scalarised cost is kept (one route per point).

>>> from explainable_nav.core.model import QA, build_mdp
>>> m = build_mdp("total", {"s": 1.0}, [QA("t", "standard"), QA("r", "count")], goals=["g"],
...     transitions=[("s", "fast", {"g": 1.0}, {"t": 2.0, "r": 0.5}),
...                  ("s", "safe", {"g": 1.0}, {"t": 5.0}),
...                  ("s", "bad", {"g": 1.0}, {"t": 6.0, "r": 0.1})])
>>> [p.values for p in pareto_front(m)]
[(2.0, 0.5), (5.0, 0.0)]
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from explainable_nav.core.model import MDP, Criterion
from explainable_nav.core.solve import cached_proper_rows
from explainable_nav.errors import ExplainableNavError

#: Labels popped before the search gives up: the front of three QAs over a large map can hold
#: very many routes, and each popped label is Python work.
LABEL_CAP = 2_000_000
#: Relative slack of the dominance test: sums that differ by round-off are equal.
TOL = 1e-9


class FrontError(ExplainableNavError, ValueError):
    """The front cannot be computed for this model (not deterministic, too large)."""


@dataclass(frozen=True)
class FrontPoint:
    """One non-dominated path: its rows in order from the start, and its QA sums (MDP order)."""

    rows: tuple[int, ...]
    values: tuple[float, ...]


def pareto_front(mdp: MDP, max_points: int | None = None, label_cap: int = LABEL_CAP) -> list[FrontPoint]:
    """The non-dominated start-to-goal paths over all of the MDP's QAs, in lexicographic order of
    their values. ``max_points`` stops after that many points (the lexicographically first);
    :class:`FrontError` when the model's moves are not deterministic or past ``label_cap``
    popped labels."""
    if mdp.criterion is not Criterion.TOTAL:
        raise FrontError("options: a Pareto front of routes needs a goal (total criterion); a patrol has none")
    rows = cached_proper_rows(mdp)
    P = mdp.P[rows]
    if rows.size and not np.all(np.diff(P.indptr) == 1):
        raise FrontError("options: the model's moves are not deterministic, so a plan is not one route; "
                         "the front of routes needs deterministic moves")
    start = int(np.flatnonzero(mdp.initial > 0)[0])
    if np.count_nonzero(mdp.initial > 0) != 1:
        raise FrontError("options: the model has several start states; give one start")
    k = len(mdp.qas)
    vals = np.asarray(mdp.qa_values[rows], dtype=float).reshape(rows.size, k)
    cost = mdp.cost()[rows]
    succ = P.indices.astype(np.int64)
    first = np.searchsorted(mdp.sa_state[rows], np.arange(mdp.n_states + 1))  # rows of state s: first[s]:first[s+1]
    vals_l, cost_l, succ_l, row_l = vals.tolist(), cost.tolist(), succ.tolist(), rows.tolist()

    labels_v: list[tuple[float, ...]] = []
    labels_pred: list[int] = []
    labels_row: list[int] = []
    permanent: dict[int, list[tuple[float, ...]]] = {}
    heap: list[tuple] = []

    def push(v: tuple[float, ...], c: float, state: int, pred: int, row: int) -> None:
        labels_v.append(v)
        labels_pred.append(pred)
        labels_row.append(row)
        heapq.heappush(heap, (*v, c, len(labels_v) - 1, state))

    push(tuple(0.0 for _ in range(k)), 0.0, start, -1, -1)
    goals: list[int] = []
    popped = 0
    while heap:
        item = heapq.heappop(heap)
        c, lab, s = item[k], item[k + 1], item[k + 2]
        v = labels_v[lab]
        if _dominated(v, permanent.get(s, ())):
            continue
        popped += 1
        if popped > label_cap:
            raise FrontError(f"options: more than {label_cap:,} partial routes are non-dominated; the front is "
                             "too large to list on this map (name fewer QAs' trade-offs with a smaller map, "
                             "or a coarser roadmap)")
        permanent.setdefault(s, []).append(v)
        if mdp.goal[s]:
            goals.append(lab)
            if max_points is not None and len(goals) >= max_points:
                break
            continue
        for j in range(int(first[s]), int(first[s + 1])):
            t = succ_l[j]
            nv = tuple(a + b for a, b in zip(v, vals_l[j]))
            if not _dominated(nv, permanent.get(t, ())):
                push(nv, c + cost_l[j], t, lab, row_l[j])
    # Sums equal up to round-off can pop in either order (51.4189...254 before ...26), so a point
    # that the tolerance says is dominated may have become permanent first: drop it here.
    goals = [g for g in goals if not _dominated(labels_v[g], [labels_v[h] for h in goals
                                                              if h != g and not _equal(labels_v[h], labels_v[g])])]
    out = []
    for goal_label in goals:
        path, lab = [], goal_label
        while labels_pred[lab] >= 0:
            path.append(labels_row[lab])
            lab = labels_pred[lab]
        out.append(FrontPoint(tuple(reversed(path)), labels_v[goal_label]))
    return out


def _dominated(v: tuple[float, ...], others) -> bool:
    """Whether some label of ``others`` is at least as good as ``v`` in every value."""
    for o in others:
        if all(a <= b + TOL * (1.0 + abs(b)) for a, b in zip(o, v)):
            return True
    return False


def _equal(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return all(abs(x - y) <= TOL * (1.0 + abs(y)) for x, y in zip(a, b))


def path_policy(mdp: MDP, rows: tuple[int, ...] | list[int]) -> np.ndarray:
    """The deterministic policy (one row per state, -1 elsewhere) that follows a simple path."""
    policy = np.full(mdp.n_states, -1, dtype=np.int64)
    for r in rows:
        policy[mdp.sa_state[r]] = r
    return policy
