"""The user picks a plan ("I would rather you took that one"): which plan, and what the robot says.

Shared by the CLI (``explainable-nav prefer``) and the ROS shell so both pick and say the same.
A choice is an alternative of the last explanation, by the QA it improves or by its number
(1 = the first alternative), or a route (a list of locations, the cheapest plan along it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from explainable_nav.core.cache import memo
from explainable_nav.core.inverse.infer import Correction, infer_weights, plans_that_change
from explainable_nav.core.limits import clip
from explainable_nav.core.model import MDP
from explainable_nav.core.policy import Policy
from explainable_nav.core.results import Contrast, Plan
from explainable_nav.core.solve import optimal_policy
from explainable_nav.errors import PreferenceError
from explainable_nav.explain.correction_words import correction_text
from explainable_nav.navigation.builder import NavProblem
from explainable_nav.navigation.wording import NAV_WORDING
from explainable_nav.navigation.policy_io import plan_steps
from explainable_nav.navigation.lattice_facts import is_lattice
from explainable_nav.navigation.lattice_pictures import is_large
from explainable_nav.navigation.route_words import difference_words


@dataclass(frozen=True)
class NavCorrection:
    correction: Correction
    chosen: Plan
    text: str | None  # None when the verbaliser is not installed
    changed: tuple[int, ...] | None = None  # earlier plans (indices into the history) that would change
    # impossible: the rivals and the nearest supported plan named by how they differ from the chosen one
    rival_names: tuple[str, ...] = ()
    nearest_name: str | None = None


def choose(contrast: Contrast, choice: str | int) -> Plan:
    """The alternative named by ``choice``: a QA it improves ("intrusiveness") or its number (1-based)."""
    alts = contrast.alternatives
    if not alts:
        raise PreferenceError("choose: the plan has no alternatives to choose from")
    text = str(choice).strip()
    if text.lstrip("-").isdigit():
        # int() refuses 4,300 digits and more; any number that long is out of range anyway
        n = int(text) if len(text) <= 20 else None
        if n is None or not 1 <= n <= len(alts):
            raise PreferenceError(f"choose: alternative {clip(text)} does not exist; give 1..{len(alts)} or a QA in "
                             f"{', '.join(a.improves for a in alts)}")
        return alts[n - 1].plan
    for a in alts:
        if a.improves == text:
            return a.plan
    raise PreferenceError(f"choose: no alternative improves '{clip(text)}'; give one of "
                     f"{', '.join(a.improves for a in alts)} or a number 1..{len(alts)}")


def route_policy(mdp: MDP, route: Sequence[str]) -> Policy:
    """The cheapest plan (under the MDP's weights) that visits exactly ``route``'s locations in order."""
    route = [str(r) for r in route]
    if len(route) < 2:
        raise PreferenceError("route: give at least two locations, the start first")
    if len(set(route)) != len(route):
        raise PreferenceError("route: a location repeats; a plan passes each location once")
    legs = set(zip(route, route[1:]))
    locs = {s.attrs.get("location") for s in mdp.states}
    unknown = [r for r in route if r not in locs]
    if unknown:
        raise PreferenceError(f"route: unknown location '{unknown[0]}'")
    cost = mdp.cost()
    off_route = np.array([a.attrs.get("type") == "moveTo" and
                          (mdp.states[s].attrs.get("location"), a.attrs.get("target")) not in legs
                          for s, a in zip(mdp.sa_state, mdp.actions)])
    # a move off the route costs more than any plan along it, so the cheapest plan stays on it
    policy = optimal_policy(mdp, np.where(off_route, cost + 1e6 * (1.0 + cost.sum()), cost))
    visited = [st["location"] for st in plan_steps(mdp, policy) if st["action"] == "moveTo"]
    targets = [st["target"] for st in plan_steps(mdp, policy) if st["action"] == "moveTo"]
    if not visited or [visited[0], *targets] != route:
        raise PreferenceError(f"route: {' -> '.join(route)} is not a way from the start to the goal along corridors")
    return policy


def correct(problem: NavProblem, policy: Policy, history: Sequence[tuple[MDP, Policy]] | None = None,
            history_names: Sequence[str] | None = None, applied: bool = True,
            planned: Policy | None = None) -> NavCorrection:
    """Infer the new weights that make ``policy`` the plan and say what changed; with ``history``
    (earlier plans of this run), also which of them the new weights would change; ``applied``
    False (a dry run): the words say what would change. ``planned``: the planner's plan under the
    problem's own weights when already solved (the explanation's), so it is not solved again."""
    corr = infer_weights(problem.mdp, policy, known=[(planned, None)] if planned is not None else ())
    chosen = corr.plan
    changed = None
    if history is not None and corr.ok:
        prices = prices_of(problem, dict(corr.weights))
        changed = tuple(plans_that_change(history, prices, per_unit=True))
    mdp = problem.mdp
    # the builder's top speed, rather than _legs' scan of a million actions' attributes (1 s at 100k)
    memo(mdp, FASTEST, lambda: max(problem.domain.speeds))
    mine = _legs(mdp, policy) if corr.status == "impossible" else None
    # a map read by its names keeps them; one drawn as a picture (or a lattice) is told by positions
    pos = location_position(problem) if is_large(problem.nav) or is_lattice(problem.nav) else None
    blocker = "another plan"
    if corr.blocker is not None and not corr.rivals:  # said only when no rival is
        blocker = route_difference(mdp, corr.blocker.policy, policy, mine, pos)
    names = None
    if changed is not None:
        names = [history_names[i] if history_names else str(i + 1) for i in changed]
    rivals = [route_difference(mdp, r.policy, policy, mine, pos) for r in corr.rivals]
    nearest = route_difference(mdp, corr.nearest.policy, policy, mine, pos) if corr.nearest is not None else None
    text = correction_text(mdp.qas, corr, blocker=blocker, changed=names, wording=NAV_WORDING, rivals=rivals,
                           nearest=nearest, applied=applied)
    return NavCorrection(corr, chosen, text, changed, tuple(rivals), nearest)


def location_position(problem: NavProblem) -> Callable[[str], tuple[float, float]]:
    """A location id's map position (m)."""
    nav = problem.nav

    def pos(i: str) -> tuple[float, float]:
        loc = nav.location(i)
        return (loc.x, loc.y)
    return pos


# The memo key of the MDP's top speed (a move at it is written "=>").
FASTEST = "fastest_speed"
# Up to this many locations where two routes differ are named; more are counted.
_NAMED = 3


def route_difference(mdp: MDP, policy: Policy, chosen: Policy, chosen_legs: list | None = None,
                     pos: Callable[[str], tuple[float, float]] | None = None) -> str:
    """A plan named by how its route differs from the chosen one's, not by its hundreds of
    locations: "the route that leaves yours after l5_3 and rejoins it at l9_8, through l6_3 and
    l7_3 instead of l5_4, l5_5 and l6_5", "your route at other speeds (full speed on 3 more
    corridors)". ``chosen_legs``: the chosen plan's :func:`_legs`, if already known. ``pos``: a
    location's position (m); with it a difference of more than a few locations is told as the
    explanation tells an alternative on a large map (route_words.difference_words): "the route
    that leaves yours at (84, 74), keeps about 6 m north-east of it for 182 m and rejoins it at
    (170, 172)"."""
    a, b = chosen_legs if chosen_legs is not None else _legs(mdp, chosen), _legs(mdp, policy)
    la, lb = [a[0][0], *(t for _, t, _ in a)] if a else [], [b[0][0], *(t for _, t, _ in b)] if b else []
    if la == lb:
        more = sum(f for *_, f in b) - sum(f for *_, f in a)
        if more == 0:
            return "your route at other speeds"
        n = abs(more)
        return (f"your route at other speeds (full speed on {n} {'more' if more > 0 else 'fewer'} "
                f"{'corridor' if n == 1 else 'corridors'})")
    i = 0
    while i < min(len(la), len(lb)) and la[i] == lb[i]:
        i += 1
    j = 0
    while j < min(len(la), len(lb)) - i and la[-1 - j] == lb[-1 - j]:
        j += 1
    mid_a, mid_b = la[i:len(la) - j], lb[i:len(lb) - j]
    where = (f"leaves yours after {lb[i - 1]} and rejoins it at {lb[len(lb) - j]}" if i and j else
             f"differs from yours until {lb[len(lb) - j]}" if j else f"leaves yours after {lb[i - 1]}" if i else
             "shares no part of yours")

    def some(locs: list[str]) -> str:
        return ", ".join(locs[:-1]) + (" and " if len(locs) > 1 else "") + locs[-1]
    if pos is not None and (len(mid_a) > _NAMED or len(mid_b) > _NAMED):
        words = difference_words(la, lb, pos)
        return "the route that " + words.removeprefix("it ").replace("my route", "yours")
    if len(mid_a) <= _NAMED and len(mid_b) <= _NAMED:
        via = (f"through {some(mid_b)}" if mid_b else "directly") + (f" instead of {some(mid_a)}" if mid_a else "")
    elif len(mid_a) == len(mid_b):
        via = f"through {len(mid_b)} other locations, as many as yours"
    else:
        via = f"through {len(mid_b)} other locations instead of {len(mid_a)}"
    return f"the route that {where}, {via}"


def _legs(mdp: MDP, policy: Policy) -> list[tuple[str, str, bool]]:
    """(from, to, at the fastest speed) per move of the plan from its most likely start, following
    each step's most likely outcome until a goal or a repeated state (plan_steps' walk, on the
    CSR arrays: a route of hundreds of moves without a sparse row slice each)."""
    fastest = memo(mdp, FASTEST, lambda: max(
        [x.attrs["speed"] for x in (*mdp.actions, *mdp.states) if x.attrs.get("speed") is not None], default=None))
    P, rows = mdp.P, policy.rows
    s, seen, out = int(np.argmax(mdp.initial)), set(), []
    while not mdp.goal[s] and s not in seen and rows[s] >= 0:
        seen.add(s)
        r = int(rows[s])
        act, here = mdp.actions[r].attrs, mdp.states[s].attrs
        if act.get("type") == "moveTo":
            speed = act.get("speed", here.get("speed"))
            out.append((str(here.get("location")), str(act.get("target")), speed == fastest))
        lo, hi = P.indptr[r], P.indptr[r + 1]
        s = int(P.indices[lo + int(np.argmax(P.data[lo:hi]))])
    return out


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
    if c.status == "impossible":
        out["tied"] = c.tied
        out["strengths"] = list(c.strengths)
        out["rivals"] = [dict(plan_json(problem, r), differs=n) for r, n in zip(c.rivals, nc.rival_names)]
        out["nearest"] = (dict(plan_json(problem, c.nearest), differs=nc.nearest_name,
                               weights=dict(c.nearest_weights) if c.nearest_weights else None,
                               prices=prices_of(problem, dict(c.nearest_weights)) if c.nearest_weights else None)
                          if c.nearest is not None else None)
    if nc.text is not None:
        out["text"] = nc.text
    return out
