"""Commands of the three syntheses: ``synth-game-theory``, ``synth-quasi-lpv``,
``synth-markov`` and the 56-mode ``synth-markov-general`` (issue 15).

Each runs its method's ``synthesize`` (one :class:`~replicate.theory.result.
SynthesisResult` shape) and writes the tidy gains with the result's metadata; solver
trouble raises :class:`~replicate.core.errors.SynthesisError` and writes nothing. The
game-theory and quasi-LPV commands design any phase of
:data:`replicate.arm.faults.GENERAL_PHASES` (the paper's three and the four of faults in
joints 1 and 3); ``synth-game-theory-general`` and ``synth-quasi-lpv-general`` are the same
commands under their issue-15 names (:data:`replicate.cli.COMMANDS`).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from replicate.arm.faults import GENERAL_PHASES
from replicate.commands.common import json_arg, parser, read_arm
from replicate.core.io import write_gains
from replicate.theory.result import SynthesisResult

__all__ = ["synth_game_theory", "synth_quasi_lpv", "synth_markov", "synth_markov_general"]


def _write(result: SynthesisResult, out: Path) -> None:
    write_gains(out, result.gains, metadata=result.file_metadata())
    print(f"wrote {out}")


def synth_game_theory(argv: list[str]) -> int:
    """``synth-game-theory --phase P --params JSON --out FILE``: Section V design of a phase.

    ``--params`` is ``config['game_theory'][phase]`` (a fault phase of joint 1 or 3:
    ``config['general_faults']['game_theory'][phase]``): ``{Q1, Q2, Q12, R, gamma}``.
    """
    from replicate.controllers import game_theory

    ap = parser("synth-game-theory", synth_game_theory.__doc__)
    ap.add_argument("--phase", required=True, choices=list(GENERAL_PHASES))
    ap.add_argument("--params", required=True, help="JSON: {Q1, Q2, Q12, R, gamma}")
    ap.add_argument("--out", required=True, type=Path)
    args = ap.parse_args(argv)
    res = game_theory.synthesize(args.phase, json_arg(args.params, "--params"))
    d = res.design
    print(f"game theory {args.phase}: gamma = {d.gamma} (infimum {d.gamma_infimum:.6f}), "
          f"K eigenvalues {np.linalg.eigvalsh(d.K).round(6).tolist()}, residual {d.residual:.2e}")
    _write(res, args.out)
    return 0


def synth_quasi_lpv(argv: list[str]) -> int:
    """``synth-quasi-lpv --phase P --params JSON --arm CSV --out FILE [--variant V]``:
    Section IV design.

    ``--params`` is ``config['quasi_lpv'][phase]`` (a fault phase of joint 1 or 3:
    ``config['general_faults']['quasi_lpv'][phase]``) plus ``solver`` and ``seed``. A
    failed certificate is written and flagged (``certificate_passed = 0``).
    """
    from replicate.controllers import quasi_lpv

    ap = parser("synth-quasi-lpv", synth_quasi_lpv.__doc__)
    ap.add_argument("--phase", required=True, choices=list(GENERAL_PHASES))
    ap.add_argument("--params", required=True,
                    help="JSON of config['quasi_lpv'][phase] plus 'solver' and 'seed'")
    ap.add_argument("--arm", required=True, help="Table I (config model.parameters)")
    ap.add_argument("--out", required=True, type=Path, help="gains parquet to write")
    ap.add_argument("--variant", choices=list(quasi_lpv.VARIANTS), default=quasi_lpv.VARIANTS[0],
                    help="certified (the configured velocity mode) or zero_velocity (the "
                         "paper's LMI count, A at dq = 0)")
    args = ap.parse_args(argv)
    params = json_arg(args.params, "--params")
    try:
        res = quasi_lpv.synthesize(args.phase, params, read_arm(args.arm),
                                   variant=args.variant)
    except Exception:
        if args.out.exists():
            print(f"note: {args.out} left untouched", file=sys.stderr)
        raise
    print(quasi_lpv.summary(res.design))
    if not res.design.certificate.passed:
        print("warning: the certificate check FAILED; the design is flagged "
              "(certificate_passed = 0)", file=sys.stderr)
    inaccurate = res.info.extra["solves"].count("optimal_inaccurate")
    if inaccurate:  # A-QLPV-13: kept, recorded in the metadata (synthesis.extra.solves)
        print(f"warning: {inaccurate} solve(s) ended optimal_inaccurate (primal feasible, "
              "dual residual and gap within the reduced tolerances); the certificate check "
              f"{'passed' if res.design.certificate.passed else 'FAILED'}", file=sys.stderr)
    _write(res, args.out)
    return 0


def _markov_parser(command: str, doc: str, n_modes: int):
    ap = parser(command, doc)
    ap.add_argument("--params", required=True, help="JSON of the design's settings")
    ap.add_argument("--transition", required=True, help=f"{n_modes} x {n_modes} transition "
                    "matrix CSV")
    ap.add_argument("--arm", required=True, help="arm of the design model (design_parameters)")
    ap.add_argument("--out", required=True, type=Path, help="output gains parquet")
    return ap


def _markov(command: str, cfg: dict, faulty_joints, args, key: str) -> SynthesisResult:
    """The Markov design of ``faulty_joints`` (:func:`replicate.controllers.markov.synthesize`)
    with the matrix of ``--transition`` (checked under ``key``), printed and written."""
    from replicate.arm.faults import markov_phases
    from replicate.controllers import markov
    from replicate.core.vocabulary import OPERATION_POINTS
    from replicate.theory.transition import read_transition

    n_modes = len(markov_phases(faulty_joints)) * OPERATION_POINTS
    P = read_transition(args.transition, n_modes, key=key)
    res = markov.synthesize(cfg, P, read_arm(args.arm), faulty_joints=faulty_joints,
                            transition_source=str(args.transition), arm_source=str(args.arm))
    info, m = res.info, res.metadata
    print(f"{command} ({m['reading']}, {n_modes} modes): gamma_min = {res.gamma:.6g} (lower "
          f"{m['gamma_lower']:.6g}), r_sigma: closed loop A + BF {m['rho_closed_loop']:.6f}, "
          f"PD only {m['rho_pd_only']:.6f}, condition iii) (worst-case w) {m['rho_L']:.6f}; "
          f"{info.extra['bisection_steps']} bisection steps, {info.iterations} Riccati "
          f"iterations, {info.solve_time_s:.2f} s")
    for h in m["bisection"]:
        print(f"  gamma = {h['gamma']:.6g}: {h['status']} ({h['iterations']} iterations)")
    _write(res, args.out)
    return res


def synth_markov(argv: list[str]) -> int:
    """``synth-markov --params JSON --transition CSV --arm CSV --out FILE``: Section VII.

    ``--params`` is one reading's resolved settings,
    ``replicate.studies.markov_readings.readings.resolve(config['markov'], reading)``; ``--arm`` is
    that reading's design model (``design_parameters``).
    """
    from replicate.arm.faults import PAPER_FAULT_JOINTS
    from replicate.controllers import markov

    args = _markov_parser("synth-markov", synth_markov.__doc__, markov.N_MODES).parse_args(argv)
    cfg = markov.check_params(json_arg(args.params, "--params"))
    _markov("synth-markov", cfg, PAPER_FAULT_JOINTS, args, "markov.transition")
    return 0


def synth_markov_general(argv: list[str]) -> int:
    """``synth-markov-general --params JSON --transition CSV --arm CSV --out FILE``: the
    56-mode Markov-jump design (a fault in any joint, issue 15).

    ``--params`` is ``{"markov": config['markov'], "general_faults": {"markov":
    config['general_faults']['markov']}}``: the default reading's settings with the PD gains
    of the new phases (:func:`replicate.studies.general_faults.design.general_params`).
    """
    from replicate.arm.faults import FAULT_JOINTS, GENERAL_N_MODES
    from replicate.config import default_markov_settings
    from replicate.studies.general_faults.design import general_params

    args = _markov_parser("synth-markov-general", synth_markov_general.__doc__,
                          GENERAL_N_MODES).parse_args(argv)
    params = json_arg(args.params, "--params")
    cfg = general_params(default_markov_settings(params), params["general_faults"]["markov"])
    _markov("synth-markov-general", cfg, FAULT_JOINTS, args, "general_faults.markov.transition")
    return 0
