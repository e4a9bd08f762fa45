"""One navigation explanation end to end: solve, find alternatives, state the facts, say them.

Shared by the CLI, the benchmark and the ROS shell so all three say the same thing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from explainable_nav.core.figures import ContrastFigures, contrast_figures, contrast_json
from explainable_nav.core.results import Contrast, Plan
from explainable_nav.navigation.builder import NavProblem
from explainable_nav.navigation.policy_io import describe_route, plan_steps


@dataclass(frozen=True)
class NavExplanation:
    problem: NavProblem
    contrast: Contrast
    facts: Any  # explain.facts.ExplanationFacts, or None when the verbaliser is absent
    text: str | None
    figures: ContrastFigures | None = None  # None: computed from the contrast when asked


def stated_figures(problem: NavProblem, contrast: Contrast) -> ContrastFigures:
    """Every figure of ``contrast`` in the units the explanation states (a patrol: per round)."""
    return contrast_figures(contrast, problem.values, problem.cost, per=problem.per)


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
            contrast: Contrast | None = None, regions: Any = None) -> NavExplanation:
    """Solve, contrast and (when the verbaliser is installed) put it in words.

    On a lattice roadmap, or given ``regions`` (:class:`~explainable_nav.navigation.regions.Regions`),
    the paper style tells routes in words and intrusiveness in metres
    (:mod:`~explainable_nav.navigation.lattice_facts`)."""
    contrast = contrast or contrast_for(problem, order)
    figures = stated_figures(problem, contrast)
    try:
        from explainable_nav.explain.facts import ExplanationFacts
        from explainable_nav.explain.verbalize import verbalize
        from explainable_nav.navigation.wording import LATTICE_WORDING, NAV_WORDING
    except ImportError:
        return NavExplanation(problem, contrast, None, None, figures)
    from explainable_nav.navigation import lattice_facts as lf

    lattice = style == "paper" and lf.is_lattice(problem.nav)
    words = style == "paper" and (lattice or regions is not None)
    told = figures
    if lattice:  # the words' intrusiveness is in metres; the message and the JSON keep the counts
        def values(plan: Plan) -> tuple[dict, dict]:
            qa, events = problem.values(plan)
            return qa, lf.metre_events(problem, plan, events)
        told = contrast_figures(contrast, values, problem.cost, per=problem.per)
    describe = lf.describer(problem, contrast, regions) if words else policy_references(contrast, style)
    facts = ExplanationFacts.from_contrast(contrast, per=problem.per, describe=describe, figures=told)
    text = verbalize(facts, style=style, wording=LATTICE_WORDING if lattice else NAV_WORDING)
    if words:
        text = lf.with_sentence(text, lf.avoided_sentence(problem, contrast, regions))
    return NavExplanation(problem, contrast, facts, text, figures)


def plan_json(problem: NavProblem, plan: Plan) -> dict:
    """``{"qa", "events", "cost", "policy"}``; a patrol's values and cost are per round (the
    raw per-step averages under ``"per_step"``)."""
    qa, events = problem.values(plan)
    return {"qa": qa, "events": events, "cost": problem.cost(plan), **_plan_extras(problem, plan)}


def _plan_extras(problem: NavProblem, plan: Plan) -> dict[str, Any]:
    out: dict[str, Any] = {"policy": plan_steps(problem.mdp, plan.policy)}
    if problem.per:
        out["per"] = problem.per
        out["per_step"] = {"qa": dict(plan.qa), "events": {k: dict(v) for k, v in plan.events.items()},
                           "cost": plan.cost}
    return out


def explanation_json(ex: NavExplanation) -> dict:
    """The CLI's ``explain --json``: :func:`~explainable_nav.core.figures.contrast_json` of the
    stated figures (the ones the text and the message state), with each plan's steps."""
    c, p = ex.contrast, ex.problem
    body = contrast_json(ex.figures or stated_figures(p, c))
    body["solution"].update(_plan_extras(p, c.solution))
    for d, a in zip(body["alternatives"], c.alternatives):
        d.update(_plan_extras(p, a.plan))
    out = {"mission": {"kind": p.mission.kind, "start": p.mission.start, "goal": p.mission.goal,
                       "waypoints": list(p.mission.waypoints), "map": p.nav.name,
                       "criterion": p.mdp.criterion.value},
           "order": list(c.settings.order or p.order), **body}
    if ex.text is not None:
        out["explanation"] = ex.text
    return out
