"""Property tests: on random small MDPs (stochastic, cycles, self-loops, traps, zero-cost
rows, three QAs incl. a nonstandard one, both criteria, multichain average-cost models)
brute force over every deterministic stationary policy confirms the solvers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, find, given, settings
from hypothesis import strategies as st

from brute_force import Candidate, policies, weighted_cost
from explainable_nav.core.alternatives import demoted_weights, find_alternatives
from explainable_nav.core.constrained.methods import METHODS, solve_constrained
from explainable_nav.core.model import MDP, QA, ModelError, build_mdp
from explainable_nav.core.constrained.penalties import max_violation, penalty_value
from explainable_nav.core.results import (AlternativeSettings, Constraint, SkipReason, SoftPenalty,
                                          SolveStatus)
from explainable_nav.core.solve import best_value, optimal_plan

SETTINGS = settings(max_examples=70, deadline=None, suppress_health_check=[HealthCheck.too_slow])
LEVELS = {"none": 0.0, "some": 1.0, "very": 3.0}
QA_NAMES = ("time", "risk", "intr")


def close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-6 * (1.0 + abs(b))


@st.composite
def probabilities(draw, k: int) -> list[float]:
    """k positive probabilities in quarters (exact in binary, never vanishingly small)."""
    if k == 1:
        return [1.0]
    cuts = sorted(draw(st.lists(st.integers(1, 3), min_size=k - 1, max_size=k - 1, unique=True)))
    parts = np.diff([0, *cuts, 4])
    return [float(p) / 4 for p in parts]


@st.composite
def qa_entry(draw) -> dict:
    if draw(st.integers(0, 3)) == 0:
        return {}  # a zero-cost row
    entry = {"time": float(draw(st.sampled_from([0, 1, 2, 3]))),
             "risk": float(draw(st.sampled_from([0.0, 0.0, 0.5, 1.0])))}
    level = draw(st.sampled_from([None, "none", "some", "very"]))
    if level:
        entry["intr"] = {level: float(draw(st.sampled_from([0.5, 1.0])))}
    return entry


@st.composite
def mdps(draw, criterion: str | None = None, deterministic: bool = False) -> MDP:
    """Random MDPs; ``deterministic``: one start and every move certain (the navigation
    domain's shape; under ``total`` (its default) solved by the exact path search)."""
    criterion = criterion or ("total" if deterministic else draw(st.sampled_from(["total", "average"])))
    total = criterion == "total"
    n = draw(st.integers(2, 5))
    names = [f"s{i}" for i in range(n)]
    # average: the last `absorbing` states only loop, so 2 of them make every policy multichain
    absorbing = draw(st.integers(0, 2)) if not total else 0
    trap = total and draw(st.booleans())  # a non-goal sink: improper policies exist
    targets = names + (["g"] if total else []) + (["trap"] if trap else [])
    tr = []
    for i, s in enumerate(names):
        if i >= n - absorbing:
            tr.append((s, "loop", {s: 1.0}, draw(qa_entry())))
            continue
        k_actions = draw(st.integers(1, 3))
        for a in range(k_actions):
            if total and a == 0:  # a chain s0 -> s1 -> ... -> g keeps some policy proper
                nxt = {names[i + 1] if i + 1 < n else "g": 1.0}
            else:
                k = 1 if deterministic else draw(st.integers(1, min(3, len(targets))))
                succ = draw(st.lists(st.sampled_from(targets), min_size=k, max_size=k, unique=True))
                nxt = dict(zip(succ, draw(probabilities(len(succ)))))
            tr.append((s, f"a{a}", nxt, draw(qa_entry())))
    if trap:
        tr.append(("trap", "stay", {"trap": 1.0}, {}))
    w = [draw(st.sampled_from([0.5, 1.0, 2.0, 5.0])) for _ in range(3)]
    if draw(st.integers(0, 5)) == 0:
        w[draw(st.integers(0, 2))] = 0.0  # a zero weight: ties only broken by other QAs
    qas = [QA("time", "standard", weight=w[0], unit="second"), QA("risk", "count", weight=w[1]),
           QA("intr", "nonstandard", weight=w[2], levels=LEVELS, scale=3.0)]
    offset = draw(st.sampled_from([0.0, 0.0, 1e-3]))
    initial = {"s0": 1.0} if deterministic or draw(st.booleans()) else {"s0": 0.5, names[-1]: 0.5}
    try:
        return build_mdp(criterion, initial, qas, tr, goals=["g"] if total else [], offset=offset)
    except ModelError:  # e.g. no action anywhere reaches the goal from some start
        assume(False)


def enumerate_all(m: MDP) -> list[Candidate]:
    cands = list(policies(m))
    assert cands, "the generator guarantees a valid policy"
    return cands


def is_multichain(m: MDP) -> bool:
    """Some deterministic policy has two or more recurrent classes."""
    from scipy.sparse.csgraph import connected_components
    for c in policies(m):
        P = m.P[c.policy.rows]
        n_comp, label = connected_components(P, directed=True, connection="strong")
        coo = P.tocoo()
        leaving = np.unique(label[coo.row][label[coo.row] != label[coo.col]])
        if n_comp - leaving.size >= 2:
            return True
    return False


# --- properties --------------------------------------------------------------------

@SETTINGS
@given(mdps())
def test_optimal_cost_and_best_values_match_brute_force(m):
    cands = enumerate_all(m)
    plan = optimal_plan(m)
    assert close(plan.cost, min(c.evaluation.cost for c in cands))
    for q in QA_NAMES:
        assert close(best_value(m, q), min(c.qa[q] for c in cands))


@SETTINGS
@given(mdps(), st.sampled_from(QA_NAMES), st.integers(0, 10**6), st.sampled_from([0.0, 0.0, -0.01, 0.05]),
       st.sampled_from(METHODS))
def test_hard_constraint_matches_brute_force(m, qa, pick, shift, method):
    cands = enumerate_all(m)
    values = sorted({c.qa[qa] for c in cands})
    theta = values[pick % len(values)] + shift
    weights = demoted_weights(m, qa)
    res = solve_constrained(m, [Constraint(qa, theta)], weights, method=method)
    feasible = [c for c in cands if c.qa[qa] <= theta + 1e-9]
    if not feasible:
        assert res.status is SolveStatus.INFEASIBLE and res.plan is None
        return
    assert res.status is SolveStatus.OPTIMAL
    assert res.proven or method != "branch"  # no big-M: the search always proves
    assert res.plan.qa[qa] <= theta + 1e-7
    assert close(weighted_cost(m, res.plan.evaluation, weights),
                 min(weighted_cost(m, c.evaluation, weights) for c in feasible))


@SETTINGS
@given(mdps(), st.sampled_from(QA_NAMES), st.sampled_from(["linear", "quadratic"]),
       st.sampled_from([0.3, 2.0, 20.0]), st.integers(1, 6), st.sampled_from([None, 1.0, 4.0]),
       st.sampled_from([0.1, 0.5, 1.0]), st.sampled_from(METHODS))
def test_soft_constraint_trades_violation_as_the_penalty_says(m, qa, kind, scale, pieces, vmax, frac, method):
    cands = enumerate_all(m)
    theta = frac * min(c.qa[qa] for c in cands)  # at or below the best: some violation
    k = Constraint(qa, theta, SoftPenalty(scale, kind, pieces=pieces, max_violation=vmax))
    vm = max_violation(m, k)
    res = solve_constrained(m, [k], method=method)
    assert res.status is SolveStatus.OPTIMAL

    def total(c) -> float:
        return c.evaluation.cost + penalty_value(k.soft, c.qa[qa] - theta, vm)

    assert close(total(res.plan), min(total(c) for c in cands))
    viol = res.plan.qa[qa] - theta
    assert res.violation == ({qa: pytest.approx(viol)} if viol > 0 else {})


@SETTINGS
@given(mdps())
def test_alternatives_are_cheapest_feasible_non_dominated_and_follow_skip_rules(m):
    cands = enumerate_all(m)
    s = AlternativeSettings()
    contrast = find_alternatives(m, s)
    sol = contrast.solution
    tol = s.tolerance
    explored = [a.improves for a in contrast.alternatives] + [k.qa for k in contrast.skipped]
    assert sorted(explored) == sorted(QA_NAMES)  # every QA said, none dropped
    alts = {a.improves: a for a in contrast.alternatives}
    earlier: list[str] = []
    for q in QA_NAMES:  # the MDP's order
        best = min(c.qa[q] for c in cands)
        theta = s.improvement_for(q).threshold(sol.qa[q])
        skip = next((k for k in contrast.skipped if k.qa == q), None)
        improved_before = [e for e in earlier if alts[e].gains.get(q, 0.0) > tol]
        if improved_before:
            assert skip is not None and skip.reason is SkipReason.IMPROVED_BY_EARLIER
            assert skip.detail == improved_before[0]
            continue
        if sol.qa[q] <= best + tol:
            assert skip is not None and skip.reason is SkipReason.ALREADY_BEST
            continue
        w = demoted_weights(m, q)
        feasible = [c for c in cands if c.qa[q] <= theta + 1e-9]
        if not feasible or all(sol.qa[q] - c.qa[q] <= tol for c in feasible):
            assert skip is not None and skip.reason is SkipReason.INFEASIBLE
            continue
        a = alts[q]
        earlier.append(q)
        # Not proven only when the engine had to clip a big-M (generic bounds on small
        # probabilities); the answer must still be the cheapest, which brute force checks below.
        assert a.proven_optimal or not solve_constrained(m, [Constraint(q, theta)], weights=w).proven
        assert a.plan.qa[q] <= theta + 1e-7
        assert close(weighted_cost(m, a.plan.evaluation, w),
                     min(weighted_cost(m, c.evaluation, w) for c in feasible))
        # non-dominated among all deterministic policies
        for c in cands:
            no_worse = all(c.qa[j] <= a.plan.qa[j] + 1e-9 for j in QA_NAMES)
            better = any(c.qa[j] < a.plan.qa[j] - 1e-6 for j in QA_NAMES)
            assert not (no_worse and better), (c.qa, a.plan.qa)
        for j in QA_NAMES:
            d = sol.qa[j] - a.plan.qa[j]
            assert (j in a.gains) == (d > tol) and (j in a.losses) == (-d > tol)


@SETTINGS
@given(mdps(deterministic=True), st.lists(st.sampled_from(QA_NAMES), min_size=1, max_size=2, unique=True),
       st.integers(0, 10**6), st.booleans())
def test_deterministic_models_path_search_and_binary_milp_match_brute_force(m, qas, pick, zero):
    # positive weights take the exact path search; a zero weight forces the 0/1 MILP
    cands = enumerate_all(m)
    thetas = [sorted({c.qa[q] for c in cands})[(pick >> (8 * i)) % len({c.qa[q] for c in cands})]
              for i, q in enumerate(qas)]
    weights = demoted_weights(m, qas[0])
    if zero:
        weights[QA_NAMES.index("intr")] = 0.0
    res = solve_constrained(m, [Constraint(q, t) for q, t in zip(qas, thetas)], weights)
    feasible = [c for c in cands if all(c.qa[q] <= t + 1e-9 for q, t in zip(qas, thetas))]
    if not feasible:
        assert res.status is SolveStatus.INFEASIBLE
        return
    assert res.status is SolveStatus.OPTIMAL
    assert all(res.plan.qa[q] <= t + 1e-7 for q, t in zip(qas, thetas))
    assert close(weighted_cost(m, res.plan.evaluation, weights),
                 min(weighted_cost(m, c.evaluation, weights) for c in feasible))
    assert close(res.objective, weighted_cost(m, res.plan.evaluation, weights))


@SETTINGS
@given(mdps("average", deterministic=True), st.sampled_from(QA_NAMES), st.integers(0, 10**6))
def test_deterministic_average_milp_with_cycle_bounds_matches_brute_force(m, qa, pick):
    # deterministic moves tighten eq. (2) with 1/girth frequency bounds: must cut no policy
    cands = enumerate_all(m)
    theta = sorted({c.qa[qa] for c in cands})[pick % len({c.qa[qa] for c in cands})]
    w = demoted_weights(m, qa)
    res = solve_constrained(m, [Constraint(qa, theta)], w)
    feasible = [c for c in cands if c.qa[qa] <= theta + 1e-9]
    assert res.status is SolveStatus.OPTIMAL
    assert close(weighted_cost(m, res.plan.evaluation, w), min(weighted_cost(m, c.evaluation, w) for c in feasible))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mdps("average"), st.sampled_from(QA_NAMES), st.integers(0, 10**6), st.sampled_from(METHODS))
def test_multichain_average_milp_objective_is_the_true_value(m, qa, pick, method):
    cands = enumerate_all(m)
    values = sorted({c.qa[qa] for c in cands})
    theta = values[pick % len(values)]
    res = solve_constrained(m, [Constraint(qa, theta)], method=method)
    assert res.status is SolveStatus.OPTIMAL
    assert close(res.plan.cost, min(c.evaluation.cost for c in cands if c.qa[qa] <= theta + 1e-9))
    # the objective of eq. (2) with y tied to the binaries equals the recovered policy's value
    assert close(res.objective, res.plan.cost)


def test_generator_produces_multichain_and_improper_cases():
    m = find(mdps("average"), is_multichain, settings=settings(max_examples=500, deadline=None))
    assert is_multichain(m)

    def has_improper(m: MDP) -> bool:
        return len(list(policies(m))) < np.prod([max(1, len(m.rows(s))) for s in range(m.n_states)])

    m = find(mdps("total"), has_improper, settings=settings(max_examples=500, deadline=None))
    assert has_improper(m)


@SETTINGS
@given(mdps(), st.sampled_from(["branch", "milp"]))
def test_zero_weight_answers_are_cheapest_and_not_dominated_by_an_equally_cheap_policy(m, method):
    # with a zero weight many policies tie on cost; both methods break the tie (branch: a
    # second search over the optimal face) so that no tying policy dominates the answer
    cands = enumerate_all(m)
    q = QA_NAMES[0]
    values = sorted({c.qa[q] for c in cands})
    theta = values[len(values) // 2]
    w = {QA_NAMES[1]: 0.0}
    res = solve_constrained(m, [Constraint(q, theta)], w, method=method)
    feasible = [c for c in cands if c.qa[q] <= theta + 1e-9]
    assert res.status is SolveStatus.OPTIMAL
    best = min(weighted_cost(m, c.evaluation, w) for c in feasible)
    assert close(weighted_cost(m, res.plan.evaluation, w), best)
    assert close(res.objective, best)
    for c in feasible:
        if close(weighted_cost(m, c.evaluation, w), best):
            no_worse = all(c.qa[j] <= res.plan.qa[j] + 1e-9 for j in QA_NAMES)
            better = any(c.qa[j] < res.plan.qa[j] - 1e-6 for j in QA_NAMES)
            assert not (no_worse and better), (c.qa, res.plan.qa)


@SETTINGS
@given(mdps("average"), st.integers(0, 10**6))
def test_average_frequencies_are_the_cesaro_limit(m, pick):
    # independent of the class decomposition in core.policy: the lazy chain (I + P) / 2 has
    # the same limiting matrix and is aperiodic, so its powers converge to it (2^60 steps;
    # rows renormalised, else round-off above 1 grows like (1 + eps)^(2^60))
    cands = list(policies(m))
    c = cands[pick % len(cands)]
    P = m.P[c.policy.rows].toarray()
    L = 0.5 * (np.eye(m.n_states) + P)
    for _ in range(60):
        L = L @ L
        L /= L.sum(axis=1, keepdims=True)
    expected = m.initial @ L
    assert np.allclose(c.evaluation.occupation, expected, atol=1e-9)
