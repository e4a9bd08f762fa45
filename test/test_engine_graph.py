"""core/graph's reachability against the definitions, on random MDPs and on a long chain.

The reference implementations below are the fixpoints written the obvious way (one layer per
iteration); the module answers the same with one breadth-first search per outer iteration.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings

from explainable_nav.core.graph import almost_sure_states, proper_rows, reachable_states
from explainable_nav.core.model import MDP, QA, build_mdp
from test_engine_properties import mdps


def successors(m: MDP, r: int) -> set[int]:
    P = m.P.tocsr()
    return set(P.indices[P.indptr[r]:P.indptr[r + 1]].tolist())


def prob1e_reference(m: MDP) -> np.ndarray:
    """Prob1E by its definition: the greatest U such that U = states that reach a goal with rows staying in U."""
    U = set(range(m.n_states))
    while True:
        R = set(np.flatnonzero(m.goal).tolist())
        grown = True
        while grown:
            grown = False
            for r in range(m.n_rows):
                s, nxt = int(m.sa_state[r]), successors(m, r)
                if s not in R and nxt and nxt <= U and nxt & R:
                    R.add(s)
                    grown = True
        if R == U:
            return np.array([s in U for s in range(m.n_states)])
        U = R


def reachable_reference(m: MDP) -> np.ndarray:
    seen = set(np.flatnonzero(m.initial > 0).tolist())
    todo = list(seen)
    while todo:
        s = todo.pop()
        for r in m.rows(s):
            for t in successors(m, r) - seen:
                seen.add(t)
                todo.append(t)
    return np.array([s in seen for s in range(m.n_states)])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(m=mdps())
def test_reachability_matches_the_definitions(m):
    assert np.array_equal(reachable_states(m), reachable_reference(m))
    if m.criterion.value == "total":
        U = prob1e_reference(m)
        assert np.array_equal(almost_sure_states(m), U)
        rows = [r for r in range(m.n_rows) if U[m.sa_state[r]] and all(U[t] for t in successors(m, r))]
        assert proper_rows(m).tolist() == rows


def test_a_long_chain_with_a_trap():
    n = 5000
    tr = [(f"s{i}", "go", {f"s{i + 1}" if i + 1 < n else "g": 0.9, f"s{i}": 0.1}, {"t": 1}) for i in range(n)]
    tr += [("s0", "risk", {"trap": 0.5, "g": 0.5}, {"t": 1}), ("trap", "stay", {"trap": 1.0}, {"t": 1})]
    m = build_mdp("total", {"s0": 1.0}, [QA("t", "count")], tr, goals=["g"])
    U = almost_sure_states(m)
    assert U.sum() == n + 1 and not U[m.state_index("trap")]
    assert reachable_states(m).all()
    assert len(proper_rows(m)) == n


def test_hop_distances_equal_unweighted_dijkstra():
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra

    from explainable_nav.core.graph import hop_distances

    rng = np.random.default_rng(0)
    for n, m in [(1, 0), (5, 3), (60, 90), (400, 900), (400, 300)]:  # sparse ones leave nodes unreached
        G = sp.csr_matrix((np.ones(m), (rng.integers(0, n, m), rng.integers(0, n, m))), shape=(n, n))
        for source in {0, n - 1}:
            want = dijkstra(G, directed=True, indices=source, unweighted=True)
            assert np.array_equal(hop_distances(G, source), want)
