"""The generic MDP file format: what loads, what each error says, and the round trip."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from explainable_nav.core.mdp_file import MdpFile, dump_mdp, load_mdp, parse_mdp, save_mdp
from explainable_nav.core.model import MDP, QA, Criterion, ModelError, QAKind, build_mdp
from explainable_nav.core.results import AlternativeSettings, Constraint, Improvement, SoftPenalty

EXAMPLES = Path(__file__).resolve().parents[1] / "config" / "examples"

# Issue 2, item 3, verbatim.
ISSUE_JSON = """{"criterion": "total",
 "initial": {"s0": 1.0},
 "goals": ["g"],
 "qas": [{"name": "time", "kind": "standard", "unit": "second", "weight": 1.0},
         {"name": "risk", "kind": "count", "weight": 10.0},
         {"name": "intrusion", "kind": "nonstandard", "weight": 3.0, "levels": {"none": 0, "some": 1, "very": 3}}],
 "transitions": [{"state": "s0", "action": "a", "next": {"s1": 0.7, "s2": 0.3},
                  "qa": {"time": 3.0, "risk": 0.1, "intrusion": {"some": 1.0}}}]}
"""

# The issue's fragment leaves s1 and s2 without actions; these make it a complete model.
COMPLETION = [
    {"state": "s1", "action": "b", "next": {"g": 1.0}, "qa": {"time": 1.0, "intrusion": {"very": 2}}},
    {"state": "s2", "action": "b", "next": {"g": 0.5, "s2": 0.5}, "qa": {"risk": 0.2}},
]


def issue_data() -> dict:
    data = json.loads(ISSUE_JSON)
    data["transitions"] += copy.deepcopy(COMPLETION)
    return data


def message(data, source: str = "model.json") -> str:
    with pytest.raises(ModelError) as exc:
        parse_mdp(data, source)
    text = str(exc.value)
    assert "\n" not in text
    assert text.startswith(f"{source}: ")
    return text


def assert_same_model(a: MDP, b: MDP) -> None:
    assert a.criterion is b.criterion
    assert [(s.name, dict(s.attrs)) for s in a.states] == [(s.name, dict(s.attrs)) for s in b.states]
    assert a.qas == b.qas
    assert [(x.name, dict(x.attrs)) for x in a.actions] == [(x.name, dict(x.attrs)) for x in b.actions]
    np.testing.assert_array_equal(a.sa_state, b.sa_state)
    np.testing.assert_array_equal(a.sa_start, b.sa_start)
    np.testing.assert_array_equal(a.goal, b.goal)
    np.testing.assert_allclose(a.initial, b.initial, rtol=1e-12, atol=0)
    # build_mdp renormalises every row, which may move a probability by an ulp.
    np.testing.assert_allclose(a.P.toarray(), b.P.toarray(), rtol=1e-12, atol=0)
    np.testing.assert_array_equal(a.qa_values, b.qa_values)
    np.testing.assert_array_equal(a.offset, b.offset)
    assert set(a.events) == set(b.events)
    for q in a.events:
        np.testing.assert_array_equal(a.events[q], b.events[q])


# --- what loads ---------------------------------------------------------------------------

def test_issue_example_loads_with_its_meaning():
    m = parse_mdp(issue_data()).mdp
    assert m.criterion is Criterion.TOTAL
    assert [q.kind for q in m.qas] == [QAKind.STANDARD, QAKind.COUNT, QAKind.NONSTANDARD]
    assert m.qa("time").unit == "second"
    assert list(m.weights) == [1.0, 10.0, 3.0]
    assert m.qa("intrusion").levels == (("none", 0.0), ("some", 1.0), ("very", 3.0))
    r = m.row_of("s0", "a")
    assert list(m.qa_values[r]) == [3.0, 0.1, 1.0]  # intrusion: 1 x "some" (penalty 1)
    assert list(m.events["intrusion"][r]) == [0.0, 1.0, 0.0]
    assert m.P[r, m.state_index("s1")] == pytest.approx(0.7)
    assert m.P[r, m.state_index("s2")] == pytest.approx(0.3)
    r1 = m.row_of("s1", "b")
    assert m.qa_values[r1, 2] == 6.0  # 2 x "very" (penalty 3)
    assert m.qa_values[r1, 1] == 0.0  # a missing QA entry is 0
    assert m.initial[m.state_index("s0")] == 1.0 and m.goal[m.state_index("g")]


def test_issue_fragment_alone_names_the_state_without_actions(tmp_path):
    f = tmp_path / "fragment.json"
    f.write_text(ISSUE_JSON)
    with pytest.raises(ModelError, match=r"fragment\.json: transitions\[0\]\.next: unknown state 's1'.*'states'"):
        load_mdp(f)
    # Declared as deliberate dead ends, the fragment is a model without any proper policy.
    data = json.loads(ISSUE_JSON)
    data["states"] = ["s1", "s2"]
    assert "initial state 's0': no proper policy" in message(data)


def test_shorthands_and_defaults():
    mf = parse_mdp({"initial": "a", "goals": ["g"], "qas": [{"name": "t", "kind": "count"}],
                    "transitions": [{"state": "a", "action": "go", "next": "g"}]})
    m = mf.mdp
    assert m.criterion is Criterion.TOTAL  # default criterion
    assert m.qa("t").weight == 1.0 and m.qa("t").scale == 1.0
    assert m.P[0, m.state_index("g")] == 1.0
    assert mf.alternatives == AlternativeSettings() and mf.constraints == ()


def test_optional_keys_map_to_the_core_types():
    data = issue_data()
    data["qas"][0].update(noun="travel time", unit_plural="seconds", scale=60.0)
    data["qas"][1].update(event="collision")
    data["transitions"][0].update(offset=1e-4, attrs={"type": "moveTo", "target": "s1"})
    data["states"] = {"s0": {"x": 1.5, "tags": ["a", None, True]}}
    data["alternatives"] = {"order": ["risk", "time"], "demote": 0.2, "time_limit": 5, "tolerance": 1e-4,
                            "method": "milp", "improvement": {"time": {"absolute": 2.0}},
                            "default_improvement": {"relative": 0.05}}
    data["constraints"] = [{"qa": "risk", "bound": 0.1},
                           {"qa": "time", "bound": 4, "soft": {"scale": 2.0, "kind": "linear"}},
                           {"qa": "intrusion", "bound": 1, "soft": {"scale": 1.0, "pieces": 4, "max_violation": 9}}]
    mf = parse_mdp(data)
    m = mf.mdp
    assert m.qa("time").label == "travel time" and m.qa("time").scale == 60.0
    assert m.qa("risk").event == "collision"
    r = m.row_of("s0", "a")
    assert m.offset[r] == 1e-4 and m.offset[m.row_of("s1", "b")] == 0.0
    assert m.actions[r].attrs == {"type": "moveTo", "target": "s1"}
    assert m.states[m.state_index("s0")].attrs == {"x": 1.5, "tags": ["a", None, True]}
    assert mf.alternatives == AlternativeSettings(
        order=("risk", "time"), demote=0.2, time_limit=5.0, tolerance=1e-4, method="milp",
        improvement={"time": Improvement(relative=0.0, absolute=2.0)},
        default_improvement=Improvement(relative=0.05))
    assert mf.alternatives.improvement_for("time").threshold(10.0) == 8.0
    assert mf.constraints == (
        Constraint("risk", 0.1),
        Constraint("time", 4.0, SoftPenalty(2.0, kind="linear")),
        Constraint("intrusion", 1.0, SoftPenalty(1.0, kind="quadratic", pieces=4, max_violation=9.0)))


def test_states_fix_the_order_and_allow_declared_dead_ends():
    data = {"initial": "a", "goals": ["g"], "states": ["g", "trap", "b", "a"],
            "qas": [{"name": "t", "kind": "count"}],
            "transitions": [{"state": "a", "action": "risky", "next": {"g": 0.5, "trap": 0.5}},
                            {"state": "a", "action": "safe", "next": "b"},
                            {"state": "b", "action": "go", "next": "g"}]}
    m = parse_mdp(data).mdp
    assert [s.name for s in m.states] == ["g", "trap", "b", "a"]
    assert list(m.rows(m.state_index("trap"))) == []


def test_average_criterion_example_loads():
    mf = load_mdp(EXAMPLES / "patrol_average.yaml")
    m = mf.mdp
    assert m.criterion is Criterion.AVERAGE and not m.goal.any()
    assert m.qa("energy").unit == "watt-hour"
    assert mf.description.startswith("Average-criterion example")


# --- every error names its place, the problem and the fix ---------------------------------

def _mutate(fn):
    data = issue_data()
    fn(data)
    return data


ERRORS = [
    # (mutation, the place, words of the problem / fix)
    ("unknown state", lambda d: d["transitions"][0]["next"].update({"s3": 0.0}),
     "transitions[0].next", ["unknown state 's3'", "list it under 'states'"]),
    ("unknown state, typo", lambda d: d["transitions"][1]["next"].update({"s22": 1.0, "g": 0.0}),
     "transitions[1].next", ["unknown state 's22'", "did you mean 's2'?"]),
    ("unknown initial state", lambda d: d.update(initial={"s9": 1.0}), "initial.s9", ["unknown state 's9'"]),
    ("probabilities", lambda d: d["transitions"][0]["next"].update(s1=0.6),
     "transitions[0].next", ["sum to 0.9, not 1", "add up to 1"]),
    ("initial probabilities", lambda d: d.update(initial={"s0": 0.5, "s1": 0.4}),
     "initial", ["sum to 0.9, not 1", "add up to 1"]),
    ("negative QA", lambda d: d["transitions"][0]["qa"].update(time=-3),
     "transitions[0].qa.time", ["negative", ">= 0"]),
    ("negative occurrences", lambda d: d["transitions"][0]["qa"]["intrusion"].update(some=-1),
     "transitions[0].qa.intrusion.some", ["negative", ">= 0"]),
    ("negative probability", lambda d: d["transitions"][0]["next"].update(s1=1.3, s2=-0.3),
     "transitions[0].next.s2", ["negative"]),
    ("negative weight", lambda d: d["qas"][1].update(weight=-1), "qas[1].weight", ["negative"]),
    ("NaN (Python float)", lambda d: d["transitions"][0]["qa"].update(risk=float("nan")),
     "transitions[0].qa.risk", ["not a finite number", "finite"]),
    ("Infinity (Python float)", lambda d: d["qas"][0].update(weight=math.inf), "qas[0].weight", ["finite"]),
    ("unknown top-level key", lambda d: d.update(goal=["g"]), "top level", ["unknown key 'goal'", "did you mean 'goals'?"]),
    ("unknown transition key", lambda d: d["transitions"][0].update(nxt={}), "transitions[0]",
     ["unknown key 'nxt'", "did you mean 'next'?", "valid keys:"]),
    ("unknown QA key", lambda d: d["qas"][0].update(units="s"), "qas[0]", ["did you mean 'unit'?"]),
    ("unknown QA in a transition", lambda d: d["transitions"][0]["qa"].update(tme=1),
     "transitions[0].qa", ["unknown QA 'tme'", "did you mean 'time'?"]),
    ("unknown level", lambda d: d["transitions"][0]["qa"]["intrusion"].update(vry=1),
     "transitions[0].qa.intrusion", ["unknown level 'vry'", "did you mean 'very'?"]),
    ("unknown criterion", lambda d: d.update(criterion="avg"), "criterion", ["'avg'", "did you mean 'average'?"]),
    ("unknown QA kind", lambda d: d["qas"][1].update(kind="counts"), "qas[1].kind", ["did you mean 'count'?"]),
    ("missing top-level key", lambda d: d.pop("initial"), "top level", ["missing key 'initial'"]),
    ("missing key", lambda d: d["transitions"][1].pop("next"), "transitions[1]", ["missing key 'next'", "add"]),
    ("missing levels", lambda d: d["qas"][2].pop("levels"), "qas[2]", ["no 'levels'", "add \"levels\""]),
    ("levels on a count QA", lambda d: d["qas"][1].update(levels={"x": 1}), "qas[1].levels", ["only a nonstandard"]),
    ("string number", lambda d: d["transitions"][0]["qa"].update(time="3"), "transitions[0].qa.time",
     ["expected a number, got the string '3'", "without quotes"]),
    ("boolean number", lambda d: d["qas"][0].update(weight=True), "qas[0].weight", ["the boolean true"]),
    ("wrong container", lambda d: d.update(qas={"time": {}}), "qas", ["expected a list"]),
    ("nonstandard value as number", lambda d: d["transitions"][0]["qa"].update(intrusion=2),
     "transitions[0].qa.intrusion", ["level -> expected occurrences"]),
    ("non-string state", lambda d: d["transitions"][1].update(state=7), "transitions[1].state",
     ["non-empty string", "quote it"]),
    ("goal with actions", lambda d: d["transitions"].append({"state": "g", "action": "x", "next": "g"}),
     "transitions[3].state", ["'g' is a goal", "remove"]),
    ("repeated action", lambda d: d["transitions"].append({"state": "s1", "action": "b", "next": "g"}),
     "transitions[3].action", ["already has action 'b' (transitions[1])"]),
    ("repeated QA", lambda d: d["qas"].append({"name": "time", "kind": "count"}), "qas[3].name", ["already defined at qas[0]"]),
    ("no goals under total", lambda d: d.pop("goals"), "goals", ["needs at least one", "average"]),
    ("goals under average", lambda d: d.update(criterion="average"), "goals", ["has no goals", "remove 'goals'"]),
    ("no proper policy", lambda d: d["transitions"][2].update(next={"s2": 1.0}),
     "initial state 's0'", ["no proper policy", "add actions towards a goal"]),
    ("zero scale", lambda d: d["qas"][0].update(scale=0), "qas[0].scale", ["must be > 0"]),
    ("order names unknown QA", lambda d: d.update(alternatives={"order": ["time", "rsk"]}),
     "alternatives.order[1]", ["unknown QA 'rsk'", "did you mean 'risk'?"]),
    ("zero improvement", lambda d: d.update(alternatives={"improvement": {"time": {"relative": 0}}}),
     "alternatives.improvement.time", ["improvement of 0", "relative"]),
    ("relative improvement of 100%", lambda d: d.update(alternatives={"default_improvement": {"relative": 1}}),
     "alternatives.default_improvement.relative", ["must be < 1"]),
    ("unknown alternatives key", lambda d: d.update(alternatives={"timelimit": 3}), "alternatives",
     ["did you mean 'time_limit'?"]),
    ("unknown method", lambda d: d.update(alternatives={"method": "simplex"}), "alternatives.method",
     ["unknown method 'simplex'", "use one of auto, branch, milp"]),
    ("soft penalty kind", lambda d: d.update(constraints=[{"qa": "risk", "bound": 1, "soft": {"scale": 1, "kind": "cubic"}}]),
     "constraints[0].soft.kind", ["'cubic'", "'linear' or 'quadratic'"]),
    ("constraint on unknown QA", lambda d: d.update(constraints=[{"qa": "danger", "bound": 1}]),
     "constraints[0].qa", ["unknown QA 'danger'"]),
    ("fractional pieces", lambda d: d.update(constraints=[{"qa": "risk", "bound": 1, "soft": {"scale": 1, "pieces": 2.5}}]),
     "constraints[0].soft.pieces", ["whole number"]),
    ("top level not an object", lambda d: d.clear() or d.update(x=1), "top level", ["unknown key 'x'"]),
]


@pytest.mark.parametrize("name,mutate,place,words", ERRORS, ids=[e[0] for e in ERRORS])
def test_error_names_place_problem_and_fix(name, mutate, place, words):
    text = message(_mutate(mutate))
    assert f"model.json: {place}: " in text or f"model.json: {place}" in text, text
    for w in words:
        assert w in text, text


def test_top_level_must_be_an_object():
    assert "top level: expected an object" in message([1, 2])


def test_average_state_without_action_is_named():
    data = {"criterion": "average", "initial": "a", "qas": [{"name": "t", "kind": "count"}],
            "transitions": [{"state": "a", "action": "go", "next": {"a": 0.5, "b": 0.5}}],
            "states": ["a", "b"]}
    assert "states.b: state 'b' has no action; under 'average'" in message(data)
    assert "self-loop" in message(data)


def _write(tmp_path, name: str, text: str) -> Path:
    f = tmp_path / name
    f.write_text(text)
    return f


def test_malformed_json_gives_line_and_column(tmp_path):
    bad = ISSUE_JSON.replace('"goals": ["g"],', '"goals": ["g"]')  # missing comma at the end of line 3
    f = _write(tmp_path, "bad.json", bad)
    with pytest.raises(ModelError) as exc:
        load_mdp(f)
    assert str(exc.value).startswith(f"{f}:4:2: invalid JSON: Expecting ',' delimiter")


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity"])
def test_json_nan_and_infinity_literals_are_rejected_at_their_place(tmp_path, literal):
    f = _write(tmp_path, "nan.json", ISSUE_JSON.replace('"risk": 0.1', f'"risk": {literal}'))
    with pytest.raises(ModelError, match=rf"nan\.json: transitions\[0\]\.qa\.risk: {literal} is not a number JSON allows"):
        load_mdp(f)


def test_json_nan_in_attributes_is_rejected(tmp_path):
    data = issue_data()
    data["transitions"][0]["attrs"] = {"speed": "X"}
    f = _write(tmp_path, "a.json", json.dumps(data).replace('"X"', "NaN"))
    with pytest.raises(ModelError, match=r"transitions\[0\]\.attrs\.speed: NaN"):
        load_mdp(f)


def test_json_repeated_key_is_rejected(tmp_path):
    f = _write(tmp_path, "dup.json", ISSUE_JSON.replace('"risk": 0.1', '"risk": 0.1, "risk": 0.2'))
    with pytest.raises(ModelError, match=r"dup\.json: transitions\[0\]\.qa: key 'risk' appears twice; keep one"):
        load_mdp(f)


def test_encoding(tmp_path):
    f = tmp_path / "bom.json"
    f.write_bytes(b"\xef\xbb\xbf" + ISSUE_JSON.replace('"transitions": [', '"transitions": [' + json.dumps(COMPLETION)[1:-1] + ",").encode())
    assert load_mdp(f).mdp.n_states == 4  # a byte-order mark is tolerated
    g = tmp_path / "latin1.json"
    g.write_bytes(ISSUE_JSON.replace('"s0"', '"s\xe9"').encode("latin-1"))
    with pytest.raises(ModelError, match=r"latin1\.json: not UTF-8 text .*save the file as UTF-8"):
        load_mdp(g)


def test_unknown_extension(tmp_path):
    f = _write(tmp_path, "model.txt", ISSUE_JSON)
    with pytest.raises(ModelError, match=r"unknown file type '\.txt'.*\*\.json, \*\.yaml or \*\.yml"):
        load_mdp(f)


# --- YAML ---------------------------------------------------------------------------------

def test_yaml_holds_the_same_structure(tmp_path):
    data = issue_data()
    f = _write(tmp_path, "issue.yaml", yaml.safe_dump(data, sort_keys=False))
    g = _write(tmp_path, "issue.json", json.dumps(data))
    assert_same_model(load_mdp(f).mdp, load_mdp(g).mdp)


def test_yaml_syntax_error_gives_line_and_column(tmp_path):
    f = _write(tmp_path, "bad.yml", "criterion: total\ninitial: {s0: 1.0\ngoals: [g]\n")
    with pytest.raises(ModelError, match=r"bad\.yml:\d+:\d+: invalid YAML: "):
        load_mdp(f)


def test_yaml_repeated_key_gives_line_and_column(tmp_path):
    f = _write(tmp_path, "dup.yaml", "criterion: total\ninitial: s0\ncriterion: average\n")
    with pytest.raises(ModelError, match=r"dup\.yaml:3:1: invalid YAML: key 'criterion' appears twice"):
        load_mdp(f)


def test_yaml_nan_is_rejected_at_its_place(tmp_path):
    data = issue_data()
    text = yaml.safe_dump(data, sort_keys=False).replace("risk: 0.1", "risk: .nan")
    f = _write(tmp_path, "nan.yaml", text)
    with pytest.raises(ModelError, match=r"nan\.yaml: transitions\[0\]\.qa\.risk: nan is not a finite number"):
        load_mdp(f)


def test_yaml_unquoted_boolean_state_name_is_explained(tmp_path):
    f = _write(tmp_path, "b.yaml", "initial: s0\ngoals: [g]\nqas: [{name: t, kind: count}]\n"
                                   "transitions: [{state: s0, action: go, next: {no: 1.0}}]\n")
    with pytest.raises(ModelError, match=r"transitions\[0\]\.next: key False must be a non-empty string; quote it"):
        load_mdp(f)


# --- round trip ---------------------------------------------------------------------------

@pytest.mark.parametrize("example", sorted(p.name for p in EXAMPLES.glob("*.*")))
def test_examples_round_trip(tmp_path, example):
    mf = load_mdp(EXAMPLES / example)
    for suffix in (".json", ".yaml"):
        out = tmp_path / f"again{suffix}"
        save_mdp(out, mf)
        again = load_mdp(out)
        assert_same_model(mf.mdp, again.mdp)
        assert again.description == mf.description
        assert dump_mdp(again) == dump_mdp(mf)


def test_round_trip_keeps_settings_constraints_attributes_and_order(tmp_path):
    data = issue_data()
    data["states"] = {"s2": {"room": "lab", "xy": [1.0, 2.5]}, "g": {}}
    data["transitions"][0]["attrs"] = {"type": "moveTo"}
    data["transitions"][1]["offset"] = 1e-4
    data["alternatives"] = {"order": ["intrusion"], "improvement": {"risk": {"relative": 0.1, "absolute": 0.01}}}
    data["constraints"] = [{"qa": "time", "bound": 9, "soft": {"scale": 3, "kind": "linear"}}]
    mf = parse_mdp(data)
    assert [s.name for s in mf.mdp.states] == ["g", "s2", "s0", "s1"]  # goals first, then 'states'
    f = tmp_path / "m.json"
    save_mdp(f, mf)
    again = load_mdp(f)
    assert_same_model(mf.mdp, again.mdp)
    assert again.alternatives == mf.alternatives and again.constraints == mf.constraints


def test_dump_of_a_model_built_in_code_reloads_identically():
    m = build_mdp(
        "total", {"a": 0.25, "b": 0.75},
        [QA("time", QAKind.STANDARD, weight=2.0, unit="second", scale=10.0),
         QA("bumps", QAKind.COUNT, event="bump"),
         QA("noise", QAKind.NONSTANDARD, levels={"low": 0.5, "high": 2.0}, noun="noise level")],
        [("b", "x", {"c": 0.3, "a": 0.7}, {"time": 1.0, "noise": {"high": 0.5}}, {"speed": 0.5}),
         ("a", "y", {"g": 1.0}, {"bumps": 0.01}),
         ("c", "z", {"c": 0.1, "g": 0.9}, {"noise": {"low": 1.0, "high": 1.0}}),
         ("a", "w", {"b": 1.0}, {})],
        goals=["g"], state_attrs={"c": {"floor": 2}}, offset={("a", "y"): 0.5})
    data = dump_mdp(m)
    assert json.loads(json.dumps(data)) == data  # plain JSON
    assert_same_model(m, parse_mdp(data).mdp)


@st.composite
def random_mdps(draw):
    criterion = draw(st.sampled_from(["total", "average"]))
    n = draw(st.integers(2, 5))
    names = [f"s{i}" for i in range(n)]
    targets = names + (["g"] if criterion == "total" else [])
    qas = [QA("t", QAKind.STANDARD, weight=draw(st.floats(0, 5)), unit="second"),
           QA("k", QAKind.COUNT, weight=draw(st.floats(0, 5))),
           QA("n", QAKind.NONSTANDARD, levels={"a": 0.0, "b": draw(st.floats(0, 3))})]
    value = st.floats(0, 100, allow_subnormal=False)
    transitions = []
    for s in names:
        for a in range(draw(st.integers(1, 3))):
            succ = draw(st.lists(st.sampled_from(targets), min_size=1, max_size=3, unique=True))
            if criterion == "total" and a == 0 and "g" not in succ:
                succ.append("g")  # keep a proper policy
            w = [draw(st.integers(1, 9)) for _ in succ]
            qa = {"t": draw(value), "n": {"b": draw(value)}}
            if draw(st.booleans()):
                qa["k"] = draw(value)
            transitions.append((s, f"a{a}", {t: wi / sum(w) for t, wi in zip(succ, w)}, qa))
    return build_mdp(criterion, {names[0]: 1.0}, qas, transitions,
                     goals=["g"] if criterion == "total" else [])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_mdps())
def test_random_models_round_trip_through_json_text(m):
    text = json.dumps(dump_mdp(m), allow_nan=False)
    again = parse_mdp(json.loads(text))
    assert isinstance(again, MdpFile)
    assert_same_model(m, again.mdp)
