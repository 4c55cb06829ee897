"""The import layering of the package: the control layer ends at the loop, the executors and the resolvers; the
tasks do not know the resolvers. Every import statement counts, the ones inside functions too."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "wbqp"

#: (layer, the packages none of its modules may import)
RULES = [("control", ("wbqp.experiment", "wbqp.record", "wbqp.viz")),
         ("tasks", ("wbqp.control",))]


def imported_modules(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``path`` (relative imports resolved)."""
    package = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts[:-1])
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package.rsplit(".", node.level - 1)[0] if node.level else ""
            module = ".".join(p for p in (base, node.module or "") if p)
            out += [(node.lineno, module)] + [(node.lineno, f"{module}.{a.name}") for a in node.names]
    return out


def violations(layer: str, forbidden: tuple[str, ...]) -> list[str]:
    found = []
    for path in sorted((PACKAGE / layer).rglob("*.py")):
        for line, module in imported_modules(path):
            if any(module == f or module.startswith(f + ".") for f in forbidden):
                found.append(f"{path.relative_to(PACKAGE.parent)}:{line} imports {module}")
    return sorted(set(found))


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
