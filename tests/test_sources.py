"""Static import closure of the commands (the workflow's code-driven rerun triggers)."""

from __future__ import annotations

import pytest

from replicate.cli import COMMANDS, command_function
from replicate.sources import PACKAGE_ROOT, command_sources, imported_modules, module_sources


def _names(paths):
    return {str(p.relative_to(PACKAGE_ROOT)) for p in paths}


def test_every_command_resolves_to_existing_sources():
    for name in COMMANDS:
        files = command_sources(*command_function(name))
        assert files and all(p.is_file() for p in files), name
        assert "__init__.py" in _names(files)


def test_a_run_depends_on_its_own_controller_only():
    gt = _names(command_sources("replicate.commands.simulation", "simulate",
                                "replicate.controllers.game_theory"))
    assert "controllers/game_theory.py" in gt and "simulation/simulate.py" in gt
    assert "controllers/quasi_lpv.py" not in gt and "controllers/markov.py" not in gt
    mk = _names(command_sources("replicate.commands.simulation", "simulate",
                                "replicate.controllers.markov"))
    assert {"controllers/markov.py", "theory/mjls.py", "arm/linearize.py"} <= mk


def test_function_level_imports_count_but_other_functions_do_not():
    """``compare`` imports the report inside its body; ``figure`` does not import it."""
    compare = _names(command_sources(*command_function("compare")))
    figure = _names(command_sources(*command_function("figure")))
    paper = {f"paper/{m}.py" for m in ("report", "claims", "register", "reference")}
    assert paper <= compare
    assert "paper/figures.py" in figure and "paper/report.py" not in figure
    assert "paper/tables.py" not in figure


def test_relative_and_package_imports_are_followed():
    assert "replicate.theory.lmi" in imported_modules("replicate.controllers.quasi_lpv")
    assert _names(module_sources("replicate.core.io")) == {"__init__.py", "core/__init__.py",
                                                            "core/io.py"}


def test_unknown_names_raise():
    with pytest.raises(ValueError, match="not found"):
        command_sources("replicate.commands.outputs", "no_such_command")
    with pytest.raises(ValueError, match="not a module of the 'replicate' package"):
        module_sources("numpy")
    with pytest.raises(ValueError, match="unknown command"):
        command_function("synth")
