"""The one vocabulary: consistent in itself, and restated nowhere else.

``replicate.core.vocabulary`` defines the phases, controllers, experiments, runs, figures and
tables. A list of two or more of these names written out in any other module of the
package or in any rule file (a tuple, list, set or dict display, or a ``"a|b"`` wildcard
pattern) is a second definition that can drift: this test finds them by tokenizing the
sources.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

from replicate.arm.partition import PARTITIONS
from replicate.core import vocabulary as V

ROOT = Path(__file__).resolve().parents[2]
NAME_SETS = {
    "phases": set(V.PHASES),
    "controllers": set(V.CONTROLLERS),
    "experiments": set(V.EXPERIMENTS),
}


def _literal(tok: str):
    try:
        value = ast.literal_eval(tok)
    except (ValueError, SyntaxError):
        return None
    return value if isinstance(value, str) else None


def restated_lists(text: str) -> list[tuple[int, str, list[str]]]:
    """``(line, kind, names)`` of every bracket display (or ``a|b`` string) holding two or
    more names of one vocabulary set."""
    found = []
    stack: list[tuple[int, list]] = []  # (line of the opening bracket, its direct strings)
    toks = tokenize.generate_tokens(io.StringIO(text).readline)
    for tok in toks:
        if tok.type == tokenize.OP and tok.string in "([{":
            stack.append((tok.start[0], []))
        elif tok.type == tokenize.OP and tok.string in ")]}":
            if stack:
                line, strings = stack.pop()
                for kind, names in NAME_SETS.items():
                    hit = sorted({s for s in strings if s in names})
                    if len(hit) >= 2:
                        found.append((line, kind, hit))
        elif tok.type == tokenize.STRING:
            value = _literal(tok.string)
            if value is None:
                continue
            if stack:
                stack[-1][1].append(value)
            if re.fullmatch(r"\w+(\|\w+)+", value):
                for kind, names in NAME_SETS.items():
                    hit = sorted(set(value.split("|")) & names)
                    if len(hit) >= 2:
                        found.append((tok.start[0], kind, hit))
    return found


def _sources():
    files = [p for p in (ROOT / "src" / "replicate").rglob("*.py") if p.name != "vocabulary.py"]
    files += sorted((ROOT / "workflow" / "rules").glob("*.smk")) + [ROOT / "Snakefile"]
    return files


def test_the_detector_finds_restated_lists():
    """Control case: the patterns the check must catch, and what it must let through."""
    assert restated_lists('X = ("AAA", "APA_u")\n') == [(1, "phases", ["AAA", "APA_u"])]
    assert restated_lists('c = "game_theory|quasi_lpv|markovian"\n')[0][1] == "controllers"
    assert restated_lists('d = {"fully_actuated": 1, "underactuated": 2}\n')[0][2] == [
        "fully_actuated", "underactuated"]
    assert restated_lists('f(PHASES[0], "AAA")\n"""AAA, APA_u and APA_l"""\n') == []


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_or_rule_file_restates_the_vocabulary(path):
    found = restated_lists(path.read_text(encoding="utf-8"))
    assert found == [], (f"{path.relative_to(ROOT)} restates names of replicate.core.vocabulary "
                         f"(import them instead): {found}")


def test_every_run_has_its_gains_and_every_figure_its_run():
    for experiment, controller in V.RUNS:
        assert controller in V.EXPERIMENTS[experiment].controllers
        gains = V.run_gains(experiment, controller)
        assert all(path in V.all_gains() for path in gains.values())
    runs = {V.trajectory_path(e, c) for e, c in V.RUNS}
    for fig in V.FIGURES.values():
        assert fig.input_path in runs | set(V.all_gains())
    # every run is drawn (a position and a torque figure)
    drawn = {(f.experiment, f.controller, f.quantity) for f in V.FIGURES.values()}
    for e, c in V.RUNS:
        assert (e, c, "position") in drawn and (e, c, "torque") in drawn


def test_table4_runs_are_the_torque_figures_of_the_paper():
    assert {c: fig for c, (_, fig) in V.TABLE4_RUNS.items()} == {
        "game_theory": "17", "quasi_lpv": "15", "markovian": "20"}


def test_phase_joints_agree_with_the_partitions():
    for phase, part in PARTITIONS.items():
        assert V.CONTROLLED_JOINTS[phase] == part.controlled
        assert V.PARTITION_SIZES[phase] == (len(part.active), len(part.controlled))
    assert V.CONTROLLED_JOINTS[V.BRAKE_PHASE] == ()


def test_paths_reject_unknown_names():
    with pytest.raises(ValueError, match="controller = 'markov'"):
        V.gains_path("markov")
    with pytest.raises(ValueError, match="phase = 'APA'"):
        V.gains_path("quasi_lpv", "APA")
    with pytest.raises(ValueError, match="not a run of the paper"):
        V.trajectory_path("markov_fault", "game_theory")
