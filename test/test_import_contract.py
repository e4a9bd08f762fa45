"""The package's import contract, checked statically on the source (no interpreter per module).

- Eight floors, nothing imports upward: errors < core < explain < navigation < report < ros < cli
  < testing (a lazy import inside a function counts too: it is the same dependency, paid later).
  report/ is the run report (its data, maps and page), read from recordings by ros/; testing/ is
  the tests' and benchmarks' helpers: nothing of the package may lean on it.
- The ROS-free floors (errors, core, explain, navigation, report) import no ROS at all: neither rclpy nor
  a message package nor anything of ros/.
- No import circle among the imports a module runs when it is imported (``if TYPE_CHECKING:``
  blocks and function bodies excepted): a circle is what made a module import only after another
  one had been imported first (core/graph.py and core/model.py had one).
- No private name (``_x``) of another module of the package, neither imported (``from m import
  _x``) nor reached through the module (``m._x``): a name used across modules is public and says so.
- bench/ imports no test code: what both need is in explainable_nav/testing/, not reached by
  putting test/ on ``sys.path``.
- No two modules of one name in different folders unless they are one concept at two levels, and
  one of them says so in its docstring ("Named like cli/solve.py: ...").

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
BENCH = PACKAGE.parent / "bench"
TEST_LOCAL = {p.stem for p in Path(__file__).resolve().parent.glob("*.py")}  # modules beside the tests
FLOORS = ("errors", "core", "explain", "navigation", "report", "ros", "cli", "testing")
ROS_FREE = ("errors", "core", "explain", "navigation", "report")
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


def _module_aliases(path: Path) -> dict[str, str]:
    """Local name -> package module: ``import explainable_nav.m as x``, ``from explainable_nav.p import m``
    and ``import explainable_nav.m`` (then reached as ``explainable_nav.m``)."""
    out: dict[str, str] = {}
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.asname and a.name in MODULES:
                    out[a.asname] = a.name
                elif not a.asname and a.name.split(".")[0] == "explainable_nav":
                    out["explainable_nav"] = "explainable_nav"
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            out.update({a.asname or a.name: f"{node.module}.{a.name}" for a in node.names
                        if f"{node.module}.{a.name}" in MODULES})
    return out


def _private_attributes(module: str, path: Path) -> list[str]:
    """``m._x`` where ``m`` is another module of the package (``import explainable_nav.a.b`` reached
    as ``explainable_nav.a.b._x`` too)."""
    aliases = _module_aliases(path)
    bad = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if not (isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")):
            continue
        parts, value = [], node.value
        while isinstance(value, ast.Attribute):
            parts.append(value.attr)
            value = value.value
        if isinstance(value, ast.Name) and value.id in aliases:
            target = ".".join([aliases[value.id], *reversed(parts)])
            if target in MODULES and target != module:
                bad.append(f"{module}:{node.lineno} uses {target}.{node.attr}")
    return bad


def test_no_private_name_of_another_module_is_used_through_it() -> None:
    assert [b for m, p in MODULES.items() for b in _private_attributes(m, p)] == []


def _test_code_imports(path: Path) -> list[str]:
    """Imports of a module beside the tests, and test/ put on ``sys.path``, in one bench file."""
    bad = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
            [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else []
        bad += [f"{path.name}:{node.lineno} imports {n}" for n in names
                if n.split(".")[0] in TEST_LOCAL or n.split(".")[0] == "test"]
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
                ast.unparse(node.func.value) == "sys.path" and \
                any(isinstance(c, ast.Constant) and c.value == "test" for c in ast.walk(node)):
            bad.append(f"{path.name}:{node.lineno} puts test/ on sys.path")
    return bad


def test_bench_imports_no_test_code() -> None:
    scripts = sorted(BENCH.glob("*.py"))
    assert len(scripts) > 10  # a move of bench/ must not silently empty the check
    assert [b for p in scripts for b in _test_code_imports(p)] == []


def _unexplained_namesakes(paths: list[Path], root: Path = PACKAGE) -> list[str]:
    """Modules of one name in different folders where neither docstring says why ("Named like
    <the other's path>": the same concept at two levels, e.g. a command and the node it runs)."""
    by_name: dict[str, list[Path]] = {}
    for p in paths:
        if p.name != "__init__.py":
            by_name.setdefault(p.name, []).append(p)
    bad = []
    for name, found in sorted(by_name.items()):
        for a, b in ((a, b) for i, a in enumerate(found) for b in found[i + 1:]):
            docs = [ast.get_docstring(ast.parse(x.read_text())) or "" for x in (a, b)]
            says = [f"Named like {y.relative_to(root).as_posix()}" in d for d, y in zip(docs, (b, a))]
            if not any(says):
                bad.append(f"{a.relative_to(root).as_posix()} and {b.relative_to(root).as_posix()}")
    return bad


def test_modules_of_one_name_say_why() -> None:
    assert _unexplained_namesakes(list(MODULES.values())) == []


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
    # a private name reached through a module, and test code imported by a benchmark
    (tmp_path / "reach.py").write_text("from explainable_nav.core import policy\nimport explainable_nav.core.model as m\n"
                                       "policy._stationary(1)\nm._check_structure\npolicy.stationary\n")
    found = _private_attributes("explainable_nav.core.probe", tmp_path / "reach.py")
    assert sorted(f.split(" uses ")[1] for f in found) == ["explainable_nav.core.model._check_structure",
                                                           "explainable_nav.core.policy._stationary"]
    (tmp_path / "bench.py").write_text('import sys\nsys.path.insert(0, str(ROOT / "test"))\nfrom nav_helpers import x\n'
                                       "from explainable_nav.testing.grid_path import shortest_length\n")
    assert sorted(f.split(":")[1] for f in _test_code_imports(tmp_path / "bench.py")) == ["2 puts test/ on sys.path",
                                                                                   "3 imports nav_helpers"]
    # two modules of one name: unexplained, then explained by one of them
    for d in ("a", "b"):
        (tmp_path / "pkg" / d).mkdir(parents=True)
    (tmp_path / "pkg" / "a" / "solve.py").write_text('"""The engine."""\n')
    (tmp_path / "pkg" / "b" / "solve.py").write_text('"""The command."""\n')
    paths = sorted((tmp_path / "pkg").rglob("*.py"))
    assert _unexplained_namesakes(paths, tmp_path / "pkg") == ["a/solve.py and b/solve.py"]
    (tmp_path / "pkg" / "b" / "solve.py").write_text('"""The command.\n\nNamed like a/solve.py: why."""\n')
    assert _unexplained_namesakes(paths, tmp_path / "pkg") == []
