"""The engine's solvers on small hand-checkable MDPs: optimal plans, best values, the
constrained MILPs (hard, soft, infeasible, time limit), alternative selection and why-not.
The randomised comparison with brute force lives in test_engine_properties.py."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from brute_force import policies, weighted_cost
from explainable_nav.core import alternatives as alt_mod
from explainable_nav.core.alternatives import demoted_weights, find_alternatives, why_not
from explainable_nav.core.constrained.methods import solve_constrained, solve_relaxation
from explainable_nav.core.model import QA, ModelError, build_mdp
from explainable_nav.core.constrained.penalties import max_violation, penalty_pieces, penalty_value
from explainable_nav.core.policy import Policy, evaluate
from explainable_nav.core.results import (AlternativeSettings, ConstrainedResult, Constraint, Improvement,
                                          Plan, SkipReason, SoftPenalty, SolveStatus)
from explainable_nav.core.solve import (_policy_iteration_total, _shortest_paths_total, best_value,
                                        optimal_plan)
from explainable_nav.errors import OptionError

T = QA("time", "standard", weight=1.0, unit="second")
R = QA("risk", "count", weight=10.0)


def routes() -> object:
    """s0 -> goal by 'fast' (time 2, risk 0.5), 'safe' (time 5) or 'slow' (time 9)."""
    return build_mdp("total", {"s0": 1.0}, [T, R], goals=["g"], transitions=[
        ("s0", "fast", {"g": 1.0}, {"time": 2.0, "risk": 0.5}),
        ("s0", "safe", {"g": 1.0}, {"time": 5.0}),
        ("s0", "slow", {"g": 1.0}, {"time": 9.0})])


# --- optimal plans ---------------------------------------------------------------

def test_total_optimal_is_cheapest_route():
    m = routes()
    plan = optimal_plan(m)  # fast: 2 + 10 x 0.5 = 7 > safe: 5
    assert plan.policy.as_dict(m) == {"s0": "safe"}
    assert plan.cost == pytest.approx(5.0)
    plan = optimal_plan(m, {"risk": 1.0})  # fast: 2.5 < 5
    assert plan.policy.as_dict(m) == {"s0": "fast"}
    assert plan.cost == pytest.approx(2.5)


def test_total_stochastic_retry_is_valued_exactly():
    # 'try' succeeds w.p. 0.25: 4 tries on average, 4 x 1 = 4 < 'sure' 4.5
    m = build_mdp("total", {"s": 1.0}, [T], goals=["g"], transitions=[
        ("s", "try", {"s": 0.75, "g": 0.25}, {"time": 1.0}),
        ("s", "sure", {"g": 1.0}, {"time": 4.5})])
    plan = optimal_plan(m)
    assert plan.policy.as_dict(m) == {"s": "try"}
    assert plan.qa["time"] == pytest.approx(4.0)


def test_total_zero_cost_cycle_and_trap_give_a_proper_plan():
    # a <-> b cost nothing forever; the trap is free but never reaches the goal.
    m = build_mdp("total", {"a": 1.0}, [T], goals=["g"], transitions=[
        ("a", "to_b", {"b": 1.0}, {}), ("a", "to_trap", {"trap": 1.0}, {}),
        ("a", "exit", {"g": 1.0}, {"time": 3.0}),
        ("b", "to_a", {"a": 1.0}, {}), ("b", "exit", {"g": 1.0}, {"time": 2.0}),
        ("trap", "stay", {"trap": 1.0}, {})])
    plan = optimal_plan(m)
    assert plan.qa["time"] == pytest.approx(2.0)
    assert plan.policy.as_dict(m) == {"a": "to_b", "b": "exit"}
    assert best_value(m, "time") == pytest.approx(2.0)


def test_total_all_zero_costs_still_proper():
    m = build_mdp("total", {"a": 1.0}, [T], goals=["g"], transitions=[
        ("a", "loop", {"a": 1.0}, {}), ("a", "to_b", {"b": 1.0}, {}),
        ("b", "back", {"a": 1.0}, {}), ("b", "exit", {"g": 0.5, "b": 0.5}, {})])
    plan = optimal_plan(m)
    assert plan.policy.as_dict(m) == {"a": "to_b", "b": "exit"}
    assert plan.cost == 0.0


def test_deterministic_shortest_paths_agree_with_policy_iteration():
    rng = np.random.default_rng(3)
    names = [f"n{i}" for i in range(12)]
    tr = []
    for i, s in enumerate(names):
        for j in rng.choice(12, size=3, replace=False):
            tr.append((s, f"to{j}", {names[j] if j != i else "g": 1.0}, {"time": float(rng.integers(0, 4))}))
        tr.append((s, "home", {"g": 1.0} if i == 11 else {names[i + 1]: 1.0}, {"time": 5.0}))
    m = build_mdp("total", {"n0": 1.0}, [T], tr, goals=["g"])
    c = m.cost()
    a = evaluate(m, _shortest_paths_total(m, c)).cost
    b = evaluate(m, _policy_iteration_total(m, c)[0]).cost
    assert a == pytest.approx(b)


def multichain():
    # From a: 'go' splits into b (cost 1 forever) or c, from which 'back' returns to a.
    return build_mdp("average", {"a": 1.0}, [QA("c", "count")], transitions=[
        ("a", "stay", {"a": 1.0}, {"c": 2.0}), ("a", "go", {"b": 0.5, "c": 0.5}, {}),
        ("b", "stay", {"b": 1.0}, {"c": 1.0}), ("c", "stay", {"c": 1.0}, {"c": 3.0}),
        ("c", "back", {"a": 1.0}, {})])


def test_average_multichain_optimum_from_initial_state():
    m = multichain()
    plan = optimal_plan(m)  # all mass ends in b eventually: average 1
    assert plan.policy.as_dict(m) == {"a": "go", "b": "stay", "c": "back"}
    assert plan.cost == pytest.approx(1.0)


def test_average_two_absorbing_classes_mixture():
    # 'split' ends in x (cost 4) or y (cost 0) half each: 2 < 'stay' at 3
    m = build_mdp("average", {"s": 1.0}, [QA("c", "count")], transitions=[
        ("s", "stay", {"s": 1.0}, {"c": 3.0}), ("s", "split", {"x": 0.5, "y": 0.5}, {"c": 10.0}),
        ("x", "stay", {"x": 1.0}, {"c": 4.0}), ("y", "stay", {"y": 1.0}, {})])
    assert optimal_plan(m).cost == pytest.approx(2.0)
    assert best_value(m, "c") == pytest.approx(2.0)


def test_zero_weight_ties_are_broken_towards_non_dominated_plan():
    # with risk weight 0, 'fast' (2, 0.5) and 'fast_safe' (2, 0) tie; only the latter is Pareto
    m = build_mdp("total", {"s": 1.0}, [T, R], goals=["g"], transitions=[
        ("s", "fast", {"g": 1.0}, {"time": 2.0, "risk": 0.5}),
        ("s", "fast_safe", {"g": 1.0}, {"time": 2.0})])
    plan = optimal_plan(m, {"risk": 0.0})
    assert plan.policy.as_dict(m) == {"s": "fast_safe"}


# --- constrained MILPs -------------------------------------------------------------

def test_hard_constraint_picks_cheapest_feasible():
    m = routes()
    res = solve_constrained(m, [Constraint("time", 4.0)], {"risk": 1.0})
    assert res.status is SolveStatus.OPTIMAL
    assert res.plan.policy.as_dict(m) == {"s0": "fast"}
    res = solve_constrained(m, [Constraint("risk", 0.0)], {"time": 1.0})
    assert res.plan.policy.as_dict(m) == {"s0": "safe"}
    assert res.plan.cost == pytest.approx(5.0)  # plans are valued under the MDP's weights


def test_infeasible_constraint_is_reported():
    res = solve_constrained(routes(), [Constraint("time", 1.0)])
    assert res.status is SolveStatus.INFEASIBLE and res.plan is None


def test_unknown_qa_in_constraint_is_a_model_error():
    with pytest.raises(ModelError, match="unknown QA 'speed'"):
        solve_constrained(routes(), [Constraint("speed", 1.0)])


def test_two_hard_constraints():
    m = build_mdp("total", {"s": 1.0}, [T, R], goals=["g"], transitions=[
        ("s", "a", {"g": 1.0}, {"time": 1.0, "risk": 1.0}),
        ("s", "b", {"g": 1.0}, {"time": 3.0, "risk": 0.4}),
        ("s", "c", {"g": 1.0}, {"time": 8.0})])
    res = solve_constrained(m, [Constraint("time", 5.0), Constraint("risk", 0.5)])
    assert res.plan.policy.as_dict(m) == {"s": "b"}


def multichain_gap():
    """A 2-state average-cost MDP on which tying only x (not y) to the binaries recovers a
    policy with E[r] = 1 although the MILP believed E[r] <= 2/3 (found by brute force)."""
    q = [QA("t", "standard"), QA("r", "count", weight=2.0)]
    return build_mdp("average", {"s0": 1.0}, q, transitions=[
        ("s0", "a0", {"s1": 1.0}, {}), ("s0", "a1", {"s0": 0.25, "s1": 0.75}, {"t": 1.0}),
        ("s0", "a2", {"s0": 1.0}, {"r": 1.0}), ("s1", "a0", {"s0": 0.5, "s1": 0.5}, {"t": 2.0, "r": 1.0}),
        ("s1", "a1", {"s0": 0.25, "s1": 0.75}, {"t": 2.0}), ("s1", "a2", {"s1": 1.0}, {"t": 2.0})])


def test_multichain_milp_matches_brute_force_where_paper_form_has_a_gap():
    m = multichain_gap()
    w = {"t": 1.0, "r": 0.2}
    theta = 2.0 / 3.0
    res = solve_constrained(m, [Constraint("r", theta)], w)
    feas = [c for c in policies(m) if c.qa["r"] <= theta + 1e-9]
    assert res.status is SolveStatus.OPTIMAL
    assert res.plan.qa["r"] <= theta + 1e-9
    assert weighted_cost(m, res.plan.evaluation, w) == pytest.approx(
        min(weighted_cost(m, c.evaluation, w) for c in feas))
    # the MILP objective is the recovered policy's true value (no gap)
    assert res.objective == pytest.approx(weighted_cost(m, res.plan.evaluation, w), abs=1e-7)


def test_soft_linear_trades_violation_against_cost():
    m = routes()
    # time <= 2 soft at 1 per second: safe = 5 + 3 = 8, fast = 2 + 10*0.5 = 7 -> fast
    res = solve_constrained(m, [Constraint("time", 2.0, SoftPenalty(1.0, "linear"))])
    assert res.plan.policy.as_dict(m) == {"s0": "fast"}
    assert res.violation == {}
    # at 0.1 per second the penalty is cheap: safe = 5 + 0.3
    res = solve_constrained(m, [Constraint("time", 2.0, SoftPenalty(0.1, "linear"))])
    assert res.plan.policy.as_dict(m) == {"s0": "safe"}
    assert res.violation == {"time": pytest.approx(3.0)}
    assert res.objective == pytest.approx(5.3)


def test_quadratic_penalty_pieces_are_chords():
    soft = SoftPenalty(2.0, "quadratic", pieces=4, max_violation=4.0)
    widths, slopes = penalty_pieces(soft, 4.0)
    assert list(widths[:-1]) == [1.0, 1.0, 1.0] and widths[-1] == np.inf
    for v in (0.0, 1.0, 2.0, 3.0, 4.0):
        assert penalty_value(soft, v, 4.0) == pytest.approx(2.0 * v * v)
    assert penalty_value(soft, 1.5, 4.0) == pytest.approx(2.0 * (1 + 4) / 2)  # chord midpoint
    assert penalty_value(soft, 5.0, 4.0) == pytest.approx(32.0 + 14.0)  # last chord continued
    assert max_violation(routes(), Constraint("time", 1.0, soft)) == 4.0


def test_soft_quadratic_uses_the_piecewise_penalty():
    m = routes()
    soft = SoftPenalty(1.0, "quadratic", pieces=2, max_violation=8.0)
    # violations of time <= 1: fast 1 -> pwl 4 (chord 0..4 has slope 4), safe 4 -> 16, slow 8 -> 64
    res = solve_constrained(m, [Constraint("time", 1.0, soft)])
    costs = {a: evaluate(m, Policy.from_actions(m, {"s0": a})).cost for a in ("fast", "safe", "slow")}
    expect = min(costs, key=lambda a: costs[a] + penalty_value(soft, {"fast": 1, "safe": 4, "slow": 8}[a], 8.0))
    assert res.plan.policy.as_dict(m) == {"s0": expect}


def test_relaxation_bounds_the_milp_from_below():
    m = multichain_gap()
    k = [Constraint("r", 0.5)]
    lp_res = solve_relaxation(m, k)
    milp_res = solve_constrained(m, k)
    assert lp_res.status == "optimal"
    assert lp_res.objective <= milp_res.objective + 1e-9


def slippery_grid(w: int, h: int):
    """A w x h grid, goal in the far corner, moves slip sideways w.p. 0.2 (test model)."""
    name = lambda x, y: "g" if (x, y) == (w - 1, h - 1) else f"c{x}_{y}"
    tr = []
    moves = {"E": (1, 0), "W": (-1, 0), "N": (0, 1), "S": (0, -1)}
    clip = lambda x, y: (min(max(x, 0), w - 1), min(max(y, 0), h - 1))
    for x in range(w):
        for y in range(h):
            if (x, y) == (w - 1, h - 1):
                continue
            for a, (dx, dy) in moves.items():
                nxt: dict[str, float] = {}
                for (ex, ey), p in (((dx, dy), 0.8), ((dy, dx), 0.1), ((-dy, -dx), 0.1)):
                    t = name(*clip(x + ex, y + ey))
                    nxt[t] = nxt.get(t, 0.0) + p
                tr.append((name(x, y), a, nxt, {"time": 1.0, "risk": 0.3 if (x + y) % 3 == 0 else 0.0}))
    return build_mdp("total", {name(0, 0): 1.0}, [T, R], tr, goals=["g"])


def test_time_limit_is_reported_and_keeps_an_incumbent():
    m = slippery_grid(14, 14)
    sol = optimal_plan(m)
    theta = 0.5 * (sol.qa["risk"] + best_value(m, "risk"))  # feasible, but not by the solution
    assert sol.qa["risk"] > theta
    res = solve_constrained(m, [Constraint("risk", theta)], time_limit=1e-4, mip_start=sol.policy)
    if res.status is SolveStatus.OPTIMAL:  # pragma: no cover - only on an absurdly fast machine
        pytest.skip("HiGHS proved optimality within 0.1 ms")
    assert res.status is SolveStatus.TIME_LIMIT
    if res.plan is not None:  # a feasible incumbent (the Lagrangian start) is kept, flagged
        assert res.plan.qa["risk"] <= theta + 1e-9


def test_solvers_print_nothing_on_stdout():
    code = ("from explainable_nav.core.constrained.methods import solve_constrained;"
            "from explainable_nav.core.results import Constraint;"
            "from explainable_nav.core.model import QA, build_mdp;"
            "m = build_mdp('total', {'s': 1.0}, [QA('t', 'count')], goals=['g'],"
            " transitions=[('s', 'a', {'g': 1.0}, {'t': 1.0}), ('s', 'b', {'g': 1.0}, {'t': 2.0})]);"
            "print(solve_constrained(m, [Constraint('t', 1.5)]).status.value, end='')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout == "optimal"


# --- alternatives ----------------------------------------------------------------

def test_alternatives_follow_the_original_rules():
    m = routes()
    c = find_alternatives(m)
    # solution: safe (5, 0). time: demoted weight 0.1 x min(1, 10) = 0.1, theta 4.95 -> fast.
    assert c.solution.policy.as_dict(m) == {"s0": "safe"}
    assert [a.improves for a in c.alternatives] == ["time"]
    a = c.alternatives[0]
    assert a.plan.policy.as_dict(m) == {"s0": "fast"}
    assert a.threshold == pytest.approx(4.95)
    assert a.gains == {"time": pytest.approx(3.0)} and a.losses == {"risk": pytest.approx(0.5)}
    assert [(s.qa, s.reason) for s in c.skipped] == [("risk", SkipReason.ALREADY_BEST)]
    assert c.unimproved == ("risk",)


def test_demoted_weight():
    m = build_mdp("total", {"s": 1.0}, [T, R, QA("x", "count", weight=0.5)], goals=["g"],
                  transitions=[("s", "a", {"g": 1.0}, {})])
    assert list(demoted_weights(m, "time")) == [pytest.approx(0.05), 10.0, 0.5]
    assert list(demoted_weights(m, "x", 0.2)) == [1.0, 10.0, pytest.approx(0.2)]


def three_way():
    """Solution 'mid' (4, 0.3, 1); 'quick' improves time and intrusion; 'calm' improves risk."""
    q = [T, R, QA("intr", "nonstandard", weight=1.0, levels={"none": 0, "some": 1, "very": 3})]
    return build_mdp("total", {"s": 1.0}, q, goals=["g"], transitions=[
        ("s", "mid", {"g": 1.0}, {"time": 4.0, "risk": 0.3, "intr": {"some": 1.0}}),
        ("s", "quick", {"g": 1.0}, {"time": 2.0, "risk": 0.7, "intr": {"none": 1.0}}),
        ("s", "calm", {"g": 1.0}, {"time": 9.0, "risk": 0.0, "intr": {"very": 1.0}})])


def test_qa_improved_by_earlier_alternative_is_not_explored():
    m = three_way()
    c = find_alternatives(m)
    assert c.solution.policy.as_dict(m) == {"s": "mid"}  # 4 + 3 + 1 = 8 < quick 9 < calm 12
    assert [a.improves for a in c.alternatives] == ["time", "risk"]
    assert c.alternatives[0].gains.keys() == {"time", "intr"}
    assert [(s.qa, s.reason, s.detail) for s in c.skipped] == [("intr", SkipReason.IMPROVED_BY_EARLIER, "time")]
    # another order explores intrusion first; time is then improved by it
    c = find_alternatives(m, AlternativeSettings(order=("intr", "risk", "time")))
    assert [a.improves for a in c.alternatives] == ["intr", "risk"]
    assert [(s.qa, s.reason, s.detail) for s in c.skipped] == [("time", SkipReason.IMPROVED_BY_EARLIER, "intr")]


def test_infeasible_improvement_is_skipped_with_reason():
    m = routes()
    settings = AlternativeSettings(improvement={"time": Improvement(relative=0.0, absolute=10.0)})
    c = find_alternatives(m, settings)
    assert ("time", SkipReason.INFEASIBLE) in [(s.qa, s.reason) for s in c.skipped]
    assert c.alternatives == ()


def test_unknown_qa_in_order_is_a_model_error():
    with pytest.raises(ModelError, match="unknown QA 'speed'"):
        find_alternatives(routes(), AlternativeSettings(order=("speed",)))


def test_time_limit_rules(monkeypatch):
    m = routes()
    sol = optimal_plan(m)
    fast = Policy.from_actions(m, {"s0": "fast"})
    plan = Plan(fast, evaluate(m, fast))
    monkeypatch.setattr(alt_mod, "solve_constrained",
                        lambda *a, **k: ConstrainedResult(SolveStatus.TIME_LIMIT, plan, message="time limit"))
    c = find_alternatives(m, solution=sol)
    assert [(a.improves, a.proven_optimal) for a in c.alternatives] == [("time", False)]
    monkeypatch.setattr(alt_mod, "solve_constrained",
                        lambda *a, **k: ConstrainedResult(SolveStatus.TIME_LIMIT, None, message="time limit"))
    c = find_alternatives(m, solution=sol)
    assert [(s.qa, s.reason) for s in c.skipped] == [("time", SkipReason.TIME_LIMIT), ("risk", SkipReason.ALREADY_BEST)]


def test_zero_weight_cannot_make_a_dominated_alternative():
    # risk has weight 0, so risk's demoted weight is 0 too and policies differing only in
    # risk tie; the alternative for time must be the risk-free one.
    q = [T, dataclasses.replace(R, weight=0.0), QA("intr", "count", weight=1.0)]
    m = build_mdp("total", {"s": 1.0}, q, goals=["g"], transitions=[
        ("s", "slow", {"g": 1.0}, {"time": 5.0}),
        ("s", "quick_risky", {"g": 1.0}, {"time": 2.0, "risk": 1.0, "intr": 4.0}),
        ("s", "quick_safe", {"g": 1.0}, {"time": 2.0, "intr": 4.0})])
    c = find_alternatives(m)
    time_alt = next(a for a in c.alternatives if a.improves == "time")
    assert time_alt.plan.policy.as_dict(m) == {"s": "quick_safe"}
    assert all(a.plan.qa["risk"] == 0.0 for a in c.alternatives)


def test_why_not_uses_original_weights():
    m = routes()
    res = why_not(m, "time", 2.5)  # time <= 2.5 -> only fast
    assert res.status is SolveStatus.OPTIMAL
    assert res.plan.policy.as_dict(m) == {"s0": "fast"}
    assert res.plan.cost == pytest.approx(7.0)
    assert why_not(m, "time", 4.0).status is SolveStatus.INFEASIBLE


def test_alternative_survives_a_big_m_leak():
    """Average cost, generic (huge) y bounds: at HiGHS's default integrality tolerance a
    binary of 1e-6 times M let y flow through a row the policy does not take, and the
    recovered policy missed theta; the verified retry must find the true alternative."""
    q = [QA("time", "standard", weight=0.5), QA("risk", "count", weight=0.5),
         QA("intr", "nonstandard", weight=0.5, levels={"none": 0, "some": 1, "very": 3}, scale=3.0)]
    m = build_mdp("average", {"s0": 0.5, "s2": 0.5}, q, transitions=[
        ("s0", "a0", {"s0": 0.25, "s1": 0.75}, {}), ("s0", "a1", {"s0": 0.25, "s1": 0.75}, {}),
        ("s0", "a2", {"s1": 1.0}, {}), ("s2", "a0", {"s2": 1.0}, {"time": 1.0}),
        ("s1", "a0", {"s0": 0.25, "s2": 0.5, "s1": 0.25}, {}), ("s1", "a1", {"s0": 1.0}, {"risk": 0.5}),
        ("s1", "a2", {"s0": 0.25, "s2": 0.75}, {})])
    c = find_alternatives(m)
    alt = next(a for a in c.alternatives if a.improves == "risk")
    theta = 0.99 * c.solution.qa["risk"]
    w = demoted_weights(m, "risk")
    feas = [p for p in policies(m) if p.qa["risk"] <= theta + 1e-9]
    assert alt.plan.qa["risk"] <= theta + 1e-9
    assert weighted_cost(m, alt.plan.evaluation, w) == pytest.approx(
        min(weighted_cost(m, p.evaluation, w) for p in feas))


# --- a stochastic ring: HiGHS presolve trouble, and big-M that must be clipped -------------------

def _stochastic_ring(n: int = 30):
    """Average cost on a ring: 'walk' is safe (risk 0), 'run' is quicker but risky; each move may
    slip one state further, so only the generic (clipped) occupation bound applies to y."""
    tr = []
    for i in range(n):
        a, b, c = f"s{i}", f"s{(i + 1) % n}", f"s{(i + 2) % n}"
        tr.append((a, "walk", {b: 0.9, c: 0.1}, {"time": 1.0}))
        tr.append((a, "run", {c: 0.9, b: 0.1}, {"time": 0.5, "risk": 1.0 if i % 3 else 0.2}))
    return build_mdp("average", {"s0": 1.0}, [QA("time", "standard", weight=1.0, unit="second"),
                                             QA("risk", "count", weight=1.0)], tr)


def test_best_value_survives_a_degenerate_lp_that_presolve_rejects():
    # The multichain dual LP for the risk alone has optimum 0 (walk everywhere); HiGHS's presolve
    # answered "Not Set" on it before lp.solve retried without presolve.
    m = _stochastic_ring()
    assert best_value(m, "risk") == pytest.approx(0.0, abs=1e-12)


def test_a_clipped_big_m_is_reported_as_not_proven():
    # HiGHS alone (auto used to stop here too; since issue 14 it hands the rest of its time to
    # the search, which proves it: see the last lines)
    m = _stochastic_ring()
    sol = optimal_plan(m)
    k = [Constraint("risk", 0.99 * sol.qa["risk"])]
    res = solve_constrained(m, k, weights={"risk": 0.1}, method="milp")
    assert res.status is SolveStatus.OPTIMAL and res.plan is not None
    assert res.plan.qa["risk"] <= 0.99 * sol.qa["risk"] + 1e-9
    assert not res.proven and "clipped" in res.message
    contrast = find_alternatives(m, AlternativeSettings(method="milp"))
    assert contrast.alternatives and all(not a.proven_optimal for a in contrast.alternatives)
    # ~16 s of the default 30 s on a quiet machine; a loaded one (CI beside other jobs) ran out of
    # it and answered unproven, which is not what this test is about: give the proof its time.
    auto = solve_constrained(m, k, weights={"risk": 0.1}, time_limit=300.0)
    assert auto.status is SolveStatus.OPTIMAL and auto.proven and auto.gap == 0.0
    assert auto.objective == pytest.approx(res.objective, rel=1e-7)


def test_branch_and_bound_proves_what_a_clipped_big_m_cannot():
    m = _stochastic_ring(14)
    k = [Constraint("risk", 0.99 * optimal_plan(m).qa["risk"])]
    milp_res = solve_constrained(m, k, weights={"risk": 0.1}, method="milp")
    assert not milp_res.proven
    res = solve_constrained(m, k, weights={"risk": 0.1}, method="branch")
    assert res.status is SolveStatus.OPTIMAL and res.proven and res.message == ""
    assert res.plan.qa["risk"] <= k[0].bound + 1e-9
    # same optimum (both exact); the search's objective is the plan's exact value
    assert res.objective == pytest.approx(milp_res.objective, rel=1e-7)
    assert res.objective == pytest.approx(weighted_cost(m, res.plan.evaluation, {"risk": 0.1}), rel=1e-12)


def test_unknown_method_is_a_model_error():
    with pytest.raises(OptionError, match="method 'simplex': use one of auto, branch, milp"):
        solve_constrained(_stochastic_ring(4), [Constraint("risk", 0.1)], method="simplex")


def test_stationary_distribution_of_a_chain_that_almost_never_visits_its_first_state():
    # a birth-death ring drifting up 9:1: pi_j ~ 9^j, so pi_0 / pi_20 ~ 1e-19 and pinning state 0
    # is singular in floating point (seen on a policy of the public pow model: all QAs valued 0)
    import scipy.sparse as sp
    from explainable_nav.core.policy import stationary
    n = 21
    P = np.zeros((n, n))
    for j in range(n):
        P[j, min(j + 1, n - 1)] += 0.9
        P[j, max(j - 1, 0)] += 0.1
    pi = stationary(sp.csr_matrix(P))
    expect = 9.0 ** np.arange(n)
    expect /= expect.sum()
    assert np.allclose(pi, expect, rtol=1e-6, atol=1e-300)
    assert abs(pi.sum() - 1.0) < 1e-12
