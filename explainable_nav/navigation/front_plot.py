"""The picture of "what are my options?": the Pareto front of routes on two QAs.

Each route of the front is a point (its values of the two QAs named); the routes that are also
non-dominated on those two alone are joined by a step line (the trade-off between them); the
robot's plan is a star, each paper alternative a diamond; every point is labelled by how its
route differs from the plan ("via h3, h4").
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from explainable_nav.navigation.builder import NavProblem
from explainable_nav.navigation.questions import Option

MAX_LABEL_NAMES = 3


def _label(o: Option) -> str:
    if o.is_plan:
        return "my plan"
    names = list(o.adds[:MAX_LABEL_NAMES]) + (["..."] if len(o.adds) > MAX_LABEL_NAMES else [])
    return ("via " + ", ".join(names)) if names else "same places, other speeds"


def _two_d_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats on both values, by the first value."""
    order = sorted(range(len(points)), key=lambda i: points[i])
    keep: list[int] = []
    for i in order:
        best = points[keep[-1]][1] if keep else float("inf")
        if not keep or points[i][1] < best - 1e-9 * (1.0 + abs(best)):
            keep.append(i)
    return keep


def plot_front(problem: NavProblem, opts: Sequence[Option], axes: tuple[str, str], out: str | Path,
               alternatives: Sequence[Option] = ()) -> None:
    """Write the front of ``opts`` on ``axes`` to ``out`` (.svg or .png)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from explainable_nav.explain.words import Words
    from explainable_nav.navigation.wording import NAV_WORDING

    qx, qy = (problem.mdp.qa(a) for a in axes)
    pts = [(o.values[qx.name], o.values[qy.name]) for o in opts]
    fig, ax = plt.subplots(figsize=(7.0, 5.6), dpi=100)
    ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=28, color="#4c72b0", zorder=3, label="a route of the front")
    line = _two_d_front(pts)
    if len(line) > 1:
        xs, ys = [pts[line[0]][0]], [pts[line[0]][1]]
        for i in line[1:]:
            xs += [pts[i][0], pts[i][0]]
            ys += [ys[-1], pts[i][1]]
        ax.plot(xs, ys, color="#4c72b0", alpha=0.5, zorder=2, label=f"best {qy.label} for each {qx.label}")
    alt_ids = {id(a) for a in alternatives}
    labels: dict[tuple[float, float], list[str]] = {}  # routes at one spot of the plot share a label
    for o, (x, y) in zip(opts, pts):
        if o.is_plan:
            ax.scatter([x], [y], marker="*", s=260, color="#dd8452", edgecolor="black", zorder=4, label="my plan")
        elif id(o) in alt_ids:
            ax.scatter([x], [y], marker="D", s=70, color="#55a868", edgecolor="black", zorder=4,
                       label="an alternative I explain" if not any(
                           h.get_label() == "an alternative I explain" for h in ax.collections) else None)
        spot = labels.setdefault((round(x, 6), round(y, 6)), [])
        if _label(o) not in spot:
            spot.append(_label(o))
    for (x, y), texts in labels.items():
        ax.annotate(" / ".join(texts), (x, y), textcoords="offset points", xytext=(6, 4), fontsize=7)

    def axis_label(q) -> str:
        unit = Words.of(q, NAV_WORDING).unit_for(False).strip()
        per = f" per {problem.per}" if problem.per else ""
        return f"{q.label}{' (' + unit + ')' if unit else ''}{per}"

    ax.set_xlabel(axis_label(qx))
    ax.set_ylabel(axis_label(qy))
    ax.set_title(f"My options: {len(opts)} routes that no other route beats on every count")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(str(out))
    plt.close(fig)
