"""Which source files of the package a command depends on (for code-driven reruns).

Snakemake reruns a job when one of its input files is newer than its outputs, but it does
not know which Python modules a shell command imports. :func:`command_sources` answers that
statically: the imports of the command's function and of its module's top level, then the
transitive closure of every ``import`` statement (module level *and* inside functions) of
the package modules reached, plus the ``__init__.py`` of every package on the way. The
workflow declares these files as each rule's ``code`` input, so editing a module reruns
exactly the jobs whose command imports it.

Dynamic imports (``importlib.import_module(name)``) are not followed; the one place that
uses them, the controller dispatch of :mod:`replicate.paper.experiments`, names the controller's
module in :data:`replicate.core.vocabulary.CONTROLLER_MODULES`, and the simulate rule adds that
module for its ``controller`` wildcard.

Standard library only: the Snakefile calls it at DAG-build time.

Examples
--------
>>> sorted(str(p.relative_to(PACKAGE_ROOT)) for p in module_sources("replicate.arm.trajectory"))
['__init__.py', 'arm/__init__.py', 'arm/trajectory.py']
>>> names = {p.name for p in command_sources("replicate.commands.outputs", "table1")}
>>> "tables.py" in names, "figures.py" in names
(True, False)
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

__all__ = ["PACKAGE_ROOT", "module_file", "imported_modules", "module_sources",
           "command_sources"]

PACKAGE = "replicate"
PACKAGE_ROOT = Path(__file__).resolve().parent
"""Folder of the installed package (``src/replicate`` in an editable install)."""


@cache  # the workflow asks for the same modules many times at DAG-build time
def module_file(name: str) -> Path:
    """Source file of the package module ``name`` (``replicate.x.y``)."""
    parts = name.split(".")
    if parts[0] != PACKAGE:
        raise ValueError(f"module {name!r}: not a module of the {PACKAGE!r} package")
    base = PACKAGE_ROOT.joinpath(*parts[1:])
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    raise ValueError(f"module {name!r}: no source file under {PACKAGE_ROOT}")


@cache
def _is_module(name: str) -> bool:
    try:
        module_file(name)
    except ValueError:
        return False
    return True


def _imports(nodes, name: str, is_pkg: bool) -> set[str]:
    """Package modules imported by the import statements found under ``nodes``."""
    here = name.split(".") if is_pkg else name.split(".")[:-1]
    found: set[str] = set()
    for top in nodes:
        for node in ast.walk(top):
            if isinstance(node, ast.Import):
                found |= {a.name for a in node.names if a.name.split(".")[0] == PACKAGE}
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = ".".join(here[: len(here) - node.level + 1])
                    mod = f"{base}.{node.module}" if node.module else base
                else:
                    mod = node.module or ""
                if mod.split(".")[0] != PACKAGE:
                    continue
                found.add(mod)
                # "from replicate import io" imports the submodule replicate.core.io
                found |= {f"{mod}.{a.name}" for a in node.names
                          if _is_module(f"{mod}.{a.name}")}
    return {m for m in found if _is_module(m)}


@cache
def _tree(name: str) -> tuple[ast.Module, bool]:
    path = module_file(name)
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path)), \
        path.name == "__init__.py"


@cache
def imported_modules(name: str) -> frozenset[str]:
    """Package modules that ``name`` imports directly (anywhere in its source)."""
    tree, is_pkg = _tree(name)
    return frozenset(_imports([tree], name, is_pkg))


def _with_parents(name: str) -> set[str]:
    parts = name.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts) + 1)}


def _closure(start) -> list[Path]:
    todo = sorted({p for n in start for p in _with_parents(n)})
    seen: set[str] = set()
    while todo:
        mod = todo.pop()
        if mod in seen:
            continue
        seen.add(mod)
        for dep in imported_modules(mod):
            todo.extend(sorted(_with_parents(dep) - seen))
    return sorted(module_file(m) for m in seen)


def module_sources(*names: str) -> list[Path]:
    """Source files of ``names`` and of every package module they import, transitively.

    Returns sorted absolute paths (the packages' ``__init__.py`` included).
    """
    return _closure(names)


def command_sources(module: str, function: str, *extra: str) -> list[Path]:
    """Source files a command function depends on: the imports of ``function`` and of
    ``module``'s top level (not those of the module's other functions), transitively,
    plus the modules ``extra`` (e.g. a controller dispatched by name)."""
    tree, is_pkg = _tree(module)
    top = [n for n in tree.body if not isinstance(n, ast.FunctionDef | ast.ClassDef)]
    funcs = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == function]
    if not funcs:
        raise ValueError(f"command function {module}.{function} not found")
    direct = _imports(top + funcs, module, is_pkg) | set(extra)
    own = {module_file(p) for p in _with_parents(module)}
    return sorted(set(_closure(direct)) | own)
