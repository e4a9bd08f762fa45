"""Soak: planner and explainer as separate processes under a steady stream of goals and queries
for an hour (``--minutes``); every minute, each process's resident memory and the counts so far.

A goal every ``--period`` seconds, alternating between rooms of the embedded default floor (map
file, start lobby), with a "why not" and a CheckPreference call after each explanation. Printed
each minute: RSS of the planner and of the explainer (MiB, from /proc/PID/status), and the
counts of goals sent, explanations received, service calls answered, and errors (an ERROR
status, a refused call, an explanation that did not come within --timeout). At the end, each
process's RSS at the last minute against its RSS after the warm-up (``--warmup`` minutes) as a
ratio; "flat" means within 5 %. The figures are one run.

    python bench/bench_soak.py [--minutes 60] [--period 1.0] [--warmup 2]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

FLAT = 0.05


def rss_mib(pid: int) -> float:
    """Resident set size of a live process, MiB (VmRSS of /proc/PID/status)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"process {pid}: no VmRSS (it exited?)")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0, help="how long to run (default 60)")
    ap.add_argument("--period", type=float, default=1.0, help="seconds between goals (default 1)")
    ap.add_argument("--warmup", type=float, default=2.0, help="minutes before the RSS baseline (default 2)")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds to wait for an explanation")
    args = ap.parse_args()
    if not (args.minutes > 0 and args.period > 0 and 0 <= args.warmup < args.minutes):
        ap.error("--minutes and --period must be > 0 and --warmup in 0 .. --minutes")
    from explainable_nav.ros.demo import isolate_ros_environment

    print(isolate_ros_environment())
    import rclpy
    from explainable_nav.testing.ros_graph import Client, kill, start_node, stop_node

    from explainable_nav.navigation.domain import find_config
    from explainable_nav.navigation.formats import load_map
    from explainable_nav.ros.common import CHECK_PREFERENCE_SERVICE, EXPLAIN_SERVICE
    from explainable_nav_msgs.msg import PlannerStatus
    from explainable_nav_msgs.srv import CheckPreference, Explain

    floor = find_config("maps/default_floor.yaml")
    nav = load_map(floor)
    goals = [(nav.location(n).x, nav.location(n).y) for n in ("server_room", "lab", "kitchen", "cafe")]
    tmp = Path(tempfile.mkdtemp(prefix="bench_soak_"))
    env = dict(os.environ)
    procs = {"planner": start_node("planner_node", tmp / "planner.log", env, f"map_file:={floor}", "start:=lobby"),
             "explainer": start_node("explainer_node", tmp / "explainer.log", env)}
    context = rclpy.context.Context()
    rclpy.init(context=context)
    c = Client(context)
    counts = {"goals": 0, "explanations": 0, "calls": 0, "errors": 0}
    why = Explain.Request(why_not_qa="travel_time", why_not_amount=1.0)
    check = CheckPreference.Request(qa_names=["travel_time", "collision", "intrusiveness"], weights=[10.0, 1.0, 1.0])
    samples: dict[str, list[float]] = {name: [] for name in procs}
    try:
        explain_cli = c.node.create_client(Explain, EXPLAIN_SERVICE)
        check_cli = c.node.create_client(CheckPreference, CHECK_PREFERENCE_SERVICE)
        c.wait_for_subscribers(60, grids=False)
        c.spin_until(lambda: explain_cli.service_is_ready() and check_cli.service_is_ready(), 60, "the services")
        print(f"{'minute':>6} {'planner MiB':>11} {'explainer MiB':>13} {'goals':>6} {'explained':>9} "
              f"{'calls':>6} {'errors':>6}")
        t0 = time.monotonic()
        end, next_minute, i = t0 + args.minutes * 60.0, t0 + 60.0, 0
        while time.monotonic() < end:
            started = time.monotonic()
            last = c.last_plan_id
            c.send_goal(goals[i % len(goals)])
            counts["goals"] += 1
            i += 1
            try:
                c.next_explanation(last, timeout=args.timeout)
                counts["explanations"] += 1
                for cli, req in ((explain_cli, why), (check_cli, check)):
                    out = c.call(cli, req, timeout=args.timeout)
                    counts["calls"] += 1
                    counts["errors"] += 0 if out.success else 1
            except Exception as exc:  # noqa: BLE001 - a soak counts failures and goes on
                counts["errors"] += 1
                print(f"  error: {type(exc).__name__}: {exc}"[:300])
            counts["errors"] += sum(st.state == PlannerStatus.ERROR for st in c.statuses)
            # the client's own lists would grow for an hour: keep the newest explanation only
            c.statuses.clear()
            del c.explanations[:-1], c.texts[:], c.paths[:]
            for name, p in procs.items():
                if p.poll() is not None:
                    raise RuntimeError(f"{name} exited with {p.returncode}; see {tmp / (name + '.log')}")
            if time.monotonic() >= next_minute:
                minute = round((time.monotonic() - t0) / 60.0)
                for name, p in procs.items():
                    samples[name].append(rss_mib(p.pid))
                print(f"{minute:>6} {samples['planner'][-1]:>11.1f} {samples['explainer'][-1]:>13.1f} "
                      f"{counts['goals']:>6} {counts['explanations']:>9} {counts['calls']:>6} "
                      f"{counts['errors']:>6}", flush=True)
                next_minute += 60.0
            rest = args.period - (time.monotonic() - started)
            if rest > 0:
                _spin_for(c, rest)
        base = max(int(round(args.warmup)), 1) - 1
        print(f"RSS after the warm-up (minute {base + 1}) -> the last minute (one run; flat = within {FLAT:.0%}):")
        flat = True
        for name, s in samples.items():
            if len(s) <= base:
                print(f"  {name}: too short a run for a warm-up of {args.warmup:g} min")
                continue
            ratio = s[-1] / s[base]
            flat &= abs(ratio - 1.0) <= FLAT
            print(f"  {name}: {s[base]:.1f} MiB -> {s[-1]:.1f} MiB = {ratio:.3f}x "
                  f"({'flat' if abs(ratio - 1.0) <= FLAT else 'NOT flat'})")
        print(f"totals: {counts['goals']} goals, {counts['explanations']} explanations, {counts['calls']} calls, "
              f"{counts['errors']} errors")
        codes = [stop_node(p) for p in procs.values()]
        print(f"exit statuses: planner {codes[0]}, explainer {codes[1]}")
        return 0 if flat and counts["errors"] == 0 and codes == [0, 0] else 1
    finally:
        kill(procs.values())
        c.close()


def _spin_for(c, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        c.executor.spin_once(timeout_sec=min(0.05, max(end - time.monotonic(), 0.0)))


if __name__ == "__main__":
    raise SystemExit(main())
