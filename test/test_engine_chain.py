"""core/chain.py: a transient chain's systems solved in its SCC order equal SuperLU's general
(COLAMD) solve, on every branch; and policy iteration built on it equals the one built on the
general LU and brute force on random small SSPs (improper policies, zero-cost cycles)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis import HealthCheck

from brute_force import policies
from explainable_nav.core import chain, solve
from explainable_nav.core.policy import chain_matrix
from explainable_nav.core.chain import BLOCK_LIMIT, solve_transient, solve_transient_lu, topological_order
from test_engine_properties import mdps


def random_chain(rng: np.random.Generator, k: int, cycle_size: int, self_loops: bool) -> sp.csr_matrix:
    """A transient chain on k states: edges to lower-numbered states (acyclic), plus cycles of
    ``cycle_size`` consecutive states (0: none) and self-loops; every row keeps some mass
    leaving it (at least 0.1 to 'outside'), so I - Q is nonsingular. States shuffled."""
    rows, cols, vals = [], [], []
    for i in range(k):
        succ = set(rng.choice(i, size=min(i, rng.integers(0, 4)), replace=False).tolist()) if i else set()
        if cycle_size > 1:
            base = i - i % cycle_size
            succ.add(base + (i - base + 1) % cycle_size if base + cycle_size <= k else i)
        if self_loops and rng.random() < 0.3:
            succ.add(i)
        succ = sorted(succ)
        if not succ:
            continue
        p = rng.dirichlet(np.ones(len(succ))) * rng.uniform(0.1, 0.9)
        rows += [i] * len(succ)
        cols += succ
        vals += p.tolist()
    perm = rng.permutation(k)
    return sp.csr_matrix((vals, (perm[rows], perm[cols])), shape=(k, k))


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / (1.0 + np.max(np.abs(b))))


@pytest.mark.parametrize("cycle_size", [0, 2, 3, BLOCK_LIMIT, BLOCK_LIMIT + 5])
@pytest.mark.parametrize("self_loops", [False, True])
@pytest.mark.parametrize("transpose", [False, True])
def test_scc_order_solve_equals_the_general_lu(cycle_size, self_loops, transpose):
    rng = np.random.default_rng(cycle_size * 4 + 2 * self_loops + transpose)
    for k in (1, 2, 7, 150, 400):
        Q = random_chain(rng, k, cycle_size, self_loops)
        b = rng.uniform(0, 5, k) * (rng.random(k) < 0.8)
        x = solve_transient(Q, b, transpose)
        ref = solve_transient_lu(Q, b, transpose)
        assert rel_err(x, ref) < 1e-10, (k, cycle_size)
        A = np.eye(k) - (Q.T if transpose else Q).toarray()
        assert rel_err(A @ x, b) < 1e-10


@pytest.mark.parametrize("cycle_size", [0, 3, BLOCK_LIMIT])
def test_acyclic_and_small_cycles_never_take_the_general_lu(monkeypatch, cycle_size):
    """The fast branches are really used: csgraph still numbers components sinks first (if a
    scipy release changed that, topological_order would return None and this would fail)."""
    def refuse(*_):
        raise AssertionError("fell back to the general LU")

    monkeypatch.setattr(chain, "solve_transient_lu", refuse)
    rng = np.random.default_rng(7)
    for k in (5, 300):
        Q = random_chain(rng, k, cycle_size, self_loops=True)
        found = topological_order(Q)
        assert found is not None
        order, sizes = found
        assert sizes.sum() == k and sorted(order.tolist()) == list(range(k))
        pos = np.empty(k, dtype=np.int64)
        pos[order] = np.arange(k)
        coo = Q.tocoo()
        block_end = np.repeat(np.cumsum(sizes), sizes)  # one past each position's component
        assert np.all(pos[coo.col] < block_end[pos[coo.row]])  # block lower triangular
        solve_transient(Q, np.ones(k))
        solve_transient(Q, np.ones(k), transpose=True)


def test_a_large_cycle_takes_the_general_lu(monkeypatch):
    calls = []
    real = chain.solve_transient_lu
    monkeypatch.setattr(chain, "solve_transient_lu", lambda *a: calls.append(1) or real(*a))
    Q = random_chain(np.random.default_rng(3), 200, BLOCK_LIMIT + 1, self_loops=False)
    solve_transient(Q, np.ones(200))
    assert calls


def test_an_unexpected_component_numbering_falls_back_to_the_general_lu(monkeypatch):
    """topological_order checks csgraph's numbering on every transition instead of trusting it."""
    Q = random_chain(np.random.default_rng(5), 50, 0, self_loops=False)
    real = chain.connected_components
    monkeypatch.setattr(chain, "connected_components", lambda *a, **k: (lambda n, lab: (n, lab.max() - lab))(*real(*a, **k)))
    assert topological_order(Q) is None
    b = np.arange(50.0)
    assert rel_err(solve_transient(Q, b), solve_transient_lu(Q, b)) < 1e-12


def test_empty_chain():
    assert solve_transient(sp.csr_matrix((0, 0)), np.zeros(0)).size == 0


def _lu_policy_values(mdp, policy, cost):
    """policy_values on SuperLU's general solve: the engine before the SCC order."""
    return solve_transient_lu(chain_matrix(mdp, policy), np.where(policy >= 0, cost[policy], 0.0))


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mdps(criterion="total"))
def test_policy_iteration_equals_the_general_lu_one_and_brute_force(m):
    """Random SSPs with cycles, self-loops, zero-cost rows (zero-cost cycles) and traps (improper
    policies): the optimal values and the policy are the same with either solver, and the cost
    is brute force's minimum."""
    cost = m.cost()
    pol, J = solve._policy_iteration_total(m, cost)
    real = solve.policy_values, solve.revalue
    try:  # the reference re-solves every step whole, by the general LU
        solve.policy_values = _lu_policy_values
        solve.revalue = lambda mdp, policy, cost, J, changed: _lu_policy_values(mdp, policy, cost)
        pol_lu, J_lu = solve._policy_iteration_total(m, cost)
    finally:
        solve.policy_values, solve.revalue = real
    assert np.array_equal(pol.rows, pol_lu.rows)
    assert rel_err(J, J_lu) < 1e-9
    start = m.initial @ J
    assert abs(start - min(c.evaluation.cost for c in policies(m))) <= 1e-9 * (1.0 + abs(start))


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mdps(criterion="total"), st.sampled_from([0.0, solve.REVALUE_SHARE, 1.0]))
def test_revalue_after_a_switch_equals_a_whole_solve(m, share):
    """From policy iteration's proper start to the optimal policy (both proper, differing on some
    states): the values re-solved on the changed states' ancestors only equal a whole solve,
    with the share forcing the ancestors' solve (1.0), the whole one (0.0) or the default."""
    cost = m.cost()
    rows = solve.cached_proper_rows(m)
    start = solve.proper_start(m, rows, cost)
    best = solve._policy_iteration_total(m, cost)[0].rows
    if not np.any(start >= 0):
        return
    changed = np.flatnonzero(start != best)
    real = solve.REVALUE_SHARE
    try:
        solve.REVALUE_SHARE = share
        J = solve.revalue(m, best, cost, solve.policy_values(m, start, cost), changed)
    finally:
        solve.REVALUE_SHARE = real
    assert rel_err(J, _lu_policy_values(m, best, cost)) < 1e-9
