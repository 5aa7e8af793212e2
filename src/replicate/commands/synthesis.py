"""Commands of the three syntheses: ``synth-game-theory``, ``synth-quasi-lpv``,
``synth-markov``.

Each runs its method's ``synthesize`` (one :class:`~replicate.theory.result.
SynthesisResult` shape) and writes the tidy gains with the result's metadata; solver
trouble raises :class:`~replicate.core.errors.SynthesisError` and writes nothing.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from replicate.commands.common import json_arg, parser, read_arm
from replicate.core.io import write_gains
from replicate.core.vocabulary import PHASES
from replicate.theory.result import SynthesisResult

__all__ = ["synth_game_theory", "synth_quasi_lpv", "synth_markov"]


def _write(result: SynthesisResult, out: Path) -> None:
    write_gains(out, result.gains, metadata=result.file_metadata())
    print(f"wrote {out}")


def synth_game_theory(argv: list[str]) -> int:
    """``synth-game-theory --phase P --params JSON --out FILE``: Section V design of a phase.

    ``--params`` is ``config['game_theory'][phase]``: ``{Q1, Q2, Q12, R, gamma}``.
    """
    from replicate.controllers import game_theory

    ap = parser("synth-game-theory", synth_game_theory.__doc__)
    ap.add_argument("--phase", required=True, choices=list(PHASES))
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

    ``--params`` is ``config['quasi_lpv'][phase]`` plus ``solver`` and ``seed``.
    """
    from replicate.controllers import quasi_lpv

    ap = parser("synth-quasi-lpv", synth_quasi_lpv.__doc__)
    ap.add_argument("--phase", required=True, choices=list(PHASES))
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


def synth_markov(argv: list[str]) -> int:
    """``synth-markov --params JSON --transition CSV --arm CSV --out FILE``: Section VII.

    ``--params`` is one reading's resolved settings,
    ``replicate.studies.markov_readings.readings.resolve(config['markov'], reading)``; ``--arm`` is
    that reading's design model (``design_parameters``).
    """
    from replicate.controllers import markov
    from replicate.theory.transition import read_transition

    ap = parser("synth-markov", synth_markov.__doc__)
    ap.add_argument("--params", required=True, help="JSON of one reading's settings")
    ap.add_argument("--transition", required=True, help="transition matrix CSV")
    ap.add_argument("--arm", required=True, help="arm of the design model (design_parameters)")
    ap.add_argument("--out", required=True, type=Path, help="output gains parquet")
    args = ap.parse_args(argv)
    cfg = markov.check_params(json_arg(args.params, "--params"))
    P = read_transition(args.transition, markov.N_MODES)
    res = markov.synthesize(cfg, P, read_arm(args.arm), transition_source=str(args.transition),
                            arm_source=str(args.arm))
    info, m = res.info, res.metadata
    print(f"synth-markov ({m['reading']}): gamma_min = {res.gamma:.6g}, r_sigma: closed loop "
          f"A + BF {m['rho_closed_loop']:.6f}, PD only {m['rho_pd_only']:.6f}, condition "
          f"iii) (worst-case w) {m['rho_L']:.6f}; {info.extra['bisection_steps']} bisection "
          f"steps, {info.iterations} Riccati iterations, {info.solve_time_s:.2f} s")
    for h in res.metadata["bisection"]:
        print(f"  gamma = {h['gamma']:.6g}: {h['status']} ({h['iterations']} iterations)")
    _write(res, args.out)
    return 0
