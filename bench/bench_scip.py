"""Our constrained solve against SCIP on the same eq. (1)/(2) model (prints figures, asserts nothing).

For each model (the shared public benchmarks in ../shared/benchmarks, skipped when absent, and
the generated families of bench_engine.py) and each QA: theta = 0.99 x the solution's value,
the QA's weight demoted as for an alternative. Each method runs once per time limit
(``--limits``, default 10 and 30 s), on the same machine one after the other:

- ours: ``solve_constrained`` with ``auto``, ``branch`` and ``milp`` (HiGHS);
- scip: SCIP (pyscipopt, a bench-only dependency: ``pip install -r requirements-bench.txt``)
  on exactly the model HiGHS is given (``prepare_milp``: pruned, tightened big-M), with the same
  MIP start.

Per run: the objective of the returned policy by EXACT evaluation (SCIP's answer is recovered to a
deterministic policy and evaluated like ours; "breaks theta" when it does not meet the bound),
proven or not, seconds, and the gap to the method's own bound. Every figure is one run.

    python bench/bench_scip.py --models grid100 patrol100 --limits 10 30
    python bench/bench_scip.py --models pow rov wlan --limits 30

``--long SECONDS``: instead, per model and QA, ``auto`` once at ``--short`` (30 s) and every
method once at the long limit (the issue's 10 minutes: 600), and auto's short answer as a ratio
of the best objective any of those runs found ("auto within 5 % of the best in 10 minutes").

    python bench/bench_scip.py --models pow rov --long 600 --methods auto branch milp
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_engine import patrol_ring, slippery_grid  # noqa: E402

from explainable_nav.core.alternatives import demoted_weights  # noqa: E402
from explainable_nav.core.constrained.methods import solve_constrained, solve_relaxation  # noqa: E402
from explainable_nav.core.mdp_file import load_mdp  # noqa: E402
from explainable_nav.core.constrained.milp import MILPModel, base_model, recover_policy  # noqa: E402
from explainable_nav.core.constrained.penalties import meets_hard, objective_of  # noqa: E402
from explainable_nav.core.policy import PolicyError, evaluate  # noqa: E402
from explainable_nav.core.results import Constraint, relative_gap  # noqa: E402
from explainable_nav.core.solve import optimal_plan  # noqa: E402
from explainable_nav.core.constrained.starts import prepare_milp  # noqa: E402

SHARED = Path(__file__).resolve().parents[2] / "shared" / "benchmarks"
FILES = {"pow": "pow_q50_k1_average.json", "rov": "rov_b500_total.json", "wlan": "wlan2_total.json"}
GENERATED = {"grid100": lambda: slippery_grid(100), "grid300": lambda: slippery_grid(300),
             "grid1000": lambda: slippery_grid(1000), "patrol100": lambda: patrol_ring(100),
             "patrol300": lambda: patrol_ring(300)}


def load_model(name: str):
    """The benchmark model ``name`` (a shared file or a generated family), or None (said) when its
    file is absent."""
    if name not in FILES:
        return GENERATED[name]()
    path = SHARED / FILES[name]
    if not path.exists():
        print(f"{name}: skipped, {path} is absent")
        return None
    return load_mdp(path).mdp


def models(names):
    """(name, MDP, its solution) per present model, each announced in a line."""
    for name in names:
        mdp = load_model(name)
        if mdp is None:
            continue
        print(f"{name}: {mdp.n_states} states, {mdp.n_rows} rows, {mdp.criterion.value}", flush=True)
        yield name, mdp, optimal_plan(mdp)


def alternative_problems(mdp, sol, qas=None):
    """Per QA (only ``qas`` if given) with a positive value: (qa, theta = 0.99 x the solution's
    value, the constraint list, the QA's demoted weights), as for an alternative."""
    for qa in mdp.qa_names:
        theta = 0.99 * sol.qa[qa]
        if theta > 0 and (not qas or qa in qas):
            yield qa, theta, [Constraint(qa, theta)], demoted_weights(mdp, qa)


def scip_solve(model: MILPModel, start, time_limit: float) -> tuple[np.ndarray | None, str, float, float]:
    """SCIP on the model's matrix: (x, status, primal objective, dual bound)."""
    from pyscipopt import Model, quicksum  # bench-only dependency

    s = Model()
    s.hideOutput()
    s.setParam("limits/time", float(time_limit))
    s.setParam("limits/gap", 1e-6)
    n = model.A.shape[1]
    v = [s.addVar(lb=float(model.col_lo[j]), ub=None if model.col_hi[j] >= 1e30 else float(model.col_hi[j]),
                  vtype="B" if model.integer[j] and model.col_hi[j] <= 1 else ("I" if model.integer[j] else "C"),
                  obj=float(model.c[j])) for j in range(n)]
    A = model.A.tocsr()
    for i in range(A.shape[0]):
        lo, hi = model.row_lo[i], model.row_hi[i]
        row = A.indptr[i], A.indptr[i + 1]
        expr = quicksum(float(a) * v[j] for j, a in zip(A.indices[row[0]:row[1]], A.data[row[0]:row[1]]))
        if lo > -1e30 and hi < 1e30 and lo == hi:
            s.addCons(expr == float(lo))
        else:
            if lo > -1e30:
                s.addCons(expr >= float(lo))
            if hi < 1e30:
                s.addCons(expr <= float(hi))
    if start is not None:
        sol = s.createPartialSol()
        chosen = start.rows[model.mdp.sa_state[model.rows]] == model.rows
        for k, p in enumerate(model.d_pos):
            s.setSolVal(sol, v[model.d0 + k], float(chosen[p]))
        s.addSol(sol)
    s.optimize()
    status = s.getStatus()
    if s.getNSols() == 0:
        return None, status, float("nan"), s.getDualbound()
    best = s.getBestSol()
    return np.array([s.getSolVal(best, x) for x in v]), status, s.getObjVal(), s.getDualbound()


def _lp_gap(value: float, lp_val: float | None) -> str:
    gap = relative_gap(value, lp_val)
    return "" if gap is None else f" (LP gap {100 * gap:.2g}%)"


def run_method(mdp, k, w, sol, method: str, limit: float) -> tuple[float | None, str]:
    """One run of ``method`` on constraints ``k`` (weights ``w``): (exact objective of the policy
    returned, or None; the row's text)."""
    t0 = time.perf_counter()
    if method == "scip":
        base, c_obj = base_model(mdp, k, w)
        model, start, infeasible, _ = prepare_milp(base, k, c_obj, sol.policy, limit)
        x, status, _, dual = (None, "infeasible", 0, np.inf) if infeasible else scip_solve(
            model, start, max(limit - (time.perf_counter() - t0), 0.1))
        secs = time.perf_counter() - t0
        if x is None:
            return None, f"scip {status} {secs:.1f}s"
        pol = recover_policy(model, x, sol.policy)
        try:
            ev = evaluate(mdp, pol)
        except PolicyError:
            return None, f"scip invalid policy {secs:.1f}s"
        val = objective_of(mdp, model.vmax, k, pol, c_obj, ev)
        ok = meets_hard(mdp, k, ev.qa)
        # SCIP's bound holds for the model it was given; with a clipped big-M
        # (core.constrained.milp.M_CAP) that is no bound for the MDP: marked "clipped"
        gap = relative_gap(val, dual)
        g = "?" if gap is None else f"{100 * gap:.2g}%" + (" clipped" if model.capped else "")
        return (val if ok else None), (f"scip {val:.6g} [{status}{'' if ok else ' BREAKS theta'}] {secs:.1f}s "
                                      f"gap {g}")
    res = solve_constrained(mdp, k, w, time_limit=limit, mip_start=sol.policy, method=method)
    secs = time.perf_counter() - t0
    g = "?" if res.gap is None else f"{100 * res.gap:.2g}%"
    val = None if res.objective is None or res.plan is None else res.objective
    proof = res.status.value
    if proof == "optimal":
        proof = "proven" if res.proven else "optimal, unproven"
    return val, f"{method} {'none' if val is None else f'{val:.6g}'} [{proof}] {secs:.1f}s gap {g}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["grid100", "patrol100", "grid300", "pow", "rov", "wlan"],
                    choices=[*GENERATED, *FILES])
    ap.add_argument("--limits", type=float, nargs="+", default=[10.0, 30.0], help="time limits, seconds")
    ap.add_argument("--methods", nargs="+", default=["auto", "branch", "milp", "scip"])
    ap.add_argument("--long", type=float, default=None,
                    help="seconds: compare auto's --short answer with the best of every method at this limit")
    ap.add_argument("--short", type=float, default=30.0, help="auto's limit in the --long comparison, seconds")
    ap.add_argument("--qas", nargs="+", default=None, help="only these QAs")
    args = ap.parse_args(argv)
    try:
        import pyscipopt  # noqa: F401
    except ImportError:
        print("pyscipopt is not installed: pip install -r requirements-bench.txt (the scip rows are left out)")
        args.methods = [m for m in args.methods if m != "scip"]
    for _, mdp, sol in models(args.models):
        for qa, theta, k, w in alternative_problems(mdp, sol, args.qas):
            if args.long is not None:
                short, text = run_method(mdp, k, w, sol, "auto", args.short)
                line = f"  {qa:14s} theta {theta:<11.6g} auto {args.short:.0f} s: {text}"
                found = [(short, f"auto {args.short:.0f} s")] if short is not None else []
                for method in args.methods:
                    val, text = run_method(mdp, k, w, sol, method, args.long)
                    line += f" | {args.long:.0f} s: {text}"
                    if val is not None:
                        found.append((val, f"{method} {args.long:.0f} s"))
                best = min(found, default=None)
                if best is None:
                    line += " | no method found a policy"
                elif short is None:
                    line += f" | best {best[0]:.6g} ({best[1]}); auto {args.short:.0f} s found none"
                else:
                    ratio = short / best[0] if best[0] else (1.0 if short == 0 else float("inf"))
                    line += f" | best {best[0]:.6g} ({best[1]}); auto {args.short:.0f} s / best = {ratio:.4f}"
                print(line, flush=True)
                continue
            # the randomised occupation LP: the bound every method starts from; each method's gap
            # below is to its own (stronger or equal) bound, "LP gap" that of its answer to this one
            lp_val = solve_relaxation(mdp, k, w, time_limit=60.0).objective
            lp_txt = f"{lp_val:<10.6g}" if lp_val is not None else "none      "
            for limit in args.limits:
                line = f"  {qa:14s} theta {theta:<11.6g} LP {lp_txt} {limit:4.0f} s:"
                for method in args.methods:
                    val, text = run_method(mdp, k, w, sol, method, limit)
                    line += f" | {text}" + (_lp_gap(val, lp_val) if val is not None else "")
                print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
