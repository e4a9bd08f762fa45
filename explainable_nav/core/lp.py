"""A thin, vectorised door to HiGHS for the engine's LPs and MILPs.

Models are passed whole (``passModel`` with a column-wise sparse matrix), never built
variable by variable, so a 10,000-state model costs one copy of its arrays.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass

import highspy
import numpy as np
import scipy.sparse as sp

INF = highspy.kHighsInf

_banner_shown = False


def new_highs(time_limit: float | None = None, mip_rel_gap: float = 1e-9) -> highspy.Highs:
    """A silent Highs instance.

    The first ``Highs()`` of a process prints a copyright banner on the C-level stdout,
    which would corrupt ``explainable-nav solve --json``; it is swallowed once here.
    """
    global _banner_shown
    if not _banner_shown:
        _banner_shown = True
        try:
            sys.stdout.flush()
            saved = os.dup(1)
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            try:
                h = highspy.Highs()
            finally:
                os.dup2(saved, 1)
                os.close(saved)
                os.close(devnull)
        except OSError:  # no usable fd 1 (embedded interpreters): accept the banner
            h = highspy.Highs()
    else:
        h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", 1)
    # The engine's LPs are small per call and the machine is shared: one thread, and
    # MIP optimality proven to (almost) exact gap so alternatives really are the cheapest.
    h.setOptionValue("mip_rel_gap", mip_rel_gap)
    h.setOptionValue("mip_abs_gap", 1e-12)
    if time_limit is not None:
        h.setOptionValue("time_limit", float(time_limit))
    return h


@dataclass
class LPResult:
    status: str  # "optimal" | "infeasible" | "unbounded" | "time_limit" | "error"
    x: np.ndarray | None
    objective: float | None
    seconds: float
    has_incumbent: bool = False
    mip_gap: float | None = None
    message: str = ""
    reduced_costs: np.ndarray | None = None  # LPs only: HiGHS's column duals


def solve(
    c: np.ndarray,
    A: sp.spmatrix,
    row_lo: np.ndarray,
    row_hi: np.ndarray,
    col_lo: np.ndarray,
    col_hi: np.ndarray,
    integer: np.ndarray | None = None,
    *,
    time_limit: float | None = None,
    start: np.ndarray | None = None,
    start_sparse: tuple[np.ndarray, np.ndarray] | None = None,
    simplex: bool = False,
    ipm: bool = False,
    mip_gap: float = 1e-9,
    integrality_tol: float = 1e-6,
) -> LPResult:
    """Minimise ``c @ x`` s.t. ``row_lo <= A x <= row_hi``, ``col_lo <= x <= col_hi``.

    ``integer``: boolean mask of integer columns (a MILP if any). ``start``: a full
    column vector offered to HiGHS as a MIP start (ignored by HiGHS if infeasible);
    ``start_sparse`` = (indices, values), a partial one that HiGHS completes.
    ``simplex``: force the simplex solver so an LP answer is a basic (vertex) solution;
    ``ipm``: interior point with crossover instead (also basic, faster on big models).
    """
    t0 = time.perf_counter()
    A = sp.csc_matrix(A)
    A.sort_indices()
    n_col = A.shape[1]
    lp = highspy.HighsLp()
    lp.num_col_ = n_col
    lp.num_row_ = A.shape[0]
    lp.col_cost_ = np.asarray(c, dtype=float)
    lp.col_lower_ = np.asarray(col_lo, dtype=float)
    lp.col_upper_ = np.asarray(col_hi, dtype=float)
    lp.row_lower_ = np.asarray(row_lo, dtype=float)
    lp.row_upper_ = np.asarray(row_hi, dtype=float)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.num_col_ = n_col
    lp.a_matrix_.num_row_ = A.shape[0]
    lp.a_matrix_.start_ = A.indptr.astype(np.int32)
    lp.a_matrix_.index_ = A.indices.astype(np.int32)
    lp.a_matrix_.value_ = A.data.astype(float)
    is_mip = integer is not None and bool(np.any(integer))
    if is_mip:
        lp.integrality_ = [highspy.HighsVarType.kInteger if b else highspy.HighsVarType.kContinuous
                           for b in integer]
    h = new_highs(time_limit, mip_gap)
    if is_mip:
        h.setOptionValue("mip_feasibility_tolerance", float(integrality_tol))
    if simplex and not is_mip:
        h.setOptionValue("solver", "simplex")
    elif ipm and not is_mip:
        h.setOptionValue("solver", "ipm")
        h.setOptionValue("run_crossover", "on")
    h.passModel(lp)
    if is_mip and start is not None:
        sol = highspy.HighsSolution()
        sol.col_value = np.asarray(start, dtype=float)
        h.setSolution(sol)
    elif is_mip and start_sparse is not None:
        idx, val = start_sparse
        h.setSolution(int(len(idx)), np.asarray(idx, dtype=np.int32), np.asarray(val, dtype=float))
    if h.run() == highspy.HighsStatus.kError and h.getModelStatus() == highspy.HighsModelStatus.kNotset:
        # HiGHS's presolve sometimes fails outright on degenerate LPs (seen with highspy 1.16 on a
        # multichain dual LP whose optimum is 0: "Not Set"); the same model solves without it.
        h.setOptionValue("presolve", "off")
        h.run()
    status = h.getModelStatus()
    info = h.getInfo()
    S = highspy.HighsModelStatus
    solution = h.getSolution()
    has_x = bool(info.primal_solution_status == 2) and len(solution.col_value) == n_col
    x = np.asarray(solution.col_value, dtype=float) if has_x else None
    obj = float(info.objective_function_value) if has_x else None
    seconds = time.perf_counter() - t0
    gap = float(info.mip_gap) if is_mip else None
    if status == S.kOptimal:
        rc = np.asarray(solution.col_dual, dtype=float) if not is_mip and solution.dual_valid else None
        return LPResult("optimal", x, obj, seconds, has_x, gap, reduced_costs=rc)
    if status == S.kInfeasible:
        return LPResult("infeasible", None, None, seconds)
    if status in (S.kUnbounded, S.kUnboundedOrInfeasible):
        return LPResult("unbounded", None, None, seconds, message=h.modelStatusToString(status))
    if status in (S.kTimeLimit, S.kIterationLimit, S.kInterrupt, S.kSolutionLimit):
        return LPResult("time_limit", x, obj, seconds, has_x, gap, h.modelStatusToString(status))
    return LPResult("error", x, obj, seconds, has_x, gap, h.modelStatusToString(status))
