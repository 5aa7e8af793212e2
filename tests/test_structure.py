"""The package's shape: one concept per module, short functions, no import cycles.

A module over 600 lines, or a function over 60 lines without a reason written beside it
(a comment ``# long: <reason>`` on the line of the ``def`` or the line above), fails here;
so does a pair of package modules importing each other.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from replicate.sources import PACKAGE_ROOT, imported_modules

MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 60
MODULES = sorted(PACKAGE_ROOT.rglob("*.py"))


def _name(path: Path) -> str:
    parts = path.relative_to(PACKAGE_ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _comment_above(lines: list[str], node) -> str:
    """The ``def`` line and the block of comment lines right above it (and its decorators)."""
    i = min([node.lineno] + [d.lineno for d in node.decorator_list]) - 2
    block = [lines[node.lineno - 1]]
    while i >= 0 and lines[i].strip().startswith("#"):
        block.append(lines[i])
        i -= 1
    return " ".join(block)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE_ROOT)))
def test_module_and_function_sizes(path):
    lines = path.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= MAX_MODULE_LINES, f"{path.name}: {len(lines)} lines"
    long = []
    for node in ast.walk(ast.parse("\n".join(lines))):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            n = node.end_lineno - node.lineno + 1
            if n > MAX_FUNCTION_LINES and "# long:" not in _comment_above(lines, node):
                long.append(f"{node.name} ({n} lines, line {node.lineno})")
    assert long == [], f"{path.name}: functions over {MAX_FUNCTION_LINES} lines without a " \
                       f"'# long: <reason>' comment: {long}"


def test_no_two_modules_import_each_other():
    names = [_name(p) for p in MODULES]
    cycles = sorted((a, b) for a in names for b in imported_modules(a)
                    if a < b and a in imported_modules(b))
    assert cycles == []


# --------------------------------------------------------------------------- layers
LAYERS = {
    "core": 0,           # typed errors, parquet I/O, Markdown, the domain vocabulary
    "theory": 1,         # robot-agnostic: LMIs and solvers, X-N, MJLS, norms, Markov chains
    "arm": 2,            # the UArm II: model, partitions, linearization, faults, plants
    "controllers": 3,    # the arm's game-theory, quasi-LPV and Markov designs and laws
    "simulation": 4,     # single-plant and batched simulators, the control computer's I/O
    "paper": 5,          # experiments, metrics, claims, reference data, figures, report
    "studies": 6,        # studies beyond the paper (one subpackage each)
    "commands": 7,       # the command line the rules call, and the DAG-time helpers:
    "cli": 7, "config": 7, "sources": 7, "__main__": 7,
}
"""Layer of each top-level part of the package: a module imports only from its own layer or
the layers below it (docs/CONTRIBUTING.md, "Layers")."""
TOP_LEVEL_LIMIT = 10


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _study(module: str) -> str | None:
    parts = module.split(".")
    return parts[2] if len(parts) > 2 and parts[1] == "studies" else None


def test_every_module_has_a_layer():
    unplaced = sorted(n for n in map(_name, MODULES) if n != "replicate"
                      and _part(n) not in LAYERS)
    assert unplaced == [], f"modules outside the layer table {sorted(LAYERS)}: {unplaced}"


def test_imports_run_down_the_layers_and_never_between_studies():
    wrong = []
    for path in MODULES:
        a = _name(path)
        if a == "replicate":
            continue
        for b in imported_modules(a):
            if b == "replicate" or _part(a) not in LAYERS or _part(b) not in LAYERS:
                continue
            if LAYERS[_part(b)] > LAYERS[_part(a)]:
                wrong.append(f"{a} -> {b} (layer {_part(a)} imports {_part(b)})")
            elif _study(a) and _study(b) and _study(a) != _study(b):
                wrong.append(f"{a} -> {b} (a study imports another study)")
    assert wrong == [], "imports against the layer rule:\n" + "\n".join(wrong)


def _private_uses(path: Path) -> list[str]:
    """``module._name`` uses of another package module's private names (and their imports)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    aliases, found = {}, []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("replicate"):
            for a in node.names:
                if a.name.startswith("_") and not a.name.startswith("__"):
                    found.append(f"from {node.module} import {a.name}")
                aliases[a.asname or a.name] = f"{node.module}.{a.name}"
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("replicate"):
                    aliases[a.asname or a.name] = a.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in aliases and node.attr.startswith("_")
                and not node.attr.startswith("__")):
            found.append(f"{node.value.id}.{node.attr}")
    return found


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE_ROOT)))
def test_no_module_uses_another_modules_private_names(path):
    assert _private_uses(path) == []


def test_the_top_level_holds_only_entry_points():
    top = sorted(p.name for p in PACKAGE_ROOT.glob("*.py"))
    assert len(top) <= TOP_LEVEL_LIMIT, f"{len(top)} modules at the top level: {top}"
    assert all(p.is_dir() for p in PACKAGE_ROOT.iterdir() if p.name in LAYERS and p.suffix == "")
