"""The generic MDP file: load, validate and dump any explainable MDP as JSON or YAML.

The format is documented in the README (section "engine"); in short::

    {"criterion": "total", "initial": {"s0": 1.0}, "goals": ["g"],
     "qas": [{"name": "time", "kind": "standard", "unit": "second", "weight": 1.0}],
     "transitions": [{"state": "s0", "action": "a", "next": {"g": 1.0}, "qa": {"time": 3.0}}]}

Optional keys: ``states`` (names, or name -> attributes; fixes the state order and allows
deliberate dead ends), ``alternatives`` (:class:`AlternativeSettings`), ``constraints``
(:class:`Constraint` list for a constrained solve) and ``description``. YAML files
(``.yaml``/``.yml``) hold the same structure. Every problem raises :class:`ModelError`
naming the file, the place (``transitions[3].next``), the problem and the fix.

>>> mf = parse_mdp({"initial": "s0", "goals": ["g"],
...                 "qas": [{"name": "time", "kind": "standard", "unit": "second"}],
...                 "transitions": [{"state": "s0", "action": "go", "next": "g", "qa": {"time": 3}}]})
>>> mf.mdp.n_states, float(mf.mdp.cost()[0])
(2, 3.0)
>>> parse_mdp({"initial": "s0", "goals": ["g"], "qas": [], "tarnsitions": []})  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
explainable_nav.errors.ModelError: <data>: top level: unknown key 'tarnsitions'; did you mean 'transitions'? valid keys: ...
"""

from __future__ import annotations

import difflib
import functools
import json
import math
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any, Iterable, Mapping, NoReturn, Sequence

import numpy as np

from explainable_nav.core.model import MDP, QA, Criterion, ModelError, QAKind, build_mdp
from explainable_nav.core.results import METHODS, AlternativeSettings, Constraint, Improvement, SoftPenalty

PROB_SUM_TOL = 1e-6

TOP_KEYS = ("description", "criterion", "initial", "goals", "states", "qas", "transitions",
            "alternatives", "constraints")
QA_KEYS = ("name", "kind", "weight", "unit", "unit_plural", "noun", "event", "scale", "levels")
TRANSITION_KEYS = ("state", "action", "next", "qa", "offset", "attrs")
ALTERNATIVE_KEYS = ("order", "demote", "improvement", "default_improvement", "time_limit", "tolerance", "method")
IMPROVEMENT_KEYS = ("relative", "absolute")
CONSTRAINT_KEYS = ("qa", "bound", "soft")
SOFT_KEYS = ("scale", "kind", "pieces", "max_violation")
SOFT_KINDS = ("linear", "quadratic")
YAML_SUFFIXES = (".yaml", ".yml")


@dataclass(frozen=True)
class MdpFile:
    """What an MDP file holds: the model, how to pick alternatives, optional constraints."""

    mdp: MDP
    alternatives: AlternativeSettings = field(default_factory=AlternativeSettings)
    constraints: tuple[Constraint, ...] = ()
    description: str = ""
    source: str = "<data>"


# --- reading ------------------------------------------------------------------------------

class _NonFinite:
    """Stands for a NaN/Infinity literal, which Python's json accepts but JSON does not.

    Kept as a marker (instead of failing in the decoder) so the error can name its place.
    """

    def __init__(self, text: str) -> None:
        self.text = text


class _DuplicateKeys(dict):
    """A JSON object whose keys repeat (json keeps the last silently); the checker reports it."""

    duplicates: tuple[str, ...] = ()


def _json_object(pairs: list[tuple[str, Any]]) -> dict:
    out: dict = {}
    dups = []
    for k, v in pairs:
        if k in out:
            dups.append(k)
        out[k] = v
    if dups:
        out = _DuplicateKeys(out)
        out.duplicates = tuple(dups)
    return out


@functools.lru_cache(maxsize=1)
def _yaml_loader():
    import yaml

    class Loader(yaml.SafeLoader):
        """SafeLoader that refuses repeated keys (PyYAML keeps the last silently)."""

    def construct_map(loader, node):
        seen = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = loader.construct_object(key_node, deep=True)
            try:
                repeated = key in seen
                seen.add(key)
            except TypeError:  # unhashable key: construct_mapping reports it
                continue
            if repeated:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} appears twice; keep one", key_node.start_mark)
        return loader.construct_mapping(node, deep=True)

    Loader.add_constructor("tag:yaml.org,2002:map", construct_map)
    return Loader


def read_data(path: str | Path) -> Any:
    """The raw structure of a JSON or YAML file (by extension); syntax errors carry line:column."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".json", *YAML_SUFFIXES):
        raise ModelError(f"{path}: unknown file type '{suffix}'; name the file *.json, *.yaml or *.yml")
    try:
        text = path.read_text(encoding="utf-8-sig")  # -sig: tolerate the BOM some editors write
    except UnicodeDecodeError as exc:
        raise ModelError(f"{path}: not UTF-8 text (byte {exc.start}); save the file as UTF-8") from None
    if suffix in YAML_SUFFIXES:
        import yaml

        try:
            return yaml.load(text, Loader=_yaml_loader())
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else str(path)
            problem = " ".join(str(exc.problem or exc.context or "syntax error").split())
            raise ModelError(f"{where}: invalid YAML: {problem}") from None
        except yaml.YAMLError as exc:
            raise ModelError(f"{path}: invalid YAML: {' '.join(str(exc).split())}") from None
    try:
        return json.loads(text, parse_constant=_NonFinite, object_pairs_hook=_json_object)
    except json.JSONDecodeError as exc:
        raise ModelError(f"{path}:{exc.lineno}:{exc.colno}: invalid JSON: {exc.msg}") from None


def load_mdp(path: str | Path) -> MdpFile:
    """Load and validate an MDP file (``.json``, ``.yaml`` or ``.yml``)."""
    return parse_mdp(read_data(path), source=str(path))


# --- validation ---------------------------------------------------------------------------

def _close(word: str, valid: Iterable[str]) -> str:
    """'; did you mean 'x'?' when a valid word is close to ``word``, else ''."""
    close = difflib.get_close_matches(str(word), list(valid), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


def _suggest(word: str, valid: Iterable[str]) -> str:
    valid = list(valid)
    close = difflib.get_close_matches(str(word), valid, n=1, cutoff=0.6)
    if close:
        return f"did you mean '{close[0]}'?"
    if len(valid) <= 12:
        return f"valid: {', '.join(valid)}"
    return f"valid names include {', '.join(valid[:8])}, ..."


class _Checker:
    """Type and range checks that name the place of every problem."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, place: str, problem: str, fix: str | None = None) -> NoReturn:
        sep = " " if problem.endswith("?") else "; "  # after "did you mean 'x'?"
        raise ModelError(f"{self.source}: {place}: {problem}" + (f"{sep}{fix}" if fix else ""))

    def obj(self, value: Any, place: str, keys: Sequence[str], required: Sequence[str] = ()) -> Mapping:
        if not isinstance(value, Mapping):
            self.fail(place, f"expected an object with keys {', '.join(keys)}, got {_kind(value)}")
        self.no_duplicates(value, place)
        for k in value:
            if k not in keys:
                self.fail(place, f"unknown key '{k}'" + _close(k, keys), f"valid keys: {', '.join(keys)}")
        for k in required:
            if k not in value:
                self.fail(place, f"missing key '{k}'", f"add \"{k}\"")
        return value

    def mapping(self, value: Any, place: str, what: str) -> Mapping:
        if not isinstance(value, Mapping):
            self.fail(place, f"expected an object mapping {what}, got {_kind(value)}")
        self.no_duplicates(value, place)
        for k in value:
            if not isinstance(k, str) or not k:
                self.fail(place, f"key {k!r} must be a non-empty string", "quote it (in YAML, e.g. '1' or 'no')")
        return value

    def no_duplicates(self, value: Mapping, place: str) -> None:
        dups = getattr(value, "duplicates", ())
        if dups:
            self.fail(place, f"key '{dups[0]}' appears twice", "keep one")

    def seq(self, value: Any, place: str, what: str) -> list:
        if not isinstance(value, list):
            self.fail(place, f"expected a list of {what}, got {_kind(value)}")
        return value

    def string(self, value: Any, place: str) -> str:
        if not isinstance(value, str) or not value:
            self.fail(place, f"expected a non-empty string, got {_kind(value)}",
                      "quote it (in YAML, e.g. '1' or 'no')" if value is not None else None)
        return value

    def number(self, value: Any, place: str, *, minimum: float | None = 0.0, positive: bool = False,
               below: float | None = None) -> float:
        if isinstance(value, _NonFinite):
            self.fail(place, f"{value.text} is not a number JSON allows", "use a finite number")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            hint = "write the number without quotes" if isinstance(value, str) and _is_number(value) else None
            self.fail(place, f"expected a number, got {_kind(value)}", hint)
        v = float(value)
        if not math.isfinite(v):
            self.fail(place, f"{value!r} is not a finite number", "use a finite number")
        if positive and v <= 0:
            self.fail(place, f"{value!r} must be > 0", None)
        if minimum is not None and v < minimum:
            what = "a negative value" if minimum == 0 else f"below {minimum:g}"
            self.fail(place, f"{value!r} is {what}", f"use a value >= {minimum:g}")
        if below is not None and v >= below:
            self.fail(place, f"{value!r} must be < {below:g}", None)
        return v

    def integer(self, value: Any, place: str, minimum: int) -> int:
        v = self.number(value, place, minimum=minimum)
        if v != int(v):
            self.fail(place, f"{value!r} must be a whole number", None)
        return int(v)

    def plain(self, value: Any, place: str) -> Any:
        """Attributes: any JSON value, but finite and without repeated keys."""
        if isinstance(value, Mapping):
            self.mapping(value, place, "names to values")
            return {k: self.plain(v, f"{place}.{k}") for k, v in value.items()}
        if isinstance(value, list):
            return [self.plain(v, f"{place}[{i}]") for i, v in enumerate(value)]
        if isinstance(value, _NonFinite) or (isinstance(value, float) and not math.isfinite(value)):
            self.number(value, place)
        if value is None or isinstance(value, (str, bool, int, float)):
            return value
        self.fail(place, f"{_kind(value)} is not a plain JSON value", None)


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _kind(value: Any) -> str:
    if isinstance(value, _NonFinite):
        return value.text
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if value is None:
        return "null"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, Mapping):
        return "an object"
    if isinstance(value, list):
        return "a list"
    return type(value).__name__


def parse_mdp(data: Any, source: str = "<data>") -> MdpFile:
    """Validate the structure of an MDP file (already decoded) and build the model.

    ``source`` prefixes every error message (usually the file name).
    """
    c = _Checker(source)
    top = c.obj(data, "top level", TOP_KEYS, required=("initial", "qas", "transitions"))
    description = c.string(top["description"], "description") if "description" in top else ""
    criterion = c.string(top.get("criterion", "total"), "criterion")
    if criterion not in [k.value for k in Criterion]:
        c.fail("criterion", f"'{criterion}' is not a criterion",
               "use 'total' (expected total cost to a goal) or 'average' (long-run average cost)"
               + _close(criterion, [k.value for k in Criterion]))
    criterion = Criterion(criterion)

    qas = _parse_qas(c, top["qas"])
    qa_by_name = {q.name: q for q in qas}
    goals = _parse_goals(c, top.get("goals", []), criterion)
    declared, state_attrs = _parse_states(c, top.get("states"))
    initial = _parse_initial(c, top["initial"])
    transitions, offsets = _parse_transitions(c, top["transitions"], qa_by_name, set(goals))

    _check_state_names(c, criterion, goals, declared, initial, transitions)
    settings = _parse_alternatives(c, top.get("alternatives", {}), qa_by_name)
    constraints = _parse_constraints(c, top.get("constraints", []), qa_by_name)

    if declared:
        # build_mdp numbers states by first appearance (goals, then initial, then transitions);
        # listing the declared states first in `initial` (probability 0 where not initial) makes
        # the `states` order the model's order, which keeps load -> dump -> load exact.
        goal_set = set(goals)
        goals = [s for s in declared if s in goal_set] + [g for g in goals if g not in set(declared)]
        initial = {**{s: initial.get(s, 0.0) for s in declared if s not in goal_set or s in initial}, **initial}
    try:
        mdp = build_mdp(criterion, initial, qas, transitions, goals=goals, state_attrs=state_attrs,
                        offset=offsets)
    except ModelError as exc:
        raise ModelError(f"{source}: {exc}") from None
    return MdpFile(mdp=mdp, alternatives=settings, constraints=constraints, description=description,
                   source=source)


def _parse_qas(c: _Checker, value: Any) -> list[QA]:
    items = c.seq(value, "qas", "quality attributes")
    if not items:
        c.fail("qas", "empty", "define at least one quality attribute, e.g. "
               "{\"name\": \"time\", \"kind\": \"standard\", \"unit\": \"second\"}")
    kinds = [k.value for k in QAKind]
    out: list[QA] = []
    seen: dict[str, int] = {}
    for i, raw in enumerate(items):
        place = f"qas[{i}]"
        q = c.obj(raw, place, QA_KEYS, required=("name", "kind"))
        name = c.string(q["name"], f"{place}.name")
        if name in seen:
            c.fail(f"{place}.name", f"QA '{name}' is already defined at qas[{seen[name]}]", "give each QA its own name")
        seen[name] = i
        kind = c.string(q["kind"], f"{place}.kind")
        if kind not in kinds:
            c.fail(f"{place}.kind", f"'{kind}' is not a QA kind",
                   f"use one of {', '.join(kinds)}" + _close(kind, kinds))
        kind = QAKind(kind)
        levels: dict[str, float] = {}
        if kind is QAKind.NONSTANDARD:
            if "levels" not in q:
                c.fail(place, f"nonstandard QA '{name}' has no 'levels'",
                       "add \"levels\": {level name: penalty, ...}, e.g. {\"none\": 0, \"some\": 1}")
            lv = c.mapping(q["levels"], f"{place}.levels", "level names to penalties")
            if not lv:
                c.fail(f"{place}.levels", "empty", "give at least one level name with its penalty")
            levels = {k: c.number(v, f"{place}.levels.{k}") for k, v in lv.items()}
        elif "levels" in q:
            c.fail(f"{place}.levels", f"only a nonstandard QA has levels (this one is '{kind.value}')",
                   "remove 'levels' or set \"kind\": \"nonstandard\"")
        texts = {k: c.string(q[k], f"{place}.{k}") for k in ("unit", "unit_plural", "noun", "event") if k in q}
        if "event" in texts and kind is not QAKind.COUNT:
            c.fail(f"{place}.event", f"only a count QA names an event (this one is '{kind.value}')",
                   "remove 'event' or set \"kind\": \"count\"")
        weight = c.number(q.get("weight", 1.0), f"{place}.weight")
        scale = c.number(q.get("scale", 1.0), f"{place}.scale", positive=True)
        try:
            out.append(QA(name, kind, weight=weight, levels=tuple(levels.items()), scale=scale, **texts))
        except ModelError as exc:
            c.fail(place, str(exc))
    return out


def _parse_goals(c: _Checker, value: Any, criterion: Criterion) -> list[str]:
    goals = c.seq(value, "goals", "state names")
    out = []
    for i, g in enumerate(goals):
        name = c.string(g, f"goals[{i}]")
        if name in out:
            c.fail(f"goals[{i}]", f"goal '{name}' is listed twice", "list it once")
        out.append(name)
    if criterion is Criterion.AVERAGE and out:
        c.fail("goals", "the 'average' criterion has no goals (it runs forever)",
               "remove 'goals', or set \"criterion\": \"total\"")
    if criterion is Criterion.TOTAL and not out:
        c.fail("goals", "missing or empty; the 'total' criterion needs at least one absorbing goal state",
               "add \"goals\": [\"...\"], or set \"criterion\": \"average\"")
    return out


def _parse_states(c: _Checker, value: Any) -> tuple[list[str] | None, dict[str, dict]]:
    if value is None:
        return None, {}
    if isinstance(value, list):
        names = [c.string(s, f"states[{i}]") for i, s in enumerate(value)]
        attrs: dict[str, dict] = {}
    else:
        m = c.mapping(value, "states", "state names to attribute objects")
        names = list(m)
        attrs = {}
        for s, a in m.items():
            a = {} if a is None else a
            attrs[s] = c.plain(c.mapping(a, f"states.{s}", "attribute names to values"), f"states.{s}")
    seen = set()
    for i, s in enumerate(names):
        if s in seen:
            c.fail(f"states[{i}]", f"state '{s}' is listed twice", "list it once")
        seen.add(s)
    return names, attrs


def _parse_initial(c: _Checker, value: Any) -> dict[str, float]:
    if isinstance(value, str):
        return {c.string(value, "initial"): 1.0}
    m = c.mapping(value, "initial", "states to probabilities (or give one state name)")
    if not m:
        c.fail("initial", "empty", "give the start state, e.g. \"initial\": \"s0\"")
    out = {s: c.number(p, f"initial.{s}") for s, p in m.items()}
    total = sum(out.values())
    if abs(total - 1.0) > PROB_SUM_TOL:
        c.fail("initial", f"probabilities sum to {total:.9g}, not 1", "make them add up to 1")
    return out


def _parse_transitions(c: _Checker, value: Any, qas: Mapping[str, QA], goals: set[str]):
    items = c.seq(value, "transitions", "transition objects")
    out = []
    offsets: dict[tuple[str, str], float] = {}
    seen: dict[tuple[str, str], int] = {}
    for i, raw in enumerate(items):
        place = f"transitions[{i}]"
        t = c.obj(raw, place, TRANSITION_KEYS, required=("state", "action", "next"))
        s = c.string(t["state"], f"{place}.state")
        if s in goals:
            c.fail(f"{place}.state", f"'{s}' is a goal, and goals are absorbing (no actions)",
                   f"remove this transition or remove '{s}' from 'goals'")
        a = c.string(t["action"], f"{place}.action")
        if (s, a) in seen:
            c.fail(f"{place}.action", f"state '{s}' already has action '{a}' (transitions[{seen[s, a]}])",
                   "give each action of a state its own name")
        seen[s, a] = i
        nxt = _parse_next(c, t["next"], f"{place}.next")
        qa = _parse_qa_values(c, t.get("qa", {}), f"{place}.qa", qas)
        if "offset" in t:
            offsets[s, a] = c.number(t["offset"], f"{place}.offset")
        attrs = c.plain(c.mapping(t["attrs"], f"{place}.attrs", "attribute names to values"),
                        f"{place}.attrs") if "attrs" in t else {}
        out.append((s, a, nxt, qa, attrs))
    return out, offsets


def _parse_next(c: _Checker, value: Any, place: str) -> dict[str, float]:
    if isinstance(value, str):
        return {c.string(value, place): 1.0}
    m = c.mapping(value, place, "next states to probabilities")
    if not m:
        c.fail(place, "no next state", "give next states with probabilities, e.g. {\"s1\": 1.0}")
    out = {t: c.number(p, f"{place}.{t}") for t, p in m.items()}
    total = sum(out.values())
    if abs(total - 1.0) > PROB_SUM_TOL:
        c.fail(place, f"probabilities sum to {total:.9g}, not 1", "make them add up to 1")
    return out


def _parse_qa_values(c: _Checker, value: Any, place: str, qas: Mapping[str, QA]) -> dict[str, Any]:
    m = c.mapping(value, place, "QA names to values")
    out: dict[str, Any] = {}
    for name, v in m.items():
        if name not in qas:
            c.fail(place, f"unknown QA '{name}'", f"{_suggest(name, qas)} (QAs are defined under 'qas')")
        q = qas[name]
        where = f"{place}.{name}"
        if q.kind is QAKind.NONSTANDARD:
            if not isinstance(v, Mapping):
                c.fail(where, f"QA '{name}' is nonstandard, so its value maps level -> expected occurrences, "
                       f"not {_kind(v)}", f"write e.g. {{\"{q.level_names[0]}\": 1}}")
            levels = c.mapping(v, where, "levels to expected occurrences")
            occ = {}
            for lv, n in levels.items():
                if lv not in q.level_names:
                    c.fail(where, f"unknown level '{lv}' of QA '{name}'", _suggest(lv, q.level_names))
                occ[lv] = c.number(n, f"{where}.{lv}")
            out[name] = occ
        else:
            out[name] = c.number(v, where)
    return out


def _check_state_names(c: _Checker, criterion: Criterion, goals: list[str], declared: list[str] | None,
                       initial: Mapping[str, float], transitions: list) -> None:
    """Every state name must be a goal, have an action, or be listed under 'states'.

    A name that only ever appears as a successor or in 'initial' is almost always a typo;
    a deliberate dead end is kept by listing it under 'states'.
    """
    acting = {t[0] for t in transitions}
    known = acting | set(goals) | set(declared or ())
    universe = list(dict.fromkeys([*goals, *(declared or ()), *(t[0] for t in transitions)]))
    why = "it is not a goal, has no action and is not listed under 'states'"
    fix = "if it is a dead end on purpose, list it under 'states'"

    def check(name: str, place: str) -> None:
        if name not in known:
            hint = _suggest(name, universe)
            c.fail(place, f"unknown state '{name}' ({why})",
                   f"{hint} {fix.capitalize()}" if hint.startswith("did") else fix)

    for s in initial:
        check(s, f"initial.{s}")
    for i, t in enumerate(transitions):
        for nxt in t[2]:
            check(nxt, f"transitions[{i}].next")
    if criterion is Criterion.AVERAGE:
        def needs_action(name: str, place: str) -> None:
            if name not in acting:
                c.fail(place, f"state '{name}' has no action; under 'average' every state needs one",
                       f"add a transition from '{name}' (a self-loop makes it absorbing)")

        for s in (declared or ()):
            needs_action(s, f"states.{s}")
        for i, t in enumerate(transitions):
            for nxt in t[2]:
                needs_action(nxt, f"transitions[{i}].next")
        for s in initial:
            needs_action(s, f"initial.{s}")


def _parse_improvement(c: _Checker, value: Any, place: str) -> Improvement:
    m = c.obj(value, place, IMPROVEMENT_KEYS)
    rel = c.number(m.get("relative", 0.0 if "absolute" in m else Improvement().relative),
                   f"{place}.relative", below=1.0)
    ab = c.number(m.get("absolute", 0.0), f"{place}.absolute")
    if rel == 0 and ab == 0:
        c.fail(place, "an improvement of 0 asks for nothing better than the solution",
               "set 'relative' (e.g. 0.01 = 1%) or 'absolute' > 0")
    return Improvement(relative=rel, absolute=ab)


def _parse_alternatives(c: _Checker, value: Any, qas: Mapping[str, QA]) -> AlternativeSettings:
    m = c.obj(value, "alternatives", ALTERNATIVE_KEYS)
    kw: dict[str, Any] = {}
    if "order" in m:
        items = c.seq(m["order"], "alternatives.order", "QA names")
        order = [c.string(q, f"alternatives.order[{i}]") for i, q in enumerate(items)]
        for i, q in enumerate(order):
            if q not in qas:
                c.fail(f"alternatives.order[{i}]", f"unknown QA '{q}'", _suggest(q, qas))
            if q in order[:i]:
                c.fail(f"alternatives.order[{i}]", f"QA '{q}' is listed twice", "list it once")
        kw["order"] = tuple(order)
    if "demote" in m:
        kw["demote"] = c.number(m["demote"], "alternatives.demote", positive=True)
    if "improvement" in m:
        imp = c.mapping(m["improvement"], "alternatives.improvement", "QA names to {relative, absolute}")
        for q in imp:
            if q not in qas:
                c.fail("alternatives.improvement", f"unknown QA '{q}'", _suggest(q, qas))
        kw["improvement"] = {q: _parse_improvement(c, v, f"alternatives.improvement.{q}") for q, v in imp.items()}
    if "default_improvement" in m:
        kw["default_improvement"] = _parse_improvement(c, m["default_improvement"], "alternatives.default_improvement")
    if "time_limit" in m:
        kw["time_limit"] = c.number(m["time_limit"], "alternatives.time_limit", positive=True)
    if "tolerance" in m:
        kw["tolerance"] = c.number(m["tolerance"], "alternatives.tolerance")
    if "method" in m:
        method = c.string(m["method"], "alternatives.method")
        if method not in METHODS:
            c.fail("alternatives.method", f"unknown method '{method}'", f"use one of {', '.join(METHODS)}")
        kw["method"] = method
    return AlternativeSettings(**kw)


def _parse_constraints(c: _Checker, value: Any, qas: Mapping[str, QA]) -> tuple[Constraint, ...]:
    out = []
    for i, raw in enumerate(c.seq(value, "constraints", "constraint objects")):
        place = f"constraints[{i}]"
        m = c.obj(raw, place, CONSTRAINT_KEYS, required=("qa", "bound"))
        q = c.string(m["qa"], f"{place}.qa")
        if q not in qas:
            c.fail(f"{place}.qa", f"unknown QA '{q}'", _suggest(q, qas))
        bound = c.number(m["bound"], f"{place}.bound")
        soft = None
        if "soft" in m:
            s = c.obj(m["soft"], f"{place}.soft", SOFT_KEYS, required=("scale",))
            kind = c.string(s.get("kind", "quadratic"), f"{place}.soft.kind")
            if kind not in SOFT_KINDS:
                c.fail(f"{place}.soft.kind", f"'{kind}' is not a penalty kind",
                       "use 'linear' or 'quadratic'" + _close(kind, SOFT_KINDS))
            soft = SoftPenalty(
                scale=c.number(s["scale"], f"{place}.soft.scale", positive=True), kind=kind,
                pieces=c.integer(s.get("pieces", SoftPenalty(1.0).pieces), f"{place}.soft.pieces", 1),
                max_violation=(c.number(s["max_violation"], f"{place}.soft.max_violation", positive=True)
                               if s.get("max_violation") is not None else None))
        out.append(Constraint(q, bound, soft))
    return tuple(out)


# --- writing ------------------------------------------------------------------------------

def _plain(value: Any) -> Any:
    """Attributes as JSON-able Python values (numpy scalars, tuples -> lists)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Enum):
        return value.value
    return value


def _dump_qa(q: QA) -> dict:
    out: dict[str, Any] = {"name": q.name, "kind": q.kind.value, "weight": float(q.weight)}
    for k in ("unit", "unit_plural", "noun", "event"):
        if getattr(q, k) is not None:
            out[k] = getattr(q, k)
    if q.scale != 1.0:
        out["scale"] = float(q.scale)
    if q.levels:
        out["levels"] = {n: float(p) for n, p in q.levels}
    return out


def _dump_improvement(imp: Improvement) -> dict:
    return {"relative": float(imp.relative), "absolute": float(imp.absolute)}


def _dump_alternatives(s: AlternativeSettings) -> dict:
    d = AlternativeSettings()
    out: dict[str, Any] = {}
    if s.order is not None:
        out["order"] = list(s.order)
    for k in ("demote", "time_limit", "tolerance"):
        if getattr(s, k) != getattr(d, k):
            out[k] = float(getattr(s, k))
    if s.improvement:
        out["improvement"] = {q: _dump_improvement(i) for q, i in s.improvement.items()}
    if s.default_improvement != d.default_improvement:
        out["default_improvement"] = _dump_improvement(s.default_improvement)
    if s.method != d.method:
        out["method"] = s.method
    return out


def dump_constraint(k: Constraint) -> dict:
    """One ``constraints`` entry of the file format."""
    out: dict[str, Any] = {"qa": k.qa, "bound": float(k.bound)}
    if k.soft is not None:
        soft: dict[str, Any] = {"scale": float(k.soft.scale), "kind": k.soft.kind, "pieces": int(k.soft.pieces)}
        if k.soft.max_violation is not None:
            soft["max_violation"] = float(k.soft.max_violation)
        out["soft"] = soft
    return out


def dump_mdp(mdp: MDP | MdpFile, alternatives: AlternativeSettings | None = None,
             constraints: Sequence[Constraint] | None = None, description: str | None = None) -> dict:
    """The file structure of ``mdp`` (a dict for ``json.dump``/``yaml.safe_dump``).

    ``states`` is always written, in the model's order, so that loading the result gives
    the same state numbering (goals are numbered first, as :func:`build_mdp` does).
    Passing an :class:`MdpFile` keeps its settings, constraints and description unless
    given explicitly.
    """
    if isinstance(mdp, MdpFile):
        alternatives = mdp.alternatives if alternatives is None else alternatives
        constraints = mdp.constraints if constraints is None else constraints
        description = mdp.description if description is None else description
        mdp = mdp.mdp
    out: dict[str, Any] = {}
    if description:
        out["description"] = description
    out["criterion"] = mdp.criterion.value
    out["initial"] = {mdp.states[s].name: float(mdp.initial[s]) for s in np.flatnonzero(mdp.initial > 0)}
    if mdp.criterion is Criterion.TOTAL:
        out["goals"] = [mdp.states[s].name for s in np.flatnonzero(mdp.goal)]
    if any(st.attrs for st in mdp.states):
        out["states"] = {st.name: _plain(st.attrs) for st in mdp.states}
    else:
        out["states"] = [st.name for st in mdp.states]
    out["qas"] = [_dump_qa(q) for q in mdp.qas]
    rows = []
    P = mdp.P.tocsr()
    for r in range(mdp.n_rows):
        lo, hi = P.indptr[r], P.indptr[r + 1]
        t: dict[str, Any] = {
            "state": mdp.states[int(mdp.sa_state[r])].name,
            "action": mdp.actions[r].name,
            "next": {mdp.states[int(j)].name: float(p) for j, p in zip(P.indices[lo:hi], P.data[lo:hi])},
        }
        qa: dict[str, Any] = {}
        for i, q in enumerate(mdp.qas):
            if q.kind is QAKind.NONSTANDARD:
                occ = {lv: float(n) for lv, n in zip(q.level_names, mdp.events[q.name][r]) if n != 0}
                if occ:
                    qa[q.name] = occ
            elif mdp.qa_values[r, i] != 0:
                qa[q.name] = float(mdp.qa_values[r, i])
        if qa:
            t["qa"] = qa
        if mdp.offset[r] != 0:
            t["offset"] = float(mdp.offset[r])
        if mdp.actions[r].attrs:
            t["attrs"] = _plain(mdp.actions[r].attrs)
        rows.append(t)
    out["transitions"] = rows
    if alternatives is not None:
        alt = _dump_alternatives(alternatives)
        if alt:
            out["alternatives"] = alt
    if constraints:
        out["constraints"] = [dump_constraint(k) for k in constraints]
    return out


def save_mdp(path: str | Path, mdp: MDP | MdpFile, **kwargs: Any) -> None:
    """Write :func:`dump_mdp` of ``mdp`` as JSON or YAML (by the file's extension)."""
    path = Path(path)
    data = dump_mdp(mdp, **kwargs)
    if path.suffix.lower() in YAML_SUFFIXES:
        import yaml

        path.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True), encoding="utf-8")
    elif path.suffix.lower() == ".json":
        path.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    else:
        raise ModelError(f"{path}: unknown file type '{path.suffix}'; name the file *.json, *.yaml or *.yml")


__all__ = ["MdpFile", "load_mdp", "parse_mdp", "dump_mdp", "dump_constraint", "save_mdp", "read_data"]
