"""Exact solves of a transient chain's linear systems by its strongly connected components.

A fixed policy's values and expected visits under the total criterion solve ``(I - Q) x = b``
and ``(I - Q^T) x = b`` with ``Q`` the policy's (substochastic, transient) matrix on the
non-goal states. A general sparse LU orders the columns for fill (COLAMD) and pays for it on
every call, although most planning chains are acyclic or nearly so: ordered by their strongly
connected components, sinks first, ``I - Q`` is block lower triangular.

- every component a single state (an acyclic chain, self-loops allowed): the system is
  triangular and one sparse back substitution solves it (``spsolve_triangular``);
- components of at most :data:`BLOCK_LIMIT` states: an LU in that order without pivoting has
  its fill inside the diagonal blocks (the entries right of the diagonal all lie in them), and
  ``I - Q`` is a nonsingular M-matrix, for which elimination without pivoting is stable
  (Funderlic & Plemmons 1981; Berman & Plemmons, *Nonnegative Matrices*, ch. 6);
- a larger component: the general LU, which orders for fill itself.

Every branch is a direct solve; none iterates to a tolerance.

>>> import scipy.sparse as sp
>>> Q = sp.csr_matrix([[0.0, 0.5], [0.0, 0.0]])  # state 0 moves to 1 half the time
>>> solve_transient(Q, np.array([1.0, 2.0])).tolist()
[2.0, 2.0]
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

#: The largest strongly connected component solved by LU in topological order (its fill is at
#: most the block's square); a chain with a larger one goes to the fill-reducing general LU.
BLOCK_LIMIT = 64


def topological_order(Q: sp.csr_matrix) -> tuple[np.ndarray, np.ndarray] | None:
    """(states sorted so that every transition leads to an earlier or the same component, the
    component sizes), or None when the components are not numbered that way.

    csgraph numbers the components of its strong-connection search sinks first (Pearce's
    algorithm finds a component after all it leads to); that numbering is not documented, so
    it is checked on every transition, and None sends the caller to the general solve.
    """
    k = Q.shape[0]
    _, lab = connected_components(Q, directed=True, connection="strong")
    row = np.repeat(lab, np.diff(Q.indptr))
    if np.any(row < lab[Q.indices]):
        return None
    sizes = np.bincount(lab, minlength=1 if k else 0)
    if sizes.size == k:  # every component one state: the labels are a permutation
        order = np.empty(k, dtype=np.int64)
        order[lab] = np.arange(k)
        return order, sizes
    return np.argsort(lab, kind="stable"), sizes


def solve_transient(Q: sp.spmatrix, b: np.ndarray, transpose: bool = False) -> np.ndarray:
    """``x`` with ``(I - Q) x = b`` (``transpose``: ``(I - Q^T) x = b``), ``Q`` square,
    nonnegative and transient (``I - Q`` nonsingular)."""
    Q = sp.csr_matrix(Q)
    b = np.asarray(b, dtype=float)
    k = Q.shape[0]
    if k == 0:
        return np.zeros(0)
    found = topological_order(Q)
    if found is None or found[1].max() > BLOCK_LIMIT:
        return solve_transient_lu(Q, b, transpose)
    order, sizes = found
    inv = np.empty(k, dtype=np.int64)
    inv[order] = np.arange(k)
    Qp = Q[order]
    Qp = sp.csr_matrix((Qp.data, inv[Qp.indices], Qp.indptr), shape=(k, k))
    A = (sp.identity(k, format="csr") - Qp).tocsr()  # block lower triangular
    rhs = b[order]
    if sizes.max() == 1:
        # unit_diagonal skips a rescaling product; a self-loop makes the diagonal 1 - q instead
        unit = not np.any(Qp.diagonal())
        x = spla.spsolve_triangular(A.T if transpose else A, rhs, lower=not transpose, unit_diagonal=unit,
                                    overwrite_A=True, overwrite_b=True)  # both are this call's copies
    else:
        # natural order, no pivoting (see the module docstring); supernodes of one column: the
        # blocks are small, and SuperLU's default panels cost several times the elimination here
        lu = spla.splu((A.T if transpose else A).tocsc(), permc_spec="NATURAL", diag_pivot_thresh=0.0,
                       relax=1, panel_size=1, options={"Equil": False})
        x = lu.solve(rhs)
    out = np.empty(k)
    out[order] = x
    return out


def solve_transient_lu(Q: sp.spmatrix, b: np.ndarray, transpose: bool = False) -> np.ndarray:
    """The same system by SuperLU with its fill-reducing column order (COLAMD), whatever the
    chain's shape: the fallback for large cycles, and the reference the tests compare with."""
    Q = sp.csr_matrix(Q)
    k = Q.shape[0]
    if k == 0:
        return np.zeros(0)
    A = sp.identity(k, format="csc") - (Q.T if transpose else Q).tocsc()
    return np.atleast_1d(spla.spsolve(A.tocsc(), np.asarray(b, dtype=float)))
