"""The array-built goal MDP equals the one build_mdp makes from the transition list (the builder
before issue 9): same states in the same order, rows, probabilities, QA values, events, offsets."""

from __future__ import annotations

import numpy as np
import pytest

import reference_builder
from explainable_nav.navigation.builder import build, resolve_profile
from explainable_nav.navigation.domain import Bump, DomainConstants
from explainable_nav.navigation.mission import Mission
from explainable_nav.navigation.map import Area, Corridor, Density, Location, NavMap
from explainable_nav.navigation.profiles import Price, PriceProfile

PROFILE = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(11)})


def random_map(n: int, seed: int) -> NavMap:
    rng = np.random.default_rng(seed)
    locs = [Location(f"L{i}", float(rng.uniform(0, 50)), float(rng.uniform(0, 50)),
                     list(Area)[int(rng.integers(3))]) for i in range(n)]
    pairs = {(i, i + 1) for i in range(n - 1)} | {tuple(sorted(rng.choice(n, 2, replace=False))) for _ in range(2 * n)}
    cors = [Corridor(f"L{a}", f"L{b}", float(rng.uniform(1, 10)), list(Density)[int(rng.integers(3))])
            for a, b in sorted(pairs)]
    return NavMap.build(locs, cors)


def same(a, b) -> None:
    assert [s.name for s in a.states] == [s.name for s in b.states]
    assert [dict(s.attrs) for s in a.states] == [dict(s.attrs) for s in b.states]
    assert [(x.name, dict(x.attrs)) for x in a.actions] == [(x.name, dict(x.attrs)) for x in b.actions]
    np.testing.assert_array_equal(a.sa_state, b.sa_state)
    np.testing.assert_array_equal(a.sa_start, b.sa_start)
    np.testing.assert_array_equal(a.initial, b.initial)
    np.testing.assert_array_equal(a.goal, b.goal)
    assert (a.P != b.P).nnz == 0 and a.P.shape == b.P.shape
    np.testing.assert_allclose(a.qa_values, b.qa_values, rtol=1e-15, atol=0)
    assert set(a.events) == set(b.events)
    for k in a.events:
        np.testing.assert_array_equal(a.events[k], b.events[k])
    np.testing.assert_allclose(a.offset, b.offset, rtol=1e-15, atol=0)
    assert a.qas == b.qas


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("domain", [DomainConstants(), DomainConstants(bump=Bump(0.3, 4.0, Density.DENSE)),
                                    DomainConstants(speeds=(0.35, 0.7, 1.0), start_speed=0.7,
                                                    bump=Bump(0.2, 2.0, Density.SPARSE))],
                         ids=["plain", "bump", "three-speeds"])
def test_array_builder_equals_transition_list(seed, domain):
    nav = random_map(12 + 3 * seed, seed)
    mission = Mission("goal", PROFILE, "L0", f"L{5 + seed}")
    got = build(nav, mission, domain).mdp
    want = reference_builder.goal_mdp(nav, mission, resolve_profile(PROFILE, nav, domain), domain)
    same(got, want)
