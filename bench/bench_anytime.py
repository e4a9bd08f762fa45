"""The default method's anytime answers: at 30 s against the best it finds in 10 min (prints
figures, asserts nothing).

Per model (the three shared ones, ../shared/benchmarks, skipped when absent; and the generated
grids and patrols of bench_scip) and per QA with an alternative problem (theta = 0.99 x the
solution's value, the QA's weight demoted, as find_alternatives asks): ``solve_constrained`` with
``method="auto"`` at ``--short`` seconds (default 30), and with ``--long`` also at that many seconds
(600 for the 10-minute runs). Printed per alternative: each run's exact objective, its proven lower
bound and gap, whether it is proven; with --long the short answer's excess over the best found
(``+x %``, the target is <= 5 %). Two checks per answer, printed as ``ok``/``FAIL``: "never past
theta" (the plan's exactly evaluated QA <= theta, to the engine's THETA_RTOL) and "bound true"
(every reported lower bound <= the best objective any run found, to 1e-9 relative: a bound the
best found crosses was not a bound). Figures are one run on a shared 2-core machine.

    python bench/bench_anytime.py --models rov wlan pow
    python bench/bench_anytime.py --models pow --qas lost --long 600
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_scip import FILES, GENERATED, alternative_problems, models  # noqa: E402

from explainable_nav.core.constrained.methods import solve_constrained  # noqa: E402
from explainable_nav.core.constrained.penalties import THETA_RTOL  # noqa: E402


def run(mdp, k, w, sol, limit: float) -> tuple[float | None, float | None, object]:
    t0 = time.perf_counter()
    res = solve_constrained(mdp, k, w, time_limit=limit, mip_start=sol.policy, method="auto")
    res_time = time.perf_counter() - t0
    value = res.objective if res.plan is not None else None
    return value, res.bound, (res, res_time)


def describe(label: str, value, bound, res, secs: float, qa: str, theta: float) -> str:
    if res.plan is None:
        return f"    {label}: {res.status.value} in {secs:.1f} s, bound {bound if bound is None else f'{bound:.8g}'}"
    got = res.plan.qa[qa]
    theta_ok = got <= theta + THETA_RTOL * abs(theta)  # as meets_hard
    gap = "proven" if res.proven else (f"gap {100 * res.gap:.3g} %" if res.gap is not None else "no bound")
    b = "none" if bound is None else f"{bound:.8g}"
    return (f"    {label}: objective {value:.8g}, bound {b}, {gap}, {secs:.1f} s; "
            f"{qa} {got:.6g} <= theta {theta:.6g}: {'ok' if theta_ok else 'FAIL'}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["rov", "wlan", "pow", "grid300", "patrol100"],
                    choices=[*GENERATED, *FILES])
    ap.add_argument("--short", type=float, default=30.0, help="the default method's limit, seconds")
    ap.add_argument("--long", type=float, default=None, help="also run at this limit (600: the 10-minute runs)")
    ap.add_argument("--qas", nargs="+", default=None, help="only these QAs")
    args = ap.parse_args(argv)
    print(f"one run each; auto at {args.short:g} s" + (f" and at {args.long:g} s" if args.long else ""))
    for _, mdp, sol in models(args.models):
        for qa, theta, k, w in alternative_problems(mdp, sol, args.qas):
            print(f"  {qa}: theta {theta:.8g}", flush=True)
            runs = [("short", *run(mdp, k, w, sol, args.short))]
            if args.long:
                runs.append(("long", *run(mdp, k, w, sol, args.long)))
            for label, value, bound, (res, secs) in runs:
                print(describe(f"{label} ({res.status.value})", value, bound, res, secs, qa, theta), flush=True)
            values = [v for _, v, _, _ in runs if v is not None]
            bounds = [b for _, _, b, _ in runs if b is not None]
            if values:
                best = min(values)
                crossed = [b for b in bounds if b > best + 1e-9 * max(1.0, abs(best))]
                print(f"    bound true: {'ok' if not crossed else 'FAIL'} (best found {best:.8g}, "
                      f"highest bound {max(bounds) if bounds else float('nan'):.8g})")
                short = runs[0][1]
                if args.long and short is not None:
                    excess = 100 * (short - best) / max(abs(best), 1e-12)
                    print(f"    short vs best found: +{excess:.3g} % ({'within' if excess <= 5 else 'OVER'} 5 %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
