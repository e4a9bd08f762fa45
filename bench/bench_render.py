"""Render time of a large map beside one explanation of the same mission, in the same run.

Usage: python bench/bench_render.py [--repeat N] [--scale S]

The map is test/floor_plan.py's office floor: 1,700 x 1,000 cells at 0.05 m (``--scale 1``), a
1 m lattice roadmap of ~3,800 locations, its area and density masks. One goal mission across it
(office 1 to office 4) is explained (solution, alternatives, text) and then drawn: the panels
with the grid as background and the masks as overlays, saved as a 100-dpi PNG, and the same
as one overlaid panel. Each figure is the median of ``--repeat`` runs and is printed beside the
explanation's time as a ratio, so that a busy machine moves both; the figures are one run's.
Target: the panels' render <= 2 s.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from explainable_nav.navigation.builder import build  # noqa: E402
from explainable_nav.navigation.explanation import explain  # noqa: E402
from explainable_nav.navigation.mission import Mission# noqa: E402
from explainable_nav.navigation.pictures import drawn_plans, legs_from_steps, render, save  # noqa: E402
from explainable_nav.navigation.policy_io import plan_steps  # noqa: E402
from explainable_nav.navigation.profiles import Price, PriceProfile  # noqa: E402
from explainable_nav.navigation.roadmap import RoadmapParams, build_roadmap  # noqa: E402
from explainable_nav.testing.floor_plan import floor  # noqa: E402


def median_time(fn, repeat: int) -> tuple[float, object]:
    ts, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scale", type=float, default=1.0, help="cells per 0.05 m (1: 1,700 x 1,000 cells)")
    args = ap.parse_args()
    occ, area, dens = floor(args.scale)
    nav = build_roadmap(occ, RoadmapParams(spacing=1.0), area, dens)
    prof = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(3)})
    mission = Mission("goal", prof, "(5, 40)", "(80, 40)")
    problem = build(nav, mission)
    t_explain, ex = median_time(lambda: explain(problem), args.repeat)
    plans = [ex.contrast.solution] + [a.plan for a in ex.contrast.alternatives]
    panels = drawn_plans(ex.facts, [legs_from_steps(plan_steps(problem.mdp, p.policy)) for p in plans])
    out = Path(tempfile.mkdtemp()) / "floor.png"
    kw = dict(start=mission.start, goal=mission.goal, grid=occ, area_mask=area, density_mask=dens)
    print(f"map {occ.width} x {occ.height} cells, {len(nav.graph):,} locations, {len(panels)} plans "
          f"(medians of {args.repeat}; one run)")
    print(f"{'':28s}{'seconds':>9s}{'x explain':>11s}")
    print(f"{'explain (solve + words)':28s}{t_explain:9.3f}{1.0:11.2f}")
    for name, overlay in (("render panels + save PNG", False), ("render overlay + save PNG", True)):
        t, _ = median_time(lambda: save(render(nav, panels, overlay=overlay, **kw), out), args.repeat)
        print(f"{name:28s}{t:9.3f}{t / t_explain:11.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
