"""Inverse planning (core.inverse.infer) against brute force over every deterministic policy.

On random small MDPs (both criteria, stochastic, traps, zero-cost rows, zero weights), for a chosen
policy pi: the returned weights make pi optimal among all enumerated policies (under ``total`` the
unique optimum, and the planner returns it); an independent LP over the enumerated policies'
value vectors (scipy's linprog, not our Bellman formulation) finds no closer weights; neither does
a fine grid; and the answer is "impossible" exactly when that enumeration LP has no solution
(when some row costs nothing under every weighting, only that the answer is justified).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from brute_force import policies, weighted_cost
from explainable_nav.core.inverse.infer import infer_weights, margin_for, plans_that_change, relative_distance
from explainable_nav.core.model import QA, ModelError, build_mdp
from explainable_nav.core.policy import Policy
from explainable_nav.core.solve import optimal_plan
from explainable_nav.errors import PreferenceError
from test_engine_properties import mdps

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _vectors(m, cands):
    """Per candidate: QA totals / scale and the offset total."""
    out = []
    for c in cands:
        off = c.evaluation.cost - m.cost_of(c.evaluation.qa)
        out.append((np.array([c.qa[q] for q in m.qa_names]) / m.scales, off))
    return out


def enumeration_lp(m, pi, cands, w0, ref, strict: float):
    """min L1 relative change s.t. cost_w(pi) + strict <= cost_w(mu) for every other plan mu,
    the reference weight fixed: the brute-force counterpart of infer_weights. None if infeasible."""
    k = len(w0)
    pos = w0[w0 > 0]
    d = np.where(w0 > 0, w0, pos.min())
    vecs = _vectors(m, cands)
    pi_i = next(i for i, c in enumerate(cands) if c.policy.same_as(m, pi))
    v_pi, off_pi = vecs[pi_i]
    A, b = [], []
    for i, (v, off) in enumerate(vecs):
        if cands[i].policy.same_as(m, pi):
            continue
        # (v_pi - v) . (w0 + p - q) + off_pi - off <= -strict
        A.append(np.r_[v_pi - v, -(v_pi - v)])
        b.append(off - off_pi - strict - (v_pi - v) @ w0)
    bounds = [(0, None)] * k + [(0, w) for w in w0]
    bounds[ref] = (0, 0)
    bounds[k + ref] = (0, 0)
    if not A:
        return 0.0
    res = linprog(np.r_[1 / d, 1 / d], A_ub=np.array(A), b_ub=np.array(b), bounds=bounds, method="highs")
    return float(res.fun) if res.status == 0 else None


def free_rows(m) -> bool:
    """Some row costs nothing under every weighting (no QA value, no offset)."""
    return bool(np.any((m.qa_values.sum(axis=1) == 0) & (m.offset == 0)))


def cost_gap(m, pi, cands, w):
    """min over other plans mu of cost_w(mu) - cost_w(pi) (> 0: pi strictly optimal)."""
    c_pi = None
    others = []
    for c in cands:
        x = weighted_cost(m, c.evaluation, w)
        if c.policy.same_as(m, pi):
            c_pi = x
        else:
            others.append(x)
    return min(others) - c_pi if others else np.inf


@SETTINGS
@given(mdps(), st.integers(0, 10**6))
def test_inferred_weights_make_the_chosen_policy_optimal_and_are_the_closest(m, pick):
    cands = list(policies(m))
    pi = cands[pick % len(cands)].policy
    w0 = m.weights
    if not np.any(w0 > 0):
        return
    corr = infer_weights(m, pi)
    ref = m.qa_index(corr.reference)
    assert ref == int(np.flatnonzero(w0 > 0)[0])
    tol = 1e-7 * (1 + max(abs(c.cost) for c in cands))
    loose = enumeration_lp(m, pi, cands, w0, ref, strict=0.0)
    if m.criterion.value == "total":
        # what ours guarantees: strictly optimal; the enumeration LP with a tiny strict margin
        # (above the LP tolerance, 1e-7) is feasible exactly when some weights make pi the unique optimum
        strict = enumeration_lp(m, pi, cands, w0, ref, strict=1e-5)
    else:
        strict = loose
    if corr.status == "impossible":
        # exact when no cycle can be free under every weighting; with rows that cost nothing
        # whatever the weights, the per-state margin is sufficient but may be conservative
        # (core.inverse.infer._rivals), so there only the certificate is checked
        if not free_rows(m):
            assert strict is None, f"enumeration finds weights at distance {strict}"
        assert corr.closest is not None
        if corr.blocker is not None:
            w_c = m.weight_vector(corr.closest)
            assert cost_gap(m, pi, cands, w_c) < tol  # the blocker is at least as cheap there
            if corr.dominated:
                b = corr.blocker
                assert all(b.qa[q] <= corr.plan.qa[q] + 1e-9 for q in m.qa_names)
        return
    assert strict is not None
    w = m.weight_vector(corr.weights)
    assert w[ref] == w0[ref]
    assert np.all(w >= 0)
    assert corr.distance == pytest.approx(relative_distance(w0, w))
    gap = cost_gap(m, pi, cands, w)
    if m.criterion.value == "total":
        assert gap > 0, "pi must be the unique optimum under the new weights"
        assert corr.planner_agrees
    else:
        assert gap >= -tol
    # no closer weights exist: the enumeration LP's optimum is ours (up to the margin's effect)
    assert corr.distance >= loose - 1e-7
    assert corr.distance <= strict + 1e-3 * (1 + strict)
    # and on a grid around w0 nothing closer makes pi (strictly, under total) optimal
    free = [i for i in range(len(w0)) if i != ref]
    factors = [0.0, *(2.0 ** (j / 4) for j in range(-16, 17))]
    for combo in itertools.product(factors, repeat=len(free)):
        wg = w0.copy()
        for i, f in zip(free, combo):
            wg[i] = f * (w0[i] if w0[i] > 0 else w0[w0 > 0].min())
        if relative_distance(w0, wg) < corr.distance - 1e-4 * (1 + corr.distance):
            g = cost_gap(m, pi, cands, wg)
            assert (g <= 0) if m.criterion.value == "total" else (g < tol), (wg, g)


def _three_routes(**w):
    qas = [QA("time", "standard", weight=w.get("time", 1.0), unit="second"),
           QA("noise", "count", weight=w.get("noise", 1.0))]
    return build_mdp("total", {"s": 1.0}, qas, goals=["g"], transitions=[
        ("s", "fast", {"g": 1.0}, {"time": 2.0, "noise": 1.0}),
        ("s", "quiet", {"g": 1.0}, {"time": 5.0}),
        ("s", "bad", {"g": 1.0}, {"time": 6.0, "noise": 0.5}),
    ])


def test_the_current_plan_is_unchanged_at_distance_zero():
    m = _three_routes()
    corr = infer_weights(m, optimal_plan(m).policy)
    assert (corr.status, corr.distance, corr.weights) == ("unchanged", 0.0, dict(corr.previous))
    assert corr.planner_agrees


def test_a_dominated_plan_is_impossible_and_names_the_plan_that_dominates_it():
    m = _three_routes()
    corr = infer_weights(m, Policy.from_actions(m, {"s": "bad"}))
    assert corr.status == "impossible" and not corr.ok
    assert corr.dominated
    assert corr.blocker.policy.as_dict(m) == {"s": "quiet"}  # slower and noisier than quiet
    assert corr.weights == corr.previous


def test_an_unsupported_plan_is_impossible_but_not_dominated():
    # mid lies above the segment between fast and slow: never optimal, yet nothing dominates it
    m = build_mdp("total", {"s": 1.0}, [QA("time", "standard"), QA("noise", "count")], goals=["g"],
                  transitions=[("s", "fast", {"g": 1.0}, {"time": 0.0, "noise": 10.0}),
                               ("s", "mid", {"g": 1.0}, {"time": 6.0, "noise": 6.0}),
                               ("s", "slow", {"g": 1.0}, {"time": 10.0, "noise": 0.0})])
    corr = infer_weights(m, Policy.from_actions(m, {"s": "mid"}))
    assert corr.status == "impossible" and not corr.dominated
    assert corr.blocker.policy.as_dict(m)["s"] in {"fast", "slow"}


def test_the_margin_breaks_ties_for_the_chosen_plan():
    m = _three_routes()
    corr = infer_weights(m, Policy.from_actions(m, {"s": "quiet"}))
    # quiet costs 5, fast 2 + noise: the tie is at noise = 3, the answer just beyond it
    assert 3.0 < corr.weights["noise"] <= 3.0 + 10 * margin_for(5.0)
    assert corr.planner_agrees


def test_reference_fixes_the_scale_and_must_have_a_positive_weight():
    m = _three_routes()
    quiet = Policy.from_actions(m, {"s": "quiet"})
    corr = infer_weights(m, quiet, reference="noise")
    assert corr.weights["noise"] == 1.0 and corr.weights["time"] < 1.0 / 3.0
    with pytest.raises(PreferenceError, match="reference: QA 'time' has weight 0"):
        infer_weights(m, quiet, weights={"time": 0.0}, reference="time")
    with pytest.raises(ModelError, match="unknown QA"):
        infer_weights(m, quiet, reference="speed")


def test_a_policy_of_another_shape_is_a_model_error():
    m = _three_routes()
    with pytest.raises(ModelError, match="policy"):
        infer_weights(m, Policy(np.array([0, 0, 0])))


def test_plans_that_change_lists_the_earlier_plans_the_new_weights_would_replace():
    m = _three_routes()
    other = _three_routes(noise=10.0)  # already prefers quiet
    history = [(m, optimal_plan(m).policy), (other, optimal_plan(other).policy)]
    assert plans_that_change(history, {"noise": 4.0}) == [0]
    assert plans_that_change(history, {"noise": 1.0}) == [1]


def test_average_cost_ties_are_broken_for_the_chosen_plan_when_possible():
    # one recurrent state, two loops; time is free, so quiet (time 1) costs nothing and the planner
    # takes it. Loud (noise 0.5 at weight 0.5) ties with it at time weight 0.25: the answer must be
    # strictly beyond the tie, or the planner could keep the quiet loop (found by hypothesis)
    m = build_mdp("average", {"s": 1.0}, [QA("time", "standard", weight=0.0), QA("noise", "count", weight=0.5)],
                  transitions=[("s", "loud", {"s": 1.0}, {"noise": 0.5}), ("s", "quiet", {"s": 1.0}, {"time": 1.0})])
    corr = infer_weights(m, Policy.from_actions(m, {"s": "loud"}))
    assert corr.reference == "noise" and corr.status == "changed" and corr.planner_agrees
    assert 0.25 < corr.weights["time"] <= 0.25 + 10 * margin_for(0.25)
