"""Average cost by iteration (core/average.py): on random multichain models it certifies a policy
whose exact value equals the LP's optimum, first and second objective, or it declines (None)."""

from __future__ import annotations

import numpy as np
import pytest

from explainable_nav.core.average import optimal_average
from explainable_nav.core.model import QA, build_mdp
from explainable_nav.core.policy import Policy, evaluate
from explainable_nav.core.solve import _multichain_lp


def multichain(n: int, seed: int):
    """Random model with absorbing traps and ties (integer costs), so that several recurrent
    classes and several optimal policies exist."""
    rng = np.random.default_rng(seed)
    tr = []
    for s in range(n):
        for a in range(int(rng.integers(1, 4))):
            if s % 5 == 0 and a == 0:
                nxt = {f"s{s}": 1.0}  # a trap
            else:
                k = int(rng.integers(1, 3))
                ts = rng.choice(n, k, replace=False)
                p = rng.dirichlet(np.ones(k))
                nxt = {f"s{t}": float(q) for t, q in zip(ts, p)}
            tr.append((f"s{s}", f"a{a}", nxt, {"x": float(rng.integers(0, 4)), "y": float(rng.integers(0, 4))}))
    init = {f"s{s}": 1.0 / n for s in range(n)}
    return build_mdp("average", init, [QA("x", "standard"), QA("y", "standard")], tr)


@pytest.mark.parametrize("seed", range(25))
def test_iteration_equals_the_lp(seed):
    mdp = multichain(30 + seed, seed)
    cost = mdp.qa_values[:, 0].astype(float)
    rows = optimal_average(mdp, cost)
    assert rows is not None
    lp = _multichain_lp(mdp, cost)
    ours, theirs = evaluate(mdp, Policy(rows)).qa["x"], evaluate(mdp, lp).qa["x"]
    assert ours == pytest.approx(theirs, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("seed", range(25))
def test_second_objective_keeps_the_first_optimal(seed):
    mdp = multichain(30 + seed, 100 + seed)
    x, y = mdp.qa_values[:, 0].astype(float), mdp.qa_values[:, 1].astype(float)
    rows = optimal_average(mdp, x, secondary=y)
    assert rows is not None
    best_x = evaluate(mdp, _multichain_lp(mdp, x)).qa["x"]
    got = evaluate(mdp, Policy(rows)).qa
    assert got["x"] == pytest.approx(best_x, rel=1e-9, abs=1e-12)
    # no worse in y than the first pass alone
    first = evaluate(mdp, Policy(optimal_average(mdp, x))).qa
    assert got["y"] <= first["y"] + 1e-9


def test_a_limit_too_short_declines():
    mdp = multichain(300, 7)
    assert optimal_average(mdp, mdp.qa_values[:, 0].astype(float), time_limit=0.0) is None
