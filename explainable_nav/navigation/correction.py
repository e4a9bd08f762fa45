"""The user picks a plan ("I would rather you took that one"): which plan, and what the robot says.

Shared by the CLI (``explainable-nav prefer``) and the ROS shell so both pick and say the same.
A choice is an alternative of the last explanation, by the QA it improves or by its number
(1 = the first alternative), or a route (a list of locations, the cheapest plan along it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from explainable_nav.core.inverse import Correction, infer_weights, plans_that_change
from explainable_nav.core.limits import clip
from explainable_nav.core.model import MDP, ModelError
from explainable_nav.core.policy import Policy
from explainable_nav.core.results import Contrast, Plan
from explainable_nav.core.solve import optimal_policy
from explainable_nav.explain.verbalize import correction_text
from explainable_nav.navigation.builder import NavProblem
from explainable_nav.navigation.wording import NAV_WORDING
from explainable_nav.navigation.policy_io import describe_route, plan_steps


@dataclass(frozen=True)
class NavCorrection:
    correction: Correction
    chosen: Plan
    text: str | None  # None when the verbaliser is not installed
    changed: tuple[int, ...] | None = None  # earlier plans (indices into the history) that would change


def choose(contrast: Contrast, choice: str | int) -> Plan:
    """The alternative named by ``choice``: a QA it improves ("intrusiveness") or its number (1-based)."""
    alts = contrast.alternatives
    if not alts:
        raise ModelError("choose: the plan has no alternatives to choose from")
    text = str(choice).strip()
    if text.lstrip("-").isdigit():
        # int() refuses 4,300 digits and more; any number that long is out of range anyway
        n = int(text) if len(text) <= 20 else None
        if n is None or not 1 <= n <= len(alts):
            raise ModelError(f"choose: alternative {clip(text)} does not exist; give 1..{len(alts)} or a QA in "
                             f"{', '.join(a.improves for a in alts)}")
        return alts[n - 1].plan
    for a in alts:
        if a.improves == text:
            return a.plan
    raise ModelError(f"choose: no alternative improves '{clip(text)}'; give one of "
                     f"{', '.join(a.improves for a in alts)} or a number 1..{len(alts)}")


def route_policy(mdp: MDP, route: Sequence[str]) -> Policy:
    """The cheapest plan (under the MDP's weights) that visits exactly ``route``'s locations in order."""
    route = [str(r) for r in route]
    if len(route) < 2:
        raise ModelError("route: give at least two locations, the start first")
    if len(set(route)) != len(route):
        raise ModelError("route: a location repeats; a plan passes each location once")
    legs = set(zip(route, route[1:]))
    locs = {s.attrs.get("location") for s in mdp.states}
    unknown = [r for r in route if r not in locs]
    if unknown:
        raise ModelError(f"route: unknown location '{unknown[0]}'")
    cost = mdp.cost()
    off_route = np.array([a.attrs.get("type") == "moveTo" and
                          (mdp.states[s].attrs.get("location"), a.attrs.get("target")) not in legs
                          for s, a in zip(mdp.sa_state, mdp.actions)])
    # a move off the route costs more than any plan along it, so the cheapest plan stays on it
    policy = optimal_policy(mdp, np.where(off_route, cost + 1e6 * (1.0 + cost.sum()), cost))
    visited = [st["location"] for st in plan_steps(mdp, policy) if st["action"] == "moveTo"]
    targets = [st["target"] for st in plan_steps(mdp, policy) if st["action"] == "moveTo"]
    if not visited or [visited[0], *targets] != route:
        raise ModelError(f"route: {' -> '.join(route)} is not a way from the start to the goal along corridors")
    return policy


def correct(problem: NavProblem, policy: Policy, history: Sequence[tuple[MDP, Policy]] | None = None,
            history_names: Sequence[str] | None = None) -> NavCorrection:
    """Infer the new weights that make ``policy`` the plan and say what changed; with ``history``
    (earlier plans of this run), also which of them the new weights would change."""
    corr = infer_weights(problem.mdp, policy)
    chosen = corr.plan
    changed = None
    if history is not None and corr.ok:
        prices = prices_of(problem, dict(corr.weights))
        changed = tuple(plans_that_change(history, prices, per_unit=True))
    blocker = f"the route {describe_route(problem.mdp, corr.blocker.policy)}" if corr.blocker else "another plan"
    names = None
    if changed is not None:
        names = [history_names[i] if history_names else str(i + 1) for i in changed]
    return NavCorrection(corr, chosen, correction_text(problem.mdp.qas, corr, blocker=blocker, changed=names, wording=NAV_WORDING),
                         changed)


def prices_of(problem: NavProblem, weights: dict[str, float]) -> dict[str, float]:
    """Dollars (cost units) per unit of each QA: weight / scale, what the planner's cost.* hold."""
    return {q.name: float(weights[q.name]) / q.scale for q in problem.mdp.qas}


def correction_json(problem: NavProblem, nc: NavCorrection) -> dict[str, Any]:
    from explainable_nav.navigation.explanation import plan_json

    c = nc.correction
    out: dict[str, Any] = {
        "status": c.status, "reference": c.reference, "distance": c.distance,
        "previous": dict(c.previous), "weights": dict(c.weights),
        "previous_prices": prices_of(problem, dict(c.previous)), "prices": prices_of(problem, dict(c.weights)),
        "planner_agrees": c.planner_agrees, "chosen": plan_json(problem, nc.chosen),
        "blocker": plan_json(problem, c.blocker) if c.blocker else None, "dominated": c.dominated,
        "detail": c.detail}
    if nc.text is not None:
        out["text"] = nc.text
    return out
