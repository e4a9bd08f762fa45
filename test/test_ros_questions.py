"""The Ask service (issue 25): "why not via / avoiding / this way?", "why can't you get there?" and
"what are my options?" on the planner's latest plan. The planner's half is checked in process
against independent computations (a plain Dijkstra over the model's state graph for the restricted
optimum, a dominance check and the paper alternatives for the front, a breadth-first search on
the cleared grid for the blocking cells); then both nodes on real DDS: a burst of concurrent
questions, bad ones among them, all answered, each answer on the answers topic, recorded to MCAP
and shown by ``explainable-nav replay``."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as NavPath
from rclpy.action import ActionClient

from explainable_nav.core.restrict import PATROL_VIA
from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.mission import load_mission_and_map
from explainable_nav.navigation.questions import Question, answer_text, ask
from explainable_nav.navigation.roadmap import RoadmapParams, build_roadmap
from explainable_nav.ros.planning import Planning, Settings, Snapper
from explainable_nav.navigation.map import MapError
from explainable_nav.ros.questions import (ASK_SERVICE, QUESTION_ANSWERS_TOPIC, PlannerView, answer,
                                           saying_why_unreachable)
from explainable_nav.ros.requests import NO_VALID_PATH, kind_of
from explainable_nav.ros.services import SERVICE_QOS
from explainable_nav.ros import messages, names
from explainable_nav_msgs.action import ComputeExplainedPath
from explainable_nav_msgs.msg import QuestionAnswer
from explainable_nav_msgs.srv import Ask
from explainable_nav.testing.ros_graph import GOAL, ISLAND, Client, floor, kill, recorded, start_recording_nodes, stop_node

HURRY = {"travel_time": 3.0, "collision": 50.0, "intrusiveness": 2.0}  # missions/hurry.yaml, per unit


@pytest.fixture(scope="module")
def floor_plan():
    """The study floor's plan elevator -> lab under the hurry prices, as the planner holds it."""
    _, nav = load_mission_and_map(find_config("missions/hurry.yaml"))
    planning = Planning(settings=Settings(prices=HURRY))
    return PlannerView(planning.solve(nav, "elevator", "lab", plan_id=7), {}, None, planning, 0.5)


@pytest.fixture(scope="module")
def patrol_plan():
    _, nav = load_mission_and_map(find_config("missions/patrol.yaml"))
    planning = Planning(settings=Settings(prices={"travel_time": 1.0, "collision": 100.0, "intrusiveness": 11.0}))
    return PlannerView(planning.solve_patrol(nav, ("h2", "copy_room", "lab", "open_desks"), plan_id=3), {}, None,
                       planning, 0.5)


def asked(view: PlannerView, **fields) -> QuestionAnswer:
    return answer(view, Ask.Request(**fields), Ask.Response()).answer


def visited(plan) -> list[str]:
    moves = [s for s in plan.policy if s.action_type == "moveTo"]
    return [moves[0].location] + [s.target for s in moves] if moves else []


def qa(plan) -> dict[str, float]:
    return {v.name: v.value for v in plan.qa}


def dijkstra_cost(mdp, banned: set[str]) -> float:
    """The cheapest start-to-goal cost over the model's state graph without the moves into or out
    of ``banned`` (the moves are deterministic: one successor per row), by networkx."""
    cost = mdp.cost()
    loc = [s.attrs["location"] for s in mdp.states]
    g = nx.DiGraph()
    for s in range(mdp.n_states):
        for r in mdp.rows(s):
            t = int(mdp.P[r].indices[0])
            if loc[s] in banned or loc[t] in banned:
                continue
            w = float(cost[r])
            if not g.has_edge(s, t) or g[s][t]["w"] > w:
                g.add_edge(s, t, w=w)
    start = int(np.flatnonzero(mdp.initial > 0)[0])
    dist = nx.single_source_dijkstra_path_length(g, start, weight="w")
    return min(d for s, d in dist.items() if mdp.goal[s])


def test_why_not_avoiding_is_the_restricted_optimum_with_its_figures(floor_plan):
    solved = floor_plan.solved
    a = asked(floor_plan, kind="why_not", avoid=["s2"])
    assert a.success and a.status == "answered" and a.plan_id == 7, a.message
    assert "s2" in visited(a.plan) and "s2" not in visited(a.asked)
    # the asked-for plan is the cheapest one that avoids s2: an independent Dijkstra agrees
    mdp = solved.mdp
    assert a.asked.cost == pytest.approx(dijkstra_cost(mdp, {"s2"}), rel=1e-9)
    assert a.plan.cost == pytest.approx(dijkstra_cost(mdp, set()), rel=1e-9)
    assert a.extra_cost == pytest.approx(a.asked.cost - a.plan.cost) and a.extra_cost > 0
    # gains and losses are the differences of the two typed plans, QA by QA
    p, q = qa(a.plan), qa(a.asked)
    for name, gain, loss in zip(a.qa_names, a.gains, a.losses):
        assert gain == pytest.approx(max(0.0, p[name] - q[name]), abs=1e-9)
        assert loss == pytest.approx(max(0.0, q[name] - p[name]), abs=1e-9)
    # the words are the ROS-free answer's, computed once, on the planner
    direct = ask(solved.problem, Question(avoid=("s2",)), solution=solved.contrast.solution)
    assert a.text == answer_text(solved.problem, direct)
    assert a.text.startswith("Avoiding s2 (") and "I decided not to do that because" in a.text


def test_why_not_along_a_drawn_path_matches_it_to_the_roadmap(floor_plan):
    nav = floor_plan.solved.navmap
    route = ["elevator", "lobby", "reception", "h1", "h2", "s1", "copy_room", "s2", "lab"]
    by_route = asked(floor_plan, kind="why_not", route=route)
    # a path drawn with a pose at every other location and one a little off: joined along corridors
    path = NavPath()
    path.header.frame_id = "map"
    for v in route[::2] + [route[-1]]:
        pose = PoseStamped()
        pose.pose.position.x, pose.pose.position.y = nav.location(v).x + 0.1, nav.location(v).y
        path.poses.append(pose)
    by_path = asked(floor_plan, kind="why_not", path=path)
    assert by_path.success, by_path.message
    assert list(by_path.route) == route
    assert (by_path.status, by_path.text, list(by_path.gains)) == (by_route.status, by_route.text, list(by_route.gains))
    assert visited(by_path.asked) == route or by_path.status == "already"


def test_bad_questions_are_refused_with_the_field_and_the_fix(floor_plan, patrol_plan):
    path = NavPath()
    far = PoseStamped()
    far.pose.position.x = 500.0
    path.poses.append(far)
    cases = [
        (dict(kind="why"), "kind: 'why' is not one of why_not, why_unreachable, options"),
        (dict(kind="why_not"), "name a place to pass (via), one to avoid, or a route"),
        (dict(kind="why_not", via=["nowhere"]), "unknown place 'nowhere'"),
        (dict(kind="why_not", route=["elevator", "lab"], path=path), "not both"),
        (dict(kind="why_not", path=path), "path.poses[0]: (500.00, 0.00) is 460.00 m from"),
        (dict(kind="options", axes=["travel_time"]), "axes: name two different QAs"),
        (dict(kind="options", axes=["travel_time", "speed"]), "axes: unknown QA 'speed'"),
        (dict(kind="options", max_points=5000), "max_points: 5000 is more than 1000"),
        (dict(kind="why_unreachable"), "this planner's map is a file"),
    ]
    for fields, reason in cases:
        a = asked(floor_plan, **fields)
        assert not a.success and reason in a.message, (fields, a.message)
        assert "\n" not in a.message and "Traceback" not in a.message
    # no plan yet
    empty = PlannerView(None, {}, None, floor_plan.planning, 0.5)
    assert "no plan yet; send a goal first" in asked(empty, kind="options").message
    # "via" on a patrol is refused with why; "avoid" is answered per round
    on_round = visited(asked(patrol_plan, kind="why_not", avoid=["h4"]).plan)
    elsewhere = next(v for v in patrol_plan.solved.navmap.ids if v not in on_round)
    via = asked(patrol_plan, kind="why_not", via=[elsewhere])
    assert not via.success and via.message == PATROL_VIA


def test_words_for_both_criteria(floor_plan, patrol_plan):
    total = asked(floor_plan, kind="why_not", via=["h3"])
    assert total.success and "per patrol round" not in total.text
    assert total.text.startswith("Going through h3 (") and "the expected intrusiveness penalty by 1" in total.text
    avoid = asked(patrol_plan, kind="why_not", avoid=["h4"])
    assert avoid.success and avoid.status == "answered", avoid.message
    assert "per patrol round" in avoid.text and avoid.text.startswith("Avoiding h4 (")
    assert "h4" not in visited(avoid.asked)
    impossible = asked(patrol_plan, kind="why_not", avoid=["lab"])
    assert impossible.status == "impossible" and impossible.text == "I cannot avoid lab: lab is a waypoint of my patrol."
    # a patrol has no goal: no front of routes, said as a refusal
    assert "a patrol has none" in asked(patrol_plan, kind="options").message


def test_options_hold_the_plan_and_every_alternative_and_none_dominates_another(floor_plan):
    solved = floor_plan.solved
    a = asked(floor_plan, kind="options", axes=["travel_time", "intrusiveness"])
    assert a.success and a.status == "front" and list(a.axes) == ["travel_time", "intrusiveness"], a.message
    vals = [np.array(p.values) for p in a.points]
    assert sum(p.is_plan for p in a.points) == 1
    plan_point = next(p for p in a.points if p.is_plan)
    assert dict(zip(a.qa_names, plan_point.values)) == pytest.approx(qa(a.plan))
    assert sum(p.is_alternative for p in a.points) == len(solved.contrast.alternatives) > 0
    for i, v in enumerate(vals):
        for j, w in enumerate(vals):
            if i != j:
                assert not (np.all(w <= v + 1e-9) and np.any(w < v - 1e-9)), (i, j)
    assert len(asked(floor_plan, kind="options", max_points=2).points) == 2


def test_why_unreachable_names_the_fewest_cells_and_the_plan_once_cleared():
    occ, area, dens = floor()
    params = RoadmapParams()
    nav = build_roadmap(occ, params, area, dens)
    planning = Planning(settings=Settings(prices={"travel_time": 1.0, "collision": 100.0, "intrusiveness": 11.0}))
    snap = Snapper(nav).snap
    start, goal = snap(0.0, 0.0, 0.75), snap(*ISLAND, 0.75)
    solved = planning.solve(nav, start, snap(*GOAL, 0.75), plan_id=1)
    view = PlannerView(solved, {"map": occ, "area_mask": area, "density_mask": dens}, params, planning, 0.75)
    req = Ask.Request(kind="why_unreachable")
    req.goal_position.x, req.goal_position.y = ISLAND
    a = answer(view, req, Ask.Response()).answer
    assert a.success and a.status == "blocked" and a.goal == goal, a.message
    assert set(a.blocking_kinds) == {"cell"} and a.text.startswith(f"I cannot get to {goal}: ")
    assert visited(a.asked)[0] == start and visited(a.asked)[-1] == goal
    # independently, by the roadmap builder alone: clearing the named cells connects the island,
    # and (brute force over every blocked cell) no fewer cells would
    cells = [tuple(float(v) for v in name.strip("()").split(",")) for name in a.blocking]  # cell centres
    xy = set(cells)

    def connects(free_xy) -> bool:
        data = np.array(occ.data, copy=True)
        for x, y in free_xy:
            data[int(y // occ.resolution), int(x // occ.resolution)] = 0
        g = build_roadmap(type(occ)(data, occ.resolution), params, area, dens).graph
        return start in g and goal in g and nx.has_path(g, start, goal)
    assert connects(xy)
    assert len(cells) == 2  # so the brute force below is over single cells
    blocked = [((c + 0.5) * occ.resolution, (r + 0.5) * occ.resolution) for r, c in zip(*np.nonzero(np.asarray(occ.data) >= 65))]
    assert not any(connects({b}) for b in blocked)
    assert asked(view, kind="why_unreachable", goal=start, start=goal).status == "blocked"
    # a goal with no plan: its error (the planner's ERROR status, the action's result) says the same
    with pytest.raises(MapError) as err:
        with saying_why_unreachable(view.grids, params, planning, start, goal):
            planning.solve(nav, start, goal)
    assert kind_of(err.value) == NO_VALID_PATH
    assert "is not reachable from" in str(err.value) and str(err.value).endswith(a.text)
    # other failures keep their words
    with pytest.raises(MapError) as err:
        with saying_why_unreachable(view.grids, params, planning, start, "nowhere"):
            planning.solve(nav, start, "nowhere")
    assert "I cannot" not in str(err.value)


# --- on DDS ------------------------------------------------------------------------------------

pytestmark_dds = pytest.mark.timeout(240)


@pytestmark_dds
def test_concurrent_questions_over_dds_are_all_answered_recorded_and_replayed(tmp_path, ros_env, capsys):
    procs = start_recording_nodes(tmp_path, ros_env)
    context = rclpy.context.Context()
    rclpy.init(context=context)
    c = Client(context)
    try:
        ex = c.first_plan(GOAL)
        on_route = visited(ex.solution)
        middle = on_route[len(on_route) // 2]
        answers: list[QuestionAnswer] = []
        c.node.create_subscription(QuestionAnswer, QUESTION_ANSWERS_TOPIC, answers.append, 100)
        # 12 calls in flight: a client with rclpy's default QoS keeps only the last 10 answers
        client = c.node.create_client(Ask, ASK_SERVICE, qos_profile=SERVICE_QOS)
        c.spin_until(client.service_is_ready, 20, ASK_SERVICE)
        island = Ask.Request(kind="why_unreachable")
        island.goal_position.x, island.goal_position.y = ISLAND
        requests = [Ask.Request(kind="why_not", avoid=[middle]), Ask.Request(kind="options", max_points=10),
                    island, Ask.Request(kind="nonsense"), Ask.Request(kind="why_not", via=["nowhere"]),
                    Ask.Request(kind="why_not", route=on_route)] * 2
        futures = [client.call_async(r) for r in requests]  # all in flight at once
        c.spin_until(lambda: all(f.done() for f in futures), 120, "every answer of the burst")
        got = [f.result() for f in futures]
        assert [g.success for g in got] == [True, True, True, False, False, True] * 2, [g.message for g in got]
        why_not, front, blocked = got[0].answer, got[1].answer, got[2].answer
        assert why_not.status == "answered" and middle not in visited(why_not.asked)
        assert why_not.plan_id == ex.plan_id and qa(why_not.plan) == pytest.approx(qa(ex.solution))
        # the first 10 points of the front in lexicographic order: none dominates another or the plan
        assert 0 < len(front.points) <= 10 and front.status == "front"
        plan_values = np.array([qa(ex.solution)[q] for q in front.qa_names])
        vals = [np.array(p.values) for p in front.points]
        for v in vals:
            assert not (np.all(v <= plan_values + 1e-9) and np.any(v < plan_values - 1e-9))
            assert not any(np.all(w <= v + 1e-9) and np.any(w < v - 1e-9) for w in vals)
        assert blocked.status == "blocked" and blocked.blocking
        assert got[5].answer.status == "already"
        assert "kind: 'nonsense' is not one of" in got[3].message
        # the same question twice gets the same answer
        assert [g.answer.text for g in got[:6]] == [g.answer.text for g in got[6:]]
        c.spin_until(lambda: len(answers) >= len(requests), 20, "every answer on the answers topic")
        assert len({a.query_id for a in answers}) == len(requests)
        # still serving after the bad ones
        again = c.call(client, Ask.Request(kind="why_not", avoid=[middle]))
        assert again.success and again.answer.text == why_not.text
        # a goal with no plan: the ERROR status says what blocks it
        err = c.next_error(c.send_goal(ISLAND))
        assert "is not reachable from" in err.message and f"I cannot get to {blocked.goal}: " in err.message
        # and so does the action's result
        action = ActionClient(c.node, ComputeExplainedPath, names.COMPUTE_EXPLAINED_PATH)
        c.spin_until(action.server_is_ready, 20, "the action server")
        sent = action.send_goal_async(ComputeExplainedPath.Goal(goal=messages.goal_pose(*ISLAND)))
        c.spin_until(sent.done, 20, "the goal to be accepted")
        result = sent.result().get_result_async()
        c.spin_until(result.done, 60, "the action's result")
        res = result.result().result
        assert res.error_code == ComputeExplainedPath.Result.NO_VALID_PATH
        assert f"I cannot get to {blocked.goal}: " in res.error_msg and blocked.text in res.error_msg
        # the failed goal left no plan; "why can't you get there?" is still answered, the same way
        late = c.call(client, island)
        assert late.success and late.answer.plan_id == 0 and late.answer.text == blocked.text, late.message
        assert [stop_node(p) for p in procs.values()] == [0, 0]
    finally:
        kill(procs.values())
        c.close()
    from explainable_nav.ros.recording import replay
    rec = recorded(tmp_path)
    shown = [e for e in replay.explanations(rec) if e.topic == QUESTION_ANSWERS_TOPIC]
    assert len(shown) == len(requests) + 2
    assert shown[0].text.startswith("asked ") and why_not.text in "\n".join(e.text for e in shown)
    assert any("refused: kind: 'nonsense'" in e.text for e in shown)
    from explainable_nav.cli import main
    files = sorted(str(f) for f in (tmp_path / "mcap").glob("*.mcap"))
    assert main(["replay", *files]) == 0
    out = capsys.readouterr().out
    assert f"asked why_not: avoid {middle}" in out and why_not.text.splitlines()[0] in out
