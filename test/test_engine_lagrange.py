"""The Lagrangian sweep (core.constrained.lagrange): its policies meet every hard bound by exact evaluation,
and its bound is never above the cheapest deterministic policy that meets them (brute force on
the random small MDPs of test_engine_properties)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from brute_force import policies
from explainable_nav.core.alternatives import demoted_weights
from explainable_nav.core.constrained.methods import solve_constrained
from explainable_nav.core.constrained.lagrange import lagrangian_branching, lagrangian_sweep
from explainable_nav.core.model import QA, build_mdp
from explainable_nav.core.constrained.penalties import THETA_RTOL, cost_under, meets_hard
from explainable_nav.core.results import Constraint
from test_engine_properties import QA_NAMES, SETTINGS, mdps
from test_engine_theta import lossy_pair


def brute_optimum(m, c_obj, constraints):
    """The cheapest deterministic policy's cost under c_obj among those meeting the bounds."""
    vals = [cost_under(c.evaluation, c.policy, c_obj) for c in policies(m) if meets_hard(m, constraints, c.qa)]
    return min(vals) if vals else None


@SETTINGS
@given(mdps(), st.lists(st.sampled_from(QA_NAMES), min_size=1, max_size=2, unique=True), st.integers(0, 10**6),
       st.sampled_from([0.0, -0.01, 0.05]))
def test_sweep_policy_meets_theta_and_bound_is_below_the_deterministic_optimum(m, qas, pick, shift):
    cands = list(policies(m))
    constraints = []
    for i, qa in enumerate(qas):
        values = sorted({c.qa[qa] for c in cands})
        constraints.append(Constraint(qa, values[(pick >> (4 * i)) % len(values)] + shift))
    c_obj = m.cost(demoted_weights(m, qas[0]))
    got = lagrangian_sweep(m, constraints, c_obj, time_limit=60.0)
    best = brute_optimum(m, c_obj, constraints)
    assert got.bound is not None  # the unconstrained solve always finishes here
    if best is not None:
        assert got.bound <= best + 1e-12 * (1 + abs(best))
    if got.policy is not None:
        for k in constraints:  # by exact evaluation, not a solver's tolerance
            assert got.evaluation.qa[k.qa] <= k.bound + THETA_RTOL * abs(k.bound)
        assert got.value == cost_under(got.evaluation, got.policy, c_obj)
        assert best is not None and got.value >= best - 1e-9 * (1 + abs(best))
        assert got.bound <= got.value
    else:
        assert best is None or got.stopped == "" or got.solves > 0


def test_sweep_on_a_badly_scaled_row_stays_below_theta():
    # E[lost] of fast/fast is 2e-3, just above theta by 6e-8: only an exact check refuses it
    m = lossy_pair(1e-3)
    theta = 2e-3 * (1 - 3e-5)
    c_obj = m.cost()
    got = lagrangian_sweep(m, [Constraint("lost", theta)], c_obj)
    assert got.policy is not None and got.evaluation.qa["lost"] <= theta
    # fast at one state, safe at the other (E[lost] = 4/3 e-3) is the cheapest that meets it
    assert got.evaluation.qa["lost"] == 4e-3 / 3
    assert got.bound <= got.value


def test_mixture_between_the_last_two_policies_beats_both():
    # one start, three states in a row, each with a cheap risky and a dear safe action: the
    # Lagrangian solves jump from all-risky to all-safe, the mixture keeps the risk at theta
    tr = []
    names = ["a", "b", "c"]
    for i, s in enumerate(names):
        nxt = names[i + 1] if i + 1 < len(names) else "g"
        tr += [(s, "risky", {nxt: 1.0}, {"time": 1.0, "risk": 1.0}),
               (s, "safe", {nxt: 1.0}, {"time": 3.0})]
    m = build_mdp("total", {"a": 1.0}, [QA("time", "standard", weight=1.0), QA("risk", "count", weight=0.0)],
                  tr, goals=["g"])
    c_obj = m.cost({"time": 1.0, "risk": 0.0})
    got = lagrangian_sweep(m, [Constraint("risk", 1.0)], c_obj)
    assert got.evaluation.qa["risk"] == 1.0 and got.value == 7.0  # one risky, two safe: optimal
    assert abs(got.bound - 7.0) < 1e-6  # the line through all-risky (3, 3) and all-safe (9, 0) at risk 1


def test_no_time_still_gives_the_unconstrained_bound():
    m = lossy_pair(1.0)
    got = lagrangian_sweep(m, [Constraint("lost", 0.5)], m.cost(), time_limit=1e-9)
    assert got.bound is not None and got.solves >= 1
    assert got.bound <= brute_optimum(m, m.cost(), [Constraint("lost", 0.5)])
    assert np.isfinite(got.bound)


@SETTINGS
@given(mdps(), st.sampled_from(QA_NAMES), st.integers(0, 10**6), st.sampled_from([0.0, -0.01, 0.05]))
def test_branching_bound_is_at_least_the_sweeps_and_below_the_deterministic_optimum(m, qa, pick, shift):
    values = sorted({c.qa[qa] for c in policies(m)})
    k = [Constraint(qa, values[pick % len(values)] + shift)]
    c_obj = m.cost(demoted_weights(m, qa))
    root = lagrangian_sweep(m, k, c_obj, time_limit=60.0)
    got = lagrangian_branching(m, k, c_obj, time_limit=60.0, node_limit=40, root=root)
    best = brute_optimum(m, c_obj, k)
    assert got.bound >= root.bound
    if best is not None:
        assert got.bound <= best + 1e-12 * (1 + abs(best))
        assert got.value is not None and got.evaluation.qa[qa] <= k[0].bound + THETA_RTOL * abs(k[0].bound)
        assert got.value >= best - 1e-9 * (1 + abs(best))


def test_branching_closes_the_gap_the_randomised_bound_leaves():
    # the one-state example of the sweep's docstring: the randomised optimum mixes fast and safe
    # (3.5); only safe (5.0) meets E[r] <= 0.5, and one branch on the state proves it
    m = build_mdp("total", {"s": 1.0}, [QA("t", "standard"), QA("r", "count")], goals=["g"],
                  transitions=[("s", "fast", {"g": 1.0}, {"t": 2.0, "r": 1.0}),
                               ("s", "safe", {"g": 1.0}, {"t": 5.0})])
    c_obj = m.cost({"t": 1.0, "r": 0.0})
    k = [Constraint("r", 0.5)]
    root = lagrangian_sweep(m, k, c_obj)
    got = lagrangian_branching(m, k, c_obj, root=root)
    assert abs(root.bound - 3.5) < 1e-6 and abs(got.bound - 5.0) < 1e-6 and got.value == 5.0


def test_auto_out_of_time_says_the_sweeps_gap():
    # no time for any LP: the sweep's policy is the answer and its bound gives the gap
    m = lossy_pair(1e-3)
    theta = 2e-3 * (1 - 3e-5)
    res = solve_constrained(m, [Constraint("lost", theta)], time_limit=1e-6)
    assert res.plan is not None and res.plan.qa["lost"] <= theta
    assert res.bound is not None and res.gap is not None
    assert res.bound <= brute_optimum(m, m.cost(), [Constraint("lost", theta)]) <= res.objective


@SETTINGS
@given(mdps(), st.sampled_from(QA_NAMES), st.integers(0, 10**6))
def test_auto_with_the_lagrangian_branching_is_exact_or_says_its_gap(monkeypatch_rows, m, qa, pick):
    # the path large models take (LAGRANGE_BRANCH_ROWS lowered to 0), checked against brute force
    values = sorted({c.qa[qa] for c in policies(m)})
    k = [Constraint(qa, values[pick % len(values)])]
    w = demoted_weights(m, qa)
    res = solve_constrained(m, k, w)
    best = brute_optimum(m, m.cost(w), k)
    if best is None:
        assert res.plan is None
        return
    assert res.plan is not None and res.plan.qa[qa] <= k[0].bound + THETA_RTOL * abs(k[0].bound)
    assert res.bound is None or res.bound <= best + 1e-9 * (1 + abs(best))
    if res.proven:
        assert abs(res.objective - best) <= 1e-6 * (1 + abs(best))


@pytest.fixture(scope="module")
def monkeypatch_rows():
    import explainable_nav.core.constrained.methods as constrained
    saved = constrained.LAGRANGE_BRANCH_ROWS
    constrained.LAGRANGE_BRANCH_ROWS = 0
    yield
    constrained.LAGRANGE_BRANCH_ROWS = saved
