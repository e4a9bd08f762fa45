"""Core results <-> ROS messages (ros/messages.py, ros/words.py, ros/context.py; markers: ros/markers.py), without DDS."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import Pose
from rclpy.serialization import deserialize_message, serialize_message

from explainable_nav.core.model import QA, ModelError, build_mdp
from explainable_nav.errors import FrameError
from explainable_nav.core.policy import Policy, evaluate
from explainable_nav.core.results import (Alternative, AlternativeSettings, Contrast, Plan, SkipReason,
                                          Skipped)
from explainable_nav.explain.facts import ExplanationFacts
from explainable_nav.explain.verbalize import verbalize
from explainable_nav.navigation.roadmap import Grid
from explainable_nav.navigation.wording import NAV_WORDING
from explainable_nav.ros import messages, words
from explainable_nav_msgs.msg import Explanation, PolicyStep

QAS = (QA("travel_time", "standard", unit="second"), QA("collision", "count", event="collision"),
       QA("intrusiveness", "nonstandard", levels={"non-intrusive": 0, "somewhat-intrusive": 1, "very-intrusive": 3}))
POS = {"A": (0.0, 0.0), "B": (1.0, 0.0), "C": (1.0, 2.0), "G": (3.0, 2.0)}


def _move(loc, speed, target, qa):
    return (f"{loc}_{speed}", f"moveTo({target})", {f"{target}_{speed}": 1.0}, qa,
            {"type": "moveTo", "target": target})


def small_contrast() -> Contrast:
    """A -> G directly (slow, private) or A -> B -> C -> G (fast, a collision), with speeds."""
    intr = lambda lv: {"intrusiveness": {lv: 1.0}}  # noqa: E731
    tr = [
        _move("A", 0.35, "G", {"travel_time": 20.0, **intr("very-intrusive")}),
        ("A_0.35", "setSpeed(0.7)", {"A_0.7": 1.0}, {}, {"type": "setSpeed", "speed": 0.7}),
        _move("A", 0.7, "B", {"travel_time": 2.0, "collision": 0.4, **intr("non-intrusive")}),
        _move("B", 0.7, "C", {"travel_time": 3.0, **intr("somewhat-intrusive")}),
        _move("C", 0.7, "G", {"travel_time": 3.0, **intr("non-intrusive")}),
    ]
    attrs = {f"{l}_{s}": {"location": l, "speed": s} for l in POS for s in (0.35, 0.7)}
    mdp = build_mdp("total", {"A_0.35": 1.0}, QAS, tr, goals=["G_0.35", "G_0.7"], state_attrs=attrs)
    slow = Policy.from_actions(mdp, {"A_0.35": "moveTo(G)"})
    fast = Policy.from_actions(mdp, {"A_0.35": "setSpeed(0.7)", "A_0.7": "moveTo(B)", "B_0.7": "moveTo(C)",
                                     "C_0.7": "moveTo(G)"})
    sol, alt = Plan(slow, evaluate(mdp, slow)), Plan(fast, evaluate(mdp, fast))
    gains = {"travel_time": 12.0, "intrusiveness": 2.0}
    return Contrast(mdp, sol, (Alternative("travel_time", alt, 19.8, gains, {"collision": 0.4}),),
                    (Skipped("collision", SkipReason.ALREADY_BEST),
                     Skipped("intrusiveness", SkipReason.IMPROVED_BY_EARLIER, "by the travel_time alternative")),
                    AlternativeSettings())


def test_explanation_message_carries_the_contrast():
    c = small_contrast()
    msg = messages.explanation_msg(c, start="A", goal="G", plan_id=7, position=POS.get)
    assert msg.plan_id == 7 and msg.criterion == "total" and (msg.start, msg.goal) == ("A", "G")
    assert msg.text == "" and msg.style == ""
    alt = msg.alternatives[0]
    assert [s.action for s in alt.plan.policy] == ["setSpeed(0.7)", "moveTo(B)", "moveTo(C)", "moveTo(G)"]
    first, second = alt.plan.policy[0], alt.plan.policy[1]
    assert first.action_type == PolicyStep.ACTION_SET_SPEED and first.target_speed == 0.7 and first.speed == 0.35
    assert second.action_type == PolicyStep.ACTION_MOVE_TO and second.target == "B" and second.location == "A"
    assert (alt.plan.policy[2].position.x, alt.plan.policy[2].position.y) == (1.0, 0.0)
    qa = {v.name: v for v in alt.plan.qa}
    assert qa["travel_time"].value == pytest.approx(8.0) and qa["travel_time"].unit == "second"
    assert qa["collision"].value == pytest.approx(0.4) and qa["collision"].noun == "collision"
    assert list(qa["intrusiveness"].event_levels) == ["non-intrusive", "somewhat-intrusive", "very-intrusive"]
    assert list(qa["intrusiveness"].event_values) == [2.0, 1.0, 0.0]
    assert alt.plan.cost == pytest.approx(c.alternatives[0].plan.cost)
    assert {g.name: g.value for g in alt.gains} == {"travel_time": 12.0, "intrusiveness": 2.0}
    assert {g.name: g.value for g in alt.losses} == {"collision": 0.4}
    assert list(msg.already_best) == ["collision"]
    assert [(s.qa, s.reason) for s in msg.skipped] == [("collision", "already_best"),
                                                       ("intrusiveness", "improved_by_earlier")]
    # the message survives the wire format
    back = deserialize_message(serialize_message(msg), Explanation)
    assert back == msg


@pytest.mark.parametrize("style", ["paper", "xplanning"])
def test_facts_from_message_give_the_same_words_as_from_the_contrast(style):
    c = small_contrast()
    msg = messages.explanation_msg(c, position=POS.get)
    direct = verbalize(ExplanationFacts.from_contrast(c), style, wording=NAV_WORDING)
    via_msg = verbalize(words.facts_from_msg(msg, c.mdp.qas), style, wording=NAV_WORDING)
    assert via_msg == direct
    assert "travel time" in direct


def test_facts_from_message_rejects_unknown_skip_reason():
    msg = messages.explanation_msg(small_contrast())
    msg.skipped[0].reason = "bored"
    with pytest.raises(ModelError, match="unknown reason 'bored'"):
        words.facts_from_msg(msg, QAS)


def test_grid_round_trip_and_malformed_grid():
    g = Grid(np.array([[0, 100, -1], [0, 0, 50]], dtype=np.int8), 0.05, -1.0, 2.0)
    m = messages.grid_msg(g)
    back = messages.grid_from_msg(m)
    assert np.array_equal(back.data, g.data) and back.resolution == pytest.approx(0.05)
    assert (back.origin_x, back.origin_y, back.frame_id) == (-1.0, 2.0, "map")
    m.data = m.data[:-1]
    with pytest.raises(ModelError, match="^map: data has 5 cells"):
        messages.grid_from_msg(m)
    m = messages.grid_msg(g)
    m.info.origin.orientation.z, m.info.origin.orientation.w = math.sin(0.5), math.cos(0.5)
    with pytest.raises(ModelError, match="yaw"):
        messages.grid_from_msg(m, "area_mask")


def test_pose_checks_frame_and_finiteness():
    p = Pose()
    p.position.x, p.position.y = 1.5, -2.0
    assert messages.pose_xy(p, "map") == (1.5, -2.0)
    assert messages.pose_xy(p, "/map") == (1.5, -2.0)
    with pytest.raises(FrameError, match="frame 'odom' is not 'map'"):
        messages.pose_xy(p, "odom", name="goal_pose")
    p.position.x = float("nan")
    with pytest.raises(ModelError, match="not finite"):
        messages.pose_xy(p, "map")
    g = messages.goal_pose(1.0, 2.0)
    assert g.header.frame_id == "map" and g.pose.orientation.w == 1.0


def test_context_round_trip_through_the_message_and_json():
    from explainable_nav.navigation.map import Area, Corridor, Density, Location
    from explainable_nav.navigation.problem_context import ProblemContext
    from explainable_nav.ros.context import from_msg, to_msg
    from explainable_nav_msgs.msg import Context
    from std_msgs.msg import String
    import json

    ctx = ProblemContext(plan_id=3, qas=QAS, fastest=0.7, per="patrol round", time_limit=None,
                         locations=(Location("A", 0.0, 1.0, Area.PUBLIC), Location("B", 2.0, 1.0, Area.PRIVATE)),
                         corridors=(Corridor("A", "B", 2.0, Density.DENSE),),
                         improvement={"collision": (0.01, 0.0), "travel_time": (0.0, 2.0)}, regions={"B": "lab 3"})
    wire = deserialize_message(serialize_message(to_msg(ctx)), Context)
    assert from_msg(wire) == ctx
    assert list(wire.location_regions) == ["", "lab 3"]
    # an old recording's std_msgs/String holds the JSON form; it reads back the same
    assert from_msg(String(data=json.dumps(ctx.to_json()))) == ctx
    assert ProblemContext.from_json(json.loads(json.dumps(ctx.to_json()))).to_json() == ctx.to_json()
    # no regions layer: no field on the wire, and the JSON of before the field
    plain = ProblemContext(plan_id=1, qas=QAS)
    assert list(to_msg(plain).location_regions) == [] and "regions" not in plain.to_json()
    assert plain.same_as(ProblemContext(plan_id=9, qas=QAS)) and not plain.same_as(ctx)


@pytest.mark.parametrize("proven, gap, wire", [(True, 0.0, 0.0), (False, 0.031, 0.031), (False, None, math.inf)])
def test_alternative_message_carries_its_gap(proven, gap, wire):
    import dataclasses

    c = small_contrast()
    alt = dataclasses.replace(c.alternatives[0], proven_optimal=proven, gap=gap)
    msg = messages.explanation_msg(dataclasses.replace(c, alternatives=(alt,)))
    back = deserialize_message(serialize_message(msg), Explanation)
    assert back.alternatives[0].proven_optimal is proven
    assert back.alternatives[0].gap == wire


@pytest.mark.parametrize("gap", [0.031, None])
def test_an_unproven_alternative_reads_the_same_through_the_message(gap):
    # The explainer words what the planner sent: the time-limit note must survive the wire (gap inf = no bound).
    import dataclasses

    c = small_contrast()
    c = dataclasses.replace(c, alternatives=(dataclasses.replace(c.alternatives[0], proven_optimal=False, gap=gap),))
    msg = deserialize_message(serialize_message(messages.explanation_msg(c, position=POS.get)), Explanation)
    direct = verbalize(ExplanationFacts.from_contrast(c), "paper", wording=NAV_WORDING)
    assert "I stopped searching at my time limit" in direct
    assert verbalize(words.facts_from_msg(msg, c.mdp.qas), "paper", wording=NAV_WORDING) == direct


@pytest.mark.parametrize("off", [True, False])
def test_a_change_s_off_route_is_the_message_s_flag_not_derived_again(off):
    # starts_off is computed once, by the planner (navigation.change); the explainer says what the
    # message carries: the same points and routes give either sentence, by the flag alone.
    from explainable_nav.navigation.problem_context import ProblemContext
    from explainable_nav.ros.plan_change import change_text
    from explainable_nav_msgs.msg import ChangedElement, PlanChange, QAValue

    values = [QAValue(name="travel_time", kind="standard", value=10.0), QAValue(name="collision", kind="count"),
              QAValue(name="intrusiveness", kind="nonstandard")]
    msg = PlanChange(previous_plan_id=1, new_plan_id=2, reason="pose", criterion="total",
                     changes=[ChangedElement(kind="start", element="start", before="A", after="C")],
                     old_route="A => B => G", new_route="C => G", old_before=values, old_executable=True,
                     old_after=values, new_values=values, off_route=off)
    text = change_text(deserialize_message(serialize_message(msg), PlanChange), ProblemContext(plan_id=1, qas=QAS))
    assert ("off the route I announced" in text) is off, text
    assert ("instead of A" in text) is not off, text
