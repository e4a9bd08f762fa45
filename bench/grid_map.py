"""Random 4-connected grid floors for the preference benchmarks (bench_prefer.py --sizes).

A side x side lattice of locations ``l<row>_<col>`` 2 m apart; each lattice corridor kept with
probability 0.85 (then the start's component is kept, so the goal may move to the farthest
corner location the start reaches); random areas (public twice as likely as each other kind) and
corridor densities (clear twice as likely). The start is the corner l0_0, the goal the opposite
corner. Written in the compact layout (dump_yaml_map), as a file's map would be loaded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

SPACING = 2.0
KEEP = 0.85
PRICES = {"travel_time": {"cost": 1, "per": 1}, "collision": {"cost": 1, "per": 0.1},
          "intrusiveness": {"cost": 1, "per": 1}}


def grid_map(side: int, seed: int = 0):
    """(NavMap, start id, goal id) of a random side x side grid (module docstring)."""
    from explainable_nav.navigation.map import NavMap

    rng = np.random.default_rng(seed)
    idx = np.arange(side * side).reshape(side, side)
    a = np.r_[idx[:, :-1].ravel(), idx[:-1, :].ravel()]
    b = np.r_[idx[:, 1:].ravel(), idx[1:, :].ravel()]
    keep = rng.random(a.size) < KEEP
    a, b = a[keep], b[keep]
    n = side * side
    _, label = connected_components(coo_matrix((np.ones(a.size), (a, b)), shape=(n, n)), directed=False)
    live = label == label[0]
    order = np.flatnonzero(live)
    new = np.full(n, -1)
    new[order] = np.arange(order.size)
    ok = live[a]
    a, b = new[a[ok]], new[b[ok]]
    rows, cols = np.divmod(order, side)
    # the goal: the reachable location farthest from the start along the diagonal (the far corner if kept)
    goal = int(np.argmax(rows + cols))
    ids = [f"l{r}_{c}" for r, c in zip(rows, cols)]
    area = rng.choice([0, 0, 1, 2], size=order.size)
    dens = rng.choice([0, 0, 1, 2], size=a.size)
    nav = NavMap.from_arrays(ids, cols * SPACING, rows * SPACING, area, a, b,
                             np.full(a.size, SPACING), dens, name=f"grid{side}x{side}")
    return nav, ids[0], ids[goal]


def write_mission(folder: Path, side: int, seed: int = 0) -> Path:
    """The map (compact YAML) and a goal mission on it in ``folder``; the mission's path."""
    from explainable_nav.navigation.formats import dump_yaml_map

    nav, start, goal = grid_map(side, seed)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "map.yaml").write_text(dump_yaml_map(nav))
    mission = {"mission": "goal", "map": "map.yaml", "start": start, "goal": goal, "profile": {"prices": PRICES}}
    path = folder / "mission.yaml"
    path.write_text(yaml.safe_dump(mission, sort_keys=False))
    return path
