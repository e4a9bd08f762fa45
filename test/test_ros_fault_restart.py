"""Faults over DDS (issue 24, "Longer and harder"): the planner alone, then the explainer alone, is
killed with SIGKILL and started again while goals and service calls keep coming.

Checked after each restart: the pair is explaining again within 5 s of the restarted node being
up (it opened its recording, which it does once configured, just before it joins the graph; the
Python start-up before that is the machine's, not the nodes'); nothing the killed node
published earlier than one second before the kill is missing from its cut-off recording (the
recorder flushes every second); no request is answered twice (one DONE status per plan id of a
planner run, one explanation per plan id of a run) and none is answered "done" for work not
done (every DONE status has its plan in the planner's recording, every explanation a DONE).
"""

from __future__ import annotations

import signal
import time
from pathlib import Path

import pytest
import rclpy

from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.ros.recording import replay
from explainable_nav_msgs.msg import PlannerStatus
from explainable_nav_msgs.srv import Explain
from explainable_nav.testing.ros_graph import Client, kill, start_node, stop_node

pytestmark = pytest.mark.timeout(420)
FLOOR = find_config("maps/default_floor.yaml")
BACK_WITHIN = 5.0


def _start(name: str, tmp: Path, env: dict, run: int):
    rec = ("record:=true", f"record_dir:={tmp / f'{name}_{run}'}")
    if name == "planner":
        return start_node("planner_node", tmp / f"planner_{run}.log", env, f"map_file:={FLOOR}", "start:=lobby", *rec)
    return start_node("explainer_node", tmp / f"explainer_{run}.log", env, *rec)


def _recording(tmp: Path, name: str, run: int):
    [f] = list((tmp / f"{name}_{run}").glob("*.mcap"))
    return replay.read_recording(f)


class Load:
    """Goals and "why not" calls, one after the other, from one client; what came back, timed."""

    def __init__(self, c: Client, goals: list) -> None:
        self.c, self.goals, self.i = c, goals, 0
        self.why = c.node.create_client(Explain, "/explainable_nav/explain")
        self.received: list[tuple[float, object]] = []  # (arrival, explanation)
        self.statuses: list[tuple[float, PlannerStatus]] = []
        self.calls_answered = 0
        self._seen_e = self._seen_s = 0
        self._future = None

    def step(self) -> None:
        """One goal, then spin 0.5 s; a why-not call whenever the previous one was answered."""
        c = self.c
        c.send_goal(self.goals[self.i % len(self.goals)])
        self.i += 1
        if self._future is None or self._future.done():
            if self._future is not None and self._future.done() and self._future.result() is not None:
                self.calls_answered += 1
            if self.why.service_is_ready():
                self._future = self.why.call_async(Explain.Request(why_not_qa="travel_time", why_not_amount=1.0))
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            c.executor.spin_once(timeout_sec=0.05)
            self.collect()

    def collect(self) -> None:
        now = time.monotonic()
        for e in self.c.explanations[self._seen_e:]:
            self.received.append((now, e))
        for s in self.c.statuses[self._seen_s:]:
            self.statuses.append((now, s))
        self._seen_e, self._seen_s = len(self.c.explanations), len(self.c.statuses)

    def explained_after(self, t: float) -> float | None:
        return next((at for at, _ in self.received if at > t), None)


def _run_until(load: Load, done, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        load.step()
        value = done()
        if value:
            return value
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def _kill(proc) -> float:
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    return time.monotonic()


def test_killing_and_restarting_each_node_alone_loses_nothing_and_answers_once(tmp_path, ros_env):
    nav = load_map(FLOOR)
    goals = [(nav.location(n).x, nav.location(n).y) for n in ("server_room", "lab", "kitchen")]
    procs = {"planner": _start("planner", tmp_path, ros_env, 1), "explainer": _start("explainer", tmp_path, ros_env, 1)}
    context = rclpy.context.Context()
    rclpy.init(context=context)
    c = Client(context)
    runs: dict[str, list] = {"planner": [], "explainer": []}  # per run: (start, kill) times
    try:
        c.wait_for_subscribers(60, grids=False)
        load = Load(c, goals)
        _run_until(load, lambda: len(load.received) >= 3, 120, "three explanations")
        for name in ("planner", "explainer"):
            for _ in range(4):  # goals and calls keep coming up to the kill
                load.step()
            killed_at = _kill(procs[name])
            for _ in range(3):  # ... and while the node is down
                load.step()
            procs[name] = _start(name, tmp_path, ros_env, 2)
            # up: the restarted node opened its recording (it does so once its configuration is
            # good, just before it joins the graph)
            up = _run_until(load, lambda: time.monotonic() if list((tmp_path / f"{name}_2").glob("*.mcap"))
                            else None, 120, f"the restarted {name}")
            back = _run_until(load, lambda: load.explained_after(up), 60, f"an explanation after the {name} restart")
            assert back - up <= BACK_WITHIN, f"{name}: explaining again {back - up:.1f} s after it was up"
            runs[name].append(killed_at)
        for _ in range(4):
            load.step()
        for p in procs.values():
            assert stop_node(p) == 0
    finally:
        kill(procs.values())
        c.close()

    # nothing published more than 1 s before a kill is missing from the killed node's recording
    planner_kill, explainer_kill = runs["planner"][0], runs["explainer"][0]
    first_planner = _recording(tmp_path, "planner", 1)
    assert first_planner.truncated
    recorded_plans = {m.message().plan_id for m in first_planner.on("/explainable_nav/plan")}
    heard_before = [e for at, e in load.received if at < planner_kill - 1.0]
    assert heard_before, "no explanation before the planner's kill"
    for e in heard_before:
        assert e.plan_id in recorded_plans, f"plan {e.plan_id} published before the kill is not in the recording"
    first_explainer = _recording(tmp_path, "explainer", 1)
    assert first_explainer.truncated
    recorded = {(m.message().plan_id, m.message().text) for m in first_explainer.on("/explainable_nav/explanation")}
    for at, e in load.received:
        if at < explainer_kill - 1.0 and at > planner_kill:  # explained by the first explainer, second planner
            assert (e.plan_id, e.text) in recorded, f"explanation of plan {e.plan_id} lost from the recording"

    # answered once, and "done" only for work done: per planner run (its plan ids begin at 1 again)
    second_planner = _recording(tmp_path, "planner", 2)
    for run, rec, (lo, hi) in ((1, first_planner, (0.0, planner_kill)), (2, second_planner, (planner_kill, 1e18))):
        done = [s.plan_id for at, s in load.statuses if lo <= at < hi and s.state == PlannerStatus.DONE]
        assert len(done) == len(set(done)), f"planner run {run}: a plan answered DONE twice: {done}"
        plans = {m.message().plan_id for m in rec.on("/explainable_nav/plan")}
        # the killed run's recording may miss its last second (not flushed yet): those are not checked
        until = planner_kill - 1.0 if run == 1 else hi
        flushed = {s.plan_id for at, s in load.statuses if lo <= at < until and s.state == PlannerStatus.DONE}
        assert flushed <= plans, f"planner run {run}: DONE for plans never published: {flushed - plans}"
        for elo, ehi in ((0.0, explainer_kill), (explainer_kill, 1e18)):  # per explainer run
            explained = [e.plan_id for at, e in load.received if max(lo, elo) <= at < min(hi, ehi)]
            # (a restarted explainer explains the planner's latched plan again: another run's answer)
            assert len(explained) == len(set(explained)), f"planner run {run}: a plan explained twice: {explained}"
            missing = set(explained) - set(done)
            assert not missing, f"planner run {run}: explained without a DONE status: {missing}"
    assert load.calls_answered, "no why-not call was answered"


