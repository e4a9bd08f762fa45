"""The public benchmark models of ../shared/benchmarks (QComp / QVBS, CC-BY 4.0): the engine's
weighted optimum equals Storm 2.0's value (that folder's README table, read at run time) to 1e-9
relative, and policy iteration's incremental re-solves (solve.revalue) give the same policy and
values as re-solving every step whole. Skipped when the folder is absent (a user's clone)."""

from __future__ import annotations

import numpy as np
import pytest

from explainable_nav.core import solve
from explainable_nav.core.mdp_file import load_mdp
from nav_helpers import shared_root

BENCHMARKS = shared_root() / "benchmarks"
pytestmark = pytest.mark.skipif(not (BENCHMARKS / "README.md").is_file(),
                                reason=f"the benchmark models are not at {BENCHMARKS} "
                                       "(set EXPLAINABLE_NAV_SHARED to the folder holding benchmarks/)")


def storm_values() -> dict[str, tuple[str, float]]:
    """{file: (criterion, Storm's weighted optimum)}, by the table's own header (a renamed column
    fails here, not as a silently empty parametrisation)."""
    if not (BENCHMARKS / "README.md").is_file():
        return {}
    lines = [[c.strip() for c in line.strip().strip("|").split("|")]
             for line in (BENCHMARKS / "README.md").read_text().splitlines() if line.startswith("|")]
    header = lines[0]
    crit, col = header.index("criterion"), header.index("weighted optimum")
    out = {cells[0]: (cells[crit], float(cells[col].replace(",", "")))
           for cells in lines[1:] if cells[0].endswith(".json")}
    assert len(out) == 3, f"expected the three models in {BENCHMARKS / 'README.md'}, found {sorted(out)}"
    return out


TABLE = storm_values()
TOTAL = sorted(name for name, (criterion, _) in TABLE.items() if criterion == "total")


@pytest.fixture(scope="module")
def models():
    loaded: dict = {}

    def get(name: str):
        if name not in loaded:  # each model is parsed once for the module's tests
            loaded[name] = load_mdp(BENCHMARKS / name).mdp
        return loaded[name]
    return get


@pytest.mark.parametrize("name", sorted(TABLE) or ["absent"])
def test_weighted_optimum_equals_storms(models, name):
    mdp, (criterion, value) = models(name), TABLE[name]
    assert mdp.criterion.value == criterion
    cost = solve.optimal_plan(mdp, time_limit=60).cost
    assert abs(cost - value) <= 1e-9 * abs(value), (name, cost, value)


@pytest.mark.parametrize("name", TOTAL or ["absent"])
def test_incremental_policy_iteration_equals_whole_re_solves(models, name, monkeypatch):
    mdp = models(name)
    cost = mdp.cost()
    calls = []
    real = solve.revalue
    monkeypatch.setattr(solve, "revalue", lambda *a: calls.append(a[-1].size) or real(*a))
    pol, J = solve._policy_iteration_total(mdp, cost)
    monkeypatch.setattr(solve, "revalue", lambda m, p, c, J, ch: solve.policy_values(m, p, c))
    pol_whole, J_whole = solve._policy_iteration_total(mdp, cost)
    assert calls, f"{name}: policy iteration stopped at its start, nothing re-solved"
    assert np.array_equal(pol.rows, pol_whole.rows)
    assert np.max(np.abs(J - J_whole)) <= 1e-9 * (1.0 + np.max(np.abs(J_whole)))
