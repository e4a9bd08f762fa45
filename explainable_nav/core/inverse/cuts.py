"""The inverse LPs of :mod:`explainable_nav.core.inverse.infer` under ``total`` by constraint generation.

The Bellman form of those LPs has a value variable per state and a row per state-action: at
10,000 locations HiGHS needed ~30 s for it. Its projection onto the weights is simple, though.
At weights w, let J* be the optimal values under c_w (the planner's). The Bellman LP has a
solution v at w iff J* itself is one: any solution has v <= J* and v = J_pi on the states pi
reaches, so (i) pi is optimal, alpha.J* = J_pi,w(alpha), and (ii) every rival row r of a state s
that pi reaches (another usable row, :func:`explainable_nav.core.inverse.infer._rivals`) has the
margin, c_w(r) + P_r J* >= J*(s) + margin. Both fail only because of a policy mu: the planner's,
or pi with r at s, and then

    J_mu,w(alpha) - margin x E_mu[uses of rival rows] >= J_pi,w(alpha),

which every w of the Bellman LP satisfies, is violated at w: a linear inequality in w (J_mu,w =
E_mu[QA] / scale . w + E_mu[offset]). So: start with no inequality, solve the LP over the
weights alone (2 k columns), run the planner at its w (one shortest-path search on a deterministic
map, one policy iteration otherwise) and check (i) and (ii); add the inequalities of the policies
that fail them, and repeat. Each round either ends (w is certified) or cuts w off for good, and
there are finitely many policies, so the answer is the Bellman LP's own optimum, not an
approximation: the same weights, distance and "impossible", for a few planner runs.

The least-regret LP of the impossible case (min over w of J_pi,w - J*_w, no margin) is generated
the same way, with one more column for the regret: a cut per policy the planner returns.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

from explainable_nav.core import lp
from explainable_nav.core.cache import memo
from explainable_nav.core.graph import hop_distances
from explainable_nav.core.model import MDP
from explainable_nav.core.policy import Policy, PolicyError, occupation, path_of
from explainable_nav.core.solve import cached_proper_rows, optimal_policy, policy_values

# Rounds before giving up (the caller then solves the Bellman LP whole); each adds a policy that
# beats the last weights, and a 3-QA floor needed at most a dozen on the 100k-location maps.
MAX_ROUNDS = 200


@dataclass(frozen=True)
class Terms:
    """A policy's value as a linear function of the weights: e . w + off + margin x dev."""

    policy: Policy
    e: np.ndarray  # E[QA] / scale per QA
    off: float  # E[offset]
    dev: float  # expected uses of pi's rival rows
    at: np.ndarray | None = None  # for the planner's answers: the weights it was optimal at

    def value(self, w: np.ndarray, margin: float = 0.0) -> float:
        """J_w(alpha) - margin x dev: the value with every use of a rival row ``margin`` cheaper."""
        return float(self.e @ w + self.off - margin * self.dev)


def terms(mdp: MDP, policy: Policy, rival_rows: np.ndarray | None = None) -> Terms:
    """The :class:`Terms` of ``policy``; ``rival_rows``: a mask over the MDP's rows."""
    path = path_of(mdp, policy)
    if path is not None:  # sure moves from the only start: each row once, with the start's mass
        rows, xs = path, np.full(path.size, float(mdp.initial[mdp.sa_state[path[0]]]))
    else:
        x = occupation(mdp, policy)
        active = np.flatnonzero((x > 0) & (policy.rows >= 0))
        rows, xs = policy.rows[active], x[active]
    e = (xs @ mdp.qa_values[rows]) / mdp.scales if rows.size else np.zeros(len(mdp.qas))
    dev = float(xs @ rival_rows[rows]) if rival_rows is not None and rows.size else 0.0
    return Terms(policy, e, float(xs @ mdp.offset[rows]) if rows.size else 0.0, dev)


@dataclass
class Cuts:
    """The weights' LP: columns [p (k), q (k)] (+ the regret t), w = w0 + p - q; one row per policy."""

    mdp: MDP
    w0: np.ndarray
    ref: int
    pi: Terms
    rival_rows: np.ndarray
    margin: float
    rows: list[Terms] = field(default_factory=list)
    answers: list[Terms] = field(default_factory=list)  # the planner's plans, each with its weights
    rounds: int = 0
    # the planner's plans already known, each with the weights it was returned at (e.g. the
    # explanation's own plan at the current weights): a best response there is not solved again
    given: list[tuple[Policy, np.ndarray]] = field(default_factory=list)
    _rivals: np.ndarray | None = None

    def _bounds(self, regret: bool) -> tuple[np.ndarray, np.ndarray]:
        k = self.w0.size
        lo = np.zeros(2 * k + regret)
        hi = np.r_[np.full(k, lp.INF), self.w0, np.full(int(regret), lp.INF)]
        hi[self.ref] = hi[k + self.ref] = 0.0  # the reference weight is kept
        return lo, hi

    def _solve(self, c: np.ndarray, regret: bool) -> np.ndarray | None:
        """Minimise c.x over the current rows; None if infeasible."""
        k, margin = self.w0.size, 0.0 if regret else self.margin
        A, hi = [], []
        for t in self.rows:
            # (e_pi - e_mu) . (w0 + p - q) + off_pi - (off_mu - margin dev_mu) <= t (regret) or 0
            g = self.pi.e - t.e
            A.append(np.r_[g, -g, [-1.0] * regret])
            hi.append(t.off - margin * t.dev - self.pi.off - g @ self.w0)
        col_lo, col_hi = self._bounds(regret)
        if not A:
            A, hi = [np.zeros(2 * k + regret)], [0.0]
        res = lp.solve(c, sp.csr_matrix(np.array(A)).tocsc(), np.full(len(hi), -lp.INF), np.array(hi),
                       col_lo, col_hi, simplex=True)
        if res.status == "infeasible":
            return None
        if res.status != "optimal":
            raise RuntimeError(f"inverse cut LP: HiGHS status {res.status} {res.message}")
        return res.x

    def _known(self, mu: Terms) -> bool:
        # the same cut again: same values, whatever the policy does where it never goes
        return any(np.array_equal(mu.e, t.e) and mu.off == t.off and mu.dev == t.dev for t in self.rows)

    def seed(self, policies: Sequence[Policy]) -> None:
        """Start from these policies' inequalities (valid for any proper policy; plans already
        found for another choice on the same model save the rounds that would find them again)."""
        for p in policies:
            t = terms(self.mdp, p, self.rival_rows)
            if not self._known(t):
                self.rows.append(t)

    def best_response(self, w: np.ndarray) -> Terms:
        """The planner's policy under c_w (its values per state, J*, by :meth:`values` when needed)."""
        mu = next((p for p, at in self.given if np.array_equal(at, w)), None)
        if mu is None:
            mu = optimal_policy(self.mdp, self.mdp.cost(w))
            self.given.append((mu, w.copy()))
        t = dataclasses.replace(terms(self.mdp, mu, self.rival_rows), at=w)
        self.answers.append(t)
        return t

    def values(self, t: Terms) -> np.ndarray:
        return policy_values(self.mdp, t.policy.rows, self.mdp.cost(t.at))

    def closest(self, d: np.ndarray) -> np.ndarray | None:
        """The closest weights (L1 of changes / d) at which pi is optimal with the margin at its
        rival rows; None if no weights are."""
        k = self.w0.size
        c = np.r_[1.0 / d, 1.0 / d]
        for self.rounds in range(1, MAX_ROUNDS + 1):
            x = self._solve(c, regret=False)
            if x is None:
                return None
            w = self.w0 + x[:k] - x[k:]
            mu = self.best_response(w)
            j_pi = self.pi.value(w)
            tol = _tol(j_pi)
            if mu.value(w) < j_pi - tol:  # (i) fails: the planner's plan is cheaper
                if self._known(mu):
                    raise NoConvergence()
                self.rows.append(mu)
                continue
            short = self._short_rows(w, self.values(mu), tol)  # (ii): rival rows without the margin
            if not short.size:
                return w
            new = [t for t in (self._deviation(mu, int(r)) for r in short) if not self._known(t)]
            if not new:
                raise NoConvergence()
            self.rows.extend(new)
        raise NoConvergence()

    def _short_rows(self, w: np.ndarray, J: np.ndarray, tol: float) -> np.ndarray:
        """Usable rival rows whose Q-value under J misses J(s) + margin (the worst few first)."""
        rr = self._rival_list
        q = self.mdp.cost(w)[rr] + self.mdp.P[rr] @ J
        slack = q - J[self.mdp.sa_state[rr]]
        bad = np.flatnonzero(slack < self.margin - tol)
        bad = bad[np.argsort(slack[bad], kind="stable")]
        out: list[int] = []
        for i in bad:  # the worst few usable ones (a test each, so no more than needed)
            if self._usable(int(rr[i])):
                out.append(int(rr[i]))
                if len(out) == _CUTS_PER_ROUND:
                    break
        return np.array(out, dtype=np.int64)

    @property
    def _rival_list(self) -> np.ndarray:
        if self._rivals is None:
            proper = np.zeros(self.mdp.n_rows, dtype=bool)
            proper[cached_proper_rows(self.mdp)] = True
            self._rivals = np.flatnonzero((self.rival_rows > 0) & proper)
        return self._rivals

    def _usable(self, r: int) -> bool:
        """Some successor of row r reaches a goal without passing r's state (over proper rows):
        else every use of r comes back to its state, and no proper policy uses it."""
        return _usable(self.mdp, r)

    def _deviation(self, mu: Terms, r: int) -> Terms:
        """Pi with row r at r's state, the planner's policy where pi does not go."""
        rows = mu.policy.rows.copy()
        own = self.pi.policy.rows >= 0
        rows[own] = self.pi.policy.rows[own]
        rows[self.mdp.sa_state[r]] = r
        try:
            return terms(self.mdp, Policy(rows), self.rival_rows)
        except PolicyError:  # r leads back into pi's loop-free part only through its state: no cut
            raise NoConvergence() from None

    def least_regret(self, d: np.ndarray, tie: float) -> tuple[np.ndarray, float]:
        """The weights where pi's regret J_pi,w - J*_w is least (distance x ``tie`` breaks ties)."""
        k = self.w0.size
        c = np.r_[tie / d, tie / d, 1.0]
        for _ in range(MAX_ROUNDS):
            x = self._solve(c, regret=True)
            w, t = self.w0 + x[:k] - x[k: 2 * k], float(x[-1])
            mu = self.best_response(w)
            regret = self.pi.value(w) - mu.value(w)
            if regret <= t + _tol(self.pi.value(w)) or self._known(mu):
                return w, regret
            self.rows.append(mu)
        raise NoConvergence()


# Rows without the margin whose deviations are added in one round (the worst first).
_CUTS_PER_ROUND = 8


def _usable(mdp: MDP, r: int) -> bool:
    """:meth:`Cuts._usable`. A successor t no more hops from a goal than r's state s is usable by
    a shortest way from t (one through s would be longer); only for the others one breadth-first
    search from the goals over the reversed proper rows, s removed. At 100,000 locations a round
    tests tens of rows: a search each took 0.2 s, the hop test takes microseconds."""
    s = int(mdp.sa_state[r])
    succ = mdp.P.indices[mdp.P.indptr[r]:mdp.P.indptr[r + 1]]
    src, dst, hops = memo(mdp, "inverse_reversed_proper", lambda: _reversed_proper(mdp))
    h = hops[succ]
    if np.any((succ != s) & np.isfinite(h) & (h <= hops[s])):
        return True
    n = mdp.n_states
    keep = (src != s) & (dst != s)
    G = sp.csr_matrix((np.ones(int(keep.sum())), (dst[keep], src[keep])), shape=(n + 1, n + 1))
    seen = np.zeros(n + 1, dtype=bool)
    seen[breadth_first_order(G, n, directed=True, return_predecessors=False)] = True
    return bool(seen[succ].any())


def _reversed_proper(mdp: MDP) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(src, dst, hops): the proper rows' edges src -> dst, with a super-goal n -> every goal as
    extra edges (src n), and each state's hops to a goal over them (inf: none)."""
    rows = cached_proper_rows(mdp)
    S = mdp.P[rows].tocoo()
    n = mdp.n_states
    goals = np.flatnonzero(mdp.goal)
    # a goal's own edge from the super-goal: listed as n -> goal, i.e. reversed goal -> n
    src = np.r_[mdp.sa_state[rows][S.row], goals]
    dst = np.r_[S.col, np.full(goals.size, n)]
    G = sp.csr_matrix((np.ones(src.size), (dst, src)), shape=(n + 1, n + 1))
    return src, dst, hop_distances(G, n)


class NoConvergence(RuntimeError):
    """More rounds than :data:`MAX_ROUNDS`; the caller falls back to the whole Bellman LP."""


def _tol(value: float) -> float:
    # the planner's own switching tolerance (core.solve.IMPROVE_TOL) on a value of this size
    return 1e-9 * (1.0 + abs(value))
