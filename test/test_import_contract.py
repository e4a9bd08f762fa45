"""The package's import contract, checked statically on the source (no interpreter per module).

- Six floors, nothing imports upward: errors < core < explain < navigation < ros < cli (a lazy
  import inside a function counts too: it is the same dependency, paid later).
- The ROS-free floors (errors, core, explain, navigation) import no ROS at all: neither rclpy nor
  a message package nor anything of ros/.
- No import circle among the imports a module runs when it is imported (``if TYPE_CHECKING:``
  blocks and function bodies excepted): a circle is what made a module import only after another
  one had been imported first (core/graph.py and core/model.py had one).
- No private name (``_x``) imported from another module of the package: a name used across
  modules is public and says so.

test_package_structure.py imports every module once, in one interpreter, for what only running
the imports shows (a name that is not there).
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import networkx as nx
import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "explainable_nav"
FLOORS = ("errors", "core", "explain", "navigation", "ros", "cli")
ROS_FREE = ("errors", "core", "explain", "navigation")
# Top-level packages that are ROS: rclpy and the interfaces (ours and the standard ones).
ROS_ROOTS = ("rclpy", "rosidl", "rcl_interfaces", "builtin_interfaces", "std_msgs", "geometry_msgs", "nav_msgs",
             "visualization_msgs", "lifecycle_msgs", "action_msgs", "explainable_nav_msgs", "mcap_ros2")


@dataclass(frozen=True)
class Import:
    module: str  # the importing module
    target: str  # the imported module (for ``from m import n``: m, or m.n when that is a module)
    names: tuple[str, ...]  # ``from m import names``; () for ``import m``
    at_import: bool  # runs when the module is imported (not in a function, not TYPE_CHECKING)
    line: int


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or \
        (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(module: str, path: Path) -> list[Import]:
    out: list[Import] = []
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]

    def visit(node: ast.AST, at_import: bool) -> None:
        if isinstance(node, ast.Import):
            out.extend(Import(module, a.name, (), at_import, node.lineno) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: resolve against the package
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            names = tuple(a.name for a in node.names)
            out.append(Import(module, base, names, at_import, node.lineno))
            out.extend(Import(module, f"{base}.{n}", (), at_import, node.lineno) for n in names
                       if f"{base}.{n}" in MODULES)
        for child in ast.iter_child_nodes(node):
            if isinstance(node, ast.If) and _is_type_checking(node.test) and child in node.body:
                visit(child, False)
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                visit(child, False)
            else:
                visit(child, at_import and not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)))

    visit(ast.parse(path.read_text(), str(path)), True)
    return out


IMPORTS = [i for m, p in MODULES.items() for i in _imports(m, p)]


def _floor(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "explainable_nav" or len(parts) < 2:
        return None
    return parts[1]


def test_the_contract_sees_the_package() -> None:
    # a rename or a move must not silently empty the checks
    assert {_floor(m) for m in MODULES} >= set(FLOORS)
    assert len(MODULES) > 60 and len(IMPORTS) > 300
    assert any(i.target == "rclpy.node" for i in IMPORTS)


@pytest.mark.parametrize("floor", FLOORS)
def test_no_floor_imports_upward(floor: str) -> None:
    above = set(FLOORS[FLOORS.index(floor) + 1:])
    bad = [f"{i.module}:{i.line} imports {i.target}" for i in IMPORTS
           if _floor(i.module) == floor and _floor(i.target) in above]
    assert bad == []


@pytest.mark.parametrize("floor", ROS_FREE)
def test_the_ros_free_floors_import_no_ros(floor: str) -> None:
    bad = [f"{i.module}:{i.line} imports {i.target}" for i in IMPORTS
           if _floor(i.module) == floor and i.target.split(".")[0] in ROS_ROOTS]
    assert bad == []


def test_no_import_circle_at_import_time() -> None:
    g = nx.DiGraph()
    g.add_nodes_from(MODULES)
    g.add_edges_from((i.module, i.target) for i in IMPORTS
                     if i.at_import and i.target in MODULES and i.target != i.module
                     and not i.module.startswith(i.target + "."))  # a package's own __init__ runs first anyway
    circles = [sorted(c) for c in nx.strongly_connected_components(g) if len(c) > 1]
    assert circles == []


def test_no_private_name_is_imported_across_modules() -> None:
    bad = [f"{i.module}:{i.line} imports {n} from {i.target}" for i in IMPORTS
           if _floor(i.module) and _floor(i.target) and i.target != i.module
           for n in i.names if n.startswith("_") and not n.startswith("__")]
    assert bad == []


def test_the_checks_can_fail(tmp_path: Path) -> None:
    # the walker on a made-up module: an upward, a ROS, a private and a lazy import are all seen
    src = ("import rclpy\nfrom explainable_nav.ros import convert\nfrom explainable_nav.core.policy import _x\n"
           "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from explainable_nav.cli import main\n"
           "def f():\n    from explainable_nav.cli import solve\n")
    path = tmp_path / "probe.py"
    path.write_text(src)
    found = _imports("explainable_nav.core.probe", path)
    seen = {(i.target, i.at_import) for i in found}
    assert ("rclpy", True) in seen and ("explainable_nav.ros", True) in seen
    assert ("explainable_nav.cli", False) in seen and ("explainable_nav.cli", True) not in seen
    assert any("_x" in i.names for i in found)
