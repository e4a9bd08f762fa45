"""Issue 14: a returned alternative never breaks its bound by exact evaluation, whatever the
solver's tolerance; every answer carries its gap to the best proven bound."""

from __future__ import annotations

import json

import pytest

from explainable_nav.core.alternatives import find_alternatives
from explainable_nav.core.constrained.methods import solve_constrained
from explainable_nav.core.model import QA, build_mdp
from explainable_nav.core.results import (METHODS, AlternativeSettings, Constraint, Improvement, SolveStatus,
                                          optimality_phrase, relative_gap)


def lossy_pair(scale: float) -> object:
    """Two states handing the robot back and forth (each step ends w.p. 0.5): 'fast' loses
    ``scale`` per step, 'safe' nothing but takes 5x the time. E[lost]: fast at both states
    2 x scale, fast at one 4/3 x scale. With scale 1e-3 the QA row's coefficients are tiny
    next to the flow rows (a badly scaled row, as `lost` of the QComp `pow` model)."""
    tr = []
    for s, o in (("s", "t"), ("t", "s")):
        tr += [(s, "fast", {"g": 0.5, o: 0.5}, {"time": 1.0, "lost": scale}),
               (s, "safe", {"g": 0.5, o: 0.5}, {"time": 5.0, "lost": 0.0})]
    return build_mdp("total", {"s": 1.0}, [QA("time", "standard", weight=1.0), QA("lost", "count", weight=1e-3)],
                     tr, goals=["g"])


@pytest.mark.parametrize("rel", [3e-7, 3e-5])
@pytest.mark.parametrize("method", METHODS)
def test_badly_scaled_bound_is_met_exactly(method, rel):
    # Before issue 14 HiGHS returned fast/fast (E[lost] = 2e-3 > theta by 6e-8) as "optimal":
    # its absolute feasibility tolerance on the tiny row; the search did too at rel 3e-7
    # (its check allowed 1e-9 absolute).
    m = lossy_pair(1e-3)
    theta = 2e-3 * (1 - rel)
    res = solve_constrained(m, [Constraint("lost", theta)], method=method)
    assert res.plan is not None
    assert res.plan.qa["lost"] <= theta
    assert res.plan.policy.as_dict(m) in ({"s": "fast", "t": "safe"}, {"s": "safe", "t": "fast"})
    assert res.plan.qa["lost"] == pytest.approx(4e-3 / 3)
    assert res.gap is not None and 0.0 <= res.gap


def test_alternative_on_badly_scaled_model_meets_theta_and_says_its_gap():
    m = lossy_pair(1e-3)
    s = AlternativeSettings(default_improvement=Improvement(relative=3e-5), method="milp")
    c = find_alternatives(m, s)
    (alt,) = [a for a in c.alternatives if a.improves == "lost"]
    assert alt.plan.qa["lost"] <= alt.threshold
    assert alt.gap is not None and alt.gap >= 0.0
    assert alt.optimality in ("proven optimal",) or alt.optimality.startswith("within ")


def test_every_method_reports_a_zero_gap_when_proven():
    m = lossy_pair(1.0)
    for method in METHODS:
        res = solve_constrained(m, [Constraint("lost", 1.9)], method=method)
        assert res.status is SolveStatus.OPTIMAL and res.proven
        assert res.gap is not None and res.gap <= 1e-6
        assert res.bound is not None and res.bound <= res.objective + 1e-9


@pytest.mark.parametrize("method", METHODS)
def test_out_of_time_answer_is_never_past_theta(method):
    # no time for HiGHS nor the search to repair anything: HiGHS's first answer breaks theta
    # (dropped, the message says by how much); auto still has the Lagrangian heuristic's policy
    m = lossy_pair(1e-3)
    theta = 2e-3 * (1 - 3e-5)
    res = solve_constrained(m, [Constraint("lost", theta)], method=method, time_limit=1e-6)
    assert res.plan is None or res.plan.qa["lost"] <= theta
    if method == "auto":
        assert res.status is SolveStatus.TIME_LIMIT and not res.proven
        assert res.plan.qa["lost"] <= theta
    if method == "milp" and res.plan is None:
        assert "breaks E[lost] <= theta" in res.message or res.status is SolveStatus.TIME_LIMIT
    if res.plan is not None and res.bound is not None:
        assert res.bound <= res.objective
        assert res.gap == pytest.approx(relative_gap(res.objective, res.bound))


def test_gap_words():
    assert optimality_phrase(True, 0.0) == "proven optimal"
    assert optimality_phrase(False, 0.0291) == "within 3 % of the best possible"
    assert optimality_phrase(False, 0.00123) == "within 0.2 % of the best possible"
    assert optimality_phrase(False, None) == "not proven optimal"
    assert relative_gap(10.0, None) is None
    assert relative_gap(10.0, 12.0) == 0.0  # a bound above the value (round-off) is no negative gap


def test_solve_json_has_the_gap(tmp_path):
    from explainable_nav.cli.solve import solve_report
    from explainable_nav.core.mdp_file import parse_mdp

    m = lossy_pair(1e-3)
    doc = {"criterion": "total", "initial": {"s": 1.0}, "goals": ["g"],
           "qas": [{"name": "time", "kind": "standard", "weight": 1.0},
                   {"name": "lost", "kind": "count", "weight": 1e-3}],
           "transitions": [{"state": s, "action": a, "next": {"g": 0.5, o: 0.5},
                            "qa": {"time": 1.0 if a == "fast" else 5.0, "lost": 1e-3 if a == "fast" else 0.0}}
                           for s, o in (("s", "t"), ("t", "s")) for a in ("fast", "safe")]}
    path = tmp_path / "m.json"
    path.write_text(json.dumps(doc))
    rep = solve_report(parse_mdp(json.loads(path.read_text())))
    assert rep["alternatives"], rep
    for a in rep["alternatives"]:  # proven ones say so; the others carry their gap
        if a["proven_optimal"]:
            assert "gap" not in a
        else:
            assert a["gap"] is None or a["gap"] >= 0.0
            assert a["optimality"] == "not proven optimal" or a["optimality"].startswith("within ")
    assert m.n_states
