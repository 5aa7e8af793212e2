"""The Markovian rows of the L2-gain check: on the 24-mode MJLS, and the evidence on the arm.

Kept apart from :mod:`replicate.studies.l2gain.study` so that only the Markovian jobs import the
Markov and MJLS modules (:data:`replicate.core.vocabulary.L2GAIN_MODULES`; the workflow's
code-driven reruns, :mod:`replicate.sources`).

* :func:`measure_mjls`: deterministic disturbances on the MJLS from the initial mode (the
  power iteration on the exact expectation, :class:`replicate.theory.l2gain_mjls.MeanSquareProblem`:
  a lower bound of the norm (40)), beside the adapted finite-horizon gain and the exact norm;
* :func:`markov_reasons`: why the design's gain on the arm exceeds its gamma.

Examples
--------
>>> from replicate.studies.l2gain.markov import measure_mjls
>>> callable(measure_mjls)
True
"""

from __future__ import annotations

import time

import numpy as np

from replicate.controllers.markov import mjls_from_gains, mode_of, operation_point
from replicate.core import io
from replicate.core.errors import ConfigError
from replicate.core.vocabulary import L2GAIN_ALL_PHASES, L2GAIN_MJLS
from replicate.studies.l2gain.arm import Design
from replicate.studies.l2gain.study import result_row
from replicate.theory.l2gain import estimate_gain, top_singular
from replicate.theory.l2gain_mjls import (
    MeanSquareProblem,
    adapted_gain,
    closed_loop,
    closed_loop_norm,
    path_ltv,
)
from replicate.theory.mjls import MJLS

__all__ = ["measure_mjls", "markov_reasons"]


def _system(path) -> tuple[MJLS, dict, dict]:
    g = io.load_gains(path)
    for key in ("A", "B", "W", "C", "D", "P", "F", "gamma"):
        if key not in g:
            raise ValueError(f"{path}: gains table lacks {key!r} (a Markov design file?)")
    return mjls_from_gains(g), dict(g.matrices), dict(g.metadata)


def markov_reasons(design: Design, record: dict, undisturbed, out: dict) -> list[str]:
    """Evidence for a violated Markovian certificate on the arm (see :func:`diagnose`)."""
    parts = []
    sw0, sw = record["undisturbed_switches"], record["worst"].get("switches", [])

    def fmt(switches):
        return ", ".join(f"{ph} at {t:.2f} s" for t, ph in switches)

    if sw0 != sw:
        first = record["levels"][0]
        parts.append(f"the phase switches move with the disturbance (undisturbed run: "
                     f"{fmt(sw0)}; worst run: {fmt(sw)}), and a moved switch puts the jump "
                     f"of the torque between the two phases into z(w) - z(0), which does not "
                     f"shrink with w: already at {first['level']:g} N m the ratio is "
                     f"{first['best']:.4g}")
    sys, gains, meta = _system(design.gains["markov"])
    b = float(meta["area_boundary_deg"])
    ctxs = undisturbed.data
    modes = [mode_of(c.phase.name, operation_point(c.x[:3], b)) - 1 for c in ctxs]
    n_in = record["n_inputs"]
    ltv = path_ltv(closed_loop(sys, gains["F"]), modes, n_in)
    g, _ = top_singular(lambda v: ltv.adjoint(ltv.forward(v)), (n_in, sys.W.shape[2]),
                        maxiter=60)
    out["gamma_mjls_path"] = g
    text = (f"with the switching instants frozen the arm's loop has small-signal gain "
            f"{record['gamma_small_signal']:.5g}; the 24-mode MJLS along the same, fixed "
            f"mode path (modes {modes[0] + 1} -> {modes[-1] + 1}) has {g:.5g}")
    if g > design.gamma:
        text += (" > gamma: the certificate (40) bounds the mean over the chain's random "
                 "paths, not the gain along one path")
    return parts + [text]



def measure_mjls(path, p: dict, seed: int):
    """The Markovian design on its 24-mode MJLS: ``(record, worst)`` (module doc).

    ``gamma_empirical`` is the power iteration over *deterministic* disturbances from the
    initial mode (a lower bound of the norm); beside it the adapted finite-horizon gain and
    the exact norm (40) by the coupled Riccati equations.
    """
    import pandas as pd

    t0, c0 = time.perf_counter(), time.process_time()
    sys, gains, meta = _system(path)
    m, e = p["mjls"], p["estimator"]
    if not 1 <= m["initial_mode"] <= sys.N:
        raise ConfigError("l2gain.mjls.initial_mode", m["initial_mode"], f"a mode 1..{sys.N}")
    pi0 = np.zeros(sys.N)
    pi0[m["initial_mode"] - 1] = 1.0
    cl = closed_loop(sys, gains["F"], pi0)
    Ts = float(meta.get("Ts", 1.0))
    n_steps, n_in = m["horizon_steps"] + m["tail_steps"], m["horizon_steps"]
    problem = MeanSquareProblem(cl, n_steps, n_in, Ts=Ts)
    est = estimate_gain(problem, [1.0], iterations=e["iterations"],
                        linear_maxiter=e["linear_iterations"], rtol=e["rtol"],
                        band_hz=tuple(e["chirp_band_hz"]), seed=seed)
    gamma = float(np.asarray(gains["gamma"]).ravel()[0])
    design = Design("markovian", L2GAIN_ALL_PHASES, L2GAIN_MJLS, {"markov": str(path)}, gamma,
                    sys.W.shape[2], None, None)
    record = result_row(design, est.gain)
    record.update({
        "gains": design.gains, "Ts_s": Ts, "horizon_steps": n_in, "tail_steps": m["tail_steps"],
        "initial_mode": m["initial_mode"], "disturbance_class": "deterministic",
        "gamma_small_signal": est.small_signal_gain,
        "gamma_adapted_horizon": adapted_gain(cl, n_steps, n_in),
        "gamma_exact": closed_loop_norm(cl),
        "forward_runs": est.forward_runs, "levels": est.levels, "reason": ""})
    if record["violated"]:
        record["reason"] = ("a deterministic disturbance cannot exceed the norm (40): the "
                            "certificate or the estimate is wrong")
    w = est.worst.w
    worst = pd.DataFrame({"t": np.arange(n_in) * Ts,
                          **{f"w{j + 1}": w[:, j] for j in range(w.shape[1])}})
    record["time_s"] = time.perf_counter() - t0
    record["cpu_s"] = time.process_time() - c0
    return record, worst
