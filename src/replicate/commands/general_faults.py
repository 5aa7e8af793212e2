"""Commands of the general-fault study (issue 15; target ``general_faults``):
``markov-general-check``, ``simulate-fault``, ``general-faults-report``,
``general-faults-figure``.

The study's designs are made by the synthesis commands (:mod:`replicate.commands.synthesis`:
``synth-markov-general``, and ``synth-game-theory`` / ``synth-quasi-lpv``, which design any
phase; ``synth-game-theory-general`` and ``synth-quasi-lpv-general`` are their issue-15
names).
"""

from __future__ import annotations

from pathlib import Path

from replicate.commands.common import json_arg, key_files, parser, read_arm

__all__ = ["markov_general_check", "simulate_fault", "general_faults_report",
           "general_faults_figure"]


CHECK_KEYS = ("gamma_lmi", "lmi_status", "lmi_modes_solved", "lmi_time_s", "lumped",
              "gamma_riccati", "gamma_lower", "bracketed")
"""The keys of the check in ``markov_general_lmi.json``."""


def markov_general_check(argv: list[str]) -> int:
    """``markov-general-check --gains FILE --gains24 FILE --params JSON --out JSON``: the
    LMI check of the 56-mode design and the synthesis times of the 24- and 56-mode models.

    ``--params`` is ``{"lmi_lumped": bool}`` plus the bisection settings of ``markov``.
    """
    from replicate.arm.faults import FAULT_JOINTS, GENERAL_PHASES
    from replicate.controllers.markov import mjls_from_gains, mode_symmetry
    from replicate.core.io import load_gains, write_json
    from replicate.studies.general_faults.design import joint_submodel, synthesis_times
    from replicate.theory.mjls_lmi import lmi_check

    ap = parser("markov-general-check", markov_general_check.__doc__)
    ap.add_argument("--gains", required=True, help="the 56-mode gains")
    ap.add_argument("--gains24", required=True, help="the paper's 24-mode gains")
    ap.add_argument("--params", required=True, help="JSON: lmi_lumped and bisection settings")
    ap.add_argument("--out", required=True, type=Path)
    args = ap.parse_args(argv)
    params = json_arg(args.params, "--params")
    g56 = load_gains(args.gains)
    sys56, sys24 = mjls_from_gains(g56), mjls_from_gains(load_gains(args.gains24))
    gamma = float(g56["gamma"].ravel()[0])
    sym = [mode_symmetry(len(GENERAL_PHASES))] if params["lmi_lumped"] else []
    check = lmi_check(sys56, gamma, float(g56.metadata["gamma_lower"]), sym,
                      what="the 56-mode design")
    out = {"check": {k: check[k] for k in CHECK_KEYS},
           "synthesis": synthesis_times(
               {"24": sys24, "56": sys56,
                **{f"joint{j}": joint_submodel(sys56, j) for j in FAULT_JOINTS}}, params)}
    c, s = out["check"], out["synthesis"]
    print(f"56 modes: Riccati gamma {gamma:.6g}, LMI gamma {c['gamma_lmi']:.6g} "
          f"({'lumped' if c['lumped'] else 'full'}, {c['lmi_time_s']:.1f} s), bracketed: "
          f"{c['bracketed']}; synthesis 24 modes {s['24']['time_s']:.2f} s, 56 modes "
          f"{s['56']['time_s']:.2f} s")
    write_json(args.out, out)
    return 0


def _gains_args(items: list[str]) -> dict[str, str]:
    return key_files(items, "--gains", "PHASE")


def simulate_fault(argv: list[str]) -> int:
    """``simulate-fault --joint J --scenario S --controller C --gains KEY=FILE ... --params
    JSON --arm CSV --out FILE``: one run of the general-fault study.

    ``--params``: ``experiments`` (the scenario's base experiment), ``simulation``,
    ``plant``, ``brakes`` and ``divergence`` (``general_faults.divergence``).
    """
    from replicate.arm.faults import FAULT_JOINTS
    from replicate.core import io
    from replicate.core.vocabulary import CONTROLLERS
    from replicate.studies.general_faults.experiments import run_fault
    from replicate.studies.general_faults.names import GENERAL_SCENARIOS

    ap = parser("simulate-fault", simulate_fault.__doc__)
    ap.add_argument("--joint", required=True, type=int, choices=list(FAULT_JOINTS))
    ap.add_argument("--scenario", required=True, choices=list(GENERAL_SCENARIOS))
    ap.add_argument("--controller", required=True, choices=list(CONTROLLERS))
    ap.add_argument("--gains", nargs="+", required=True, metavar="KEY=FILE")
    ap.add_argument("--params", required=True)
    ap.add_argument("--arm", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    cfg = json_arg(args.params, "--params")
    frame, meta = run_fault(args.joint, args.scenario, args.controller, cfg,
                            _gains_args(args.gains), read_arm(args.arm), cfg["divergence"])
    io.write_trajectory(args.out, frame, metadata=meta)
    print(f"fault joint {args.joint} / {args.scenario} / {args.controller}: {len(frame)} "
          f"samples; diverged at {meta['diverged_at_s']}; phases "
          f"{[(round(e['t'], 3), e['phase']) for e in meta['events']]}")
    return 0


def general_faults_report(argv: list[str]) -> int:
    """``general-faults-report --runs J/S/C=FILE ... --gains FILE --check JSON --qlpv
    PHASE=FILE ... --params JSON --csv FILE --md FILE --section FILE``: the result matrix and
    the report section.

    ``--qlpv``: the quasi-LPV designs of the new phases; ``--params``: ``experiments`` (the
    three base experiments).
    """
    import json

    from replicate.arm.faults import FAULT_JOINTS
    from replicate.core.io import atomic_write, load_gains, read_trajectory
    from replicate.studies.general_faults import report as FR
    from replicate.studies.general_faults.names import general_figure

    ap = parser("general-faults-report", general_faults_report.__doc__)
    ap.add_argument("--runs", nargs="+", required=True, metavar="J/S/C=FILE")
    ap.add_argument("--gains", required=True, help="the 56-mode gains")
    ap.add_argument("--check", required=True, help="markov-general-check JSON")
    ap.add_argument("--qlpv", nargs="*", default=[], metavar="PHASE=FILE",
                    help="quasi-LPV designs of the new phases")
    ap.add_argument("--params", required=True)
    for k in ("csv", "md", "section"):
        ap.add_argument(f"--{k}", required=True, type=Path)
    args = ap.parse_args(argv)
    cfg = json_arg(args.params, "--params")
    runs = {}
    for key, path in key_files(args.runs, "--runs", "JOINT/SCENARIO/CONTROLLER").items():
        j, s, c = key.split("/")
        runs[(int(j), s, c)] = read_trajectory(path)
    qlpv = {p: dict(load_gains(f).metadata) for p, f in _gains_args(args.qlpv).items()}
    matrix = FR.result_matrix(runs, cfg, FR.design_flags(qlpv))
    design = load_gains(args.gains)
    mats, meta = design.matrices, design.metadata
    radii = FR.phase_radii(mats["A"], mats["B"], mats["F"])
    mk = {j: runs[(j, "markov", "markovian")] for j in FAULT_JOINTS}
    facts = {j: FR.markov_run_facts(*mk[j], j) for j in FAULT_JOINTS}
    eq = {j: FR.held_equilibrium(mats, mk[j][0], j, float(meta["area_boundary_deg"]))
          for j in FAULT_JOINTS}
    check = json.loads(Path(args.check).read_text(encoding="utf-8"))
    text = FR.section(matrix, check, radii, facts, eq,
                      {j: general_figure(j)[1] for j in FAULT_JOINTS}, qlpv)
    with atomic_write(args.csv) as tmp:
        matrix.to_csv(tmp, index=False)
    with atomic_write(args.md) as tmp:
        Path(tmp).write_text(FR.matrix_markdown(matrix) + "\n", encoding="utf-8")
    with atomic_write(args.section) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")
    print(matrix.to_string())
    return 0


def general_faults_figure(argv: list[str]) -> int:
    """``general-faults-figure --joint J --runs LABEL=FILE ... --style JSON --pdf --png``:
    the joint positions of every run of one fault, overlaid."""
    from replicate.core.io import read_trajectory
    from replicate.paper.figures import save_figure
    from replicate.studies.general_faults.plot import plot_fault_positions

    ap = parser("general-faults-figure", general_faults_figure.__doc__)
    ap.add_argument("--joint", required=True, type=int)
    ap.add_argument("--runs", nargs="+", required=True, metavar="LABEL=FILE")
    ap.add_argument("--style", required=True, help="JSON of config figures.style")
    ap.add_argument("--pdf", required=True)
    ap.add_argument("--png", required=True)
    args = ap.parse_args(argv)
    style = json_arg(args.style, "--style")
    runs = {label: read_trajectory(path)[0]
            for label, path in key_files(args.runs, "--runs", "LABEL").items()}
    save_figure(plot_fault_positions(runs, args.joint, style), args.pdf, args.png,
                style["dpi"])
    print(f"wrote {args.pdf}, {args.png}")
    return 0
