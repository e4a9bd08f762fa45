"""Services never starve (issue 13): 50 concurrent calls of each kind (plain Explain, "why not",
CheckPreference) from 5 client nodes while goals arrive, over DDS, against both ways of running
the nodes: `bringup` (one process, one executor) and the two nodes as separate processes.

Before the fix, 20 concurrent calls got exactly 10 answers (the services' default QoS keeps the
last 10 requests) and 4 concurrent "why not" calls none (4 executor threads all waiting on the
nested call to the planner, none free to take its answer).
"""

from __future__ import annotations

import sys
import time

import pytest
import rclpy

from explainable_nav.ros.common import CHECK_PREFERENCE_SERVICE, EXPLAIN_SERVICE
from explainable_nav.ros.services import SERVICE_QOS
from explainable_nav_msgs.srv import CheckPreference, Explain
from explainable_nav.testing.ros_graph import GOAL, Client, kill, qa, start_node, stop_node

pytestmark = pytest.mark.timeout(240)

CALLS = 50  # per kind
# The callers keep every answer too: with rclpy's default client QoS (the last 10 answers) and 10
# calls in flight per client, the explainer sent all 100 Explain answers but the clients' futures
# got 76-97 of them (3 loaded runs): lost in the clients' readers, not by the services.
CLIENT_QOS = SERVICE_QOS
CLIENTS = 5
QAS = ["travel_time", "collision", "intrusiveness"]


def _start(how: str, tmp, env):
    params = ["snap_tolerance:=0.75", "alternatives.time_limit:=20.0"]
    if how == "separate":
        return [start_node("planner_node", tmp / "planner.log", env, *params),
                start_node("explainer_node", tmp / "explainer.log", env)]
    import subprocess
    args = [sys.executable, "-c", "import sys; from explainable_nav.cli import main; sys.exit(main())",
            "bringup", "--ros-args"]
    for p in params:
        args += ["-p", p]
    return [subprocess.Popen(args, env=env, stdout=(tmp / "bringup.log").open("w"), stderr=subprocess.STDOUT)]


@pytest.mark.parametrize("how", ["bringup", "separate"])
def test_fifty_concurrent_calls_of_each_kind_from_five_clients_while_goals_arrive(tmp_path, ros_env, how):
    procs = _start(how, tmp_path, ros_env)
    context = rclpy.context.Context()
    rclpy.init(context=context)
    c = Client(context)
    users = [rclpy.create_node(f"user_{i}", context=context) for i in range(CLIENTS)]
    try:
        for u in users:
            c.executor.add_node(u)
        first = c.first_plan(GOAL)

        kinds = {
            "explain": (Explain, EXPLAIN_SERVICE, lambda: Explain.Request()),
            "why_not": (Explain, EXPLAIN_SERVICE, lambda: Explain.Request(why_not_qa="travel_time",
                                                                           why_not_amount=5.0)),
            "check": (CheckPreference, CHECK_PREFERENCE_SERVICE,
                      lambda: CheckPreference.Request(qa_names=QAS, weights=[10.0, 0.0, 0.0])),
        }
        clients = {(kind, i): users[i].create_client(srv, name, qos_profile=CLIENT_QOS)
                   for kind, (srv, name, _) in kinds.items() for i in range(CLIENTS)}
        c.spin_until(lambda: all(cl.service_is_ready() for cl in clients.values()), 20, "the services")
        futures = []
        goals_sent = 0
        # interleave: a goal every 10 calls, so goals arrive while the queries are queued
        for n in range(CALLS):
            for kind, (_, _, make) in kinds.items():
                futures.append((kind, clients[(kind, n % CLIENTS)].call_async(make())))
            if n % 10 == 0:
                c.send_goal(GOAL)
                goals_sent += 1
            c.executor.spin_once(timeout_sec=0)
        try:
            c.spin_until(lambda: all(f.done() for _, f in futures), 120, "every service answer")
        except AssertionError:
            done = {kind: sum(f.done() for k, f in futures if k == kind) for kind in kinds}
            raise AssertionError(f"answered after 120 s, of {CALLS} each: {done}") from None

        answers = {kind: [f.result() for k, f in futures if k == kind] for kind in kinds}
        assert {kind: len(a) for kind, a in answers.items()} == {kind: CALLS for kind in kinds}
        for kind, got in answers.items():
            failed = [r.message for r in got if not r.success]
            assert not failed, f"{kind}: {len(failed)} refused, e.g. {failed[0]}"
        for r in answers["explain"]:
            assert r.explanation.plan_id >= first.plan_id and r.explanation.text
        for r in answers["why_not"]:
            [alt] = r.explanation.alternatives
            assert alt.improves == "travel_time"
            assert qa(r.explanation.solution)["travel_time"] - qa(alt.plan)["travel_time"] >= 5.0 - 1e-6
        for r in answers["check"]:
            assert not r.aligned and r.gain > 0 and qa(r.best)["travel_time"] < qa(r.robot)["travel_time"]

        # the goals sent meanwhile were planned, and the next goal's explanation comes as usual
        last = c.last_plan_id
        assert last >= first.plan_id + 1
        t0 = time.monotonic()
        c.send_goal(GOAL)
        nxt = c.next_explanation(last, timeout=60)
        latency = time.monotonic() - t0
        print(f"\n{how}: {3 * CALLS} calls answered; {goals_sent} goals sent meanwhile; "
              f"next goal's explanation after {latency:.2f} s (one run)")
        assert qa(nxt.solution)["travel_time"] == pytest.approx(qa(first.solution)["travel_time"])
        for p in procs:
            assert stop_node(p) == 0
    finally:
        kill(procs)
        for u in users:
            u.destroy_node()
        c.close()
