"""Inverse planning: the weights closest to the current ones under which a chosen plan is optimal.

The user points at a deterministic policy pi ("I would rather you took that one"); we look for
new QA weights w >= 0 that make pi optimal among *all* policies, changing the current weights
w0 as little as possible. Costs are linear in w, c_w(r) = sum_i w_i QA_i(r) / scale_i + offset(r),
so optimality can be written as linear constraints in (w, value function) jointly:

- ``total``: any v with v(s) <= c_w(r) + P_r v for every proper row r of s is a lower bound,
  v <= J_mu for every proper policy mu (iterate the inequality along mu). So pi is optimal from
  the initial distribution alpha iff some such v has alpha.v >= J_pi,w(alpha), which is linear in
  w (J_pi,w(alpha) = sum_i w_i E_pi[QA_i] / scale_i + E_pi[offset]). Then v = J_pi on every
  state pi reaches, and a margin on the other rows of those states (v(s) + eps <= c_w(r) + P_r v)
  makes pi the *unique* optimum there, so the planner returns exactly pi, ties included. The
  margin is exact (necessary as well as sufficient) when every cycle costs something under the
  new weights, as in the navigation domain (1e-4 per action); a row on a cycle that costs
  nothing whatever the weights can make the answer "impossible" although pi could be the
  unique optimum (see :func:`_rivals`): conservative, never wrong about the plan it promises.
- ``average``: Puterman's multichain conditions (1994, section 9.3): g(s) <= P_r g and
  g(s) + h(s) <= c_w(r) + P_r h for every row give g <= g_mu for every policy mu; pi is optimal
  from alpha iff some feasible (g, h) has alpha.g >= g_pi,w(alpha). Under the average criterion
  ties are common (transient states do not change the gain), so the closest weights are found
  without a margin first; if the planner would then pick another (tied) plan, the LP is solved
  again with the margin on the bias inequalities of the other rows at the states pi reaches, and
  that answer is taken when it exists. :attr:`Correction.planner_agrees` says whether the
  planner picks pi itself.

Normalisation: multiplying every weight by the same factor does not change which plan is
optimal (up to the offsets), so one weight, the *reference* QA's (default: the first QA with a
positive weight, travel time in the navigation domain), is kept fixed; every other weight is a
price in units of the reference. The distance minimised is the L1 norm of relative changes,

    distance(w) = sum_i |w_i - w0_i| / d_i,   d_i = w0_i if w0_i > 0, else the smallest positive w0_j,

an LP after splitting w - w0 into its positive and negative parts (HiGHS). L1 tends to change
as few weights as possible, which is what can be said in one sentence.

Under ``total`` the LPs are not built whole (a value variable per state): their projection onto
the weights is generated a few inequalities at a time, one per policy the planner finds beating
pi (:mod:`~explainable_nav.core.inverse.cuts`), which gives the same optimum for a few planner runs
(10,000 locations: ~1 s instead of ~30 s). The average criterion solves the multichain LP whole.

When no weights work (the LP is infeasible), :func:`infer_weights` says why: it finds the
weights at which pi comes closest (the least *regret*, J_pi,w - J*_w, another LP) and the plan
that is optimal there, the one that still beats pi; if some plan the inference met (or, on small
models, the exact constrained search) is no worse than pi in every QA, pi is *dominated* by it and
no weighting can ever prefer pi. And in the terms of the explanation
(:mod:`~explainable_nav.core.inverse.why`): the QAs pi is better in than the current plan, the plan
(or two) beating pi at every weighting that favours them, and the nearest plan that can be chosen,
with the closest weights that choose it.

>>> from explainable_nav.core.model import QA, build_mdp
>>> from explainable_nav.core.policy import Policy
>>> m = build_mdp("total", {"s": 1.0}, [QA("time", "standard"), QA("noise", "count")],
...     goals=["g"], transitions=[("s", "fast", {"g": 1.0}, {"time": 2.0, "noise": 1.0}),
...                               ("s", "quiet", {"g": 1.0}, {"time": 5.0})])
>>> c = infer_weights(m, Policy.from_actions(m, {"s": "quiet"}))
>>> c.status, round(c.weights["noise"], 4), c.weights["time"], c.planner_agrees
('changed', 3.0, 1.0, True)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import scipy.sparse as sp

from explainable_nav.core import lp

from explainable_nav.core.inverse import cuts as inverse_cuts, why as inverse_why
from explainable_nav.core.constrained.methods import solve_constrained
from explainable_nav.core.model import MDP, Criterion, ModelError
from explainable_nav.core.policy import Policy, check_policy_covers, evaluate, reachable_under
from explainable_nav.core.results import Constraint, Plan, SolveStatus
from explainable_nav.core.solve import cached_proper_rows, optimal_plan
from explainable_nav.errors import PreferenceError

# The margin by which pi must beat every other action at the states it reaches, in cost units:
# max(MARGIN, MARGIN_REL x |J_pi|). Above HiGHS's feasibility tolerance (1e-7) and 10x the
# planner's switching tolerance (1e-9 x (1 + |J|), core.solve.IMPROVE_TOL), and below the
# smallest cost difference that matters: the study's 1e-4 per action separates plans that differ
# by one speed change, at costs |J| of a few hundred.
MARGIN = 1e-6
MARGIN_REL = 1e-8
# The exact search for a plan that dominates the chosen one (a constrained path / MILP with a bound
# per QA) on models up to this many state-action rows: the study floor's ~1,000 in milliseconds, a
# 10,000-location map's ~90,000 in ~1 s, 100,000 locations in ~30 s. Above it only the plans the
# inference met are tried, so "dominated" is said only when shown, never wrongly.
DOMINANCE_SEARCH_ROWS = 20_000
# Regret LP: a tiny price on the distance picks, among equally close-to-optimal weights, the nearest.
_REGRET_TIE = 1e-6


@dataclass(frozen=True)
class Correction:
    """The outcome of :func:`infer_weights`.

    ``status``: ``"unchanged"`` (pi is already the optimal plan under the current weights),
    ``"changed"`` (``weights`` make it optimal) or ``"impossible"`` (no weights with the reference
    kept do; ``blocker`` is the plan that still beats pi where it comes closest, at
    ``closest`` weights, or only ties with it there (``tied``) but is the planner's pick, and
    ``dominated`` says whether it is no worse than pi in every QA).
    ``distance`` is the L1 norm of relative changes (module docstring). ``plan`` is pi evaluated
    under ``weights`` (the new ones, or the current ones if impossible). ``planner_agrees``: the
    planner, run with ``weights``, returns pi itself (on the states pi reaches).
    """

    status: str
    reference: str
    previous: Mapping[str, float]
    weights: Mapping[str, float]
    distance: float
    plan: Plan
    planner_agrees: bool
    blocker: Plan | None = None
    dominated: bool = False
    closest: Mapping[str, float] | None = None
    detail: str = ""
    # impossible only: at ``closest`` the blocker ties with pi (no cheaper), and the planner takes it
    tied: bool = False
    # impossible only (core.inverse.why): the QAs pi is better in than the current plan, that
    # plan, a plan (or two) beating pi at every weighting under which pi beats the current plan,
    # and the supported plan most like pi with the closest weights that make it the planner's plan
    strengths: tuple[str, ...] = ()
    current: Plan | None = None
    rivals: tuple[Plan, ...] = ()
    nearest: Plan | None = None
    nearest_weights: Mapping[str, float] | None = None

    @property
    def ok(self) -> bool:
        return self.status != "impossible"


def _as_dict(mdp: MDP, w: np.ndarray) -> dict[str, float]:
    return {q: float(x) for q, x in zip(mdp.qa_names, w)}


def _denominators(w0: np.ndarray) -> np.ndarray:
    pos = w0[w0 > 0]
    return np.where(w0 > 0, w0, pos.min() if pos.size else 1.0)


def relative_distance(w0: Sequence[float], w: Sequence[float]) -> float:
    """The L1 norm of relative weight changes that :func:`infer_weights` minimises."""
    w0 = np.asarray(w0, dtype=float)
    return float(np.sum(np.abs(np.asarray(w, dtype=float) - w0) / _denominators(w0)))


def _reference(mdp: MDP, w0: np.ndarray, reference: str | None) -> int:
    if reference is None:
        pos = np.flatnonzero(w0 > 0)
        if not pos.size:
            raise PreferenceError("weights: every weight is 0; give at least one QA a positive weight")
        return int(pos[0])
    i = mdp.qa_index(reference)
    if w0[i] <= 0:
        raise PreferenceError(f"reference: QA '{reference}' has weight 0, so it cannot fix the scale; "
                         "choose a QA with a positive weight")
    return i


class _Model:
    """Columns [p (k), q (k), value variables]; w = w0 + p - q, p, q >= 0."""

    def __init__(self, mdp: MDP, w0: np.ndarray, ref: int, policy: Policy) -> None:
        self.mdp, self.w0, self.ref, self.policy = mdp, w0, ref, policy
        self.k = len(w0)
        self.n = mdp.n_states
        self.avg = mdp.criterion is Criterion.AVERAGE
        self.n_val = 2 * self.n if self.avg else self.n
        self.qs = mdp.qa_values / mdp.scales  # normalised QA per row
        self.c0 = mdp.cost(w0)

    @property
    def rows(self) -> np.ndarray:
        # the Bellman LP's rows; the total criterion's constraint generation needs none
        return np.arange(self.mdp.n_rows) if self.avg else cached_proper_rows(self.mdp)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        k = self.k
        lo = np.r_[np.zeros(2 * k), np.full(self.n_val, -lp.INF)]
        hi = np.r_[np.full(k, lp.INF), self.w0, np.full(self.n_val, lp.INF)]  # w = w0 + p - q >= 0
        hi[self.ref] = hi[k + self.ref] = 0.0  # the reference weight is kept
        if not self.avg:
            lo[2 * k:][self.mdp.goal] = hi[2 * k:][self.mdp.goal] = 0.0  # v = 0 on goals
        return lo, hi

    def lower_bound_rows(self, margin: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
        """v <= T_w v (total) or the multichain pair (average), as A x <= b."""
        mdp, r = self.mdp, self.rows
        m = r.size
        E = sp.csr_matrix((np.ones(m), (np.arange(m), mdp.sa_state[r])), shape=(m, self.n))
        D = (E - mdp.P[r]).tocsr()  # v(s) - P_r v
        Q = sp.csr_matrix(self.qs[r])
        if not self.avg:
            A = sp.hstack([-Q, Q, D])
            return A.tocsr(), np.full(m, -lp.INF), self.c0[r] - margin
        Z = sp.csr_matrix((m, self.n))
        Zk = sp.csr_matrix((m, self.k))
        gain = sp.hstack([Zk, Zk, D, Z])  # g(s) - P_r g <= 0
        bias = sp.hstack([-Q, Q, E, D])  # g(s) + h(s) - P_r h - dw.q_r <= c0_r
        A = sp.vstack([gain, bias]).tocsr()
        return A, np.full(2 * m, -lp.INF), np.r_[np.zeros(m), self.c0[r] - margin]

    def pi_value_row(self, ev_qa: np.ndarray) -> np.ndarray:
        """Coefficients of alpha.(value) - dw.E_pi[QA]/scale (>= J_pi,w0(alpha) for optimality)."""
        val = np.zeros(self.n_val)
        val[: self.n] = self.mdp.initial  # alpha.v, or alpha.g under average
        e = ev_qa / self.mdp.scales
        return np.r_[-e, e, val]


def infer_weights(mdp: MDP, policy: Policy, weights: Mapping[str, float] | Sequence[float] | None = None,
                  reference: str | None = None, *, why: bool = True, seed: Sequence[Policy] = (),
                  known: Sequence[tuple[Policy, Mapping[str, float] | Sequence[float] | None]] = ()) -> Correction:
    """The weights closest to ``weights`` (default: the MDP's) under which ``policy`` is optimal.

    See the module docstring for the conditions, the margin, the normalisation (``reference``
    keeps its weight) and the distance (L1 of relative changes). ``why``: when impossible, also
    the rival and the nearest supported plan (:mod:`~explainable_nav.core.inverse.why`). ``seed``:
    proper policies of the same MDP to start the constraint generation from (total criterion;
    they change how fast, not what is found). ``known``: plans the planner already returned, each
    with the weights it returned it at (None: the MDP's), e.g. the explanation's own plan: a
    planner's run at those weights is not repeated (total criterion). Raises :class:`ModelError` on a
    policy that does not fit the MDP or cannot be evaluated (improper under ``total``).
    """
    check_policy_covers(mdp, policy)
    w0 = mdp.weight_vector(weights)
    ref = _reference(mdp, w0, reference)
    try:
        ev0 = evaluate(mdp, policy, w0)
    except ValueError as exc:
        raise ModelError(f"policy: {exc}") from None
    qa_pi = np.array([ev0.qa[q] for q in mdp.qa_names])
    model = _Model(mdp, w0, ref, policy)
    cuts = None
    if model.avg:
        r = model.rows
        found = _closest(model, qa_pi, ev0.cost, np.zeros(r.size))
        if found is not None and not found[1]:
            # ties under the average criterion: try for a strict preference (on the bias
            # inequalities of the other rows at the states pi reaches); keep the tie if impossible
            reach = reachable_under(mdp, policy)
            rival = reach[mdp.sa_state[r]] & (policy.rows[mdp.sa_state[r]] != r)
            found = _closest(model, qa_pi, ev0.cost, np.where(rival, margin_for(ev0.cost), 0.0)) or found
    else:
        cuts = _cuts(mdp, w0, ref, policy, ev0.cost)
        cuts.seed(seed)
        cuts.given.extend((p, mdp.weight_vector(at)) for p, at in known)
        try:
            w = cuts.closest(_denominators(w0))
            found = None if w is None else _found(model, w, cuts.answers[-1])
        except inverse_cuts.NoConvergence:  # the Bellman LP whole (never seen; kept as the exact fallback)
            cuts = None
            r = model.rows
            found = _closest(model, qa_pi, ev0.cost, np.where(_rivals(mdp, policy, r), margin_for(ev0.cost), 0.0))
    names = mdp.qa_names
    if found is None:
        return _impossible(mdp, policy, model, w0, qa_pi, ev0, cuts, why)
    w, agrees = found
    dist = relative_distance(w0, w)
    plan = Plan(policy, evaluate(mdp, policy, w))
    status = "unchanged" if dist == 0.0 else "changed"
    return Correction(status, names[ref], _as_dict(mdp, w0), _as_dict(mdp, w), dist, plan, agrees)


def _closest(model: "_Model", qa_pi: np.ndarray, cost_pi: float, margin: np.ndarray,
             ) -> tuple[np.ndarray, bool] | None:
    """The LP of :func:`infer_weights` with ``margin`` per row: the new weights and whether the
    planner then returns pi, or None if no weights work."""
    mdp, w0 = model.mdp, model.w0
    A, lo_r, hi_r = model.lower_bound_rows(margin)
    A_all = sp.vstack([A, sp.csr_matrix(model.pi_value_row(qa_pi))]).tocsc()
    d = _denominators(w0)
    c = np.r_[1.0 / d, 1.0 / d, np.zeros(model.n_val)]
    col_lo, col_hi = model.bounds()
    res = lp.solve(c, A_all, np.r_[lo_r, cost_pi], np.r_[hi_r, lp.INF], col_lo, col_hi, simplex=True)
    if res.status == "infeasible":
        return None
    if res.status != "optimal":
        raise RuntimeError(f"inverse LP: HiGHS status {res.status} {res.message}")
    return _found(model, w0 + res.x[: model.k] - res.x[model.k: 2 * model.k])


def _found(model: "_Model", w: np.ndarray, answer: inverse_cuts.Terms | None = None) -> tuple[np.ndarray, bool]:
    """The LP's weights, cleaned, and whether the planner then returns pi (``answer``: the
    planner's plan at ``w`` if known, used when cleaning did not move w)."""
    wc = _clean(w, model.w0)
    if answer is not None and np.array_equal(wc, w) and np.array_equal(answer.at, w):
        return wc, same_plan(model.mdp, answer.policy, model.policy)
    return wc, same_plan(model.mdp, optimal_plan(model.mdp, wc).policy, model.policy)


def _cuts(mdp: MDP, w0: np.ndarray, ref: int, policy: Policy, cost_pi: float) -> inverse_cuts.Cuts:
    """The constraint-generation form of the total-cost LPs (:mod:`~explainable_nav.core.inverse.cuts`):
    the rival rows are the other rows at the states pi reaches."""
    reach = reachable_under(mdp, policy)
    rival = reach[mdp.sa_state] & (policy.rows[mdp.sa_state] != np.arange(mdp.n_rows))
    pi = inverse_cuts.terms(mdp, policy, rival)
    return inverse_cuts.Cuts(mdp, w0, ref, pi, rival.astype(float), margin_for(cost_pi))


def same_plan(mdp: MDP, a: Policy, b: Policy) -> bool:
    """:meth:`Policy.same_as` (the same row at every state either reaches) on the arrays: at
    100,000 locations the name dictionaries it compares took 0.2 s a call."""
    ra, rb = reachable_under(mdp, a) & (a.rows >= 0), reachable_under(mdp, b) & (b.rows >= 0)
    return bool(np.array_equal(ra, rb) and np.array_equal(a.rows[ra], b.rows[rb]))


def margin_for(cost: float) -> float:
    """The margin (cost units) for a chosen plan of cost ``cost``; see :data:`MARGIN`."""
    return max(MARGIN, MARGIN_REL * abs(cost))


def _rivals(mdp: MDP, policy: Policy, rows: np.ndarray) -> np.ndarray:
    """Rows that must lose to pi by the margin: the other proper rows at states pi reaches,
    except those that no proper policy can take. A row r of s is usable by a proper policy
    iff some successor reaches a goal without passing through s (over proper rows); otherwise
    every use of r comes back to s surely, and r is on a cycle that a proper policy never
    closes (a zero-cost one would make the margin infeasible for no reason).

    Why this gives uniqueness: a proper policy mu that differs from pi on the states pi reaches
    first deviates at such a state s with a usable row r, so alpha.J_mu - alpha.v >= x_mu(s) *
    margin > 0 (sum the lower-bound inequalities along mu's occupation x_mu)."""
    reach = reachable_under(mdp, policy)
    st = mdp.sa_state[rows]
    rival = reach[st] & (policy.rows[st] != rows)
    if not rival.any():
        return rival
    S = mdp.P[rows].tocoo()
    back: dict[int, set[int]] = {}  # successor -> states with a proper row into it
    for a, b in zip(st[S.row], S.col):
        back.setdefault(int(b), set()).add(int(a))
    goals = [int(g) for g in np.flatnonzero(mdp.goal)]
    escapes: dict[int, np.ndarray] = {}
    for s in np.unique(st[rival]):
        seen = np.zeros(mdp.n_states, dtype=bool)  # states that can reach a goal avoiding s
        stack = list(goals)
        seen[goals] = True
        while stack:
            for a in back.get(stack.pop(), ()):
                if a != s and not seen[a]:
                    seen[a] = True
                    stack.append(a)
        escapes[int(s)] = seen
    for i in np.flatnonzero(rival):
        rival[i] = bool(escapes[int(st[i])][mdp.P[rows[i]].indices].any())
    return rival


def _clean(w: np.ndarray, w0: np.ndarray) -> np.ndarray:
    """Snap LP round-off: unchanged weights exactly w0, none below 0."""
    w = np.maximum(w, 0.0)
    same = np.abs(w - w0) <= 1e-9 * np.maximum(1.0, np.abs(w0))
    return np.where(same, w0, w)


def _impossible(mdp: MDP, policy: Policy, model: _Model, w0: np.ndarray, qa_pi: np.ndarray,
                ev0, cuts: inverse_cuts.Cuts | None = None, why: bool = True) -> Correction:
    """Why no weights work: the least-regret weights and the plan that beats pi there."""
    names = mdp.qa_names
    plan0 = Plan(policy, ev0)
    wc = best = None
    if cuts is not None:
        try:
            w_raw = cuts.least_regret(_denominators(w0), _REGRET_TIE)[0]
            wc = _clean(w_raw, w0)
            if np.array_equal(wc, w_raw):  # the planner's plan there is the last answer
                best = cuts.answers[-1].policy
        except inverse_cuts.NoConvergence:
            wc = None
    if wc is None:
        wc = _least_regret_lp(model, w0, qa_pi)
    blocker = _dominating(mdp, policy, qa_pi, w0, cuts.answers if cuts is not None else ())
    dominated = blocker is not None
    tied = False
    if blocker is None:
        best = best if best is not None else optimal_plan(mdp, wc).policy
        if not same_plan(mdp, best, policy):
            blocker = Plan(best, evaluate(mdp, best, w0))
            # the planner's plan there may only tie with pi (pi optimal but never uniquely, e.g. a
            # route with another's QA totals, or a speed mix on a hull edge): then it is not cheaper
            own = evaluate(mdp, policy, wc).cost
            tied = own <= evaluate(mdp, best, wc).cost + 1e-9 * (1.0 + abs(own))
    detail = ("every weighting prefers another plan: it is no worse in any QA" if dominated else
              "at best it ties with another plan, which the planner picks instead" if tied else
              "at every weighting some other plan is cheaper" if blocker is not None else
              "at best it ties with another plan, which the planner would pick instead")
    told = _why(mdp, policy, model, w0, cuts, blocker, dominated, wc) if why else {}
    return Correction("impossible", names[model.ref], _as_dict(mdp, w0), _as_dict(mdp, w0), 0.0, plan0,
                      False, blocker=blocker, dominated=dominated, closest=_as_dict(mdp, wc),
                      detail=detail, tied=tied, **told)


def _why(mdp: MDP, policy: Policy, model: _Model, w0: np.ndarray, cuts: inverse_cuts.Cuts | None,
         blocker: Plan | None, dominated: bool, closest: np.ndarray | None = None) -> dict:
    """The :class:`Correction` fields of :func:`~explainable_nav.core.inverse.why.explain_impossible`,
    from the planner's answers of the inference (the blocker too)."""
    pi = cuts.pi if cuts is not None else inverse_cuts.terms(mdp, policy)
    answers = list(cuts.answers) if cuts is not None else []
    others = list(cuts.rows) if cuts is not None else []
    at_w0 = [a for a in answers if a.at is not None and np.array_equal(a.at, w0)]
    given = [p for p, at in (cuts.given if cuts is not None else ()) if np.array_equal(at, w0)]
    current = at_w0[0] if at_w0 else dataclasses.replace(
        inverse_cuts.terms(mdp, given[0] if given else optimal_plan(mdp, w0).policy), at=w0)
    if blocker is not None:
        others.append(inverse_cuts.terms(mdp, blocker.policy))
    found = inverse_why.explain_impossible(mdp, model.ref, w0, pi, current, answers, others)

    def plan(t: inverse_cuts.Terms | None) -> Plan | None:
        return None if t is None else Plan(t.policy, evaluate(mdp, t.policy, w0))

    rivals = (blocker,) if dominated else tuple(plan(t) for t in found.rivals)
    nearest = plan(found.nearest)
    nearest_w = None
    if blocker is None and closest is not None:
        # the planner returns pi itself where it comes closest, tied with another plan: the
        # nearest plan that can be chosen is pi, at those weights (not by a margin)
        nearest, nearest_w = Plan(policy, evaluate(mdp, policy, w0)), _as_dict(mdp, closest)
    elif nearest is not None:
        c = infer_weights(mdp, nearest.policy, w0, mdp.qa_names[model.ref], why=False,
                          seed=[a.policy for a in answers if a.at is not None],
                          known=[(p, at) for p, at in cuts.given] if cuts is not None else ())
        if c.ok:
            nearest_w = dict(c.weights)
        elif found.nearest.at is not None:  # tied where the planner returned it: those weights
            nearest_w = _as_dict(mdp, found.nearest.at)
    return {"strengths": found.strengths, "current": plan(current), "rivals": rivals, "nearest": nearest,
            "nearest_weights": nearest_w}


def _least_regret_lp(model: _Model, w0: np.ndarray, qa_pi: np.ndarray) -> np.ndarray:
    """The least-regret weights by the whole Bellman LP (the average criterion)."""
    A, lo_r, hi_r = model.lower_bound_rows(np.zeros(model.rows.size))
    # regret = J_pi,w(alpha) - alpha.v = -(opt_row . x) + J_pi,w0(alpha); minimise -(opt_row . x)
    d = _denominators(w0)
    c = -model.pi_value_row(qa_pi) + _REGRET_TIE * np.r_[1.0 / d, 1.0 / d, np.zeros(model.n_val)]
    col_lo, col_hi = model.bounds()
    res = lp.solve(c, A.tocsc(), lo_r, hi_r, col_lo, col_hi, simplex=True)
    if res.status != "optimal":
        raise RuntimeError(f"inverse regret LP: HiGHS status {res.status} {res.message}")
    return _clean(w0 + res.x[: model.k] - res.x[model.k: 2 * model.k], w0)


def _dominating(mdp: MDP, policy: Policy, qa_pi: np.ndarray, w0: np.ndarray,
                found: Sequence[inverse_cuts.Terms] = ()) -> Plan | None:
    """A plan no worse than pi in every QA and better in one, if any: among the planner's answers
    ``found`` (the one cheapest under w0), else, on models of at most :data:`DOMINANCE_SEARCH_ROWS`
    rows, by the exact constrained search (the cheapest such under w0)."""
    tol = 1e-9 * np.maximum(1.0, np.abs(qa_pi))
    better = [t for t in found if np.all(t.e * mdp.scales <= qa_pi + tol) and np.any(t.e * mdp.scales < qa_pi - tol)]
    if better:
        t = min(better, key=lambda t: t.value(w0))
        return Plan(t.policy, evaluate(mdp, t.policy, w0))
    if mdp.n_rows > DOMINANCE_SEARCH_ROWS:
        return None
    bounds = [Constraint(q, float(v) * (1 + 1e-9) + 1e-12) for q, v in zip(mdp.qa_names, qa_pi)]
    res = solve_constrained(mdp, bounds, w0 + (w0 == 0))  # positive weights: no tie-break MILP
    if res.status is not SolveStatus.OPTIMAL or same_plan(mdp, res.plan.policy, policy):
        return None
    qa_b = np.array([res.plan.qa[q] for q in mdp.qa_names])
    better_b = qa_b < qa_pi - tol
    return Plan(res.plan.policy, evaluate(mdp, res.plan.policy, w0)) if better_b.any() else None


def plans_that_change(mdp_plans: Sequence[tuple[MDP, Policy]], weights: Mapping[str, float],
                      per_unit: bool = False) -> list[int]:
    """Indices of earlier plans (each with its MDP) that the planner would now choose differently
    under ``weights`` (named by QA; QAs not named keep each MDP's own weight). ``per_unit``: the
    values are weight / scale (prices per unit of a QA), converted with each MDP's own scales, for
    plans whose models normalise differently (another map: another longest corridor)."""
    changed = []
    for i, (m, pol) in enumerate(mdp_plans):
        w = {q: v * (m.qa(q).scale if per_unit else 1.0) for q, v in weights.items() if q in m.qa_names}
        if not optimal_plan(m, w).policy.same_as(m, pol):
            changed.append(i)
    return changed
