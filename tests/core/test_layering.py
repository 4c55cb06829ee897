"""The import layering of the package: the control layer ends at the loop, the executors and the resolvers; the
tasks do not know the resolvers. Every import statement counts, the ones inside functions too."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "wbqp"

#: (layer: a folder or a module of wbqp, the packages none of its modules may import); issues 13, 23 and 24 (the
#: base laser's data in scan/ and world/, the damper law in tasks/: none of them imports the simulator, the control
#: layer or the experiments)
RULES = [("control", ("wbqp.experiment", "wbqp.record", "wbqp.viz", "wbqp.ros", "wbqp.bench")),
         ("tasks", ("wbqp.control", "wbqp.sim", "wbqp.experiment")),
         ("scan", ("wbqp.sim", "wbqp.control", "wbqp.experiment")),
         ("world", ("wbqp.sim", "wbqp.control", "wbqp.experiment")),
         ("viz", ("wbqp.experiment",)),
         # the ROS core reads the scanner's pose from the robot model (wbqp.robots.scanner): no simulator object
         ("ros/core.py", ("wbqp.experiment", "wbqp.sim.scanner", "wbqp.sim.simulator", "wbqp.sim.physics")),
         ("experiment/analysis", ("wbqp.experiment.batch",))]


def imported_modules(path: Path, runtime: bool = False) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``path`` (relative imports resolved); ``runtime``: not those
    under ``if TYPE_CHECKING:`` (they are never executed, so they make no import cycle)."""
    package = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts[:-1])
    out = []
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    skip = set()
    if runtime:
        for node in ast.walk(tree):
            if isinstance(node, ast.If) and ast.unparse(node.test) in ("TYPE_CHECKING", "typing.TYPE_CHECKING"):
                skip |= {id(n) for stmt in node.body for n in ast.walk(stmt)}
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package.rsplit(".", node.level - 1)[0] if node.level else ""
            module = ".".join(p for p in (base, node.module or "") if p)
            out += [(node.lineno, module)] + [(node.lineno, f"{module}.{a.name}") for a in node.names]
    return out


def violations(layer: str, forbidden: tuple[str, ...]) -> list[str]:
    found = []
    where = PACKAGE / layer
    for path in sorted(where.rglob("*.py")) if where.is_dir() else [where]:
        for line, module in imported_modules(path):
            if any(module == f or module.startswith(f + ".") for f in forbidden):
                found.append(f"{path.relative_to(PACKAGE.parent)}:{line} imports {module}")
    return sorted(set(found))


#: the packages from the bottom up (the README's layout): none imports a package after it. scan/ sits below tasks/
#: (issue 23): the base dampers keep their obstacle memory in scan's ObstacleGrid, and scan needs only robots/
#: (the scanner's mount, wrap_angle) and world/ (the footprint geometry, the map)
LAYERS = ("robots", "world", "scan", "tasks", "dmp", "record", "control", "sim", "viz", "experiment", "bench", "ros")


def test_packages_import_only_the_ones_below():
    assert sorted(p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()) == sorted(LAYERS)
    found = []
    for i, layer in enumerate(LAYERS):
        found += violations(layer, tuple(f"wbqp.{higher}" for higher in LAYERS[i + 1:]))
    assert found == []


@pytest.mark.parametrize(("layer", "forbidden"), RULES, ids=[r[0] for r in RULES])
def test_layer_does_not_import_upwards(layer, forbidden):
    assert violations(layer, forbidden) == []


def test_the_checker_sees_lazy_and_relative_imports(tmp_path, monkeypatch):
    pkg = tmp_path / "wbqp" / "control"
    pkg.mkdir(parents=True)
    (pkg / "m.py").write_text("def f():\n    from ..experiment import spec\n    import wbqp.viz.html\n")
    monkeypatch.setattr(sys.modules[__name__], "PACKAGE", tmp_path / "wbqp")
    assert violations("control", ("wbqp.experiment", "wbqp.viz")) == [
        "wbqp/control/m.py:2 imports wbqp.experiment", "wbqp/control/m.py:2 imports wbqp.experiment.spec",
        "wbqp/control/m.py:3 imports wbqp.viz.html"]


def package_cycles() -> list[list[str]]:
    """Import cycles among the modules of one package (a folder's own .py files and its subpackages, lazy imports
    counted): each cycle as its modules, e.g. ``["wbqp.experiment.runner", "wbqp.experiment.ray_engine"]``."""
    cycles = []
    for init in sorted(PACKAGE.rglob("__init__.py")):
        folder = init.parent
        package = ".".join(folder.relative_to(PACKAGE.parent).parts)
        members = {f"{package}.{p.stem}": p for p in folder.glob("*.py") if p.stem != "__init__"}
        members.update({f"{package}.{d.name}": d / "__init__.py" for d in folder.iterdir()
                        if (d / "__init__.py").is_file()})
        edges = {}
        for name, path in members.items():
            files = sorted(path.parent.rglob("*.py")) if path.name == "__init__.py" else [path]
            targets = set()
            for f in files:
                for _, module in imported_modules(f, runtime=True):
                    for other in members:
                        if other != name and (module == other or module.startswith(other + ".")):
                            targets.add(other)
            edges[name] = targets
        reach = {v: set(edges[v]) for v in edges}  # transitive closure (a package holds a few dozen modules)
        changed = True
        while changed:
            changed = False
            for seen in reach.values():
                new = set().union(*(reach[w] for w in seen)) - seen
                if new:
                    seen |= new
                    changed = True
        out = sorted({tuple(sorted({v} | {w for w in reach[v] if v in reach[w]})) for v in reach if v in reach[v]})
        cycles += [list(c) for c in out]
    return cycles


def test_no_import_cycle_inside_a_package():
    assert package_cycles() == []


def test_the_cycle_finder_sees_a_cycle(tmp_path, monkeypatch):
    pkg = tmp_path / "wbqp" / "experiment"
    pkg.mkdir(parents=True)
    (tmp_path / "wbqp" / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "runner.py").write_text("def f():\n    from wbqp.experiment import ray_engine\n")
    (pkg / "ray_engine.py").write_text("from .runner import f\n")
    (pkg / "spec.py").write_text("import wbqp.experiment.runner\n")
    # plan <-> study only through a TYPE_CHECKING import: never executed, no cycle
    (pkg / "plan.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from . import study\n")
    (pkg / "study.py").write_text("from . import plan\n")
    monkeypatch.setattr(sys.modules[__name__], "PACKAGE", tmp_path / "wbqp")
    assert package_cycles() == [["wbqp.experiment.ray_engine", "wbqp.experiment.runner"]]
