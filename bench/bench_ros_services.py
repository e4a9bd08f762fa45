"""Service load over DDS: what a burst of concurrent queries costs a goal's explanation.

Planner and explainer as separate processes on the embedded default floor (map file, start lobby).
Baseline, measured in the same run: one goal -> Explanation, and one "why not" call, with nothing
else going on (median of --repeats). Then a burst of --calls plain Explain + "why not" +
CheckPreference calls from 5 clients, and a goal sent right after it: the time until every call
is answered, the mean per call, and the goal's explanation latency under the burst, each beside
its baseline as a ratio. The burst figures are one run each (--bursts for more).

    python bench/bench_ros_services.py [--calls 50] [--repeats 10] [--bursts 1]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

CLIENTS = 5


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=50, help="calls of each kind per burst")
    ap.add_argument("--repeats", type=int, default=10, help="baseline samples")
    ap.add_argument("--bursts", type=int, default=1)
    args = ap.parse_args()
    from explainable_nav.ros.demo import isolate_ros_environment

    print(isolate_ros_environment())
    import rclpy
    from explainable_nav.testing.ros_graph import Client, kill, start_node, stop_node

    from explainable_nav.navigation.domain import find_config
    from explainable_nav.navigation.formats import load_map
    from explainable_nav.ros.common import CHECK_PREFERENCE_SERVICE, EXPLAIN_SERVICE
    from explainable_nav_msgs.srv import CheckPreference, Explain

    floor = find_config("maps/default_floor.yaml")
    nav = load_map(floor)
    goals = [(nav.location(n).x, nav.location(n).y) for n in ("server_room", "lab")]
    tmp = Path(tempfile.mkdtemp(prefix="bench_services_"))
    env = dict(os.environ)
    procs = [start_node("planner_node", tmp / "planner.log", env, f"map_file:={floor}", "start:=lobby"),
             start_node("explainer_node", tmp / "explainer.log", env)]
    context = rclpy.context.Context()
    rclpy.init(context=context)
    c = Client(context)
    users = [rclpy.create_node(f"bench_user_{i}", context=context) for i in range(CLIENTS)]
    why = Explain.Request(why_not_qa="travel_time", why_not_amount=1.0)
    kinds = {"explain": (Explain, EXPLAIN_SERVICE, Explain.Request()), "why_not": (Explain, EXPLAIN_SERVICE, why),
             "check": (CheckPreference, CHECK_PREFERENCE_SERVICE,
                       CheckPreference.Request(qa_names=["travel_time", "collision", "intrusiveness"],
                                               weights=[10.0, 1.0, 1.0]))}
    try:
        for u in users:
            c.executor.add_node(u)
        clients = {(k, i): users[i].create_client(srv, name) for k, (srv, name, _) in kinds.items()
                   for i in range(CLIENTS)}
        c.wait_for_subscribers(30, grids=False)
        c.spin_until(lambda: all(cl.service_is_ready() for cl in clients.values()), 30, "the services")

        def goal_latency(i: int) -> float:
            last = c.last_plan_id
            t0 = time.perf_counter()
            c.send_goal(goals[i % len(goals)])
            c.next_explanation(last, timeout=300)
            return time.perf_counter() - t0

        goal_latency(0)  # warm-up
        base_goal = [goal_latency(i) for i in range(args.repeats)]
        base_call = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            assert c.call(c.explain, why).success
            base_call.append(time.perf_counter() - t0)
        g0, q0 = float(np.median(base_goal)), float(np.median(base_call))
        print(f"baseline (median of {args.repeats}): goal -> Explanation {g0 * 1000:.0f} ms; "
              f"one 'why not' call {q0 * 1000:.0f} ms")
        for b in range(args.bursts):
            t0 = time.perf_counter()
            futures = [clients[(k, n % CLIENTS)].call_async(req) for n in range(args.calls)
                       for k, (_, _, req) in kinds.items()]
            goal_t0 = time.perf_counter()
            last = c.last_plan_id
            c.send_goal(goals[b % len(goals)])
            c.next_explanation(last, timeout=300)
            goal_dt = time.perf_counter() - goal_t0
            c.spin_until(lambda: all(f.done() for f in futures), 600, "every answer")
            total = time.perf_counter() - t0
            ok = sum(f.result().success for f in futures)
            per_call = total / len(futures)
            print(f"burst {b + 1} (one run): {ok}/{len(futures)} answered with success in {total:.2f} s, "
                  f"{per_call * 1000:.0f} ms per call = {per_call / q0:.2f} x one call alone; "
                  f"goal -> Explanation during it {goal_dt * 1000:.0f} ms = {goal_dt / g0:.2f} x baseline")
        for p in procs:
            stop_node(p)
    finally:
        kill(procs)
        for u in users:
            u.destroy_node()
        c.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
