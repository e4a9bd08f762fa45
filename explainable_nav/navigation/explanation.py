"""One navigation explanation end to end: solve, find alternatives, state the facts, say them.

Shared by the CLI, the benchmark and the ROS shell so all three say the same thing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from explainable_nav.core.results import Contrast, Plan
from explainable_nav.navigation.builder import NavProblem
from explainable_nav.navigation.policy_io import describe_route, plan_steps


@dataclass(frozen=True)
class NavExplanation:
    problem: NavProblem
    contrast: Contrast
    facts: Any  # explain.facts.ExplanationFacts, or None when the verbaliser is absent
    text: str | None


def contrast_for(problem: NavProblem, order: tuple[str, ...] | None = None) -> Contrast:
    """The solution and its alternatives, explored in ``order`` (default: the profile's)."""
    from explainable_nav.core.alternatives import find_alternatives

    if problem.rounds is not None:  # a patrol on the round graph: its own exact search
        from explainable_nav.navigation.rounds import round_contrast

        return round_contrast(problem.rounds, problem.settings(order))
    return find_alternatives(problem.mdp, problem.settings(order))


def policy_references(contrast: Contrast, style: str) -> Callable[[Plan], str]:
    """How a text refers to a plan: the original's file names (``xplanning``) or the route."""
    names = {id(contrast.solution): "solnPolicy.json"}
    for i, a in enumerate(contrast.alternatives, 1):
        names[id(a.plan)] = f"altPolicy{i}.json"
    if style == "xplanning":
        return lambda plan: names.get(id(plan), "")
    return lambda plan: describe_route(contrast.mdp, plan.policy)


def explain(problem: NavProblem, order: tuple[str, ...] | None = None, style: str = "paper",
            contrast: Contrast | None = None) -> NavExplanation:
    """Solve, contrast and (when the verbaliser is installed) put it in words."""
    contrast = contrast or contrast_for(problem, order)
    try:
        from explainable_nav.explain.facts import ExplanationFacts
        from explainable_nav.explain.verbalize import verbalize
        from explainable_nav.navigation.wording import NAV_WORDING
    except ImportError:
        return NavExplanation(problem, contrast, None, None)
    facts = ExplanationFacts.from_contrast(contrast, values=problem.values, per=problem.per,
                                           describe=policy_references(contrast, style))
    return NavExplanation(problem, contrast, facts, verbalize(facts, style=style, wording=NAV_WORDING))


def plan_json(problem: NavProblem, plan: Plan) -> dict:
    """``{"qa", "events", "cost", "policy"}``; a patrol's values and cost are per round (the
    raw per-step averages under ``"per_step"``)."""
    qa, events = problem.values(plan)
    out: dict[str, Any] = {"qa": qa, "events": events, "cost": problem.cost(plan),
                           "policy": plan_steps(problem.mdp, plan.policy)}
    if problem.per:
        out["per"] = problem.per
        out["per_step"] = {"qa": dict(plan.qa), "events": {k: dict(v) for k, v in plan.events.items()},
                           "cost": plan.cost}
    return out


def explanation_json(ex: NavExplanation) -> dict:
    c, p = ex.contrast, ex.problem
    alts = []
    for a in c.alternatives:
        d = plan_json(p, a.plan)
        d["improves"] = a.improves
        d["gains"] = dict(a.gains)
        d["losses"] = dict(a.losses)
        alts.append(d)
    out = {"mission": {"kind": p.mission.kind, "start": p.mission.start, "goal": p.mission.goal,
                       "waypoints": list(p.mission.waypoints), "map": p.nav.name,
                       "criterion": p.mdp.criterion.value},
           "order": list(c.settings.order or p.order),
           "solution": plan_json(p, c.solution), "alternatives": alts,
           "skipped": [{"qa": s.qa, "reason": s.reason.value, "detail": s.detail} for s in c.skipped]}
    if ex.text is not None:
        out["explanation"] = ex.text
    return out
