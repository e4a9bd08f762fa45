"""Map + mission + domain constants -> the engine's explainable MDP.

The model is the original implementation's (see ``../shared/xplanning/README.md``):

- states (location, speed); the robot starts at ``start_speed``; a goal mission's goal is
  the goal location at any speed, absorbing;
- actions ``moveTo(adjacent)`` and ``setSpeed(other speed)``, deterministic;
- QAs are charged on moveTo only: ``travel_time`` = length / speed; ``collision`` = the
  density's probability when the speed is above ``collision_above``; ``intrusiveness`` =
  one arrival in the destination's level (goal included, start not);
- every action pays the per-step offset (1e-4), which breaks ties towards shorter plans.

A **bump** (``DomainConstants.bump``) makes a moveTo on a corridor of the bump's density
stochastic: with probability p the robot ends in a "bumped" state at the target whose
only action, ``recover``, costs the bump's seconds. The engine sees ordinary stochastic rows.

A **patrol** visits its waypoints in order forever under the long-run average criterion
(eq. 2). States are (location, next waypoint, round clock); each move chooses its speed
(``moveTo(b)@0.7``; a speed change between moves is free, the ``setSpeed`` tie-breaking offset
only exists in goal missions), and every round is padded to exactly ``max_steps_per_round``
steps with zero-cost ``wait`` steps at the first waypoint. Why: an average per *step* would
otherwise reward useless extra steps (a ``setSpeed`` costs almost nothing, so toggling it
dilutes the average, and so do detours over many short corridors). With a fixed number of
steps per round, minimising the average per step is minimising the cost per round, and
:func:`per_round` (average per step / rounds per step) states the values per round.
``max_steps_per_round`` bounds the moves of a round (default: the fewest possible plus 4,
room for detours). Speed is not part of a patrol state: it would double the states for a
1e-4 tie-breaker, and the engine's average-criterion MILPs grow much harder with it.
Past :data:`~explainable_nav.navigation.rounds.CLOCKED_STATES` states a patrol is the round graph
of :mod:`~explainable_nav.navigation.rounds` instead (same answers and per-round values).

>>> from explainable_nav.navigation.map import NavMap, Location, Corridor
>>> nav = NavMap.build([Location("a", 0, 0), Location("b", 7, 0)], [Corridor("a", "b", 7.0)])
>>> from explainable_nav.navigation.mission import Mission
>>> from explainable_nav.navigation.profiles import PriceProfile, Price
>>> prof = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(11)})
>>> p = build(nav, Mission("goal", prof, "a", "b"))
>>> p.mdp.n_states, [a.name for a in p.mdp.actions[:2]]
(4, ['moveTo(b)', 'setSpeed(0.7)'])
"""

from __future__ import annotations

import operator
from collections import deque
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import networkx as nx
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

from explainable_nav.core.gcpause import paused_gc
from explainable_nav.core.limits import limit, over_limit
from explainable_nav.core.model import (MAX_MAGNITUDE, MDP, QA, Action, Criterion, NameIndex, QAKind, RowActions, State,
                                        build_mdp, check_probability, check_structure)
from explainable_nav.core.results import AlternativeSettings, Plan
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.mission import Mission
from explainable_nav.navigation.map import Area, Density, MapError, NavMap
from explainable_nav.navigation.profiles import CostProfile, PriceProfile, Profile

if TYPE_CHECKING:
    from explainable_nav.navigation.rounds import RoundModel

PER_ROUND = "patrol round"


def speed_key(speed: float) -> str:
    return f"{float(speed):g}"


def state_name(loc: str, speed: float) -> str:
    return f"{loc}@{speed_key(speed)}"


def move_name(target: str) -> str:
    return f"moveTo({target})"


def speed_name(speed: float) -> str:
    return f"setSpeed({speed_key(speed)})"


def max_steps(nav: NavMap, domain: DomainConstants) -> dict[str, float]:
    """The original's max-step-value per QA for this map (travel time: longest corridor / slowest speed)."""
    return {"travel_time": nav.longest_corridor() / domain.slowest, **domain.max_step}


def resolve_profile(profile: Profile, nav: NavMap, domain: DomainConstants) -> CostProfile:
    hi = max_steps(nav, domain)
    if isinstance(profile, PriceProfile):
        return profile.to_cost_profile(hi)
    return profile.resolve(hi)


def cost_range_error(profile: CostProfile, field: Callable[[str], str], per_unit: bool) -> str | None:
    """Why a resolved profile cannot give a plan on its map, or None. A move costs at most the sum
    of the scaling constants k (each QA's value is at most its max step value ``hi``): beyond
    ``MAX_MAGNITUDE`` the solvers lose exactness, and every plan would fail with a state's name.
    The message names the QA with the largest share (``field(qa)``: the parameter or the file's
    field) and the most it may be given the others; ``per_unit``: the field is a price per unit
    (k / scale), else the scaling constant k itself."""
    total = sum(o.k for o in profile.objectives)
    if total <= MAX_MAGNITUDE:
        return None
    worst = max(profile.objectives, key=lambda o: o.k)
    room = max(MAX_MAGNITUDE - (total - worst.k), 0.0)
    most, now = (room / worst.scale, worst.k / worst.scale) if per_unit else (room, worst.k)
    return (f"{field(worst.qa)}: {now:.6g} makes one move cost up to {total:.3g} on this map, beyond "
            f"{MAX_MAGNITUDE:g} where the solvers lose exactness; give {worst.qa} a value in 0 .. {most:.6g} "
            "(with the other prices as they are), or lower all prices together")


def make_qas(profile: CostProfile, domain: DomainConstants) -> tuple[QA, ...]:
    """The three QAs in the text's order (travel time, collision, intrusiveness)."""
    o = {ob.qa: ob for ob in profile.objectives}
    levels = tuple(domain.level_penalties().items())
    return (
        QA("travel_time", QAKind.STANDARD, weight=o["travel_time"].k, scale=o["travel_time"].scale,
           unit="second", noun="travel time"),
        QA("collision", QAKind.COUNT, weight=o["collision"].k, scale=o["collision"].scale,
           event="collision", noun="collision"),
        QA("intrusiveness", QAKind.NONSTANDARD, weight=o["intrusiveness"].k, scale=o["intrusiveness"].scale,
           levels=levels, noun="intrusiveness"),
    )


@dataclass(frozen=True)
class NavProblem:
    """A built navigation problem: the MDP plus what is needed to explain it."""

    mdp: MDP
    nav: NavMap
    mission: Mission
    profile: CostProfile
    domain: DomainConstants
    # a patrol on the round graph (navigation/rounds.py); then ``mdp`` is its average-criterion form
    rounds: "RoundModel | None" = None

    @property
    def order(self) -> tuple[str, ...]:
        """The default exploration order: the profile's."""
        return self.profile.order

    @property
    def per(self) -> str | None:
        return PER_ROUND if self.mission.is_patrol else None

    def settings(self, order: tuple[str, ...] | None = None) -> AlternativeSettings:
        return AlternativeSettings(order=tuple(order) if order else self.order)

    def cost(self, plan: Plan) -> float:
        """The plan's scalarised cost in stated units: total, or per patrol round."""
        return plan.cost / rounds_per_step(self.mdp, plan) if self.mission.is_patrol else plan.cost

    def values(self, plan: Plan) -> tuple[dict[str, float], dict[str, dict[str, float]]]:
        """The values an explanation states: totals, or per patrol round."""
        if self.mission.is_patrol:
            return per_round(self.mdp, plan)
        return dict(plan.qa), {k: dict(v) for k, v in plan.events.items()}


class GoalStates(Sequence):
    """A goal mission's states (location, speed, bumped), each :class:`State` made when read:
    the same names and attributes as a tuple of them, without building a million objects that
    only a route's few hundred are ever asked for."""

    def __init__(self, locs: list[str], speeds: Sequence[float], loc: np.ndarray, speed: np.ndarray,
                 bumped: np.ndarray) -> None:
        self.locs, self.speeds = locs, tuple(speeds)
        self.keys = [speed_key(v) for v in self.speeds]
        self.loc, self.speed, self.bumped = loc, speed, bumped

    def __len__(self) -> int:
        return int(self.loc.size)

    @property
    def fastest(self) -> float:
        """The fastest speed of any state (every speed is some state's: a speed change reaches it)."""
        return max(self.speeds[int(b)] for b in np.unique(self.speed))

    def _make(self, a: int, b: int, c: int) -> State:
        loc = self.locs[a]
        return State(f"{loc}@{self.keys[b]}" + ("!bumped" if c else ""),
                     {"location": loc, "speed": self.speeds[b], **({"bumped": True} if c else {})})

    def __getitem__(self, i):  # type: ignore[override]
        if isinstance(i, slice):
            return tuple(self[j] for j in range(*i.indices(len(self))))
        i = operator.index(i)
        if not -len(self) <= i < len(self):
            raise IndexError(f"state {i} out of range")
        return self._make(int(self.loc[i]), int(self.speed[i]), int(self.bumped[i]))

    def __iter__(self) -> Iterator[State]:
        make = self._make
        return (make(a, b, c) for a, b, c in zip(self.loc.tolist(), self.speed.tolist(), self.bumped.tolist()))


class GoalActions(Sequence):
    """A goal mission's distinct actions: ``moveTo`` each location (made when read), then the
    speed changes and ``recover``."""

    def __init__(self, locs: list[str], others: list[Action]) -> None:
        self.locs, self.others = locs, others

    def __len__(self) -> int:
        return len(self.locs) + len(self.others)

    def __getitem__(self, k):  # type: ignore[override]
        k = operator.index(k)
        if 0 <= k < len(self.locs):
            loc = self.locs[k]
            return Action(move_name(loc), {"type": "moveTo", "target": loc})
        return self.others[k - len(self.locs)]


@paused_gc()  # many small acyclic objects: see core/gcpause.py
def build(nav: NavMap, mission: Mission, domain: DomainConstants | None = None,
          patrol_model: str = "auto") -> NavProblem:
    """The :class:`NavProblem` of a mission on a map. ``patrol_model``: ``"clock"`` (the padded
    rounds below), ``"rounds"`` (the round graph of :mod:`~explainable_nav.navigation.rounds`, the
    same answers and per-round values) or ``"auto"``: the clocked model while it has at most
    :data:`~explainable_nav.navigation.rounds.CLOCKED_STATES` states, the round graph beyond."""
    if patrol_model not in ("auto", "clock", "rounds"):
        raise MapError(f"patrol_model '{patrol_model}': use auto, clock or rounds")
    domain = domain or DomainConstants()
    where = str(mission.source) if mission.source else "mission"
    if nav.n_corridors == 0:  # else the profile's max step of travel time, 0 s, is the error
        raise MapError(f"{where}: map '{nav.name}' has no corridors, so the robot cannot move; give the map "
                       "corridors between its locations")
    profile = resolve_profile(mission.profile, nav, domain)
    priced = isinstance(mission.profile, PriceProfile)
    too_big = cost_range_error(profile, lambda qa: f"{where}: profile.{'prices.' if priced else ''}{qa}", priced)
    if too_big:
        raise MapError(too_big)
    nav.require(mission.start, f"{where}: start")
    if mission.is_patrol:
        for i, w in enumerate(mission.waypoints):
            nav.require(w, f"{where}: waypoints[{i}]")
            nav.require_path(mission.waypoints[0], w, f"{where}: waypoints[{i}]")
        nav.require_path(mission.start, mission.waypoints[0], f"{where}: waypoints[0]")
        model = _patrol_mdp(nav, mission, profile, domain, where, patrol_model)
        if not isinstance(model, MDP):
            return NavProblem(model.mdp, nav, mission, profile, domain, rounds=model)
        mdp = model
    else:
        assert mission.goal is not None
        nav.require(mission.goal, f"{where}: goal")
        if mission.goal == mission.start:
            raise MapError(f"{where}: goal '{mission.goal}' is the start; choose another goal")
        nav.require_path(mission.start, mission.goal, f"{where}: goal")
        mdp = _goal_mdp(nav, mission, profile, domain)
    return NavProblem(mdp, nav, mission, profile, domain)


def _move_values(nav: NavMap, a: str, b: str, speed: float, domain: DomainConstants) -> dict:
    c = nav.corridor(a, b)
    collision = domain.collision_probability[c.density] if speed > domain.collision_above else 0.0
    level = domain.levels[nav.location(b).area][0]
    return {"travel_time": c.length / speed, "collision": collision, "intrusiveness": {level: 1.0}}


def _goal_mdp(nav: NavMap, mission: Mission, profile: CostProfile, domain: DomainConstants) -> MDP:
    """The goal mission's MDP, built from arrays (one numpy pass per field, no per-corridor
    Python beyond reading the map): the same states, rows and order as
    :func:`~explainable_nav.core.model.build_mdp` gives for the transitions listed per location
    and speed (moves to each neighbour, then speed changes; bumped states' ``recover`` last)."""
    goal = mission.goal
    speeds = np.array(domain.speeds, dtype=float)
    S = speeds.size
    arr = nav.arrays()
    n_all = len(arr.ids)
    G = sp.csr_matrix((np.ones(arr.dst.size), arr.dst, arr.ptr), shape=(n_all, n_all))
    where_all = nav.index
    comp = np.sort(breadth_first_order(G, where_all[mission.start], directed=False, return_predecessors=False))
    # the reachable locations in map order, renumbered 0..L-1
    L = comp.size
    new_of = np.full(n_all, -1, dtype=np.int64)
    new_of[comp] = np.arange(L)
    locs = [arr.ids[i] for i in comp.tolist()]
    g = int(new_of[where_all[goal]])
    deg = np.diff(arr.ptr)[comp]
    deg[g] = 0  # the goal is absorbing
    entry_src = np.repeat(np.arange(n_all), np.diff(arr.ptr))
    take = np.flatnonzero((new_of[entry_src] >= 0) & (entry_src != comp[g]))
    nbr_a = new_of[arr.dst[take]]
    length_a = arr.length[take]
    dens = arr.density[take]
    levels = tuple(domain.level_penalties())
    area_level = np.array([levels.index(domain.levels[a][0]) for a in Area])[arr.area[comp]]
    p_coll = np.array([domain.collision_probability[d] for d in Density], dtype=float)[dens]
    bump = domain.bump
    bumped_edge = (dens == list(Density).index(bump.density)) if bump.active else np.zeros(dens.size, dtype=bool)
    adj_ptr = np.r_[0, np.cumsum(deg)]

    # one block of rows per (location, speed), locations in order, speeds inside
    blk_loc = np.repeat(np.flatnonzero(np.arange(L) != g), S)
    blk_v = np.tile(np.arange(S), L - 1)
    sizes = deg[blk_loc] + S - 1
    n_tr = int(sizes.sum())
    src_loc = np.repeat(blk_loc, sizes)
    src_v = np.repeat(blk_v, sizes)
    at = np.arange(n_tr) - np.repeat(np.r_[0, np.cumsum(sizes)[:-1]], sizes)
    d_src = deg[src_loc]
    move = at < d_src
    edge = np.where(move, adj_ptr[src_loc] + at, 0)
    w_idx = at - d_src
    dst_loc = np.where(move, nbr_a[edge] if nbr_a.size else 0, src_loc)
    dst_v = np.where(move, src_v, w_idx + (w_idx >= src_v))
    bumped = move & bumped_edge[edge] if bumped_edge.size else np.zeros(n_tr, dtype=bool)

    # states as keys (location, speed, bumped); recover rows for bumped states at the end
    def key(loc, v, b):
        return (loc * S + v) * 2 + b

    k_src = key(src_loc, src_v, 0)
    k_dst = key(dst_loc, dst_v, 0)
    k_bmp = key(dst_loc, dst_v, 1)
    # first appearance, as build_mdp numbers states: goals, the start, then per transition
    # its state and its successors (a bumped move: the normal one, then the bumped one)
    seq = np.full((n_tr, 3), -1, dtype=np.int64)
    seq[:, 0], seq[:, 1] = k_src, k_dst
    seq[bumped, 2] = k_bmp[bumped]
    s0 = domain.speeds.index(domain.start_speed)
    head = np.r_[key(np.full(S, g), np.arange(S), 0), key(int(new_of[where_all[mission.start]]), s0, 0)]
    flat = np.r_[head, seq.ravel()]
    flat = flat[flat >= 0]
    uniq, first = np.unique(flat, return_index=True)
    keys = uniq[np.argsort(first)]
    index_of = np.empty(uniq.size, dtype=np.int64)
    index_of[np.argsort(first)] = np.arange(uniq.size)

    def state(k):
        return index_of[np.searchsorted(uniq, k)]

    bkeys = keys[keys % 2 == 1]  # bumped states in creation order: their recover rows
    n_rec = bkeys.size
    m = n_tr + n_rec
    row_src = np.r_[state(k_src), state(bkeys)]
    order = np.argsort(row_src, kind="stable")  # rows grouped by state, listing order kept
    where = np.empty(m, dtype=np.int64)
    where[order] = np.arange(m)

    p_b = bump.probability if bump.active else 0.0
    for p in (p_b, 1.0 - p_b):
        check_probability(p, "domain.bump.probability")  # as build_mdp checks every probability
    tr_rows = where[:n_tr]
    rec_rows = where[n_tr:]
    normal_p = np.where(bumped, 1.0 - p_b, 1.0)
    pi = np.r_[tr_rows, tr_rows[bumped], rec_rows]
    pj = np.r_[state(k_dst), state(k_bmp[bumped]), state(bkeys - 1)]
    pp = np.r_[normal_p, np.full(int(bumped.sum()), p_b), np.ones(n_rec)]
    keep = pp > 0
    P = sp.csr_matrix((pp[keep], (pi[keep], pj[keep])), shape=(m, uniq.size))

    qa = np.zeros((m, 3))
    ev = np.zeros((m, len(levels)))
    mv = np.flatnonzero(move)
    v_mv = speeds[src_v[mv]]
    qa[tr_rows[mv], 0] = length_a[edge[mv]] / v_mv
    qa[tr_rows[mv], 1] = np.where(v_mv > domain.collision_above, p_coll[edge[mv]], 0.0)
    ev[tr_rows[mv], area_level[dst_loc[mv]]] = 1.0
    qa[:, 2] = ev @ np.array(list(domain.level_penalties().values()), dtype=float)
    qa[rec_rows, 0] = bump.seconds
    offset = np.full(m, domain.step_offset)
    offset[tr_rows[mv]] += profile.moveto_offset()

    changes = [Action(speed_name(w), {"type": "setSpeed", "speed": w}) for w in domain.speeds]
    recover = Action("recover", {"type": "recover"})
    kind = np.r_[np.where(move, dst_loc, L + dst_v), np.full(n_rec, L + S)]
    actions = RowActions(GoalActions(locs, changes + [recover]), kind[order])

    states = GoalStates(locs, domain.speeds, keys // 2 // S, keys // 2 % S, keys % 2)
    n = len(states)
    initial = np.zeros(n)
    initial[state(key(int(new_of[where_all[mission.start]]), s0, 0))] = 1.0
    goal_mask = np.zeros(n, dtype=bool)
    goal_mask[state(key(np.full(S, g), np.arange(S), 0))] = True
    sa_state = row_src[order]
    mdp = MDP(criterion=Criterion.TOTAL, states=states, qas=make_qas(profile, domain), initial=initial,
              goal=goal_mask, sa_state=sa_state, sa_start=np.searchsorted(sa_state, np.arange(n + 1)),
              actions=actions, P=P, qa_values=qa, events={"intrusiveness": ev}, offset=offset,
              _index=NameIndex(states))
    check_structure(mdp)  # the checks build_mdp makes on a finished model (proper start, cost magnitudes)
    return mdp


# --- patrol -----------------------------------------------------------------------
def default_round_steps(nav: NavMap, waypoints: tuple[str, ...]) -> int:
    """The fewest moves of a round plus 4: room for detours around dense corridors or private rooms."""
    hops = sum(nx.shortest_path_length(nav.graph, waypoints[i], waypoints[(i + 1) % len(waypoints)])
               for i in range(len(waypoints)))
    return hops + 4


def _patrol_mdp(nav: NavMap, mission: Mission, profile: CostProfile, domain: DomainConstants, where: str,
                patrol_model: str = "clock") -> "MDP | RoundModel":
    from explainable_nav.navigation.rounds import CLOCKED_STATES, round_model

    wps = mission.waypoints
    n = len(wps)
    if domain.bump.active:
        raise MapError(f"{where}: the domain's bump applies to goal missions only; set bump.probability: 0 "
                       "for a patrol")
    if mission.start != wps[0]:
        raise MapError(f"{where}: start: a patrol starts at its first waypoint '{wps[0]}'; remove 'start' "
                       "or put the start first in 'waypoints'")
    if mission.max_steps_per_round is None and (patrol_model == "rounds" or (
            patrol_model == "auto" and (n + 4) * nav.n_locations > CLOCKED_STATES)):  # (the default L >= n + 4)
        # the round graph without a bound: the default L, and the breadth-first searches it takes, are not needed
        return round_model(nav, wps, None, make_qas(profile, domain), profile, domain)
    L = mission.max_steps_per_round or default_round_steps(nav, wps)
    clocked = patrol_model == "clock" or (patrol_model == "auto" and L * nav.n_locations <= CLOCKED_STATES
                                          and L <= limit("max_steps_per_round"))
    if clocked and L > limit("max_steps_per_round"):  # the MDP grows with L times the locations: refuse before building
        raise MapError(f"{where}: max_steps_per_round: " + over_limit("max_steps_per_round", L))
    dist = {w: nx.single_source_shortest_path_length(nav.graph, w) for w in set(wps)}
    # rest[t]: moves from waypoint t through the remaining legs back to waypoint 0.
    rest = [0] * n
    for t in range(n - 1, 0, -1):
        rest[t] = dist[wps[t]][wps[(t + 1) % n]] + (rest[t + 1] if t + 1 < n else 0)
    if rest[1] + dist[wps[1]][wps[0]] > L:
        raise MapError(f"{where}: max_steps_per_round: {L} steps cannot complete a round (it needs at least "
                       f"{rest[1] + dist[wps[1]][wps[0]]} moves); raise it")
    if not clocked:  # the default L only bounds the clocked model's size: the round graph needs none
        return round_model(nav, wps, mission.max_steps_per_round, make_qas(profile, domain), profile, domain)

    def viable(loc: str, t: int, k: int) -> bool:
        return k + dist[wps[t]][loc] + rest[t] <= L

    def name(loc: str, t: int | None, k: int) -> str:
        tag = "wait" if t is None else f">{wps[t]}.{t}"
        return f"{loc}{tag}#{k}"

    attrs: dict[str, dict] = {}

    def node(loc: str, t: int | None, k: int) -> str:
        s = name(loc, t, k)
        if s not in attrs:
            attrs[s] = {"location": loc, "speed": None, "next": None if t is None else wps[t], "leg": t, "clock": k}
            queue.append((loc, t, k))
        return s

    def after_round(k: int) -> str:
        return node(wps[0], 1, 0) if k >= L else node(wps[0], None, k)

    step, move_extra = domain.step_offset, profile.moveto_offset()
    queue: deque = deque()
    init = node(wps[0], 1, 0)
    transitions, offset = [], {}
    while queue:
        loc, t, k = queue.popleft()
        s = name(loc, t, k)
        if t is None:  # waiting at the first waypoint for the round's clock to run out
            transitions.append((s, "wait", {after_round(k + 1): 1.0}, {}, {"type": "wait"}))
            continue
        for nb in nav.neighbours(loc):
            if nb == wps[t]:
                nt = (t + 1) % n
                ok = t == 0 or viable(nb, nt, k + 1)
            else:
                nt, ok = t, viable(nb, t, k + 1)
            if not ok:
                continue
            nxt = after_round(k + 1) if t == 0 and nb == wps[0] else node(nb, nt, k + 1)
            for w in domain.speeds:
                a = f"{move_name(nb)}@{speed_key(w)}"
                transitions.append((s, a, {nxt: 1.0}, _move_values(nav, loc, nb, w, domain),
                                    {"type": "moveTo", "target": nb, "speed": w}))
                offset[(s, a)] = step + move_extra
    return build_mdp(Criterion.AVERAGE, {init: 1.0}, make_qas(profile, domain), transitions,
                     state_attrs=attrs, offset=offset)


def round_starts(mdp: MDP) -> np.ndarray:
    """Per state: is it the first step of a patrol round? All False in a goal mission."""
    if isinstance(mdp.states, GoalStates):  # no walk over a million states made on demand
        return np.zeros(mdp.n_states, dtype=bool)
    return np.array([s.attrs.get("clock") == 0 and s.attrs.get("leg") == 1 for s in mdp.states], dtype=bool)


def rounds_per_step(mdp: MDP, plan: Plan) -> float:
    """Long-run patrol rounds completed per step: the frequency of entering a round's first step."""
    starts = round_starts(mdp).astype(float)
    occ = plan.evaluation.occupation
    rows = plan.policy.rows
    active = np.flatnonzero((occ > 0) & (rows >= 0))
    return float(occ[active] @ (mdp.P[rows[active]] @ starts))


def per_round(mdp: MDP, plan: Plan) -> tuple[dict[str, float], dict[str, dict[str, float]]]:
    """A patrol plan's QA values and event counts per round (long-run average per step / rounds per step)."""
    rps = rounds_per_step(mdp, plan)
    if rps <= 0:
        raise MapError("patrol: the plan never completes a round; check the waypoints")
    qa = {k: v / rps for k, v in plan.qa.items()}
    events = {k: {lv: c / rps for lv, c in d.items()} for k, d in plan.events.items()}
    return qa, events
