"""The constrained path search (core/constrained/paths.py): equal to the pre-issue-9 label search and to brute
force over every simple path on random graphs, and its time limit stops it with what it found."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import reference_paths
from explainable_nav.core.model import QA, build_mdp
from explainable_nav.core.constrained.paths import INFEASIBLE, Cut, constrained_path, to_goal
import explainable_nav.core.policy as policy_module
from explainable_nav.core.policy import Policy, evaluate, evaluate_path


@st.composite
def graphs(draw, max_states: int = 7, k: int | None = None):
    """A random MDP of deterministic moves (parallel moves, zero costs and cycles allowed) from
    s0 to the goal g, a path s0 -> ... -> g guaranteed, and 1-2 bounds between the least and
    the cheapest path's resources."""
    n = draw(st.integers(2, max_states))
    k = k or draw(st.integers(1, 2))
    names = [f"s{i}" for i in range(n)] + ["g"]
    value = st.sampled_from([0.0, 0.5, 1.0, 2.0, 3.0, 7.0])
    edges = [(names[i], names[i + 1]) for i in range(n)]  # the guaranteed path
    extra = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n)), max_size=3 * n))
    edges += [(names[a], names[b]) for a, b in extra if a != b]
    qas = [QA("c", "standard", weight=1.0)] + [QA(f"r{i}", "standard", weight=1.0) for i in range(k)]
    transitions = []
    for i, (a, b) in enumerate(edges):
        vals = {q.name: draw(value) for q in qas}
        transitions.append((a, f"to{b}#{i}", {b: 1.0}, vals))
    mdp = build_mdp("total", {"s0": 1.0}, qas, transitions, goals=["g"])
    frac = draw(st.lists(st.floats(0.0, 1.2), min_size=k, max_size=k))
    return mdp, np.array(frac)


def problem(mdp, frac):
    rows = np.arange(mdp.n_rows)
    cost = mdp.qa_values[:, 0].copy()
    res = mdp.qa_values[:, 1:].T.copy()
    src, dst = mdp.sa_state, mdp.P.indices
    lo = np.array([to_goal(mdp, src, dst, r)[mdp.state_index("s0")] for r in res])
    hi = res.sum(axis=1)
    return rows, cost, res, lo + frac * (hi - lo)


def simple_paths(mdp):
    """Every simple path s0 -> goal, as its rows in order."""
    dst, out = mdp.P.indices, []

    def walk(s, seen, rows):
        if mdp.goal[s]:
            out.append(np.array(rows, dtype=np.int64))
            return
        for row in mdp.rows(s):
            t = int(dst[row])
            if t not in seen:
                walk(t, seen | {t}, rows + [row])

    s0 = int(np.flatnonzero(mdp.initial)[0])
    walk(s0, {s0}, [])
    return out


def brute_force(mdp, cost, res, theta):
    """The least cost over every simple path s0 -> goal meeting the bounds (inf if none)."""
    return min((float(cost[p].sum()) for p in simple_paths(mdp) if np.all(res[:, p].sum(axis=1) <= theta + 1e-9)),
               default=np.inf)


def path_value(mdp, found, cost, res, theta):
    """The path's cost, after checking it is a start-to-goal chain of rows within the bounds."""
    s = int(np.flatnonzero(mdp.initial)[0])
    for row in found:
        assert mdp.sa_state[row] == s
        s = int(mdp.P.indices[row])
    assert mdp.goal[s]
    assert np.all(res[:, found].sum(axis=1) <= theta + 1e-9 * (1 + np.abs(theta)))
    return float(cost[found].sum())


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(graphs())
def test_equals_reference_and_brute_force(case):
    mdp, frac = case
    rows, cost, res, theta = problem(mdp, frac)
    new = constrained_path(mdp, rows, cost, res, theta)
    old = reference_paths.constrained_path(mdp, rows, cost, res, theta)
    truth = brute_force(mdp, cost, res, theta)
    if not np.isfinite(truth):
        assert isinstance(new, str) and new == INFEASIBLE and old == INFEASIBLE
        return
    assert not isinstance(new, (str, Cut)) and new is not None
    got = path_value(mdp, new, cost, res, theta)
    assert got == pytest.approx(truth, rel=1e-9, abs=1e-9)
    assert got == pytest.approx(path_value(mdp, old, cost, res, theta), rel=1e-9, abs=1e-9)


def lattice(side: int, seed: int = 0):
    """A side x side grid of two-way moves with random cost and resource: many Pareto labels."""
    rng = np.random.default_rng(seed)
    name = lambda i, j: f"{i},{j}"  # noqa: E731
    tr = []
    for i in range(side):
        for j in range(side):
            for di, dj in ((0, 1), (1, 0), (0, -1), (-1, 0)):
                a, b = i + di, j + dj
                if 0 <= a < side and 0 <= b < side and name(i, j) != name(side - 1, side - 1):
                    tr.append((name(i, j), f"to{a},{b}", {name(a, b): 1.0},
                               {"c": float(rng.integers(1, 100)), "r": float(rng.integers(1, 100))}))
    mdp = build_mdp("total", {"0,0": 1.0}, [QA("c", "standard"), QA("r", "standard")], tr,
                    goals=[name(side - 1, side - 1)])
    rows = np.arange(mdp.n_rows)
    return mdp, rows, mdp.qa_values[:, 0].copy(), mdp.qa_values[:, 1:].T.copy()


def test_lattice_equals_reference():
    mdp, rows, cost, res = lattice(12)
    lo = to_goal(mdp, mdp.sa_state, mdp.P.indices, res[0])[mdp.state_index("0,0")]
    for theta in (lo, lo * 1.05, lo * 1.3):
        new = constrained_path(mdp, rows, cost, res, np.array([theta]))
        old = reference_paths.constrained_path(mdp, rows, cost, res, np.array([theta]))
        assert path_value(mdp, new, cost, res, [theta]) == pytest.approx(
            path_value(mdp, old, cost, res, [theta]), rel=1e-12)


def two_bounds(side: int, frac: float, seed: int = 3):
    """A lattice with two resources (no Lagrangian shortcut: the labels do all the work), bounds
    a fraction ``frac`` of the way from each least to each unconstrained-cheapest value."""
    mdp, rows, cost, res = lattice(side, seed)
    res = np.vstack([res, np.roll(res[0], 7)])
    s = mdp.state_index("0,0")
    lo = np.array([to_goal(mdp, mdp.sa_state, mdp.P.indices, r)[s] for r in res])
    hi = np.array([r[constrained_path(mdp, rows, cost, r[None], [np.inf])].sum() for r in res])
    return mdp, rows, cost, res, lo + frac * (hi - lo)


def test_time_limit_stops_with_what_it_has():
    # A zero limit stops at the first check: a Cut whose bound is below the optimum and whose
    # path, if any, is feasible and no better than it.
    mdp, rows, cost, res, theta = two_bounds(20, 0.7)
    cut = constrained_path(mdp, rows, cost, res, theta, time_limit=0.0)
    assert isinstance(cut, Cut)
    best = path_value(mdp, constrained_path(mdp, rows, cost, res, theta), cost, res, theta)
    assert cut.bound <= best + 1e-9
    if cut.rows is not None:
        assert path_value(mdp, cut.rows, cost, res, theta) >= best - 1e-9


def test_a_search_that_cannot_finish_stops_at_its_limit():
    # This one needs ~1 minute of labels on this machine; given 0.3 s it stops and says so.
    import time

    mdp, rows, cost, res, theta = two_bounds(30, 0.5)
    t0 = time.perf_counter()
    cut = constrained_path(mdp, rows, cost, res, theta, time_limit=0.3)
    assert isinstance(cut, Cut)
    assert time.perf_counter() - t0 < 5.0  # the limit, not the minute the search would take
    if cut.rows is not None:
        assert path_value(mdp, cut.rows, cost, res, theta) >= cut.bound - 1e-9


def _policy_along(mdp, found):
    """The policy that follows ``found`` and takes each state's first row elsewhere."""
    rows = np.full(mdp.n_states, -1, dtype=np.int64)
    has = np.diff(mdp.sa_start) > 0
    rows[has] = mdp.sa_start[:-1][has]
    rows[mdp.sa_state[found]] = found
    return Policy(rows)


def _same_evaluation(a, b):
    assert a.qa == pytest.approx(b.qa, rel=1e-12, abs=1e-12)
    assert a.cost == pytest.approx(b.cost, rel=1e-12, abs=1e-12)
    assert a.events == b.events
    np.testing.assert_allclose(a.occupation, b.occupation, rtol=1e-12, atol=1e-12)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(graphs())
def test_path_evaluation_equals_the_chain_solve(case):
    # the path search's answer is evaluated without a chain solve: it must be evaluate()'s answer
    mdp, frac = case
    rows, cost, res, theta = problem(mdp, frac)
    found = constrained_path(mdp, rows, cost, res, theta)
    if isinstance(found, str) or found is None or isinstance(found, Cut):
        return
    policy = _policy_along(mdp, found)
    # the shortcut is taken on every simple path (the search's answers are simple)
    assert policy_module._follows_once(mdp, policy, np.asarray(found))
    _same_evaluation(evaluate_path(mdp, policy, found), evaluate(mdp, policy))


def test_path_evaluation_falls_back_where_the_shortcut_does_not_hold():
    # a stochastic move, a path the policy leaves, and a repeated state: evaluate()'s answer each time
    qas = [QA("t", "standard")]
    tr = [("s", "risky", {"g": 0.5, "s": 0.5}, {"t": 1.0}), ("s", "sure", {"a": 1.0}, {"t": 2.0}),
          ("a", "go", {"g": 1.0}, {"t": 1.0}), ("a", "back", {"s": 1.0}, {"t": 1.0})]
    m = build_mdp("total", {"s": 1.0}, qas, tr, goals=["g"])
    risky = Policy.from_actions(m, {"s": "risky", "a": "go"})
    e = evaluate_path(m, risky, np.array([m.row_of("s", "risky")]))
    assert e.qa["t"] == pytest.approx(2.0)  # 1 + 0.5 + 0.25 + ... visits, not one
    _same_evaluation(e, evaluate(m, risky))
    sure = Policy.from_actions(m, {"s": "sure", "a": "go"})
    left = evaluate_path(m, sure, np.array([m.row_of("s", "sure"), m.row_of("a", "back")]))
    assert not policy_module._follows_once(m, sure, np.array([m.row_of("s", "sure"), m.row_of("a", "back")]))
    _same_evaluation(left, evaluate(m, sure))
    assert left.qa["t"] == pytest.approx(3.0)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(graphs(), st.data())
def test_a_known_path_changes_where_the_search_starts_not_its_answer(case, data):
    # the caller's plan (feasible or not) seeds the incumbent and the hull; the answer is still
    # the brute-force optimum, and a simple path (the splices onto a tree are cut where they loop)
    mdp, frac = case
    rows, cost, res, theta = problem(mdp, frac)
    every = simple_paths(mdp)
    known = [every[data.draw(st.integers(0, len(every) - 1))] for _ in range(data.draw(st.integers(1, 2)))]
    found = constrained_path(mdp, rows, cost, res, theta, known=known)
    truth = brute_force(mdp, cost, res, theta)
    if not np.isfinite(truth):
        assert isinstance(found, str) and found == INFEASIBLE
        return
    assert path_value(mdp, found, cost, res, theta) == pytest.approx(truth, rel=1e-9, abs=1e-9)
    assert np.unique(mdp.sa_state[found]).size == len(found)


def test_path_of_follows_sure_moves_only():
    qas = [QA("t", "standard")]
    tr = [("s", "sure", {"a": 1.0}, {"t": 2.0}), ("s", "risky", {"g": 0.5, "s": 0.5}, {"t": 1.0}),
          ("a", "go", {"g": 1.0}, {"t": 1.0}), ("a", "back", {"s": 1.0}, {"t": 1.0})]
    m = build_mdp("total", {"s": 1.0}, qas, tr, goals=["g"])
    sure = Policy.from_actions(m, {"s": "sure", "a": "go"})
    assert policy_module.path_of(m, sure).tolist() == [m.row_of("s", "sure"), m.row_of("a", "go")]
    assert policy_module.path_of(m, Policy.from_actions(m, {"s": "risky", "a": "go"})) is None
    assert policy_module.path_of(m, Policy.from_actions(m, {"s": "sure", "a": "back"})) is None  # a loop


def test_every_phase_looks_at_the_clock():
    # One constraint: the bounds and the hull search come before any label. A limit already
    # spent stops right after the least-resource tree, with its path (feasible, no better than
    # the optimum) and a valid bound (the unconstrained optimum).
    mdp, rows, cost, res = lattice(12)
    lo = to_goal(mdp, mdp.sa_state, mdp.P.indices, res[0])[mdp.state_index("0,0")]
    theta = np.array([lo * 1.05])
    best = path_value(mdp, constrained_path(mdp, rows, cost, res, theta), cost, res, theta)
    cut = constrained_path(mdp, rows, cost, res, theta, time_limit=0.0)
    assert isinstance(cut, Cut) and cut.rows is not None
    assert res[0, cut.rows].sum() == pytest.approx(lo)  # the least-resource path
    assert path_value(mdp, cut.rows, cost, res, theta) >= best - 1e-9
    assert cut.bound == pytest.approx(to_goal(mdp, mdp.sa_state, mdp.P.indices, cost)[mdp.state_index("0,0")])
    assert cut.bound <= best + 1e-9
