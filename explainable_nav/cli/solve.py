"""`explainable-nav solve FILE`: the optimal plan of an MDP file and its Pareto alternatives.

With ``--json`` it prints::

    {"file", "criterion", "weights",
     "solution": {"cost", "qa": {qa: value}, "events": {qa: {level: count}}, "policy": {state: action}},
     "alternatives": [{"improves", "threshold", "cost", "qa", "events", "policy", "gains", "losses",
                       "proven_optimal", "gap", "optimality"}],   # the last two only when not proven optimal
     "skipped": [{"qa", "reason", "detail", "threshold"}],  # threshold: the θ an infeasible QA missed
     "constrained": {...}            # only when the file has "constraints"
    }

``cost`` is always the scalarised cost under the file's (original) weights, and each
policy lists only the states it reaches. An alternative that is not proven optimal also has
``gap``, how far its constrained objective may be above the best possible, relative (null
when no bound was proven), and ``optimality``, that in words ("within 3 % of the best
possible"); so has ``constrained`` when its plan is not proven optimal. Without ``--json``: a table.

Named like core/solve.py: the same solve at two levels, this the command (with the
alternatives), that the engine.
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import json
from typing import Any

from explainable_nav.cli import UserError
from explainable_nav.core.alternatives import find_alternatives
from explainable_nav.core.figures import contrast_figures, contrast_json
from explainable_nav.core.limits import check_number
from explainable_nav.core.mdp_file import MdpFile, dump_constraint, load_mdp
from explainable_nav.core.constrained.methods import solve_constrained
from explainable_nav.core.model import MDP, QAKind
from explainable_nav.core.results import METHODS, AlternativeSettings, Contrast, Plan, SkipReason, SolveStatus
from explainable_nav.core.solve import optimal_plan

REASONS = {
    SkipReason.ALREADY_BEST: "the solution already has the best possible value",
    SkipReason.IMPROVED_BY_EARLIER: "an earlier alternative already improves it",
    SkipReason.INFEASIBLE: "no deterministic policy improves it by the required amount",
    SkipReason.TIME_LIMIT: "the constrained solve stopped at the time limit without a usable policy",
    SkipReason.ERROR: "the solver failed",
}
POLICY_SHOWN = 12  # states per policy line in the table; the JSON always has all of them


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "solve", help="solve an MDP file: the optimal plan and one alternative per QA",
        description="Solve an MDP file (JSON or YAML, format in the README section 'engine'): the optimal "
                    "plan for its weights, a Pareto-optimal alternative improving each QA, and the "
                    "constrained plan if the file has constraints.")
    p.add_argument("file", metavar="FILE", help="MDP file (.json, .yaml or .yml)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--order", metavar="QA,QA", help="QAs to explore for alternatives, in this order "
                   "(default: the file's 'alternatives.order', else the order of 'qas')")
    p.add_argument("--time-limit", type=float, metavar="S", help="seconds per constrained solve (default: the file's "
                   f"'alternatives.time_limit', else {AlternativeSettings().time_limit:g})")
    p.add_argument("--method", choices=METHODS, help="how each constrained problem is solved: 'branch' "
                   "(branch-and-bound on the occupation LP), 'milp' (HiGHS on the paper's eq. 1/2) or 'auto' "
                   "(path search for deterministic moves, else a portfolio within the time limit: branch-and-bound for "
                   "half of it, then HiGHS from its incumbent, then the search again if HiGHS has no proof; "
                   "default: the file's 'alternatives.method', else auto)")
    return p


def run(args: argparse.Namespace) -> int:
    mf = load_mdp(args.file)
    settings = _settings(mf, args.order, args.time_limit)
    if args.method is not None:
        settings = dataclasses.replace(settings, method=args.method)
    report = solve_report(mf, settings)
    report = {"file": str(args.file), **report}
    print(json.dumps(report, indent=2, allow_nan=False) if args.json else format_table(mf.mdp, report))
    return 0


def _settings(mf: MdpFile, order: str | None, time_limit: float | None) -> AlternativeSettings:
    settings = mf.alternatives
    if order is not None:
        names = [q.strip() for q in order.split(",") if q.strip()]
        if not names:
            raise UserError("--order: give QA names separated by commas, e.g. --order time,collisions")
        known = mf.mdp.qa_names
        for q in names:
            if q not in known:
                close = difflib.get_close_matches(q, known, n=1)
                hint = f"did you mean '{close[0]}'? " if close else ""
                raise UserError(f"--order: unknown QA '{q}'; {hint}known: {', '.join(known)}")
        if len(set(names)) != len(names):
            raise UserError("--order: a QA is listed twice; list each once")
        settings = dataclasses.replace(settings, order=tuple(names))
    if time_limit is not None:
        settings = dataclasses.replace(settings, time_limit=check_number("time_limit", time_limit, "--time-limit"))
    return settings


def _plan(mdp: MDP, plan: Plan) -> dict[str, Any]:
    # Every engine Plan is evaluated under the MDP's own weights (solve_constrained's too,
    # whatever weights it optimised), so `cost` is under the original weights.
    return {"cost": plan.cost, "qa": dict(plan.qa), "events": {q: dict(v) for q, v in plan.events.items()},
            "policy": plan.policy.as_dict(mdp)}


def solve_report(mf: MdpFile, settings: AlternativeSettings | None = None) -> dict[str, Any]:
    """Solve the file's model and return the JSON-able report (see the module docstring)."""
    mdp = mf.mdp
    settings = mf.alternatives if settings is None else settings
    solution = optimal_plan(mdp, time_limit=settings.time_limit)
    contrast: Contrast = find_alternatives(mdp, settings, solution=solution)
    out: dict[str, Any] = {
        "criterion": mdp.criterion.value,
        "weights": {q.name: q.weight for q in mdp.qas},
        **contrast_json(contrast_figures(contrast)),
    }
    # the one Contrast -> JSON path (core.figures), with each reached state's action
    out["solution"]["policy"] = contrast.solution.policy.as_dict(mdp)
    for d, a in zip(out["alternatives"], contrast.alternatives):
        d["policy"] = a.plan.policy.as_dict(mdp)
    if mf.constraints:
        out["constrained"] = _constrained(mf, settings)
    return out


def _constrained(mf: MdpFile, settings: AlternativeSettings) -> dict[str, Any]:
    res = solve_constrained(mf.mdp, list(mf.constraints), time_limit=settings.time_limit, method=settings.method)
    plan = _plan(mf.mdp, res.plan) if res.plan is not None else None
    out = {"constraints": [dump_constraint(k) for k in mf.constraints],
           "status": res.status.value, "plan": plan, "violation": dict(res.violation), "message": res.message}
    if res.plan is not None and not (res.status is SolveStatus.OPTIMAL and res.proven):
        out["gap"] = res.gap
    if plan is not None:
        # The exact penalty of the exact violations (the solvers only see a piecewise-linear one).
        out["penalty"] = sum(k.soft.scale * (v if k.soft.kind == "linear" else v * v)
                             for k in mf.constraints if k.soft is not None
                             for v in [max(0.0, plan["qa"][k.qa] - k.bound)])
    return out


# --- the table ----------------------------------------------------------------------------

def _num(v: float) -> str:
    return f"{v:.6g}" if abs(v) >= 1e-12 else "0"


def format_table(mdp: MDP, report: dict[str, Any]) -> str:
    """The report as a text table: plans as columns, QAs (with units and levels) as rows."""
    columns = [("solution", report["solution"])]
    columns += [(f"better {a['improves']}", a) for a in report["alternatives"]]
    con = report.get("constrained")
    if con and con["plan"] is not None:
        columns.append(("constrained", con["plan"]))
    rows: list[tuple[str, list[str]]] = []
    for q in mdp.qas:
        label = q.name + {QAKind.STANDARD: f" ({q.unit})" if q.unit else "", QAKind.COUNT: " (count)",
                          QAKind.NONSTANDARD: " (penalty)"}[q.kind]
        rows.append((label, [_num(c["qa"][q.name]) for _, c in columns]))
        if q.kind is QAKind.NONSTANDARD:
            for lv in q.level_names:
                rows.append((f"  {lv} (count)", [_num(c["events"][q.name][lv]) for _, c in columns]))
    rows.append(("cost", [_num(c["cost"]) for _, c in columns]))
    width0 = max(len(r[0]) for r in rows)
    widths = [max(len(h), *(len(r[1][i]) for r in rows)) for i, (h, _) in enumerate(columns)]

    def line(first: str, cells: list[str]) -> str:
        return "  ".join([first.ljust(width0), *(c.rjust(w) for c, w in zip(cells, widths))]).rstrip()

    crit = {"total": "expected totals until the goal", "average": "long-run averages per step"}[report["criterion"]]
    weights = ", ".join(f"{k} {_num(v)}" for k, v in report["weights"].items())
    out = [f"{report.get('file', 'model')}: {crit}; weights {weights}", "",
           line("", [h for h, _ in columns]), *(line(r[0], r[1]) for r in rows), "", "policies:"]
    for h, c in columns:
        items = [f"{s}->{a}" for s, a in c["policy"].items()]
        more = f" ... ({len(items) - POLICY_SHOWN} more)" if len(items) > POLICY_SHOWN else ""
        out.append(f"  {h}: {', '.join(items[:POLICY_SHOWN])}{more}")
    unproven = [a for a in report["alternatives"] if not a["proven_optimal"]]
    if unproven:
        out += ["", "not proven optimal:"] + [f"  better {a['improves']}: {a['optimality']}" for a in unproven]
    if report["skipped"]:
        out += ["", "no alternative for:"]
        for s in report["skipped"]:
            reason = SkipReason(s["reason"])
            if reason is SkipReason.IMPROVED_BY_EARLIER and s["detail"]:
                text = f"the alternative for {s['detail']} already improves it"
            else:
                text = REASONS.get(reason, reason.value) + (f" ({s['detail']})" if s["detail"] else "")
            out.append(f"  {s['qa']}: {text}")
    if con:
        bounds = "; ".join(f"{k['qa']} <= {_num(k['bound'])}" + (f" (soft, {k['soft']['kind']})" if "soft" in k else "")
                           for k in con["constraints"])
        status = con["status"] + (f" - {con['message']}" if con["message"] else "")
        out += ["", f"constrained plan ({bounds}): {status}"]
        for q, v in con["violation"].items():
            out.append(f"  {q} exceeds its soft bound by {_num(v)}")
        if con.get("penalty"):
            total = con["plan"]["cost"] + con["penalty"]
            out.append(f"  penalty {_num(con['penalty'])}, so cost + penalty = {_num(total)}")
    return "\n".join(out)
