"""Why no weights make a chosen plan optimal, in terms a person can check.

When :func:`explainable_nav.core.inverse.infer.infer_weights` answers "impossible", the chosen plan pi
sits in a dent of the trade-off curve (or behind a plan that dominates it). Two facts say why:

- ``strengths``: the QAs in which pi is better than the robot's current plan S, what the user
  presumably chose it for. The weightings that *favour* them are those under which pi beats S:
  W+ = {w >= 0, reference kept : J_pi,w <= J_S,w}.
- ``rivals``: a plan B that beats pi at every weighting of W+ (max over W+ of J_B,w - J_pi,w <= 0,
  one LP over the weights alone), the one most like pi in its QA values among the plans the
  inference met (the planner's answers and the policies whose inequalities made the LP
  infeasible: together they beat pi everywhere). So whoever prefers pi over S for its strengths
  prefers B even more: that is the sentence to say. When no single plan does, the pair that
  does (at every w of W+ one of the two is no more expensive than pi: max over W+ of the
  smaller of the two differences <= 0, one LP per pair), else none. If W+ is empty, S is the rival.

And one offer: ``nearest``, the plan most like pi (least L1 distance of QA values / scale) among
those the planner returned, each optimal at the weights it was returned for, so a plan that
some weights make the robot's plan (a supported one); the caller infers the closest such weights.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.sparse as sp

from explainable_nav.core import lp
from explainable_nav.core.inverse.cuts import Terms
from explainable_nav.core.model import MDP


@dataclass(frozen=True)
class Why:
    """See the module docstring; plans as :class:`Terms` (the caller evaluates them)."""

    strengths: tuple[str, ...]
    current: Terms
    rivals: tuple[Terms, ...]
    nearest: Terms | None


def explain_impossible(mdp: MDP, ref: int, w0: np.ndarray, pi: Terms, current: Terms,
                       answers: Sequence[Terms], others: Sequence[Terms] = ()) -> Why:
    """The :class:`Why` of an impossible pi, from the planner's ``answers`` (each optimal at
    its weights) and ``others`` (further proper policies, e.g. the inference's deviations)."""
    candidates = [*answers, *others]
    tol = 1e-9 * (1.0 + abs(pi.value(w0)))
    better = pi.e < current.e - 1e-12 * np.maximum(1.0, np.abs(current.e))
    strengths = tuple(q for q, b in zip(mdp.qa_names, better) if b)
    others = _distinct([c for c in candidates if not _same(c, pi)])
    if not _favoured_somewhere(pi, current, ref, w0):
        rivals: tuple[Terms, ...] = (current,)  # no weighting prefers pi over the current plan
    else:
        rivals = _cover(pi, current, sorted(others, key=lambda t: float(np.abs(t.e - pi.e).sum())), ref, w0, tol)
    supported = [c for c in _distinct(answers) if not _same(c, current) and not _same(c, pi)]
    return Why(strengths, current, rivals, _most_like(pi, supported))


def _same(a: Terms, b: Terms) -> bool:
    return bool(np.array_equal(a.e, b.e) and a.off == b.off)


def _distinct(ts: Sequence[Terms]) -> list[Terms]:
    out: list[Terms] = []
    for t in ts:
        if not any(_same(t, o) for o in out):
            out.append(t)
    return out


def _most_like(pi: Terms, ts: Sequence[Terms]) -> Terms | None:
    return min(ts, key=lambda t: float(np.abs(t.e - pi.e).sum()), default=None)


def _weights_lp(c: np.ndarray, rows: list[tuple[np.ndarray, float]], ref: int, w0: np.ndarray):
    """min c.w s.t. g.w <= h for each (g, h), w >= 0 with w[ref] = w0[ref]."""
    k = w0.size
    lo, hi = np.zeros(k), np.full(k, lp.INF)
    lo[ref] = hi[ref] = w0[ref]
    A = sp.csr_matrix(np.array([g for g, _ in rows])).tocsc()
    return lp.solve(c, A, np.full(len(rows), -lp.INF), np.array([h for _, h in rows]), lo, hi, simplex=True)


def _w_plus(pi: Terms, current: Terms) -> tuple[np.ndarray, float]:
    """J_pi,w <= J_S,w as g.w <= h."""
    return pi.e - current.e, current.off - pi.off


def _cover(pi: Terms, current: Terms, ts: Sequence[Terms], ref: int, w0: np.ndarray,
           tol: float) -> tuple[Terms, ...]:
    """The first plan (in ``ts``' order) no more expensive than pi anywhere on W+, else the first
    pair of which one always is; () if none."""
    for b in ts:
        if _worst(pi, current, (b,), ref, w0) <= tol:
            return (b,)
    for i, b in enumerate(ts):
        for c in ts[i + 1:]:
            if _worst(pi, current, (b, c), ref, w0) <= tol:
                return (b, c)
    return ()


def _worst(pi: Terms, current: Terms, bs: Sequence[Terms], ref: int, w0: np.ndarray) -> float:
    """max over W+ of min over B in ``bs`` of J_B,w - J_pi,w (inf if unbounded, -inf if W+ is
    empty): columns [w (k), t], max t s.t. t <= J_B,w - J_pi,w for each B."""
    k = w0.size
    g, h = _w_plus(pi, current)
    rows = [(np.r_[g, 0.0], h)]
    for b in bs:  # t - (e_B - e_pi).w <= off_B - off_pi
        rows.append((np.r_[-(b.e - pi.e), 1.0], b.off - pi.off))
    c = np.r_[np.zeros(k), -1.0]
    lo, hi = np.r_[np.zeros(k), -lp.INF], np.r_[np.full(k, lp.INF), lp.INF]
    lo[ref] = hi[ref] = w0[ref]
    A = sp.csr_matrix(np.array([r for r, _ in rows])).tocsc()
    res = lp.solve(c, A, np.full(len(rows), -lp.INF), np.array([v for _, v in rows]), lo, hi, simplex=True)
    if res.status == "infeasible":
        return -np.inf
    if res.status != "optimal":
        return np.inf
    return -float(res.objective)


def _favoured_somewhere(pi: Terms, current: Terms, ref: int, w0: np.ndarray) -> bool:
    return _weights_lp(np.zeros(w0.size), [_w_plus(pi, current)], ref, w0).status == "optimal"
