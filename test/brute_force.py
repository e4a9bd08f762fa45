"""Brute force over every deterministic stationary policy of a small MDP (test oracle).

Each policy is evaluated with :func:`~explainable_nav.core.policy.evaluate`; under the
``total`` criterion improper policies (evaluate refuses them) are left out.
"""

from __future__ import annotations

import itertools
from typing import Callable, Iterator

import numpy as np

from explainable_nav.core.model import MDP
from explainable_nav.core.policy import Evaluation, Policy, PolicyError, evaluate
from explainable_nav.core.results import Plan


# A candidate is a core Plan: a deterministic policy with its exact evaluation.
Candidate = Plan


def policies(mdp: MDP) -> Iterator[Candidate]:
    """Every deterministic policy that can be evaluated (proper ones for ``total``)."""
    states = [s for s in range(mdp.n_states) if len(mdp.rows(s))]
    for choice in itertools.product(*(mdp.rows(s) for s in states)):
        rows = np.full(mdp.n_states, -1, dtype=np.int64)
        rows[states] = choice
        pol = Policy(rows)
        try:
            ev = evaluate(mdp, pol)
        except PolicyError:
            continue
        yield Candidate(pol, ev)


def weighted_cost(mdp: MDP, ev: Evaluation, weights) -> float:
    """Scalarised cost of an evaluation under other weights (offsets included)."""
    offset = ev.cost - mdp.cost_of(ev.qa)
    return mdp.cost_of(ev.qa, offset, weights)


def best(cands: list[Candidate], key: Callable[[Candidate], float],
         feasible: Callable[[Candidate], bool] = lambda c: True) -> float | None:
    """The minimum of ``key`` over feasible candidates, or None if none is feasible."""
    vals = [key(c) for c in cands if feasible(c)]
    return min(vals) if vals else None
