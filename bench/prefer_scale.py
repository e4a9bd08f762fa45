"""`prefer` at building scale, beside one plain explanation of the same mission (bench_prefer.py --sizes).

Per size, a random 4-connected grid floor (grid_map.py: 2 m spacing, corridors kept with p = 0.85,
random areas and densities, start and goal in opposite corners), written in the compact layout:

- CLI: ``explainable-nav explain --mission M`` and ``explainable-nav prefer --mission M --choose 1``,
  each a fresh process (load, plan, alternatives; prefer then infers), and their ratio;
- in-process: the explanation (contrast_for + words) and the inference with its words (correct,
  given the explanation's plan, what both the CLI and the Prefer service run after the
  explanation), timed apart, and their ratio; for alternative 1 and for a plan the planner returns
  at other weights (2.7x or 0.37x one price: the "changed" side). Each answer is checked
  independently: under the returned weights one plain Dijkstra (scipy.csgraph on the state graph)
  from the start costs exactly the chosen plan's cost and the planner returns it (changed), or
  Dijkstra ties or beats it at the weights where it comes closest, with the nearest offered plan's
  cost equal to the Dijkstra optimum at the weights offered for it (impossible);
- service (--ros): planner and explainer nodes with the map file; a goal at the far corner -> its
  Explanation, then one Prefer call (dry run) on alternative 1, and their ratio.

Figures are one run each (the machine is shared: compare the ratios measured in the same run).
"""

from __future__ import annotations

import os
import resource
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


def timed_cli(*args: str) -> tuple[float, float, int]:
    """(wall s, CPU s of the process, exit status): on a shared machine the wall time is mostly the
    wait for a core, so its CPU time (user + system, from the children's rusage) is printed too."""
    exe = Path(sys.executable).with_name("explainable-nav")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run([str(exe), *args], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, p.returncode


def _tied(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * (1 + abs(b))


def check_changed(mdp, pi, c) -> bool:
    """Under the returned weights the chosen plan costs the Dijkstra optimum, and the planner
    returns it (planner_agrees, recomputed here with optimal_plan)."""
    from explainable_nav.core.inverse.infer import same_plan
    from explainable_nav.core.policy import evaluate
    from explainable_nav.core.solve import optimal_plan

    own = evaluate(mdp, pi, c.weights).cost
    return _tied(dijkstra_cost(mdp, c.weights), own) and same_plan(mdp, optimal_plan(mdp, c.weights).policy, pi)


def check_impossible(mdp, pi, c) -> bool:
    """Where the chosen plan comes closest, Dijkstra ties or beats it; the nearest offered plan is
    the Dijkstra optimum (and the planner's plan) under the weights offered for it."""
    from explainable_nav.core.inverse.infer import same_plan
    from explainable_nav.core.policy import evaluate
    from explainable_nav.core.solve import optimal_plan

    own = evaluate(mdp, pi, c.closest).cost
    ok = dijkstra_cost(mdp, c.closest) <= own + 1e-9 * (1 + abs(own))
    if c.nearest is not None and c.nearest_weights is not None:
        ok = ok and _tied(dijkstra_cost(mdp, c.nearest_weights), evaluate(mdp, c.nearest.policy, c.nearest_weights).cost)
        ok = ok and same_plan(mdp, optimal_plan(mdp, c.nearest_weights).policy, c.nearest.policy)
    return ok


def supported_other(mdp, current):
    """A plan the planner returns at other weights (collision or intrusiveness priced 2.7x or 0.37x, off
    the round ratios at which speeds tie):
    a choice that some weights make the plan, for the "changed" side of the inference."""
    from explainable_nav.core.inverse.infer import same_plan
    from explainable_nav.core.solve import optimal_plan

    w0 = mdp.weight_vector(None)
    for i in range(1, w0.size):
        for f in (2.7, 0.37):
            w = w0.copy()
            w[i] *= f
            p = optimal_plan(mdp, w).policy
            if not same_plan(mdp, p, current):
                return p
    return None


def jittered_mission(folder: Path, side: int) -> Path:
    """grid_map's floor with each corridor 0-10 % longer (random): on the 2 m lattice many routes
    have the same totals, so a plan is rarely the only optimum at any weights and the answer is
    "impossible (a tie)"; here optima are unique, so the inference's "changed" side is measured."""
    import yaml

    from explainable_nav.navigation.formats import dump_yaml_map
    from explainable_nav.navigation.map import NavMap
    from grid_map import PRICES, grid_map

    nav, start, goal = grid_map(side)
    ar = nav.arrays()
    src = np.repeat(np.arange(len(ar.ids)), np.diff(ar.ptr))
    one = src < ar.dst  # each corridor once
    xy = np.array([(nav.location(i).x, nav.location(i).y) for i in ar.ids])
    rng = np.random.default_rng(1)
    jit = NavMap.from_arrays(ar.ids, xy[:, 0], xy[:, 1], ar.area, src[one], ar.dst[one],
                             ar.length[one] * rng.uniform(1.0, 1.1, int(one.sum())), ar.density[one], name=nav.name)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "map.yaml").write_text(dump_yaml_map(jit))
    path = folder / "mission.yaml"
    path.write_text(yaml.safe_dump({"mission": "goal", "map": "map.yaml", "start": start, "goal": goal,
                                    "profile": {"prices": PRICES}}, sort_keys=False))
    return path


def changed_side(mission: Path) -> dict:
    """On a floor with unique optima: a plan the planner returns at other prices, chosen; the
    inference's time beside the explanation's, and the answer checked (changed) by Dijkstra."""
    from explainable_nav.navigation.builder import build
    from explainable_nav.navigation.correction import correct
    from explainable_nav.navigation.explanation import contrast_for, explain
    from explainable_nav.navigation.mission import load_mission_and_map

    m, nav = load_mission_and_map(mission)
    problem = build(nav, m)
    t0 = time.perf_counter()
    contrast = contrast_for(problem)
    explain(problem, contrast=contrast)
    t_explain = time.perf_counter() - t0
    planned = contrast.solution.policy
    other = supported_other(problem.mdp, planned)
    t0, u0 = time.perf_counter(), time.process_time()
    c = correct(problem, other, planned=planned).correction
    t, u = time.perf_counter() - t0, time.process_time() - u0
    ok = check_changed(problem.mdp, other, c) if c.ok else check_impossible(problem.mdp, other, c)
    return {"explain": t_explain, "prefer": t, "prefer_cpu": u, "status": c.status + (f" ({c.detail})" if c.detail else ""),
            "check": ok, "distance": c.distance}


def in_process(mission: Path) -> dict:
    from explainable_nav.navigation.builder import build
    from explainable_nav.navigation.correction import choose, correct
    from explainable_nav.navigation.explanation import contrast_for, explain
    from explainable_nav.navigation.mission import load_mission_and_map

    m, nav = load_mission_and_map(mission)
    problem = build(nav, m)
    mdp = problem.mdp
    t0, u0 = time.perf_counter(), time.process_time()
    contrast = contrast_for(problem)
    explain(problem, contrast=contrast)
    t_explain, u_explain = time.perf_counter() - t0, time.process_time() - u0
    planned = contrast.solution.policy
    pi = choose(contrast, 1).policy
    t0, u0 = time.perf_counter(), time.process_time()
    nc = correct(problem, pi, planned=planned)  # what the CLI and the service run after the explanation
    t_prefer, u_prefer = time.perf_counter() - t0, time.process_time() - u0
    c = nc.correction
    out = {"states": mdp.n_states, "rows": mdp.n_rows, "explain": t_explain, "prefer": t_prefer,
           "explain_cpu": u_explain, "prefer_cpu": u_prefer,
           "status": c.status, "text": nc.text,
           "check": check_changed(mdp, pi, c) if c.ok else check_impossible(mdp, pi, c)}
    # the other side, a plan some weights make the planner's: the nearest plan offered for
    # alternative 1, else one the planner returns at other prices (it may still only tie there)
    other = c.nearest.policy if not c.ok and c.nearest is not None else supported_other(mdp, planned)
    if other is not None:
        t0 = time.perf_counter()
        c2 = correct(problem, other, planned=planned).correction
        out["prefer2"] = time.perf_counter() - t0
        out["which2"] = "the nearest plan offered for alternative 1" if other is not None and not c.ok and \
            c.nearest is not None else "a plan optimal at other prices"
        out["status2"] = c2.status + (f" ({c2.detail})" if c2.detail else "")
        out["check2"] = check_changed(mdp, other, c2) if c2.ok else check_impossible(mdp, other, c2)
    return out


def nodes_cpu(procs) -> float:
    """CPU seconds (user + system) the node processes have used so far (/proc/<pid>/stat)."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0.0
    for p in procs:
        fields = Path(f"/proc/{p.pid}/stat").read_text().rsplit(")", 1)[1].split()
        total += (int(fields[11]) + int(fields[12])) / tick  # utime, stime (fields 14, 15 of stat)
    return total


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
        t0, u0 = time.perf_counter(), nodes_cpu(procs)
        c.send_goal((goal.x, goal.y))
        ex = c.next_explanation(0, timeout=900)
        t_goal, u_goal = time.perf_counter() - t0, nodes_cpu(procs) - u0
        cli = c.node.create_client(Prefer, PREFER_SERVICE)
        t0, u0 = time.perf_counter(), nodes_cpu(procs)
        res = c.call(cli, Prefer.Request(plan_id=ex.plan_id, alternative=1), timeout=600)
        t_prefer, u_prefer = time.perf_counter() - t0, nodes_cpu(procs) - u0
        for p in procs:
            stop_node(p)
        return {"goal": t_goal, "prefer": t_prefer, "goal_cpu": u_goal, "prefer_cpu": u_prefer, "status": res.status,
                "success": res.success, "rivals": list(res.rivals), "nearest": res.nearest}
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
        load = os.getloadavg()[0]
        ip = in_process(mission)
        print(f"\n{label} ({SIDES[label]} x {SIDES[label]} grid, {ip['states']} states, {ip['rows']} rows), one run, "
              f"load average {load:.1f} on {os.cpu_count()} cores:")
        print(f"  in-process: explanation (alternatives + words) {ip['explain']:.2f} s ({ip['explain_cpu']:.2f} s CPU); "
              f"the inference with its words (alternative 1) {ip['prefer']:.2f} s ({ip['prefer_cpu']:.2f} s CPU), ratio "
              f"{ip['prefer'] / ip['explain']:.2f}; {ip['status']}; "
              f"independent check (plain Dijkstra on the state graph): {'ok' if ip['check'] else 'FAILED'}")
        failures += not ip["check"]
        if "prefer2" in ip:
            print(f"  in-process, {ip['which2']}: the inference {ip['prefer2']:.2f} s, ratio "
                  f"{ip['prefer2'] / ip['explain']:.2f} to the explanation; {ip['status2']}; independent check "
                  f"(plain Dijkstra, as for alternative 1): {'ok' if ip['check2'] else 'FAILED'}")
            failures += not ip["check2"]
        ch = changed_side(jittered_mission(tmp / "jittered", SIDES[label]))
        print(f"  in-process, the same floor with corridors 0-10 % longer (unique optima), a plan optimal at other "
              f"prices chosen: explanation {ch['explain']:.2f} s, the inference {ch['prefer']:.2f} s ({ch['prefer_cpu']:.2f} s CPU), ratio "
              f"{ch['prefer'] / ch['explain']:.2f}; {ch['status']}, relative change {ch['distance']:.3g}; independent "
              f"check (Dijkstra optimum = its cost under the new weights, and the planner returns it): "
              f"{'ok' if ch['check'] else 'FAILED'}")
        failures += not ch["check"]
        te, ue, ce = timed_cli("explain", "--mission", str(mission))
        tp, up, cp = timed_cli("prefer", "--mission", str(mission), "--choose", "1")
        print(f"  CLI (fresh processes): explain {te:.2f} s wall / {ue:.2f} s CPU (exit {ce}), prefer --choose 1 "
              f"{tp:.2f} s wall / {up:.2f} s CPU (exit {cp}); ratio {tp / te:.2f} wall, {up / ue:.2f} CPU; prefer - "
              f"explain {up - ue:.2f} s CPU (prefer plans and finds the alternatives as explain does, then infers)")
        if ros:
            r = over_ros(mission, tmp)
            print(f"  service: goal -> Explanation {r['goal']:.2f} s wall / {r['goal_cpu']:.2f} s CPU of the nodes, "
                  f"Prefer (dry run) {r['prefer']:.2f} s wall / {r['prefer_cpu']:.2f} s CPU, ratio "
                  f"{r['prefer'] / r['goal']:.2f} wall; {r['status']} (success {r['success']}), "
                  f"{len(r['rivals'])} rival(s), nearest {'given' if r['nearest'] else 'none'}")
        print(f"  says: {ip['text']}")
    return 1 if failures else 0
