"""The direction of the imports between the packages, read from the source files with ``ast``.

Equation numbers refer to the paper cited in README.md (none are used here). The layout is drawn in
``docs/architecture.md``: the design core (the top level of ``lmifb``) imports none of the subpackages
``lmifb.simulation``, ``lmifb.cli``, ``lmifb.reproduce``; ``proofs_check`` imports neither ``lmifb`` nor
``reports``; ``reports`` imports neither ``lmifb`` nor ``proofs_check``; no module imports a private
(``_``) module of another package; the modules of ``lmifb`` import each other without a cycle. Every
import counts, also one inside a function (a lazy import is still an arrow).
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("lmifb", "proofs_check", "reports")
SUBPACKAGES = ("lmifb.simulation", "lmifb.cli", "lmifb.reproduce")
# Front ends beside the CLI, outside the design core: they may use lmifb.cli (public names only).
FRONT_ENDS = ("lmifb.pytest_plugin",)


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            if "__pycache__" not in path.parts:
                found[_module_name(path)] = path
    return found


MODULES = _modules()


def _package_of(module: str) -> str:
    """The package a module belongs to: itself for a package's ``__init__``, else its parent."""
    return module if MODULES.get(module, Path()).name == "__init__.py" else module.rpartition(".")[0]


def _targets(module: str, node: ast.Import | ast.ImportFrom) -> list[str]:
    """Modules of this tree (or outside names) that one import statement reaches."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if node.level:
        base_parts = _package_of(module).split(".")
        base_parts = base_parts[: len(base_parts) - (node.level - 1)]
        base = ".".join(base_parts + ([node.module] if node.module else []))
    else:
        base = node.module or ""
    # ``from pkg import sub`` reaches the module ``pkg.sub`` when it is one, else ``pkg`` itself.
    return [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]


def _imports() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        graph[module] = {t for node in ast.walk(tree) if isinstance(node, (ast.Import, ast.ImportFrom))
                         for t in _targets(module, node)}
    return graph


IMPORTS = _imports()


def _within(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def _core(module: str) -> bool:
    return (_within(module, "lmifb") and not any(_within(module, sub) for sub in SUBPACKAGES)
            and module not in FRONT_ENDS)


def _arrows(source, target) -> list[str]:
    return sorted(f"{m} -> {t}" for m, targets in IMPORTS.items() if source(m)
                  for t in targets if target(t))


def test_front_ends_use_only_the_public_cli() -> None:
    """The pytest plugin imports ``lmifb.cli`` and the core's public modules, nothing private, and
    nothing imports it (pytest loads it through its entry point)."""
    assert set(FRONT_ENDS) <= set(MODULES)
    private = [t for f in FRONT_ENDS for t in IMPORTS[f]
               if any(p.startswith("_") and not p.startswith("__") for p in t.split("."))]
    assert private == []
    assert _arrows(lambda m: m not in FRONT_ENDS, lambda t: t in FRONT_ENDS) == []


def test_the_tree_is_read() -> None:
    assert {"lmifb.synthesis", "lmifb.cli._run", "lmifb.simulation", "proofs_check.verify",
            "reports"} <= set(MODULES)
    assert "lmifb.cli._outcomes" in IMPORTS["lmifb.cli._run"]          # relative import resolved
    assert "lmifb.cli._run" in IMPORTS["lmifb.cli._commands"]          # ``from . import _run``


@pytest.mark.parametrize("subpackage", SUBPACKAGES)
def test_the_core_imports_no_subpackage(subpackage: str) -> None:
    assert _arrows(_core, lambda t: _within(t, subpackage)) == []


@pytest.mark.parametrize(("package", "forbidden"), [("proofs_check", "lmifb"), ("proofs_check", "reports"),
                                                    ("reports", "lmifb"), ("reports", "proofs_check")])
def test_independent_packages(package: str, forbidden: str) -> None:
    assert _arrows(lambda m: _within(m, package), lambda t: _within(t, forbidden)) == []


def test_no_module_imports_another_packages_private_module() -> None:
    def private(target: str) -> bool:
        return target in MODULES and any(part.startswith("_") and not part.startswith("__")
                                         for part in target.split("."))

    bad = sorted(f"{m} -> {t}" for m, targets in IMPORTS.items() for t in targets
                 if private(t) and _package_of(t) != _package_of(m))
    assert bad == []


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of nodes, or None (depth-first search with colours)."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state and (found := visit(start)):
            return found
    return None


def test_cycle_search_finds_a_cycle() -> None:
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


@pytest.mark.parametrize("package", PACKAGES)
def test_no_import_cycle(package: str) -> None:
    graph = {m: {t for t in targets if t in MODULES and t != m} for m, targets in IMPORTS.items()
             if _within(m, package)}
    assert _cycle(graph) is None


@pytest.mark.parametrize("package", sorted(m for m, p in MODULES.items() if p.name == "__init__.py"))
def test_every_package_has_a_sorted_all(package: str) -> None:
    module = importlib.import_module(package)
    names = getattr(module, "__all__", None)
    assert names is not None, f"{package} has no __all__"
    assert list(names) == sorted(names) and len(set(names)) == len(names)
    assert all(hasattr(module, name) for name in names)


@pytest.mark.parametrize("package", sorted(m for m, p in MODULES.items() if p.name == "__init__.py"))
def test_every_package_says_its_job(package: str) -> None:
    doc = ast.get_docstring(ast.parse(MODULES[package].read_text()))
    assert doc and len(doc.splitlines()[0]) > 20
