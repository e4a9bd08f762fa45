"""The package's shape: every module imports, the layers import no ROS, one error family.

The layering and the absence of import circles are checked statically
(test_import_contract.py); what only running the imports shows (a name a module imports that is
not there, a module-level statement that fails) is checked here in ONE fresh interpreter, which
imports the ROS-free floors first and then everything else.
"""

from __future__ import annotations

import importlib.util
import json
import pkgutil
import subprocess
import sys


import explainable_nav

MODULES = sorted(m.name for m in pkgutil.walk_packages(explainable_nav.__path__, "explainable_nav."))
HAS_RCLPY = importlib.util.find_spec("rclpy") is not None
ROS_FREE = ("explainable_nav.core", "explainable_nav.navigation", "explainable_nav.explain",
            "explainable_nav.errors", "explainable_nav.report")


def _needs_ros(name: str) -> bool:
    return name.startswith("explainable_nav.ros") or name in ("explainable_nav.cli.bringup",
                                                              "explainable_nav.cli.demo")


def test_every_module_imports_in_one_fresh_interpreter() -> None:
    free = [m for m in MODULES if m.startswith(ROS_FREE)]
    rest = [m for m in MODULES if m not in free and (HAS_RCLPY or not _needs_ros(m))]
    # the ROS-free floors first: after them, no rclpy may be loaded; then the rest
    code = ("import importlib, json, sys\n"
            "failed = {}\n"
            "def load(names):\n"
            "    for n in names:\n"
            "        try:\n"
            "            importlib.import_module(n)\n"
            "        except Exception as exc:\n"
            "            failed[n] = f'{type(exc).__name__}: {exc}'\n"
            f"load({free!r})\n"
            "ros = sorted(m for m in sys.modules if m == 'rclpy' or m.startswith('rclpy.'))\n"
            f"load({rest!r})\n"
            "print(json.dumps({'failed': failed, 'ros': ros}))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    report = json.loads(out.stdout.splitlines()[-1])
    assert report["failed"] == {}
    assert report["ros"] == [], "a ROS-free module pulled in rclpy"


def test_the_modules_list_is_the_package() -> None:
    # the walk finds the split constrained solve and the error module (a rename would drop them)
    for name in ("explainable_nav.errors", "explainable_nav.core.constrained.methods", "explainable_nav.core.constrained.milp",
                 "explainable_nav.core.constrained.penalties", "explainable_nav.core.constrained.starts",
                 "explainable_nav.core.constrained.branch_search", "explainable_nav.core.graph"):
        assert name in MODULES


def test_graph_takes_the_mdp_type_for_annotations_only() -> None:
    import explainable_nav.core.graph as graph

    assert "MDP" not in vars(graph)


def test_one_error_family_with_the_old_names_in_it() -> None:
    from explainable_nav.cli import UserError
    from explainable_nav.core.model import ModelError
    from explainable_nav.core.policy import PolicyError
    from explainable_nav.errors import ExplainableNavError, InputError, ServiceUnavailable
    from explainable_nav.navigation.map import MapError

    assert issubclass(InputError, ExplainableNavError) and issubclass(ServiceUnavailable, ExplainableNavError)
    for kind in (ModelError, MapError, UserError):
        assert issubclass(kind, InputError)
    assert issubclass(PolicyError, ExplainableNavError)
    # callers that caught ValueError before still do; "try again later" is no input error
    assert issubclass(ModelError, ValueError) and issubclass(PolicyError, ValueError)
    assert not issubclass(ServiceUnavailable, InputError)
    if HAS_RCLPY:
        from explainable_nav.ros.recording.replay import ReplayError

        assert issubclass(ReplayError, InputError)


def test_every_solver_reports_the_one_status_enum() -> None:
    import numpy as np
    import scipy.sparse as sp

    from explainable_nav.core import lp
    from explainable_nav.core.constrained.branch import OccupationLP, branch_and_bound
    from explainable_nav.core.results import SolveStatus

    A = sp.csc_matrix([[1.0, 1.0]])
    res = lp.solve(np.array([1.0, 2.0]), A, np.ones(1), np.ones(1), np.zeros(2), np.full(2, lp.INF))
    assert res.status is SolveStatus.OPTIMAL
    res = lp.solve(np.array([1.0, 2.0]), A, np.full(1, 3.0), np.full(1, 3.0), np.zeros(2), np.ones(2))
    assert res.status is SolveStatus.INFEASIBLE
    occ = OccupationLP(np.array([1.0, 3.0]), A, np.ones(1), np.ones(1), np.zeros(2), np.full(2, lp.INF),
                       np.zeros(2, int))
    found = branch_and_bound(occ, lambda z: [(1.0, 0)] if z[0] > 0.5 else [])
    assert found.status is SolveStatus.OPTIMAL and found.best == 0
    assert f"{SolveStatus.NODE_LIMIT}" == "node_limit"  # the value in messages, on every Python


def test_explain_says_no_navigation_word_of_its_own() -> None:
    # the navigation's number formats, vocabulary and picture words are its data
    # (navigation/wording.py, navigation/pictures.py); explain/ keeps only what any domain uses
    import ast
    from pathlib import Path

    words = ("travel", "collision", "intrusiv", "obstacle", "speed", "location", "navigation")
    found = []
    for path in sorted((Path(explainable_nav.__file__).parent / "explain").glob("*.py")):
        tree = ast.parse(path.read_text())
        docs = {id(node.body[0].value) for node in ast.walk(tree)
                if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef)) and ast.get_docstring(node)}
        found += [(path.name, node.lineno, node.value) for node in ast.walk(tree)
                  if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs
                  and any(w in node.value.lower() for w in words)]
    assert found == []
