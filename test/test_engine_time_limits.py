"""Every unbounded-looking solve honours its time limit and says what was cut short: the
average-cost LP (solution and best value), and find_alternatives as a whole."""

from __future__ import annotations

import time

import numpy as np
import pytest

from explainable_nav.core.alternatives import find_alternatives
from explainable_nav.core.model import QA, build_mdp
from explainable_nav.core.results import AlternativeSettings
from explainable_nav.core.solve import TimeLimitReached, best_value, optimal_plan


def random_average(n: int, seed: int = 0):
    """A random multichain average-cost MDP, 3 actions per state with 3 successors each: big
    enough that its LP cannot finish in a millisecond."""
    rng = np.random.default_rng(seed)
    qas = [QA("a", "standard"), QA("b", "standard")]
    tr = []
    for s in range(n):
        for a in range(3):
            nxt = rng.choice(n, 3, replace=False)
            p = rng.dirichlet(np.ones(3))
            tr.append((f"s{s}", f"a{a}", {f"s{t}": float(q) for t, q in zip(nxt, p)},
                       {"a": float(rng.uniform(0, 5)), "b": float(rng.uniform(0, 5))}))
    return build_mdp("average", {"s0": 1.0}, qas, tr)


def test_average_lp_stops_at_its_limit_and_says_so():
    mdp = random_average(3000)
    t0 = time.perf_counter()
    with pytest.raises(TimeLimitReached, match="did not finish within 0.001 s"):
        optimal_plan(mdp, time_limit=0.001)
    with pytest.raises(TimeLimitReached):
        best_value(mdp, "a", time_limit=0.001)
    assert time.perf_counter() - t0 < 20  # the limit (plus HiGHS's set-up), not the full solves


def test_best_value_cut_short_is_not_cached():
    mdp = random_average(40, seed=1)
    with pytest.raises(TimeLimitReached):
        best_value(mdp, "a", time_limit=1e-9)
    assert np.isfinite(best_value(mdp, "a"))  # a later call with time solves it


def test_find_alternatives_goes_on_when_a_best_value_is_cut_short():
    # A tiny limit: every best-value LP and constrained solve is cut short; each QA is then
    # skipped with a reason or gets an unproven alternative, never an unbounded run.
    mdp = random_average(40, seed=2)
    solution = optimal_plan(mdp)
    t0 = time.perf_counter()
    c = find_alternatives(mdp, AlternativeSettings(time_limit=1e-6), solution=solution)
    assert time.perf_counter() - t0 < 10  # unlimited, the branch-and-bound runs far longer on some QAs
    assert sorted([a.improves for a in c.alternatives] + [s.qa for s in c.skipped]) == ["a", "b"]
    assert all(a.improves in a.gains for a in c.alternatives)
