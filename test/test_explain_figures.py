"""One set of figures: the CLI's ``--json``, the typed ``Explanation`` message and the words state
the same gains, losses and θ, under the total criterion and a patrol's long-run average (per round).

The per-round values are checked against an independent computation: the policy's Markov chain
solved densely with numpy (stationary distribution, then the frequency of a round's first step),
not the builder's ``per_round``.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from explainable_nav.cli import main
from explainable_nav.core.alternatives import find_alternatives
from explainable_nav.core.figures import contrast_figures, contrast_json
from explainable_nav.core.model import QA, build_mdp
from explainable_nav.core.results import Plan, SkipReason
from explainable_nav.navigation.builder import build, round_starts
from explainable_nav.navigation.explanation import explain, stated_figures
from explainable_nav.navigation.mission import load_mission_and_map
from explainable_nav.navigation.problem_context import ProblemContext
from explainable_nav.ros import messages, words
from explainable_nav_msgs.msg import Explanation

MISSIONS = sorted((Path(__file__).resolve().parents[1] / "config" / "missions").glob("*.yaml"))


def _cli_json(capsys: pytest.CaptureFixture, mission: Path) -> dict:
    assert main(["explain", "--mission", str(mission), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _per_round_by_chain(mdp, plan: Plan) -> dict[str, float]:
    """Long-run average per step / rounds per step, from the dense chain of the policy on the
    states it reaches: the stationary distribution by least squares (pi P = pi, sum pi = 1)."""
    rows = plan.policy.rows
    P = np.zeros((mdp.n_states, mdp.n_states))
    r = np.zeros((mdp.n_states, len(mdp.qa_names)))
    for s in np.flatnonzero(rows >= 0):
        P[s] = mdp.P[rows[s]].toarray().ravel()
        r[s] = mdp.qa_values[rows[s]]
    reach, frontier = set(np.flatnonzero(mdp.initial > 0)), list(np.flatnonzero(mdp.initial > 0))
    while frontier:
        for t in np.flatnonzero(P[frontier.pop()] > 0):
            if t not in reach:
                reach.add(t)
                frontier.append(t)
    idx = np.array(sorted(reach))
    Q = P[np.ix_(idx, idx)]
    A = np.vstack([Q.T - np.eye(len(idx)), np.ones(len(idx))])
    b = np.zeros(len(idx) + 1)
    b[-1] = 1.0
    pi = np.linalg.lstsq(A, b, rcond=None)[0]
    rps = float(pi @ (Q @ round_starts(mdp)[idx].astype(float)))
    return {q: float(pi @ r[idx, i]) / rps for i, q in enumerate(mdp.qa_names)}


def _numbers_after(text: str, phrase: str) -> list[float]:
    return [float(x) for x in re.findall(re.escape(phrase) + r" by ([0-9.]+)", text)]


@pytest.mark.parametrize("mission", MISSIONS, ids=lambda p: p.stem)
def test_json_message_and_words_state_the_same_figures(mission: Path, capsys: pytest.CaptureFixture) -> None:
    out = _cli_json(capsys, mission)
    m, nav = load_mission_and_map(mission)
    problem = build(nav, m)
    ex = explain(problem, style="paper")
    figures = stated_figures(problem, ex.contrast)
    msg = deserialize_message(serialize_message(
        messages.explanation_msg(ex.contrast, values=problem.values, cost=problem.cost)), Explanation)
    facts = words.facts_from_msg(msg, problem.mdp.qas, tolerance=ex.contrast.settings.tolerance, per=problem.per)

    assert len(out["alternatives"]) == len(msg.alternatives) == len(facts.alternatives) == len(ex.contrast.alternatives)
    sol = {v.name: v.value for v in msg.solution.qa}
    assert out["solution"]["qa"] == pytest.approx(sol, rel=1e-12)
    for j, wire, fa, a in zip(out["alternatives"], msg.alternatives, facts.alternatives, ex.contrast.alternatives):
        alt = {v.name: v.value for v in wire.plan.qa}
        # gains and losses are differences of the stated values, the same on all three paths
        expected_gains = {q: sol[q] - alt[q] for q in sol if sol[q] - alt[q] > 1e-6}
        expected_losses = {q: alt[q] - sol[q] for q in sol if alt[q] - sol[q] > 1e-6}
        assert j["gains"] == pytest.approx(expected_gains, rel=1e-9)
        assert j["losses"] == pytest.approx(expected_losses, rel=1e-9)
        assert {v.name: v.value for v in wire.gains} == pytest.approx(j["gains"], rel=1e-12)
        assert {v.name: v.value for v in wire.losses} == pytest.approx(j["losses"], rel=1e-12)
        assert dict(fa.gains) == pytest.approx(j["gains"], rel=1e-12)
        assert wire.threshold == pytest.approx(j["threshold"], rel=1e-12)
        # θ in stated units: the alternative meets it
        assert alt[a.improves] <= j["threshold"] + 1e-9
        if problem.per:  # a patrol: per round, checked against the chain solved independently
            assert out["solution"]["per"] == "patrol round"
            assert _per_round_by_chain(problem.mdp, ex.contrast.solution) == pytest.approx(sol, rel=1e-6, abs=1e-9)
            assert _per_round_by_chain(problem.mdp, a.plan) == pytest.approx(alt, rel=1e-6, abs=1e-9)
    for js, ws in zip(out["skipped"], msg.skipped):
        assert (js["qa"], js["reason"]) == (ws.qa, ws.reason)
        if js["reason"] == "infeasible":
            assert ws.threshold == pytest.approx(js["threshold"])
        else:
            assert js["threshold"] is None and ws.threshold == 0.0
    # the words: from the message as the explainer says them, the same as the CLI's text
    ctx = ProblemContext(plan_id=0, qas=problem.mdp.qas, tolerance=ex.contrast.settings.tolerance,
                         fastest=max(problem.domain.speeds), per=problem.per)
    assert words.explanation_text(msg, ctx, "paper") == out["explanation"] == ex.text
    # every "reduce the expected travel time by N" states the JSON's gain, rounded to a second
    if "travel_time" in {a.improves for a in ex.contrast.alternatives}:
        j = next(j for j in out["alternatives"] if j["improves"] == "travel_time")
        said = _numbers_after(out["explanation"], "reduce the expected travel time")
        assert said and abs(said[0] - j["gains"]["travel_time"]) <= 0.5 + 1e-9
    assert figures.solution.qa == pytest.approx(out["solution"]["qa"])


def test_the_patrol_gain_is_per_round_not_per_step(capsys: pytest.CaptureFixture) -> None:
    # The bug this file guards: --json printed the per-step gain (0.612) beside per-round values.
    patrol = next(p for p in MISSIONS if p.stem == "patrol")
    out = _cli_json(capsys, patrol)
    sol = out["solution"]
    for j in out["alternatives"]:
        for q, g in j["gains"].items():
            assert g == pytest.approx(sol["qa"][q] - j["qa"][q])
            per_step = sol["per_step"]["qa"][q] - j["per_step"]["qa"][q]
            assert not math.isclose(g, per_step, rel_tol=1e-3)


def _tiny():
    return build_mdp("total", {"s": 1.0}, [QA("t", "standard", weight=1.0), QA("r", "count", weight=5.0)],
                     goals=["g"], transitions=[("s", "fast", {"g": 1.0}, {"t": 2.0, "r": 0.1}),
                                               ("s", "safe", {"g": 1.0}, {"t": 5.0})])


def test_figures_rescale_theta_with_the_stated_values() -> None:
    c = find_alternatives(_tiny())
    raw = contrast_figures(c)
    doubled = contrast_figures(c, values=lambda p: ({k: 2 * v for k, v in p.qa.items()}, p.events))
    assert doubled.alternatives[0].threshold == pytest.approx(2 * raw.alternatives[0].threshold)
    assert doubled.alternatives[0].gains == pytest.approx({q: 2 * g for q, g in raw.alternatives[0].gains.items()})
    skipped = {s.qa: s for s in raw.skipped}
    assert skipped["t"].reason is SkipReason.ALREADY_BEST and skipped["t"].threshold is None
    j = contrast_json(raw)
    assert j["alternatives"][0]["threshold"] == pytest.approx(0.099)
    assert json.loads(json.dumps(j, allow_nan=False)) == j
