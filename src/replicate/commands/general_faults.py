"""Commands of the general-fault study (issue 15; target ``general_faults``):
``synth-markov-general``, ``markov-general-check``, ``synth-game-theory-general``,
``synth-quasi-lpv-general``, ``simulate-fault``, ``general-faults-report``,
``general-faults-figure``.
"""

from __future__ import annotations

from pathlib import Path

from replicate.commands.common import json_arg, key_files, parser, read_arm

__all__ = ["synth_markov_general", "markov_general_check", "synth_game_theory_general",
           "synth_quasi_lpv_general", "simulate_fault", "general_faults_report",
           "general_faults_figure"]


def synth_markov_general(argv: list[str]) -> int:
    """``synth-markov-general --params JSON --transition CSV --arm CSV --out FILE``: the
    56-mode Markov-jump design.

    ``--params`` is ``{"markov": config['markov'], "general_faults": {"markov":
    config['general_faults']['markov']}}``.
    """
    from replicate.arm.faults import GENERAL_N_MODES
    from replicate.config import default_markov_settings
    from replicate.controllers import markov_general as mg
    from replicate.core.io import write_gains
    from replicate.theory.transition import read_transition

    ap = parser("synth-markov-general", synth_markov_general.__doc__)
    ap.add_argument("--params", required=True, help="JSON: markov and general_faults.markov")
    ap.add_argument("--transition", required=True, help="56 x 56 transition matrix CSV")
    ap.add_argument("--arm", required=True, help="arm of the design model")
    ap.add_argument("--out", required=True, type=Path, help="output gains parquet")
    args = ap.parse_args(argv)
    params = json_arg(args.params, "--params")
    cfg = mg.general_params(default_markov_settings(params), params["general_faults"]["markov"])
    P = read_transition(args.transition, GENERAL_N_MODES, key="general_faults.markov.transition")
    res = mg.synthesize_general(cfg, P, read_arm(args.arm),
                                transition_source=str(args.transition), arm_source=str(args.arm))
    m = res.metadata
    print(f"synth-markov-general: gamma_min = {res.gamma:.6g} (lower {m['gamma_lower']:.6g}), "
          f"r_sigma closed loop {m['rho_closed_loop']:.6f}, condition iii) {m['rho_L']:.6f}; "
          f"{res.info.solve_time_s:.2f} s")
    write_gains(args.out, res.gains, metadata=res.file_metadata())
    print(f"wrote {args.out}")
    return 0


def markov_general_check(argv: list[str]) -> int:
    """``markov-general-check --gains FILE --gains24 FILE --params JSON --out JSON``: the
    LMI check of the 56-mode design and the synthesis times of the 24- and 56-mode models.

    ``--params`` is ``{"lmi_lumped": bool}`` plus the bisection settings of ``markov``.
    """
    from replicate.arm.faults import FAULT_JOINTS
    from replicate.controllers import markov_general as mg
    from replicate.core.io import read_gains, write_json
    from replicate.studies.markov_readings.account import mjls_from_gains

    ap = parser("markov-general-check", markov_general_check.__doc__)
    ap.add_argument("--gains", required=True, help="the 56-mode gains")
    ap.add_argument("--gains24", required=True, help="the paper's 24-mode gains")
    ap.add_argument("--params", required=True, help="JSON: lmi_lumped and bisection settings")
    ap.add_argument("--out", required=True, type=Path)
    args = ap.parse_args(argv)
    params = json_arg(args.params, "--params")
    mats, meta = read_gains(args.gains)
    mats24, _ = read_gains(args.gains24)
    sys56, sys24 = mjls_from_gains(mats), mjls_from_gains(mats24)
    gamma = float(mats["gamma"].ravel()[0])
    out = {"check": mg.lmi_check(sys56, gamma, float(meta["gamma_lower"]),
                                 lumped=params["lmi_lumped"]),
           "synthesis": mg.synthesis_times(
               {"24": sys24, "56": sys56,
                **{f"joint{j}": mg.joint_submodel(sys56, j) for j in FAULT_JOINTS}}, params)}
    c, s = out["check"], out["synthesis"]
    print(f"56 modes: Riccati gamma {gamma:.6g}, LMI gamma {c['gamma_lmi']:.6g} "
          f"({'lumped' if c['lumped'] else 'full'}, {c['lmi_time_s']:.1f} s), bracketed: "
          f"{c['bracketed']}; synthesis 24 modes {s['24']['time_s']:.2f} s, 56 modes "
          f"{s['56']['time_s']:.2f} s")
    write_json(args.out, out)
    return 0


def synth_game_theory_general(argv: list[str]) -> int:
    """``synth-game-theory-general --phase P --params JSON --out FILE``: the game-theory
    design of a new fault phase (PAA_u, PAA_l, AAP_u, AAP_l), Section V.

    ``--params`` is ``config['general_faults']['game_theory'][phase]``.
    """
    from replicate.arm.fault_partition import GENERAL_PARTITIONS
    from replicate.arm.faults import NEW_FAULT_PHASES
    from replicate.controllers import game_theory
    from replicate.core.io import write_gains

    ap = parser("synth-game-theory-general", synth_game_theory_general.__doc__)
    ap.add_argument("--phase", required=True, choices=list(NEW_FAULT_PHASES))
    ap.add_argument("--params", required=True, help="JSON: {Q1, Q2, Q12, R, gamma}")
    ap.add_argument("--out", required=True, type=Path)
    args = ap.parse_args(argv)
    p = json_arg(args.params, "--params")
    missing = [k for k in game_theory.WEIGHTS if k not in p]
    if missing:
        raise ValueError(f"general_faults.game_theory.{args.phase}: keys {missing} missing")
    part = GENERAL_PARTITIONS[args.phase]
    d = game_theory.design(p["Q1"], p["Q2"], p["Q12"], p["R"], p["gamma"], part.n_controlled)
    meta = {"method": "game_theory", "phase": args.phase, "partition": part.label,
            "weights": {k: p[k] for k in game_theory.WEIGHTS}, "solver": d.info.as_dict(),
            "gamma_infimum": d.gamma_infimum, "residual": d.residual}
    print(f"game theory {args.phase} ({part.label}): gamma = {d.gamma} (infimum "
          f"{d.gamma_infimum:.6f}), residual {d.residual:.2e}")
    write_gains(args.out, d.gains(), metadata=meta)
    print(f"wrote {args.out}")
    return 0


def synth_quasi_lpv_general(argv: list[str]) -> int:
    """``synth-quasi-lpv-general --phase P --params JSON --arm CSV --out FILE``: the
    quasi-LPV design (Section IV) of a new fault phase (PAA_u, PAA_l, AAP_u, AAP_l).

    ``--params`` is ``config['general_faults']['quasi_lpv'][phase]`` plus ``solver``
    (``quasi_lpv.solver``) and ``seed``. Solver trouble (infeasible LMIs) raises
    ``SynthesisError`` and writes nothing; a failed certificate is written and flagged
    (``certificate_passed = 0``), as ``synth-quasi-lpv`` does.
    """
    import sys

    from replicate.arm.faults import NEW_FAULT_PHASES
    from replicate.controllers import quasi_lpv
    from replicate.core.io import write_gains

    ap = parser("synth-quasi-lpv-general", synth_quasi_lpv_general.__doc__)
    ap.add_argument("--phase", required=True, choices=list(NEW_FAULT_PHASES))
    ap.add_argument("--params", required=True,
                    help="JSON of general_faults.quasi_lpv[phase] plus 'solver' and 'seed'")
    ap.add_argument("--arm", required=True, help="Table I (config model.parameters)")
    ap.add_argument("--out", required=True, type=Path)
    args = ap.parse_args(argv)
    res = quasi_lpv.synthesize(args.phase, json_arg(args.params, "--params"),
                               read_arm(args.arm))
    print(quasi_lpv.summary(res.design))
    if not res.design.certificate.passed:
        print("warning: the certificate check FAILED; the design is flagged "
              "(certificate_passed = 0)", file=sys.stderr)
    write_gains(args.out, res.gains, metadata=res.file_metadata())
    print(f"wrote {args.out}")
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
    from replicate.core.io import atomic_write, read_gains, read_trajectory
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
    qlpv = {p: read_gains(f)[1] for p, f in _gains_args(args.qlpv).items()}
    matrix = FR.result_matrix(runs, cfg, FR.design_flags(qlpv))
    mats, meta = read_gains(args.gains)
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
