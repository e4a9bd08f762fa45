"""Exact constrained shortest paths: the MILP of eq. (1) when every move is deterministic.

With deterministic transitions and one start state, a deterministic proper policy is a
simple path to a goal and its expected totals are the path's sums, so the constrained
problem "min cost s.t. sum of QA_i <= theta_i" is a resource-constrained shortest path.
Cycles never help (costs and resources are >= 0; an equal label is dominated), so the path
found is simple. :func:`~explainable_nav.core.constrained.methods.solve_constrained` uses it for hard
constraints with positive weights and falls back to the MILP otherwise or when the label
count exceeds a cap.

How (each step one C-speed ``scipy.sparse.csgraph.dijkstra`` on the reversed graph):

1. Reverse-Dijkstra bounds per QA and for the cost: a state whose least resource to a
   goal already breaks a bound is never entered; the cheapest path is the answer when it
   is feasible; the least-resource path proves infeasibility or is a first incumbent. A path
   the caller knows (the plan being improved, usually just over the bound) and its splice
   (the cheapest feasible path that follows the plan to some state and the least-resource
   tree from there) are incumbents and lines too: the splice is often near-optimal, which
   saves hull steps and thins the labels' band.
2. With one constraint, the Lagrangian dual max_l min_p cost(p) + l (res(p) - theta) by the
   hull search (Handler & Zang 1980): l is where the lines of the best feasible and the best
   infeasible path so far cross; a Dijkstra on cost + l res either finds a path below both
   lines (it replaces one of them) or proves l optimal. A few Dijkstras give a lower bound
   and usually the optimum itself (no duality gap left).
3. What gap remains is closed exactly by label setting (Pareto labels (cost, resources) per
   state), ordered and pruned by the bound  c + l r + d_l(v) - l theta  (any feasible
   completion of a label costs at least that) and by the resource bounds; every label also
   tries the l-optimal completion from its state (its sums are known per state), which
   tightens the incumbent as the search goes.

A time limit stops step 3 with the incumbent and the proven bound (:class:`Cut`).
"""

from __future__ import annotations

import bisect
import heapq
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from explainable_nav.core.cache import memo
from explainable_nav.core.model import MDP

INFEASIBLE = "infeasible"
LABEL_CAP = 200_000
HULL_STEPS = 60  # the hull search ends in a handful of steps; this only bounds pathological round-off


@dataclass(frozen=True)
class Cut:
    """The search stopped at its time limit: the best feasible path so far (rows in order, None
    if none) and a proven lower bound on the optimal cost."""

    rows: np.ndarray | None
    bound: float


def to_goal(mdp: MDP, src: np.ndarray, dst: np.ndarray, w: np.ndarray, return_predecessors: bool = False):
    """Least sum of ``w`` from every state to a goal (inf if none), Dijkstra on the reversed
    graph from a super-goal; zero weights are kept as explicit zero edges. With
    ``return_predecessors``, also each state's next state on a cheapest path (the
    super-goal, index n, for goals; negative where none)."""
    g = ReverseGraph(mdp.n_states, np.flatnonzero(mdp.goal), src, dst)
    dist, pred = g.dijkstra(np.asarray(w, dtype=float))
    return (dist, pred) if return_predecessors else dist


class ReverseGraph:
    """Edges ``src -> dst`` (parallel ones allowed) reversed, with a super-goal (index n) pointing
    at the goals, laid out once so that each weight vector costs one ``reduceat`` and one Dijkstra."""

    def __init__(self, n: int, goals: np.ndarray, src: np.ndarray, dst: np.ndarray) -> None:
        self.n = n
        src = np.asarray(src, dtype=np.int64)
        dst = np.asarray(dst, dtype=np.int64)
        # group parallel edges, groups sorted by (dst, src): the reversed graph's CSR order
        key = dst * (n + 1) + src
        self.order = np.argsort(key, kind="stable")
        k = key[self.order]
        self.gstart = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
        gk = k[self.gstart]
        g_dst, g_src = gk // (n + 1), gk % (n + 1)
        self.rev_key = gk  # sorted: a group's position from its (dst, src)
        counts = np.bincount(g_dst, minlength=n + 1)
        counts[n] += goals.size
        self.indptr = np.r_[0, np.cumsum(counts)]
        # the super-goal's row is the last one in CSR order, so its edges go at the end
        self.indices = np.r_[g_src, goals].astype(np.int32)
        self.n_goal = goals.size

    def dijkstra(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(distance to a goal per state, next state on a cheapest path: n for goals, < 0 if none)."""
        gw = w[self.order]
        if self.gstart.size < self.order.size:  # parallel edges: the cheapest of each group
            gw = np.minimum.reduceat(gw, self.gstart)
        G = sp.csr_matrix((np.r_[gw, np.zeros(self.n_goal)], self.indices, self.indptr),
                          shape=(self.n + 1, self.n + 1))
        dist, pred = dijkstra(G, directed=True, indices=self.n, return_predecessors=True)
        # csgraph hands back int32 predecessors; under NumPy 2 an int32 array times a Python int
        # stays int32, so next_edges' key pred * (n + 1) + state wrapped past n ~ 46k states
        return dist[:self.n], pred[:self.n].astype(np.int64)

    def next_edges(self, w: np.ndarray, states: np.ndarray, nxt: np.ndarray) -> np.ndarray:
        """The cheapest edge (index into ``src``/``dst``) under ``w`` from each state to its next state."""
        n = self.n
        # int64 whatever the callers pass: the key needs (n + 1)^2 < 2^63, not < 2^31
        key = np.asarray(nxt, dtype=np.int64) * (n + 1) + np.asarray(states, dtype=np.int64)
        g = np.searchsorted(self.rev_key, key)
        if self.gstart.size == self.order.size:  # no parallel edges: a group is its edge
            return self.order[g]
        if g.size == 0:
            return np.zeros(0, dtype=np.int64)
        # only the asked groups' members: a path asks for ~100 of the graph's ~100k groups
        first = self.gstart[g]
        sizes = np.r_[self.gstart, self.order.size][g + 1] - first
        at = np.r_[0, np.cumsum(sizes)[:-1]]
        members = np.repeat(first - at, sizes) + np.arange(int(sizes.sum()))
        ws = w[self.order[members]]
        is_min = np.flatnonzero(ws <= np.repeat(np.minimum.reduceat(ws, at), sizes))
        return self.order[members[is_min[np.searchsorted(is_min, at)]]]


@dataclass
class _Tree:
    """A cheapest-path tree to the goals under weights ``w``: per state the distance and the next
    state (n at goals, < 0 at dead ends); :meth:`path` walks it, :meth:`sums` totals it everywhere."""

    g: ReverseGraph
    w: np.ndarray
    dist: np.ndarray
    pred: np.ndarray

    def path(self, v: int) -> list[int]:
        """Edges of the tree path from ``v`` to a goal."""
        n, nodes = self.g.n, []
        while 0 <= self.pred[v] < n:
            nodes.append(v)
            v = int(self.pred[v])
        a = np.array(nodes, dtype=np.int64)
        return self.g.next_edges(self.w, a, self.pred[a]).tolist() if nodes else []

    def sums(self, cost: np.ndarray, res: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cost and (k, n) resource sums along every state's tree path, by pointer doubling:
        log2(depth) vector steps instead of a walk per state."""
        n = self.g.n
        live = np.flatnonzero((self.pred >= 0) & (self.pred < n))
        edge = self.g.next_edges(self.w, live, self.pred[live]) if live.size else np.zeros(0, dtype=np.int64)
        ptr = np.full(n + 1, n, dtype=np.int64)
        ptr[live] = self.pred[live]
        acc = []  # one 1-D array per sum: gathering a 2-D array's columns is ~10x slower
        for w in (cost, *res):
            a = np.zeros(n + 1)
            a[live] = w[edge]
            acc.append(a)
        while np.any(ptr[:n] != n):
            acc = [a + a[ptr] for a in acc]
            ptr = ptr[ptr]
        return acc[0][:n], np.array([a[:n] for a in acc[1:]]).reshape(res.shape[0], n)


def _tree(g: ReverseGraph, w: np.ndarray) -> _Tree:
    return _Tree(g, w, *g.dijkstra(w))


def constrained_path(mdp: MDP, rows: np.ndarray, cost: np.ndarray, res: np.ndarray,
                     theta: np.ndarray, time_limit: float | None = None,
                     known: Sequence[np.ndarray] = ()) -> np.ndarray | str | Cut | None:
    """Rows of a cheapest start-to-goal path with ``res`` sums <= ``theta``.

    ``rows``: the usable MDP rows (each with exactly one successor); ``cost`` (len(rows),)
    and ``res`` (k, len(rows)) per usable row, all >= 0. ``known``: start-to-goal paths the
    caller already has (positions into ``rows``, in order; e.g. the plan being improved): each,
    and its splice onto each least-resource tree (:func:`_splices`), is an incumbent if feasible
    and a first line for the hull search either way. Returns the path's rows (in order),
    :data:`INFEASIBLE`, None when the search exceeds :data:`LABEL_CAP` labels, or a
    :class:`Cut` when ``time_limit`` (seconds) ran out before the gap was closed.
    """
    t0 = time.perf_counter()
    start = int(np.flatnonzero(mdp.initial > 0)[0])
    if mdp.goal[start]:
        return np.zeros(0, dtype=np.int64)
    cost = np.asarray(cost, dtype=float)
    res = np.asarray(res, dtype=float).reshape(-1, rows.size)
    theta = np.asarray(theta, dtype=float)
    k = res.shape[0]
    tol = 1e-9 * (1.0 + np.abs(theta))
    deadline = None if time_limit is None else t0 + float(time_limit)

    def late() -> bool:  # every phase looks at the clock: a time limit is a time limit
        return deadline is not None and time.perf_counter() > deadline

    # the layouts depend on the usable rows only, the same for every QA's alternative

    def layouts():
        src = mdp.sa_state[rows]
        dst = mdp.P[rows].indices.astype(np.int64)
        return (src, dst, ReverseGraph(mdp.n_states, np.flatnonzero(mdp.goal), src, dst),
                ReverseGraph(mdp.n_states, np.array([start]), dst, src))

    src, dst, g, fwd = memo(mdp, ("paths_graphs", start, rows.size, hash(rows.tobytes())), layouts)
    cheapest = _tree(g, cost)
    if not np.isfinite(cheapest.dist[start]):
        return INFEASIBLE
    # the clock is first read after the least-resource trees: with one bound, the least-resource
    # path is then a feasible answer to stop with (one Dijkstra per bound past the limit at most)
    lowest = [_tree(g, res[i]) for i in range(k)]
    h_res = np.array([t.dist for t in lowest]).reshape(k, mdp.n_states)
    if np.any(h_res[:, start] > theta + tol):
        return INFEASIBLE

    paths = [t.path(start) for t in [cheapest] + lowest]
    if np.all(res[:, paths[0]].sum(axis=1) <= theta + tol):  # the cheapest path is within the bounds
        return rows[np.array(paths[0], dtype=np.int64)]
    known = [np.asarray(p, dtype=np.int64) for p in known]
    paths += [p.tolist() for p in known] + ([] if late() else _splices(known, lowest, src, cost, res, theta + tol))
    lines = [(float(cost[p].sum()), res[:, p].sum(axis=1)) for p in paths]
    best_cost, best_path = np.inf, None
    for (c, r), p in zip(lines, paths):
        if np.all(r <= theta + tol) and c < best_cost:
            best_cost, best_path = c, p
    lam, guide = np.zeros(k), cheapest

    def cut(lower: float) -> Cut:
        if best_path is None:
            return Cut(None, lower)
        return Cut(rows[np.array(best_path, dtype=np.int64)], min(lower, best_cost))

    if late():
        return cut(float(cheapest.dist[start]))
    if k == 1:
        lam, guide, hull_best = _hull(g, cost, res, theta, tol, start, *_first_pair(lines, float(theta[0] + tol[0])),
                                      deadline=deadline)
        if hull_best is not None and hull_best[0] < best_cost:
            best_cost, best_path = hull_best
    lower = max(float(cheapest.dist[start]), float(guide.dist[start] - lam @ theta))
    if best_cost <= lower + 1e-12 * (1.0 + abs(lower)):
        return rows[np.array(best_path, dtype=np.int64)]
    if late():  # (the hull's multiplier, if it stopped early, still gives a valid bound)
        return cut(lower)
    found = _labels(mdp, start, src, dst, cost, res, theta, tol, cheapest.dist, h_res, lam, guide,
                    best_cost, best_path, deadline, fwd)
    if found is None or isinstance(found, str):
        return found
    p, bound = found
    if p is not None:  # a label's path joined to the guide tree's may meet itself
        p = np.array(_simple(p, src), dtype=np.int64)
    if bound is not None:
        return Cut(None, bound) if p is None else Cut(rows[p], min(bound, float(cost[p].sum())))
    return rows[p]


def _splices(known: list[np.ndarray], trees: list[_Tree], src: np.ndarray, cost: np.ndarray, res: np.ndarray,
             lim: np.ndarray) -> list[list[int]]:
    """Per known path and least-resource tree, the cheapest path that follows the known one as
    far as it can and the tree from there within ``lim``: a feasible path close to a plan that is
    usually just over the bound, so the hull search starts near the optimal multiplier."""
    out: list[list[int]] = []
    for tree in trees if known else ():
        t_cost, t_res = tree.sums(cost, res)
        for p in known:
            v = src[p]  # the state before each step: leave the known path there
            pc = np.r_[0.0, np.cumsum(cost[p])[:-1]]
            pr = np.c_[np.zeros((res.shape[0], 1)), np.cumsum(res[:, p], axis=1)[:, :-1]]
            ok = np.flatnonzero(np.all(pr + t_res[:, v] <= lim[:, None], axis=0) & np.isfinite(t_cost[v]))
            if ok.size:
                i = int(ok[np.argmin(pc[ok] + t_cost[v[ok]])])
                out.append(_simple(p[:i].tolist() + tree.path(int(v[i])), src))
    return out


def _simple(edges: list[int], src: np.ndarray) -> list[int]:
    """``edges`` (a walk from its first state to a goal) without its loops: where a state comes
    again, the walk since its first visit is cut out (costs and resources are >= 0, so the path
    is never worse than the walk).

    >>> _simple([0, 1, 2, 3], np.array([5, 6, 5, 7]))  # states 5 6 5 7: the loop 5 -> 6 -> 5 goes
    [2, 3]
    """
    out: list[int] = []
    at: dict[int, int] = {}  # state -> its step in out
    for e in edges:
        v = int(src[e])
        i = at.get(v)
        if i is not None:
            for f in out[i:]:
                del at[int(src[f])]
            del out[i:]
        at[v] = len(out)
        out.append(e)
    return out


def _first_pair(lines: list[tuple], lim: float) -> tuple[tuple, tuple]:
    """The infeasible and the feasible line (cost, resources) of one constraint whose crossing is
    lowest: the dual's maximum is the lowest crossing of such a pair, so the hull starts there."""
    infeasible = [x for x in lines if x[1][0] > lim]
    feasible = [x for x in lines if x[1][0] <= lim]

    def crossing(pair: tuple[tuple, tuple]) -> float:
        (ic, ir), (fc, fr) = pair
        lam = max((fc - ic) / (ir[0] - fr[0]), 0.0)
        return fc + lam * (fr[0] - lim)

    return min(((i, f) for i in infeasible for f in feasible), key=crossing)


def _hull(g: ReverseGraph, cost: np.ndarray, res: np.ndarray, theta: np.ndarray, tol: np.ndarray,
          start: int, infeasible: tuple, feasible: tuple, deadline: float | None = None):
    """One constraint: the optimal Lagrange multiplier, its tree, and the best feasible path met
    (cost, edges) or None. ``infeasible`` and ``feasible``: (cost, resources) of a path over
    and one within the bound (the first pair of lines). Past ``deadline`` it stops at the last
    multiplier tried: any multiplier >= 0 gives a valid lower bound, only a weaker one."""
    th = float(theta[0])
    ic, ir = infeasible[0], float(infeasible[1][0])
    fc, fr = feasible[0], float(feasible[1][0])
    best = None
    lam, tree = 0.0, None
    for _ in range(HULL_STEPS):
        if ir - fr <= 0 or (tree is not None and deadline is not None and time.perf_counter() > deadline):
            break
        lam = max((fc - ic) / (ir - fr), 0.0)
        tree = _tree(g, cost + lam * res[0])
        p = tree.path(start)
        pc, pr = float(cost[p].sum()), float(res[0, p].sum())
        line = fc + lam * fr
        if pc + lam * pr >= line - 1e-12 * (1.0 + abs(line)):
            break  # no path below both lines: lam maximises the dual
        if pr <= th + tol[0]:
            fc, fr = pc, pr
            if best is None or pc < best[0]:
                best = (pc, p)
        else:
            ic, ir = pc, pr
    if tree is None:
        tree = _tree(g, cost + lam * res[0])
    return np.array([lam]), tree, best


def _labels(mdp: MDP, start: int, src: np.ndarray, dst: np.ndarray, cost: np.ndarray, res: np.ndarray,
            theta: np.ndarray, tol: np.ndarray, h: np.ndarray, h_res: np.ndarray, lam: np.ndarray,
            guide: _Tree, best_cost: float, best_path: list[int] | None, deadline: float | None,
            forward: ReverseGraph):
    """Label setting from the start, closing the gap left by the bounds (``forward``: the graph
    from the start, for the edge filter). Returns (edges of the
    best path, None) when proven, (edges or None, lower bound) at the deadline, INFEASIBLE, or
    None past :data:`LABEL_CAP`."""
    n = mdp.n_states
    k = res.shape[0]
    # Edges usable at all: into a state from which the goal is reachable within every bound, and
    # (one forward Dijkstra under the guide's weights) on some start-goal path whose Lagrangian
    # bound is below the incumbent; usually a thin band around the optimum.
    ok = np.isfinite(h[dst]) & np.all(h_res[:, dst] <= (theta + tol)[:, None], axis=0)
    lam_theta = float(lam @ theta)
    if np.isfinite(best_cost):
        fwd, _ = forward.dijkstra(guide.w)
        ok &= fwd[src] + guide.w + guide.dist[dst] - lam_theta < best_cost - 1e-12 * (1.0 + abs(best_cost))
    order = np.flatnonzero(ok)[np.argsort(src[ok], kind="stable")]
    seg = np.searchsorted(src[order], np.arange(n + 1)).tolist()
    t_cost, t_res = guide.sums(cost, res)
    if k == 1:
        return _labels_one(start, order, seg, dst, cost, res[0], float(theta[0] + tol[0]), h, h_res[0],
                           float(lam[0]), lam_theta, guide, t_cost, t_res[0], mdp.goal, best_cost, best_path,
                           deadline)
    e_dst = dst[order].tolist()
    e_cost = cost[order].tolist()
    e_id = order.tolist()
    lim = (theta + tol).tolist()
    e_res = [tuple(c) for c in res[:, order].T.tolist()]
    s_hres = [tuple(c) for c in h_res.T.tolist()]
    s_tres = [tuple(c) for c in t_res.T.tolist()]
    s_h = h.tolist()
    s_d = guide.dist.tolist()
    s_tcost = t_cost.tolist()
    s_goal = mdp.goal.tolist()
    # label i: (cost, resources, state, predecessor label, edge taken)
    L: list[tuple] = [(0.0, (0.0,) * k, start, -1, -1)]
    dead = [False]
    at: dict[int, list[int]] = {start: [0]}
    heap = [(max(s_h[start], s_d[start] - lam_theta), 0)]
    best_label, best_tail = -1, None  # the incumbent as (label, completes along the guide tree)
    eps = 1e-12 * (1.0 + abs(best_cost))
    clock = _Clock(deadline)
    while (top := _pop(heap, dead, best_cost - eps)) is not None:
        if clock.passed(heap, top):
            return _incumbent(best_path, best_label, best_tail, L, guide, dst), min(best_cost, top[0])
        c, r, v = L[li := top[1]][:3]
        for j in range(seg[v], seg[v + 1]):
            t = e_dst[j]
            nc = c + e_cost[j]
            nr = tuple(a + b for a, b in zip(r, e_res[j]))
            if any(a + b > m for a, b, m in zip(nr, s_hres[t], lim)):
                continue
            lb = max(nc + s_d[t], nc + s_h[t])
            if lb >= best_cost - eps:
                continue
            others = at.setdefault(t, [])
            if any(L[o][0] <= nc and all(a <= b for a, b in zip(L[o][1], nr)) for o in others if not dead[o]):
                continue
            for o in others:
                if not dead[o] and nc <= L[o][0] and all(a <= b for a, b in zip(nr, L[o][1])):
                    dead[o] = True
            new = len(L)
            L.append((nc, nr, t, li, e_id[j]))
            dead.append(False)
            others.append(new)
            if s_goal[t]:  # a bound below the incumbent does not make the path itself cheaper
                if nc < best_cost:
                    best_cost, best_label, best_tail, best_path = nc, new, False, None
                    eps = 1e-12 * (1.0 + abs(best_cost))
                continue
            # the guide tree's completion from t: feasible -> a new incumbent
            tr = s_tres[t]
            if all(a + b <= m for a, b, m in zip(nr, tr, lim)) and nc + s_tcost[t] < best_cost:
                best_cost, best_label, best_tail, best_path = nc + s_tcost[t], new, True, None
                eps = 1e-12 * (1.0 + abs(best_cost))
            heapq.heappush(heap, (lb, new))
            if new > LABEL_CAP:
                return None
    return _finish(_incumbent(best_path, best_label, best_tail, L, guide, dst))


def _labels_one(start: int, order: np.ndarray, seg: list[int], dst: np.ndarray, cost: np.ndarray,
                res: np.ndarray, lim: float, h: np.ndarray, h_res: np.ndarray, lam: float, lam_theta: float,
                guide: _Tree, t_cost: np.ndarray, t_res: np.ndarray, goal: np.ndarray, best_cost: float,
                best_path: list[int] | None, deadline: float | None):
    """:func:`_labels` for one constraint, the common case, the same search in fewer steps: what
    a label's edge adds to its bounds is one number per edge, computed for all edges at once,
    and each state's labels are a Pareto front sorted by cost (resources then strictly
    decrease), so a dominance test is one bisection instead of a scan of the state's labels."""
    d_dst = dst[order]
    e_dst = d_dst.tolist()
    e_cost = cost[order].tolist()
    e_res = res[order].tolist()
    e_id = order.tolist()
    # a label (c, r) may take edge j only if r <= e_rmax[j] (the goal stays within the bound) and
    # then its bound is max(c + lam r + e_lag[j], c + e_h[j])
    e_rmax = (lim - res[order] - h_res[d_dst]).tolist()
    e_lag = (cost[order] + lam * res[order] + guide.dist[d_dst] - lam_theta).tolist()
    e_h = (cost[order] + h[d_dst]).tolist()
    # a label reaching state t completes along the guide tree within the bound iff r <= s_tmax[t]
    s_tmax = (lim - t_res).tolist()
    s_tcost = t_cost.tolist()
    s_goal = goal.tolist()
    L: list[tuple] = [(0.0, 0.0, start, -1, -1)]  # as in _labels
    dead = [False]
    # per state: costs ascending, resources strictly descending, label ids (the live labels)
    front_c: dict[int, list[float]] = {start: [0.0]}
    front_r: dict[int, list[float]] = {start: [0.0]}
    front_id: dict[int, list[int]] = {start: [0]}
    heap = [(max(float(h[start]), float(guide.dist[start]) - lam_theta), 0)]
    best_label, best_tail = -1, None
    eps = 1e-12 * (1.0 + abs(best_cost))
    clock, bisect_right, bisect_left = _Clock(deadline), bisect.bisect_right, bisect.bisect_left
    while (top := _pop(heap, dead, best_cost - eps)) is not None:
        if clock.passed(heap, top):
            return _incumbent(best_path, best_label, best_tail, L, guide, dst), min(best_cost, top[0])
        c, r, v = L[li := top[1]][:3]
        base = c + lam * r
        for j in range(seg[v], seg[v + 1]):
            if r > e_rmax[j]:
                continue
            lb = base + e_lag[j]
            lb2 = c + e_h[j]
            if lb2 > lb:
                lb = lb2
            if lb >= best_cost - eps:
                continue
            t = e_dst[j]
            nc = c + e_cost[j]
            nr = r + e_res[j]
            fc = front_c.get(t)
            if fc is None:
                fc, fr, fi = front_c[t], front_r[t], front_id[t] = [], [], []
                i0 = 0
            else:
                fr, fi = front_r[t], front_id[t]
                i = bisect_right(fc, nc)
                if i and fr[i - 1] <= nr:  # the cheapest-resource label costing <= nc dominates
                    continue
                # the labels costing >= nc with resources >= nr are dominated: a run from i0
                i0 = bisect_left(fc, nc)
                i1 = i0
                while i1 < len(fc) and fr[i1] >= nr:
                    dead[fi[i1]] = True
                    i1 += 1
                if i1 > i0:
                    del fc[i0:i1], fr[i0:i1], fi[i0:i1]
            new = len(L)
            fc.insert(i0, nc)
            fr.insert(i0, nr)
            fi.insert(i0, new)
            L.append((nc, nr, t, li, e_id[j]))
            dead.append(False)
            if s_goal[t]:  # a bound below the incumbent does not make the path itself cheaper
                if nc < best_cost:
                    best_cost, best_label, best_tail, best_path = nc, new, False, None
                    eps = 1e-12 * (1.0 + abs(best_cost))
                continue
            if nr <= s_tmax[t] and nc + s_tcost[t] < best_cost:  # the guide tree's completion
                best_cost, best_label, best_tail, best_path = nc + s_tcost[t], new, True, None
                eps = 1e-12 * (1.0 + abs(best_cost))
            if new > LABEL_CAP:
                return None
            heapq.heappush(heap, (lb, new))
    return _finish(_incumbent(best_path, best_label, best_tail, L, guide, dst))


def _finish(path: list[int] | None):
    """The search's answer when the heap holds nothing below the incumbent: proven."""
    return INFEASIBLE if path is None else (path, None)


def _pop(heap: list, dead: list[bool], below: float) -> tuple[float, int] | None:
    """The next live label (key, id) with key < ``below``, or None (a label at or above it stays
    in the heap: its key is the proven bound)."""
    while heap:
        key, li = heapq.heappop(heap)
        if key >= below:
            heapq.heappush(heap, (key, li))
            return None
        if not dead[li]:
            return key, li
    return None


class _Clock:
    """The label search's deadline, read every 256 pops (a clock read costs more than a pop)."""

    def __init__(self, deadline: float | None) -> None:
        self.deadline = deadline
        self.pops = 0

    def passed(self, heap: list, top: tuple[float, int]) -> bool:
        """Past the deadline: ``top`` goes back to the heap (its key is the proven bound)."""
        self.pops += 1
        if self.deadline is not None and not self.pops & 255 and time.perf_counter() > self.deadline:
            heapq.heappush(heap, top)
            return True
        return False


def _incumbent(best_path: list[int] | None, label: int, tail: bool | None, L: list[tuple],
               guide: _Tree, dst: np.ndarray) -> list[int] | None:
    """The incumbent's edges: a path found before the search, or a label's edges (plus the guide
    tree's completion when the label was one)."""
    if label < 0:
        return best_path
    out = []
    li = label
    while L[li][3] >= 0:
        out.append(L[li][4])
        li = L[li][3]
    out.reverse()
    if tail:
        out += guide.path(int(dst[out[-1]]))
    return out
