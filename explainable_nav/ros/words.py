"""The words of the typed messages, as the explainer says them (no node, no I/O).

- ``Explanation`` message + :class:`~explainable_nav.navigation.problem_context.ProblemContext`
  -> :class:`ExplanationFacts` (what the verbaliser reads: every figure the message's own, none
  recomputed) -> the text (:func:`explanation_text`);
- a plan's route as the CLI writes it (:func:`describe_route`); on a lattice roadmap, or with the
  planner's regions layer, in regions and turns as the CLI's ``--regions`` does
  (:mod:`~explainable_nav.navigation.route_words`, called here on the context's positions).

Named like explain/words.py: words at two levels, that one a QA's words and number formats, this
one an explanation message's words, built on them.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping, Sequence

from explainable_nav.core.model import QA, ModelError
from explainable_nav.core.results import SkipReason, optimality_phrase
from explainable_nav.explain.facts import AlternativeFacts, ExplanationFacts, PlanFacts, SkippedFacts
from explainable_nav.navigation.lattice_facts import route_texts, with_sentence
from explainable_nav.navigation.policy_io import route_text
from explainable_nav.navigation.problem_context import ProblemContext
from explainable_nav.navigation.route_words import avoided_words
from explainable_nav_msgs import msg as xmsg


def _plan_facts(plan: "xmsg.Plan", describe: Callable[["xmsg.Plan"], str] | None) -> PlanFacts:
    return PlanFacts(qa={v.name: float(v.value) for v in plan.qa},
                     events={v.name: dict(zip(v.event_levels, map(float, v.event_values)))
                             for v in plan.qa if v.event_levels},
                     policy=describe(plan) if describe else "")


def facts_from_msg(msg: "xmsg.Explanation", qas: Sequence[QA], *, tolerance: float = 1e-6,
                   time_limit: float | None = None, describe: Callable[["xmsg.Plan"], str] | None = None,
                   per: str | None = None) -> ExplanationFacts:
    """What the verbaliser needs, from a typed explanation and the QA vocabulary.

    ``per``: the unit the message's long-run averages are stated in ("patrol round"), as
    :meth:`ExplanationFacts.from_contrast` takes it; None under the total criterion.

    Every figure is the message's own (gains, losses, an infeasible QA's θ): the planner computed
    them once (:func:`~explainable_nav.core.figures.contrast_figures`); nothing is recomputed here.
    """
    sol = _plan_facts(msg.solution, describe)
    alts = [AlternativeFacts(a.improves, _plan_facts(a.plan, describe),
                             {v.name: float(v.value) for v in a.gains}, {v.name: float(v.value) for v in a.losses},
                             optimality=optimality_phrase(a.proven_optimal, a.gap if math.isfinite(a.gap) else None))
            for a in msg.alternatives]
    skipped = []
    for s in msg.skipped:
        try:
            reason = SkipReason(s.reason)
        except ValueError:
            raise ModelError(f"explanation.skipped['{s.qa}']: unknown reason '{s.reason}'; known: "
                             f"{', '.join(r.value for r in SkipReason)}") from None
        threshold = float(s.threshold) if reason is SkipReason.INFEASIBLE else None
        skipped.append(SkippedFacts(qa=s.qa, reason=reason, detail=s.detail, threshold=threshold,
                                    time_limit=time_limit if reason is SkipReason.TIME_LIMIT else None))
    return ExplanationFacts(criterion=msg.criterion or "total", qas=tuple(qas), solution=sol,
                            alternatives=tuple(alts), skipped=tuple(skipped), per=per, tolerance=tolerance)



def describe_route(plan: "xmsg.Plan", fastest: float | None = None,
                   positions: Mapping[str, Sequence[float]] | None = None) -> str:
    """The route as the CLI writes it (:func:`~explainable_nav.navigation.policy_io.route_text`):
    legs at ``fastest`` speed ``=>``, slower ones ``->`` (``fastest`` None: the fastest speed this
    plan uses); with ``positions`` (a lattice roadmap) straight runs at one speed are one leg.
    """
    moves = [s for s in plan.policy if s.action_type == xmsg.PolicyStep.ACTION_MOVE_TO]
    if not plan.policy:
        return ""
    top = fastest if fastest is not None else max((s.speed for s in moves), default=0.0)
    return route_text(plan.policy[0].location, [(s.location, s.target, s.speed >= top) for s in moves], positions)



def route_ids(plan: "xmsg.Plan") -> list[str]:
    """The locations a plan's moves pass in order, the first included (a lattice route's points)."""
    moves = [s for s in plan.policy if s.action_type == xmsg.PolicyStep.ACTION_MOVE_TO]
    return [moves[0].location] + [s.target for s in moves] if moves else []


def place_describer(context: ProblemContext, msg: "xmsg.Explanation") -> Callable[["xmsg.Plan"], str]:
    """How the text refers to a plan of ``msg`` on a lattice or with regions: the CLI's words
    (:func:`~explainable_nav.navigation.lattice_facts.route_texts`: each route in regions and
    turns, an alternative also by how it differs from the solution's), from the message's routes
    and move speeds."""
    plans = [msg.solution] + [a.plan for a in msg.alternatives]
    moves = [[s for s in p.policy if s.action_type == xmsg.PolicyStep.ACTION_MOVE_TO] for p in plans]
    texts = route_texts(context.navmap, [route_ids(p) for p in plans], context.region_lookup(),
                        [[s.speed for s in m] for m in moves])
    by = {id(p): text for p, text in zip(plans, texts)}
    return lambda plan: by[id(plan)]


def told_in_places(context: ProblemContext, style: str) -> bool:
    """Whether the paper style tells routes in places (a lattice roadmap, or a regions layer)."""
    return style == "paper" and (context.lattice or bool(context.regions))


def explanation_text(msg: "xmsg.Explanation", context: ProblemContext, style: str = "paper") -> str:
    """The words of a typed explanation, as the explainer says them. Plans are referred to by their
    route (``paper``: on a lattice or with regions in regions and turns, with what the route keeps
    out of) or by the original's file names (``xplanning``)."""
    from explainable_nav.explain.verbalize import verbalize
    from explainable_nav.navigation.wording import NAV_WORDING

    refs = {id(msg.solution): "solnPolicy.json"}
    refs.update({id(a.plan): f"altPolicy{i}.json" for i, a in enumerate(msg.alternatives, 1)})
    places = told_in_places(context, style)
    if places:
        describe = place_describer(context, msg)
    else:
        positions = context.positions if context.lattice else None

        def describe(plan: Any) -> str:
            return refs.get(id(plan), "") if style == "xplanning" else describe_route(plan, context.fastest,
                                                                                       positions)

    facts = facts_from_msg(msg, context.qas, tolerance=context.tolerance, time_limit=context.time_limit,
                           describe=describe, per=context.per)
    text = verbalize(facts, style, wording=NAV_WORDING)
    if places and not context.per and msg.goal:  # a patrol's round has no single shortest way
        text = with_sentence(text, avoided_words(context.navmap, route_ids(msg.solution), context.region_lookup()))
    return text
