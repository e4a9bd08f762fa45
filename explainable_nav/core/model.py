"""The explainable MDP: states, actions, quality attributes (QAs) and sparse arrays.

Everything the solvers and the explainer need lives in one immutable :class:`MDP`.
State-action pairs are flattened into *rows*: the rows of state ``s`` are
``mdp.rows(s) == range(sa_start[s], sa_start[s+1])``. A deterministic stationary
policy is therefore one row index per state (``-1`` where a state has no action:
goals, or states the policy never reaches).

>>> from explainable_nav.core.model import QA, QAKind, build_mdp
>>> m = build_mdp(
...     criterion="total", initial={"s0": 1.0}, goals=["g"],
...     qas=[QA("time", QAKind.STANDARD, weight=1.0, unit="second")],
...     transitions=[("s0", "go", {"g": 1.0}, {"time": 3.0})])
>>> m.n_states, m.n_rows, float(m.cost()[0])
(2, 1, 3.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from collections.abc import Mapping as MappingABC, Sequence as SequenceABC
from typing import Any, Iterable, Iterator, Mapping, Sequence

import numpy as np
import scipy.sparse as sp

from explainable_nav.core.graph import proper_rows
from explainable_nav.errors import ModelError

#: How far the probabilities of one distribution may sum from 1: the sum is taken exactly
#: (math.fsum), and a slack of 1e-15 absorbs decimal-to-binary rounding, so 0.999999 and
#: {0.5, 0.500001} are both exactly 1e-6 away and both accepted, whatever the shape.
PROB_SUM_TOL = 1e-6
#: The smallest nonzero probability: below it 1 - p rounds to 1 and a policy's value matrix
#: becomes singular, so the solvers could not give an exact answer.
MIN_PROBABILITY = 1e-9
#: The largest magnitude of a number in a model, and of a row's scalarised cost: beyond it,
#: sums lose the digits the solvers compare (HiGHS reads 1e20 as infinite).
MAX_MAGNITUDE = 1e12


def probability_sum_error(probabilities: Iterable[float]) -> float | None:
    """The exact sum of a distribution if it is not within :data:`PROB_SUM_TOL` of 1, else None."""
    total = math.fsum(probabilities)
    return None if abs(total - 1.0) <= PROB_SUM_TOL + 1e-15 else total


def check_probability(p: float, place: str) -> None:
    """Refuse a nonzero probability too small to solve with exactly."""
    if 0 < p < MIN_PROBABILITY:
        raise ModelError(f"{place}: probability {p!r} is below {MIN_PROBABILITY:g}, too small to solve exactly "
                         "(1 - p rounds to 1); use 0 or a probability >= "
                         f"{MIN_PROBABILITY:g}")


class Criterion(str, Enum):
    TOTAL = "total"  # expected total cost until an absorbing goal (SSP)
    AVERAGE = "average"  # long-run average cost per step


class QAKind(str, Enum):
    COUNT = "count"  # expected count of an event (e.g. collisions)
    STANDARD = "standard"  # a measurement with a unit (e.g. seconds)
    NONSTANDARD = "nonstandard"  # event levels with penalties (e.g. intrusiveness)


@dataclass(frozen=True)
class QA:
    """One quality attribute and the words the explanations need for it.

    ``levels`` (nonstandard only) is an ordered tuple of ``(level name, penalty)``;
    its value per (s, a) is the sum over levels of expected occurrences x penalty.
    ``noun`` is what the QA is called in a sentence ("travel time"); it defaults
    to the name with underscores as spaces. ``event`` (count only) is the singular
    noun of the counted event ("collision").

    ``weight`` is the user's scaling constant k; ``scale`` normalises the value, so the
    QA adds ``weight * value / scale`` to the cost (the original's (v - lo) / (hi - lo)
    with lo = 0 is ``scale = hi``). Alternatives demote ``weight``, never ``scale``.
    """

    name: str
    kind: QAKind
    weight: float = 1.0
    unit: str | None = None
    levels: tuple[tuple[str, float], ...] = ()
    noun: str | None = None
    event: str | None = None
    unit_plural: str | None = None
    scale: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", QAKind(self.kind))
        if isinstance(self.levels, Mapping):
            object.__setattr__(self, "levels", tuple((str(k), float(v)) for k, v in self.levels.items()))
        else:
            object.__setattr__(self, "levels", tuple((str(k), float(v)) for k, v in self.levels))
        where = f"qa '{self.name}'"
        if not self.name:
            raise ModelError("qa: 'name' is empty; give every QA a name")
        if not _finite_nonneg(self.weight):
            raise ModelError(f"{where}: weight {self.weight!r} must be a finite number >= 0")
        if not (_finite_nonneg(self.scale) and float(self.scale) > 0):
            raise ModelError(f"{where}: scale {self.scale!r} must be a finite number > 0")
        if self.kind is QAKind.NONSTANDARD:
            if not self.levels:
                raise ModelError(f"{where}: a nonstandard QA needs 'levels' (level name -> penalty)")
            names = [n for n, _ in self.levels]
            if len(set(names)) != len(names):
                raise ModelError(f"{where}: level names repeat in {names}")
            for n, pen in self.levels:
                if not _finite_nonneg(pen):
                    raise ModelError(f"{where}: level '{n}' penalty {pen!r} must be a finite number >= 0")
        elif self.levels:
            raise ModelError(f"{where}: only a nonstandard QA has 'levels' (kind is {self.kind.value})")

    @property
    def label(self) -> str:
        return self.noun or self.name.replace("_", " ")

    @property
    def level_names(self) -> tuple[str, ...]:
        return tuple(n for n, _ in self.levels)

    @property
    def penalties(self) -> np.ndarray:
        return np.array([p for _, p in self.levels], dtype=float)


@dataclass(frozen=True)
class State:
    """A state; ``attrs`` holds typed domain attributes (e.g. location, speed)."""

    name: str
    attrs: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Action:
    """An action; ``attrs`` holds typed parameters (e.g. type=moveTo, target=L2)."""

    name: str
    attrs: Mapping[str, Any] = field(default_factory=dict)


class RowActions(SequenceABC):
    """The per-row actions of a large model, each drawn from a small pool: ``pool[kind[r]]`` for
    row ``r``, read on demand. Why: a tuple of a million references costs a Python loop to build
    and tens of MB to hold, and only the rows of a route are ever read."""

    def __init__(self, pool: Sequence[Action], kind: np.ndarray) -> None:
        self.pool = pool  # any sequence: it may make its actions when read
        self.kind = np.asarray(kind, dtype=np.int64)

    def __len__(self) -> int:
        return int(self.kind.size)

    def __getitem__(self, r):  # type: ignore[override]
        if isinstance(r, slice):
            return tuple(self.pool[k] for k in self.kind[r].tolist())
        return self.pool[self.kind[r]]

    def __iter__(self) -> Iterator[Action]:
        pool = self.pool
        return (pool[k] for k in self.kind.tolist())


class NameIndex(MappingABC):
    """State name -> index of a state sequence, built on the first look-up (most runs of a large
    model never look a state up by name)."""

    def __init__(self, states: Sequence[State]) -> None:
        self.states = states
        self._map: dict[str, int] | None = None

    def _names(self) -> dict[str, int]:
        if self._map is None:
            self._map = {st.name: i for i, st in enumerate(self.states)}
        return self._map

    def __getitem__(self, name: str) -> int:
        return self._names()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __len__(self) -> int:
        return len(self.states)


@dataclass(frozen=True, eq=False)
class MDP:
    """An immutable multi-objective MDP with QA-grounded costs.

    Arrays (``m`` = number of state-action rows, ``n`` = number of states):

    - ``sa_state`` (m,) int: the state of each row; rows are grouped by state.
    - ``sa_start`` (n+1,) int: rows of state s are ``sa_start[s]:sa_start[s+1]``.
    - ``actions`` (m,) :class:`Action` per row.
    - ``P`` (m x n) CSR: transition probabilities per row.
    - ``qa_values`` (m x k): the per-row value of each QA (nonstandard: the penalty sum).
    - ``events``: for each nonstandard QA, an (m x levels) array of expected occurrences.
    - ``offset`` (m,): a cost per row that belongs to no QA (e.g. the original's 1e-4 per
      action, which breaks ties towards shorter plans); never reported as a QA value.
    - ``initial`` (n,): the initial distribution; ``goal`` (n,) bool: absorbing goals
      (``total`` criterion only; they have no rows).
    """

    criterion: Criterion
    states: Sequence[State]
    qas: tuple[QA, ...]
    initial: np.ndarray
    goal: np.ndarray
    sa_state: np.ndarray
    sa_start: np.ndarray
    actions: Sequence[Action]
    P: sp.csr_matrix
    qa_values: np.ndarray
    events: Mapping[str, np.ndarray]
    offset: np.ndarray
    _index: Mapping[str, int] = field(default_factory=dict, repr=False)

    # --- sizes and look-ups -------------------------------------------------
    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def n_rows(self) -> int:
        return len(self.actions)

    @property
    def qa_names(self) -> tuple[str, ...]:
        return tuple(q.name for q in self.qas)

    @property
    def weights(self) -> np.ndarray:
        return np.array([q.weight for q in self.qas], dtype=float)

    @property
    def scales(self) -> np.ndarray:
        return np.array([q.scale for q in self.qas], dtype=float)

    def state_index(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise ModelError(f"unknown state '{name}'") from None

    def qa(self, name: str) -> QA:
        for q in self.qas:
            if q.name == name:
                return q
        raise ModelError(f"unknown QA '{name}'; known: {', '.join(self.qa_names)}")

    def qa_index(self, name: str) -> int:
        return self.qa_names.index(self.qa(name).name)

    def rows(self, s: int) -> range:
        return range(int(self.sa_start[s]), int(self.sa_start[s + 1]))

    def row_of(self, state: str, action: str) -> int:
        s = self.state_index(state)
        for r in self.rows(s):
            if self.actions[r].name == action:
                return r
        raise ModelError(f"state '{state}' has no action '{action}'")

    # --- costs ----------------------------------------------------------------
    def weight_vector(self, weights: Mapping[str, float] | Sequence[float] | None = None) -> np.ndarray:
        """Weights as an array in QA order; a mapping may name only some QAs (the rest keep theirs)."""
        if weights is None:
            return self.weights
        if isinstance(weights, Mapping):
            w = self.weights.copy()
            for name, value in weights.items():
                w[self.qa_index(name)] = float(value)
            return w
        w = np.asarray(weights, dtype=float)
        if w.shape != (len(self.qas),):
            raise ModelError(f"weights: expected {len(self.qas)} values, got {w.shape}")
        return w

    def cost(self, weights: Mapping[str, float] | Sequence[float] | None = None) -> np.ndarray:
        """Scalarised cost per row, C(s,a) = sum_i k_i * QA_i(s,a) / scale_i + offset(s,a)."""
        return self.qa_values @ (self.weight_vector(weights) / self.scales) + self.offset

    def cost_of(self, qa_values: Mapping[str, float] | np.ndarray, offset: float = 0.0,
                weights: Mapping[str, float] | Sequence[float] | None = None) -> float:
        """The scalarised cost of given QA totals (e.g. an evaluation) plus an offset total."""
        v = np.array([qa_values[n] for n in self.qa_names]) if isinstance(qa_values, Mapping) else qa_values
        return float(v @ (self.weight_vector(weights) / self.scales) + offset)


def _finite_nonneg(x: Any) -> bool:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return False
    return math.isfinite(v) and v >= 0


Transition = tuple  # (state, action, {next: prob}, {qa: value or {level: occurrences}}[, action attrs])


def build_mdp(
    criterion: Criterion | str,
    initial: Mapping[str, float],
    qas: Sequence[QA],
    transitions: Iterable[Transition],
    goals: Iterable[str] = (),
    state_attrs: Mapping[str, Mapping[str, Any]] | None = None,
    where: str = "transitions",
    offset: float | Mapping[tuple[str, str], float] = 0.0,
) -> MDP:
    """Build and validate an :class:`MDP` from plain Python data.

    Each transition is ``(state, action, next, qa)`` or ``(state, action, next, qa, action_attrs)``
    with ``next`` a mapping next-state -> probability and ``qa`` a mapping QA name -> value
    (a nonstandard QA maps level -> expected occurrences; a missing QA is 0). States are
    named by any string; the order of first appearance (goals, initial, then transitions)
    fixes their index. Errors name the transition index (``where[i]``) and the problem.
    ``offset`` is a non-QA cost for every row (a number) or per ``(state, action)``.
    """
    try:
        criterion = Criterion(criterion)
    except ValueError:
        raise ModelError(f"criterion: '{criterion}' is not one of 'total', 'average'") from None
    qas = tuple(qas)
    if not qas:
        raise ModelError("qas: at least one QA is needed")
    names = [q.name for q in qas]
    if len(set(names)) != len(names):
        raise ModelError(f"qas: QA names repeat in {names}")
    qa_pos = {q.name: i for i, q in enumerate(qas)}
    goals = list(goals)
    if criterion is Criterion.AVERAGE and goals:
        raise ModelError("goals: the 'average' criterion has no goals; remove 'goals' or use 'total'")
    if criterion is Criterion.TOTAL and not goals:
        raise ModelError("goals: the 'total' criterion needs at least one goal state")

    index: dict[str, int] = {}

    def idx(name: Any, place: str) -> int:
        if not isinstance(name, str) or not name:
            raise ModelError(f"{place}: state name {name!r} must be a non-empty string")
        if name not in index:
            index[name] = len(index)
        return index[name]

    for g in goals:
        idx(g, "goals")
    init_items = list(initial.items())
    if not init_items:
        raise ModelError("initial: empty; give at least one state with probability 1")
    for s, p in init_items:
        idx(s, "initial")
        if not _finite_nonneg(p):
            raise ModelError(f"initial['{s}']: probability {p!r} must be a finite number >= 0")

    # Group by state while keeping the file's action order within a state.
    per_state: dict[int, list[tuple[int, Action, dict[int, float], np.ndarray, dict[str, np.ndarray]]]] = {}
    goal_set = set(goals)
    raw = []
    for i, tr in enumerate(transitions):
        place = f"{where}[{i}]"
        if len(tr) not in (4, 5):
            raise ModelError(f"{place}: expected (state, action, next, qa[, attrs])")
        s_name, a_name, nxt, qa_entry = tr[:4]
        a_attrs = tr[4] if len(tr) == 5 else {}
        s = idx(s_name, f"{place}.state")
        if s_name in goal_set:
            raise ModelError(f"{place}: goal state '{s_name}' is absorbing and cannot have actions")
        if not isinstance(a_name, str) or not a_name:
            raise ModelError(f"{place}.action: {a_name!r} must be a non-empty string")
        if not isinstance(nxt, Mapping) or not nxt:
            raise ModelError(f"{place}.next: must map next states to probabilities")
        raw.append((place, s, a_name, nxt, qa_entry or {}, a_attrs))
        for t in nxt:
            idx(t, f"{place}.next")

    n = len(index)
    state_names = [None] * n
    for name, i in index.items():
        state_names[i] = name

    level_pos = {q.name: {lv: j for j, lv in enumerate(q.level_names)} for q in qas if q.kind is QAKind.NONSTANDARD}
    seen: set[tuple[int, str]] = set()
    for place, s, a_name, nxt, qa_entry, a_attrs in raw:
        if (s, a_name) in seen:
            raise ModelError(f"{place}: action '{a_name}' of state '{state_names[s]}' is given twice")
        seen.add((s, a_name))
        probs: dict[int, float] = {}
        for t, p in nxt.items():
            if not _finite_nonneg(p):
                raise ModelError(f"{place}.next['{t}']: probability {p!r} must be a finite number >= 0")
            check_probability(float(p), f"{place}.next['{t}']")
            if float(p) > 0:
                probs[index[t]] = probs.get(index[t], 0.0) + float(p)
        bad_sum = probability_sum_error(probs.values())
        if bad_sum is not None:
            raise ModelError(f"{place}.next: probabilities sum to {bad_sum:.9g}, not 1")
        total = math.fsum(probs.values())
        probs = {t: p / total for t, p in probs.items()}
        values = np.zeros(len(qas))
        ev: dict[str, np.ndarray] = {}
        if not isinstance(qa_entry, Mapping):
            raise ModelError(f"{place}.qa: must map QA names to values")
        for qname, v in qa_entry.items():
            if qname not in qa_pos:
                raise ModelError(f"{place}.qa: unknown QA '{qname}'; known: {', '.join(names)}")
            q = qas[qa_pos[qname]]
            if q.kind is QAKind.NONSTANDARD:
                if not isinstance(v, Mapping):
                    raise ModelError(f"{place}.qa['{qname}']: a nonstandard QA maps level -> occurrences")
                occ = np.zeros(len(q.levels))
                for lv, c in v.items():
                    if lv not in level_pos[qname]:
                        raise ModelError(f"{place}.qa['{qname}']: unknown level '{lv}'; known: {', '.join(q.level_names)}")
                    if not _finite_nonneg(c):
                        raise ModelError(f"{place}.qa['{qname}']['{lv}']: {c!r} must be a finite number >= 0")
                    occ[level_pos[qname][lv]] = float(c)
                ev[qname] = occ
                values[qa_pos[qname]] = float(occ @ q.penalties)
            else:
                if not _finite_nonneg(v):
                    raise ModelError(f"{place}.qa['{qname}']: value {v!r} must be a finite number >= 0")
                values[qa_pos[qname]] = float(v)
        per_state.setdefault(s, []).append((s, Action(a_name, dict(a_attrs)), probs, values, ev))

    sa_start = np.zeros(n + 1, dtype=np.int64)
    actions: list[Action] = []
    sa_state: list[int] = []
    rows_i: list[int] = []
    rows_j: list[int] = []
    rows_p: list[float] = []
    qa_rows: list[np.ndarray] = []
    ev_rows = {q: [] for q in level_pos}
    for s in range(n):
        for _, act, probs, values, ev in per_state.get(s, []):
            r = len(actions)
            actions.append(act)
            sa_state.append(s)
            for t, p in probs.items():
                rows_i.append(r)
                rows_j.append(t)
                rows_p.append(p)
            qa_rows.append(values)
            for qname in level_pos:
                ev_rows[qname].append(ev.get(qname, np.zeros(len(qas[qa_pos[qname]].levels))))
        sa_start[s + 1] = len(actions)
    m = len(actions)
    P = sp.csr_matrix((rows_p, (rows_i, rows_j)), shape=(m, n))
    init = np.zeros(n)
    for s_name, p in init_items:
        init[index[s_name]] += float(p)
    bad_sum = probability_sum_error(init)
    if bad_sum is not None:
        raise ModelError(f"initial: probabilities sum to {bad_sum:.9g}, not 1")
    for s_name, p in init_items:
        check_probability(float(p), f"initial['{s_name}']")
    init /= math.fsum(init)
    goal = np.zeros(n, dtype=bool)
    for g in goals:
        goal[index[g]] = True
    attrs = state_attrs or {}
    states = tuple(State(nm, dict(attrs.get(nm, {}))) for nm in state_names)
    mdp = MDP(
        criterion=criterion,
        states=states,
        qas=qas,
        initial=init,
        goal=goal,
        sa_state=np.asarray(sa_state, dtype=np.int64),
        sa_start=sa_start,
        actions=tuple(actions),
        P=P,
        qa_values=np.asarray(qa_rows, dtype=float).reshape(m, len(qas)),
        events={q: np.asarray(v, dtype=float).reshape(m, len(qas[qa_pos[q]].levels)) for q, v in ev_rows.items()},
        offset=_offsets(offset, state_names, sa_state, actions),
        _index=dict(index),
    )
    check_structure(mdp)
    return mdp


def _offsets(offset: float | Mapping[tuple[str, str], float], state_names: list, sa_state: list,
             actions: list[Action]) -> np.ndarray:
    if isinstance(offset, Mapping):
        out = np.array([float(offset.get((state_names[s], a.name), 0.0)) for s, a in zip(sa_state, actions)])
    else:
        out = np.full(len(actions), float(offset))
    if not np.all(np.isfinite(out)) or (out < 0).any():
        raise ModelError("offset: every per-action offset must be a finite number >= 0")
    return out


def check_structure(mdp: MDP) -> None:
    """The checks every finished model must pass (cost magnitudes, a proper start); builders that
    assemble an MDP from arrays call it as build_mdp does."""
    with np.errstate(over="ignore", invalid="ignore"):
        cost = mdp.cost()
    big = np.flatnonzero(~(np.abs(cost) <= MAX_MAGNITUDE))
    if big.size:
        r = int(big[0])
        raise ModelError(
            f"state '{mdp.states[mdp.sa_state[r]].name}' action '{mdp.actions[r].name}': its cost "
            f"(weight x value / scale + offset) is {cost[r]:.3g}, beyond {MAX_MAGNITUDE:g}, where the solvers "
            "lose exactness; rescale the weights, the values or the units")

    counts = np.diff(mdp.sa_start)
    if mdp.criterion is Criterion.AVERAGE:
        dead = np.flatnonzero(counts == 0)
        if dead.size:
            raise ModelError(
                f"state '{mdp.states[dead[0]].name}': no action; under the 'average' criterion every "
                "state needs at least one action (add a self-loop to make it absorbing)")
        return
    keep = proper_rows(mdp)
    ok_state = np.zeros(mdp.n_states, dtype=bool)
    ok_state[mdp.goal] = True
    ok_state[mdp.sa_state[keep]] = True
    bad = np.flatnonzero((mdp.initial > 0) & ~ok_state)
    if bad.size:
        raise ModelError(
            f"initial state '{mdp.states[bad[0]].name}': no proper policy (no policy reaches a goal "
            "with probability 1 from it); add actions towards a goal or remove it from 'initial'")
