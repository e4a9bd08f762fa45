"""A thin, vectorised door to HiGHS for the engine's LPs and MILPs.

Models are passed whole (``passModel`` with a column-wise sparse matrix), never built
variable by variable, so a 10,000-state model costs one copy of its arrays.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass

import highspy
import numpy as np
import scipy.sparse as sp

from explainable_nav.core.model import ModelError
from explainable_nav.core.results import SolveStatus

INF = highspy.kHighsInf
# HiGHS's indices are 32-bit (HighsInt): past this an .astype(np.int32) would wrap silently
HIGHS_MAX_INDEX = int(np.iinfo(np.int32).max)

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
    status: SolveStatus  # OPTIMAL, INFEASIBLE, UNBOUNDED, TIME_LIMIT, ERROR; WarmLP also CUTOFF
    x: np.ndarray | None
    objective: float | None
    seconds: float
    mip_gap: float | None = None
    message: str = ""
    reduced_costs: np.ndarray | None = None  # LPs only: HiGHS's column duals
    # MILPs only: HiGHS's dual bound, a lower bound on every integer solution's objective
    # (-inf when none is proven yet); the gap of an answer is measured against it
    bound: float | None = None


def _highs_lp(c: np.ndarray, A: sp.spmatrix, row_lo: np.ndarray, row_hi: np.ndarray,
              col_lo: np.ndarray, col_hi: np.ndarray) -> highspy.HighsLp:
    A = sp.csc_matrix(A)
    if max(A.nnz, *A.shape) > HIGHS_MAX_INDEX:
        raise ModelError(f"the LP has {A.shape[0]:,} rows, {A.shape[1]:,} columns and {A.nnz:,} nonzeros; HiGHS "
                         f"indexes at most {HIGHS_MAX_INDEX:,}: use a smaller model (e.g. a coarser roadmap.spacing)")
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
    return lp


def _run(h: highspy.Highs) -> None:
    if h.run() == highspy.HighsStatus.kError and h.getModelStatus() == highspy.HighsModelStatus.kNotset:
        # HiGHS's presolve sometimes fails outright on degenerate LPs (seen with highspy 1.16 on a
        # multichain dual LP whose optimum is 0: "Not Set"); the same model solves without it.
        h.setOptionValue("presolve", "off")
        h.run()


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
    lp = _highs_lp(c, A, row_lo, row_hi, col_lo, col_hi)
    n_col = lp.num_col_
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
    _run(h)
    status = h.getModelStatus()
    info = h.getInfo()
    S = highspy.HighsModelStatus
    solution = h.getSolution()
    has_x = bool(info.primal_solution_status == 2) and len(solution.col_value) == n_col
    x = np.asarray(solution.col_value, dtype=float) if has_x else None
    obj = float(info.objective_function_value) if has_x else None
    seconds = time.perf_counter() - t0
    gap = float(info.mip_gap) if is_mip else None
    bound = float(info.mip_dual_bound) if is_mip else None
    if bound is not None and not math.isfinite(bound):
        bound = -math.inf
    if status == S.kOptimal:
        rc = np.asarray(solution.col_dual, dtype=float) if not is_mip and solution.dual_valid else None
        return LPResult(SolveStatus.OPTIMAL, x, obj, seconds, gap, reduced_costs=rc, bound=bound)
    if status == S.kInfeasible:
        return LPResult(SolveStatus.INFEASIBLE, None, None, seconds)
    if status in (S.kUnbounded, S.kUnboundedOrInfeasible):
        return LPResult(SolveStatus.UNBOUNDED, None, None, seconds, message=h.modelStatusToString(status))
    if status in (S.kTimeLimit, S.kIterationLimit, S.kInterrupt, S.kSolutionLimit):
        return LPResult(SolveStatus.TIME_LIMIT, x, obj, seconds, gap, h.modelStatusToString(status), bound=bound)
    return LPResult(SolveStatus.ERROR, x, obj, seconds, gap, h.modelStatusToString(status), bound=bound)


class WarmLP:
    """One HiGHS LP kept alive across solves that differ only in column upper bounds.

    Branch-and-bound changes a few bounds per node; HiGHS's dual simplex then restarts
    from the previous optimal basis instead of from scratch (a few pivots, not thousands).

    >>> import numpy as np, scipy.sparse as sp
    >>> w = WarmLP(np.array([1.0, 2.0]), sp.csc_matrix([[1.0, 1.0]]), np.ones(1), np.ones(1),
    ...            np.zeros(2), np.full(2, INF))
    >>> w.solve().objective, w.set_upper(np.array([0.0, INF])) or w.solve().objective
    (1.0, 2.0)
    """

    def __init__(self, c: np.ndarray, A: sp.spmatrix, row_lo: np.ndarray, row_hi: np.ndarray,
                 col_lo: np.ndarray, col_hi: np.ndarray) -> None:
        self._h = new_highs()
        self._h.setOptionValue("solver", "simplex")  # basic solutions, and warm starts
        self._h.passModel(_highs_lp(c, A, row_lo, row_hi, col_lo, col_hi))
        self._lo = np.asarray(col_lo, dtype=float)
        self._hi = np.asarray(col_hi, dtype=float).copy()

    def set_upper(self, col_hi: np.ndarray) -> None:
        """Make ``col_hi`` the column upper bounds (only the changed ones reach HiGHS)."""
        diff = np.flatnonzero(col_hi != self._hi)
        if diff.size:
            self._h.changeColsBounds(int(diff.size), diff.astype(np.int32), self._lo[diff],
                                     np.asarray(col_hi[diff], dtype=float))
            self._hi = np.asarray(col_hi, dtype=float).copy()

    def solve(self, time_limit: float | None = None, cutoff: float | None = None) -> LPResult:
        """Solve from the last basis. ``cutoff``: the dual simplex may stop as soon as the
        objective is proven to reach it (status CUTOFF: the optimum is >= cutoff)."""
        t0 = time.perf_counter()
        # HiGHS's time limit counts the instance's run time over all solves: add what is spent
        limit = self._h.getRunTime() + float(time_limit) if time_limit is not None else INF
        self._h.setOptionValue("time_limit", limit)
        self._h.setOptionValue("objective_bound", float(cutoff) if cutoff is not None else INF)
        _run(self._h)
        S = highspy.HighsModelStatus
        status = self._h.getModelStatus()
        if status not in (S.kOptimal, S.kInfeasible, S.kTimeLimit, S.kIterationLimit, S.kInterrupt,
                          S.kObjectiveBound):
            # A long chain of warm starts can end in "Unknown" (seen after ~1000 nodes on a
            # degenerate average-cost LP); the same LP solved cold is fine.
            self._h.clearSolver()
            self._h.run()
            status = self._h.getModelStatus()
        seconds = time.perf_counter() - t0
        if status == S.kOptimal:
            x = np.asarray(self._h.getSolution().col_value, dtype=float)
            return LPResult(SolveStatus.OPTIMAL, x, float(self._h.getInfo().objective_function_value), seconds)
        if status == S.kInfeasible:
            return LPResult(SolveStatus.INFEASIBLE, None, None, seconds)
        if status == S.kObjectiveBound:
            return LPResult(SolveStatus.CUTOFF, None, cutoff, seconds)
        if status in (S.kTimeLimit, S.kIterationLimit, S.kInterrupt):
            return LPResult(SolveStatus.TIME_LIMIT, None, None, seconds, message=self._h.modelStatusToString(status))
        return LPResult(SolveStatus.ERROR, None, None, seconds, message=self._h.modelStatusToString(status))
