"""`prefer` at building scale, beside one plain explanation of the same mission (bench_prefer.py --sizes).

Per size, a random 4-connected grid floor (grid_map.py: 2 m spacing, corridors kept with p = 0.85,
random areas and densities, start and goal in opposite corners), written in the compact layout:

- CLI: ``explainable-nav explain --mission M`` and ``explainable-nav prefer --mission M --choose 1``,
  each a fresh process (load, plan, alternatives; prefer then infers), and their ratio;
- in-process: the explanation (contrast_for + words) and the inference with its words (correct, what
  both the CLI and the Prefer service run after the explanation), and their ratio; the answer is
  checked independently: under the returned weights one plain Dijkstra (scipy.csgraph on the state
  graph) from the start costs exactly the chosen plan's cost (changed), or less than it at the
  weights where it comes closest, with the nearest offered plan's cost equal to the Dijkstra
  optimum at the weights offered for it (impossible);
- service (--ros): planner and explainer nodes with the map file; a goal at the far corner -> its
  Explanation, then one Prefer call (dry run) on alternative 1, and their ratio.

Figures are one run each (the machine is shared: compare the ratios measured in the same run).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SIDES = {"1k": 32, "10k": 100, "22k": 150, "100k": 316}


def dijkstra_cost(mdp, weights) -> float:
    """The least cost from the start to a goal under ``weights``: scipy's Dijkstra on the state
    graph (deterministic moves), no engine code."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra

    cost = mdp.cost(weights)
    n = mdp.n_states
    dst = mdp.P.indices  # one successor per row
    g = sp.csr_matrix((np.r_[cost, np.zeros(1)] + 1e-300, (np.r_[mdp.sa_state, [0]], np.r_[dst, [0]])),
                      shape=(n, n))
    d = dijkstra(g, directed=True, indices=int(np.argmax(mdp.initial)))
    return float(d[mdp.goal].min())


def timed_cli(*args: str) -> tuple[float, int, str]:
    exe = Path(sys.executable).with_name("explainable-nav")
    t0 = time.perf_counter()
    p = subprocess.run([str(exe), *args], capture_output=True, text=True)
    return time.perf_counter() - t0, p.returncode, p.stdout


def in_process(mission: Path) -> dict:
    from explainable_nav.core.solve import optimal_plan
    from explainable_nav.navigation.builder import build
    from explainable_nav.navigation.correction import choose, correct
    from explainable_nav.navigation.explanation import contrast_for, explain
    from explainable_nav.navigation.mission import load_mission_and_map

    m, nav = load_mission_and_map(mission)
    problem = build(nav, m)
    mdp = problem.mdp
    t0 = time.perf_counter()
    contrast = contrast_for(problem)
    explain(problem, contrast=contrast)
    t_explain = time.perf_counter() - t0
    pi = choose(contrast, 1).policy
    t0 = time.perf_counter()
    nc = correct(problem, pi)
    t_prefer = time.perf_counter() - t0
    c = nc.correction
    out = {"states": mdp.n_states, "rows": mdp.n_rows, "explain": t_explain, "prefer": t_prefer,
           "status": c.status, "text": nc.text}
    if c.ok:
        best = dijkstra_cost(mdp, c.weights)
        out["check"] = abs(best - c.plan.cost) <= 1e-9 * (1 + abs(best))
        out["check_what"] = "Dijkstra optimum = chosen plan's cost under the new weights"
    else:
        at = mdp.weight_vector(c.closest)
        from explainable_nav.core.policy import evaluate
        own = evaluate(mdp, pi, at).cost
        ok = dijkstra_cost(mdp, at) <= own + 1e-9 * (1 + abs(own))  # no better than tied there
        if c.nearest is not None and c.nearest_weights is not None:
            near = evaluate(mdp, c.nearest.policy, c.nearest_weights).cost
            ok = ok and abs(dijkstra_cost(mdp, c.nearest_weights) - near) <= 1e-9 * (1 + abs(near))
            ok = ok and optimal_plan(mdp, c.nearest_weights).policy.same_as(mdp, c.nearest.policy)
        out["check"] = ok
        out["check_what"] = ("Dijkstra ties or beats the chosen plan where it comes closest; the nearest offered "
                             "plan is the Dijkstra optimum (and the planner's) under its weights")
    return out


def over_ros(mission: Path, tmp: Path) -> dict:
    from explainable_nav.ros.demo import isolate_ros_environment

    isolate_ros_environment()
    import rclpy
    from explainable_nav.testing.ros_graph import Client, kill, start_node, stop_node

    from explainable_nav.navigation.mission import load_mission_and_map
    from explainable_nav.ros.prefer import PREFER_SERVICE
    from explainable_nav_msgs.srv import Prefer

    m, nav = load_mission_and_map(mission)
    goal = nav.location(m.goal)
    env = dict(os.environ)
    procs = [start_node("planner_node", tmp / "planner.log", env, f"map_file:={mission.parent / 'map.yaml'}",
                        f"start:={m.start}", "cost.collision:=10.0", "cost.intrusiveness:=1.0", "alternatives.time_limit:=120.0"),
             start_node("explainer_node", tmp / "explainer.log", env, "service_timeout:=300.0")]
    context = rclpy.context.Context()
    rclpy.init(context=context)
    c = Client(context)
    try:
        c.wait_for_subscribers(300, grids=False)
        t0 = time.perf_counter()
        c.send_goal((goal.x, goal.y))
        ex = c.next_explanation(0, timeout=900)
        t_goal = time.perf_counter() - t0
        cli = c.node.create_client(Prefer, PREFER_SERVICE)
        t0 = time.perf_counter()
        res = c.call(cli, Prefer.Request(plan_id=ex.plan_id, alternative=1), timeout=600)
        t_prefer = time.perf_counter() - t0
        for p in procs:
            stop_node(p)
        return {"goal": t_goal, "prefer": t_prefer, "status": res.status, "success": res.success,
                "rivals": list(res.rivals), "nearest": res.nearest}
    finally:
        kill(procs)
        c.close()


def run(sizes: list[str], ros: bool) -> int:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from grid_map import write_mission

    failures = 0
    for label in sizes:
        tmp = Path(tempfile.mkdtemp(prefix=f"bench_prefer_{label}_"))
        mission = write_mission(tmp, SIDES[label])
        ip = in_process(mission)
        print(f"\n{label} ({SIDES[label]} x {SIDES[label]} grid, {ip['states']} states, {ip['rows']} rows), one run:")
        print(f"  in-process: explanation {ip['explain']:.2f} s, prefer (inference + words) {ip['prefer']:.2f} s, "
              f"ratio {ip['prefer'] / ip['explain']:.2f}; {ip['status']}; independent check "
              f"({ip['check_what']}): {'ok' if ip['check'] else 'FAILED'}")
        failures += not ip["check"]
        te, ce, _ = timed_cli("explain", "--mission", str(mission))
        tp, cp, _ = timed_cli("prefer", "--mission", str(mission), "--choose", "1")
        print(f"  CLI (fresh processes): explain {te:.2f} s (exit {ce}), prefer --choose 1 {tp:.2f} s (exit {cp}), "
              f"ratio {tp / te:.2f}; prefer - explain {tp - te:.2f} s")
        if ros:
            r = over_ros(mission, tmp)
            print(f"  service: goal -> Explanation {r['goal']:.2f} s, Prefer (dry run) {r['prefer']:.2f} s, ratio "
                  f"{r['prefer'] / r['goal']:.2f}; {r['status']} (success {r['success']}), "
                  f"{len(r['rivals'])} rival(s), nearest {'given' if r['nearest'] else 'none'}")
        print(f"  says: {ip['text']}")
    return 1 if failures else 0
