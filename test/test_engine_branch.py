"""The branch-and-bound of core.constrained.branch, on its own (the MDP-level checks against brute force
are in test_engine_properties.py, with method='branch')."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from explainable_nav.core import lp
from explainable_nav.core.constrained.branch import MIN_GAP, OccupationLP, branch_and_bound, mixed_states


def one_state(c, q, theta):
    """One state, one action per entry of c, each straight to the goal: x_a sums to 1;
    q: one row of QA values per constraint E[q] <= theta."""
    c, q = np.asarray(c, float), np.atleast_2d(np.asarray(q, float))
    theta = np.atleast_1d(np.asarray(theta, float))
    n = c.size
    return OccupationLP(c, sp.csc_matrix(np.vstack([np.ones(n), q])), np.r_[1.0, np.full(theta.size, -lp.INF)],
                        np.r_[1.0, theta], np.zeros(n), np.full(n, lp.INF), np.zeros(n, int)), c, q


def pure(c, q, theta):
    q, theta = np.atleast_2d(q), np.atleast_1d(theta)

    def cands(z):
        return [(float(c[j]), int(j)) for j in np.flatnonzero(z > 1e-9) if np.all(q[:, j] <= theta + 1e-12)]
    return cands


def test_no_deterministic_choice_meets_the_bounds_is_infeasible():
    # a 50/50 mix meets both E[q1] <= 0.5 and E[q2] <= 0.5; neither action alone does
    occ, c, q = one_state([1.0, 2.0], [[1.0, 0.0], [0.0, 1.0]], [0.5, 0.5])
    r = branch_and_bound(occ, pure(c, q, [0.5, 0.5]))
    assert r.status == "infeasible" and r.best is None and r.nodes == 3  # root and both children


def test_randomised_optimum_is_branched_to_the_cheapest_pure_choice():
    occ, c, q = one_state([1.0, 2.0, 5.0], [3.0, 1.0, 0.0], 1.0)
    r = branch_and_bound(occ, pure(c, q, 1.0))
    assert (r.status, r.best, r.value) == ("optimal", 1, 2.0)
    assert r.bound <= r.value


def test_out_of_time_keeps_the_incumbent_and_reports_the_bound():
    occ, c, q = one_state([1.0, 2.0, 5.0], [3.0, 1.0, 0.0], 1.0)
    r = branch_and_bound(occ, pure(c, q, 1.0), incumbent=(5.0, 2), time_limit=0.0)
    assert r.status == "time_limit" and (r.best, r.value) == (2, 5.0)
    assert r.bound == -np.inf and "0 nodes" in r.message


def test_an_incumbent_that_attains_the_root_bound_ends_the_search():
    occ, c, q = one_state([1.0, 2.0], [0.0, 1.0], 1.0)  # the LP's optimum is action 0 itself
    r = branch_and_bound(occ, pure(c, q, 1.0))
    assert (r.status, r.best, r.nodes) == ("optimal", 0, 1)


def test_mixed_states_rank_x_mixing_before_y_only_mixing():
    # eq. 2 layout: x columns 0-3, y columns 4-7; states 0, 0, 1, 1
    state = np.array([0, 0, 1, 1])
    z = np.array([0.0, 0.0, 0.3, 0.2,   0.9, 0.8, 0.0, 0.0])  # state 0 mixes only in y (more flow)
    assert list(mixed_states(z, state, 4, True)) == [1, 0]
    assert list(mixed_states(z, state, 4, False)) == [1]  # without y, state 0 carries no flow


@pytest.mark.parametrize("gap", [1e-9, 1e-3])
def test_gap_is_never_finer_than_min_gap(gap):
    occ, c, q = one_state([1.0, 1.0 + 0.5 * MIN_GAP, 3.0], [2.0, 0.0, 0.0], 1.0)
    # the root LP mixes actions 0 and 1 at cost 1 + MIN_GAP / 4: within MIN_GAP of the incumbent
    r = branch_and_bound(occ, pure(c, q, 1.0), incumbent=(1.0 + 0.5 * MIN_GAP, 1), gap=gap)
    assert r.status == "optimal" and r.best == 1 and r.nodes == 1


def test_node_limit_stops_with_the_best_so_far():
    occ, c, q = one_state([1.0, 5.0], [3.0, 0.0], 1.0)
    r = branch_and_bound(occ, pure(c, q, 1.0), node_limit=1)
    # the root mixes 1/3 of action 0 with 2/3 of action 1 (cost 11/3); rounding finds action 1
    assert r.status == "node_limit" and r.nodes == 1 and (r.best, r.value) == (1, 5.0)
    assert r.bound == pytest.approx(11 / 3)
    assert branch_and_bound(occ, pure(c, q, 1.0)).status == "optimal"
