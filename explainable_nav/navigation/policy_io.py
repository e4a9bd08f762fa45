"""Policies in and out: the original's policy JSON, and a plan as steps in path order.

The original's file lists ``{"state": {"rLoc", "rSpeed"}, "action": {"type", "params"}}``
over the reachable non-goal states, in no particular order.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from explainable_nav.core.cache import memo
from explainable_nav.core.documents import read_document
from explainable_nav.core.model import MDP, ModelError
from explainable_nav.core.policy import Policy, occupation, reachable_under
from explainable_nav.navigation.builder import move_name, round_starts, speed_name, state_name
from explainable_nav.navigation.map import MapError


def policy_from_original(mdp: MDP, data: Any, where: str = "policy") -> Policy:
    """A :class:`Policy` of a goal-mission MDP from the original's policy JSON (parsed)."""
    entries = data.get("policy") if isinstance(data, dict) else None
    if not isinstance(entries, list):
        raise MapError(f"{where}: expected {{\"policy\": [{{\"state\", \"action\"}}, ...]}}")
    actions: dict[str, str] = {}
    for i, e in enumerate(entries):
        w = f"{where}: policy[{i}]"
        try:
            st, act = e["state"], e["action"]
            s = state_name(str(st["rLoc"]), float(st["rSpeed"]))
            kind, params = act["type"], act.get("params", [])
        except (KeyError, TypeError, ValueError):
            raise MapError(f"{w}: expected state {{rLoc, rSpeed}} and action {{type, params}}") from None
        if kind == "moveTo":
            a = move_name(str(params[0]))
        elif kind == "setSpeed":
            a = speed_name(float(params[0]))
        else:
            raise MapError(f"{w}.action.type: '{kind}' is not moveTo or setSpeed")
        actions[s] = a
    try:
        return Policy.from_actions(mdp, actions)
    except ModelError as exc:
        raise MapError(f"{where}: {exc}; is it a policy for this map and mission?") from None


def load_original_policy(mdp: MDP, path: str | Path) -> Policy:
    p = Path(path)
    return policy_from_original(mdp, read_document(p, error=MapError, other_suffix="json"), str(p))


def policy_to_original(mdp: MDP, policy: Policy) -> dict:
    """The original's JSON for a goal-mission policy, over the states it reaches."""
    reach = reachable_under(mdp, policy)
    out = []
    for s in np.flatnonzero(reach):
        r = int(policy.rows[s])
        if r < 0:
            continue
        st, at = mdp.states[s].attrs, mdp.actions[r].attrs
        if at.get("type") == "moveTo":
            params: list = [at["target"]]
        elif at.get("type") == "setSpeed":
            params = [at["speed"]]
        else:
            continue  # our own extensions (recover, wait) have no counterpart
        out.append({"state": {"rLoc": st["location"], "rSpeed": st["speed"]},
                    "action": {"type": at["type"], "params": params}})
    return {"policy": out}


def plan_steps(mdp: MDP, policy: Policy, limit: int = 10_000) -> list[dict]:
    """The plan as steps in path order from the initial state: ``{"location", "speed", "action",
    "target"}`` (``target``: the destination of a moveTo, the new speed of a setSpeed).

    A stochastic step follows its most likely outcome; the walk stops at a goal or when a
    state repeats. A patrol's walk is one round of the long run: from the start of the round
    the plan repeats forever to the start of the next. A patrol move carries its own speed;
    where it differs from the previous move's, a ``setSpeed`` step is shown before it.
    """
    s = _first_state(mdp, policy)
    seen: set[int] = set()
    walk: list[tuple[dict, object]] = []
    while not mdp.goal[s] and s not in seen and len(walk) < limit:
        seen.add(s)
        r = int(policy.rows[s])
        if r < 0:
            break
        walk.append((mdp.states[s].attrs | {"_name": mdp.states[s].name}, mdp.actions[r]))
        lo, hi = mdp.P.indptr[r], mdp.P.indptr[r + 1]  # the row's slice: a scipy row object per step is ~1,000x slower
        s = int(mdp.P.indices[lo + np.argmax(mdp.P.data[lo:hi])])
    move_speeds = [a.attrs["speed"] for _, a in walk if a.attrs.get("type") == "moveTo" and "speed" in a.attrs]
    current = move_speeds[-1] if move_speeds else None  # a patrol round starts at the speed the last one ended
    steps: list[dict] = []
    for st, act in walk:
        kind = act.attrs.get("type", act.name)
        loc = st.get("location", st["_name"])
        speed = st.get("speed") if st.get("speed") is not None else current
        extra = {"next_waypoint": st["next"]} if "next" in st else {}
        if kind == "moveTo" and "speed" in act.attrs:
            if act.attrs["speed"] != speed:
                steps.append({"location": loc, "speed": speed, "action": "setSpeed", "target": act.attrs["speed"],
                              **extra})
            speed = current = act.attrs["speed"]
        target = act.attrs.get("target", act.attrs.get("speed"))
        steps.append({"location": loc, "speed": speed, "action": kind, "target": target, **extra})
    return steps


def _first_state(mdp: MDP, policy: Policy) -> int:
    starts = np.flatnonzero(round_starts(mdp))
    if not starts.size:
        return int(np.argmax(mdp.initial))
    occ = occupation(mdp, policy)
    return int(max(starts, key=lambda i: occ[i]))


def route_text(start: str, legs: Iterable[tuple[str, str, bool]],
               positions: Mapping[str, Sequence[float]] | None = None) -> str:
    """A short route text from ``(from, to, at full speed)`` legs: ``=>`` full speed, ``->`` slower.

    With ``positions`` (a lattice roadmap, whose locations are many and unnamed), straight runs
    at one speed are told as one leg.

    >>> route_text("a", [("a", "b", False), ("b", "c", True)])
    'a -> b => c'
    >>> route_text("(0, 0)", [("(0, 0)", "(1, 0)", True), ("(1, 0)", "(2, 0)", True)],
    ...            {"(0, 0)": (0, 0), "(1, 0)": (1, 0), "(2, 0)": (2, 0)})
    '(0, 0) => (2, 0)'
    """
    told: list[tuple[str, str]] = []  # (arrow, target)
    heading: tuple[float, float] | None = None
    for here, there, fast in legs:
        arrow = "=>" if fast else "->"
        new_heading = None
        if positions and here in positions and there in positions:
            (x1, y1), (x2, y2) = positions[here][:2], positions[there][:2]
            d = math.hypot(x2 - x1, y2 - y1) or 1.0
            new_heading = ((x2 - x1) / d, (y2 - y1) / d)
        if (told and new_heading is not None and heading is not None and told[-1][0] == arrow
                and math.isclose(new_heading[0], heading[0], abs_tol=1e-6)
                and math.isclose(new_heading[1], heading[1], abs_tol=1e-6)):
            told[-1] = (arrow, there)
        else:
            told.append((arrow, there))
        heading = new_heading
    return " ".join([str(start)] + [f"{a} {t}" for a, t in told])


def _fastest(mdp: MDP) -> float:
    known = getattr(mdp.states, "fastest", None)  # a goal mission's states made on demand know it
    if known is not None:
        return known
    speeds = [st.attrs.get("speed") for st in mdp.states] + [a.attrs.get("speed") for a in mdp.actions]
    return max(v for v in speeds if v is not None)


def describe_route(mdp: MDP, policy: Policy) -> str:
    """A short route text: locations in order, full-speed legs marked ``=>``, half speed ``->``."""
    steps = plan_steps(mdp, policy)
    if not steps:
        return ""
    fastest = memo(mdp, "fastest_speed", lambda: _fastest(mdp))
    return route_text(str(steps[0]["location"]), [(st["location"], st["target"], st["speed"] == fastest)
                                                  for st in steps if st["action"] == "moveTo"])
