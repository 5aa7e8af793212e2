"""The L2-gain study: every design's empirical gain beside the gamma it certifies.

One function per kind of row of ``results/tables/l2_gain.csv``:

* :func:`measure_design`: a game-theory or quasi-LPV design of one phase, or the Markovian
  design on the arm (VII-C), simulated by the project's simulator
  (:mod:`replicate.studies.l2gain.arm`) and probed by
  :func:`replicate.theory.l2gain.estimate_gain` at the configured torque levels; when the
  empirical gain exceeds gamma,
  :func:`diagnose` reruns the small-signal estimate with a faster sampling and with a rigid
  brake to tell which one explains it;
* :func:`replicate.studies.l2gain.markov.measure_mjls`: the Markovian design on its own 24-mode
  MJLS (deterministic disturbances, a lower bound; the adapted gain and the exact norm).

Each returns ``(record, worst)``: a JSON-able record and the worst disturbance found as a
table (``t`` and ``w1..wm``; ``taud1..3``, the joint torque it applied, on the arm).

Examples
--------
>>> p = check_params({"estimator": {"iterations": -1}})  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
replicate.core.errors.ConfigError: config key 'l2gain.estimator' = ...
"""

from __future__ import annotations

import copy
import importlib
import math
import time

import numpy as np

from replicate.arm import model
from replicate.arm.partition import PARTITIONS
from replicate.core.checks import check_slice
from replicate.core.errors import ConfigError
from replicate.core.vocabulary import (
    CONTROLLERS,
    L2GAIN_ALL_PHASES,
    L2GAIN_ARM,
    L2GAIN_MJLS,
    L2GAIN_MODULES,
    PHASE_GAINS,
    PHASES,
    l2gain_experiment,
)
from replicate.studies.l2gain.arm import (
    ArmLoop,
    Design,
    frozen_model,
    game_theory_design,
    markov_design,
    quasi_lpv_design,
    rest_scenario,
    scenario,
)
from replicate.theory.hinf import hinf_norm
from replicate.theory.l2gain import GainProblem, estimate_gain

__all__ = ["check_params", "load_design", "measure_design", "diagnose", "result_row"]

ESTIMATOR_KEYS = ("iterations", "linear_iterations", "rtol", "chirp_band_hz")
ARM_KEYS = ("horizon_s", "tail_s", "markov_horizon_s", "markov_tail_s", "amplitudes_Nm",
            "jacobian_step_s", "jacobian_dense_s", "fd_step", "diagnose")
DIAGNOSE_KEYS = ("refine", "brake_stiffness_factor", "brake_lag_factor")
MJLS_KEYS = ("horizon_steps", "tail_steps", "initial_mode")
"""Keys of the ``l2gain`` config sections (defaults: ``config/schema.yaml``)."""


def _need(section: dict, keys, where: str) -> dict:
    check_slice(where, section, required=keys)
    return section


def _number(where: str, v, *, integer=False, positive=True, minimum=None):
    ok = not isinstance(v, bool) and isinstance(v, int | float) and math.isfinite(v)
    if ok and integer:
        ok = float(v).is_integer()
    if ok and positive:
        ok = v > 0
    if ok and minimum is not None:
        ok = v >= minimum
    if not ok:
        rule = "an integer" if integer else "a finite number"
        rule += " > 0" if positive else (f" >= {minimum}" if minimum is not None else "")
        raise ConfigError(where, v, rule)
    return int(v) if integer else float(v)


# long: one check per key of the three sections, each naming its key; a table of rules
# would hide which rule a key breaks
def check_params(p: dict) -> dict:
    """Check the ``l2gain`` sections a job uses (``estimator`` and ``arm`` or ``mjls``).

    Raises :class:`replicate.core.errors.ConfigError` naming the key, the value and the rule
    (a non-positive horizon, an empty or non-increasing list of levels, ...).
    """
    out = {}
    est = _need(p.get("estimator"), ESTIMATOR_KEYS, "l2gain.estimator")
    out["estimator"] = {
        "iterations": _number("l2gain.estimator.iterations", est["iterations"], integer=True,
                              positive=False, minimum=0),
        "linear_iterations": _number("l2gain.estimator.linear_iterations",
                                     est["linear_iterations"], integer=True),
        "rtol": _number("l2gain.estimator.rtol", est["rtol"]),
        "chirp_band_hz": list(est["chirp_band_hz"])}
    band = out["estimator"]["chirp_band_hz"]
    if len(band) != 2 or not 0 < band[0] < band[1]:
        raise ConfigError("l2gain.estimator.chirp_band_hz", band, "[low, high], 0 < low < high")
    if "arm" in p:
        a = _need(p["arm"], ARM_KEYS, "l2gain.arm")
        arm = {k: _number(f"l2gain.arm.{k}", a[k]) for k in
               ("horizon_s", "markov_horizon_s", "fd_step", "jacobian_step_s")}
        for k in ("tail_s", "markov_tail_s", "jacobian_dense_s"):
            arm[k] = _number(f"l2gain.arm.{k}", a[k], positive=False, minimum=0)
        lv = a["amplitudes_Nm"]
        if not isinstance(lv, list | tuple) or not lv or any(
                isinstance(v, bool) or not isinstance(v, int | float) or not v > 0 for v in lv) \
                or list(lv) != sorted(set(lv)):
            raise ConfigError("l2gain.arm.amplitudes_Nm", lv,
                              "a non-empty increasing list of RMS torques > 0")
        arm["amplitudes_Nm"] = [float(v) for v in lv]
        d = _need(a["diagnose"], DIAGNOSE_KEYS, "l2gain.arm.diagnose")
        arm["diagnose"] = {
            "refine": _number("l2gain.arm.diagnose.refine", d["refine"], integer=True),
            "brake_stiffness_factor": _number("l2gain.arm.diagnose.brake_stiffness_factor",
                                              d["brake_stiffness_factor"]),
            "brake_lag_factor": _number("l2gain.arm.diagnose.brake_lag_factor",
                                        d["brake_lag_factor"])}
        out["arm"] = arm
    if "mjls" in p:
        m = _need(p["mjls"], MJLS_KEYS, "l2gain.mjls")
        out["mjls"] = {"horizon_steps": _number("l2gain.mjls.horizon_steps",
                                                m["horizon_steps"], integer=True),
                       "tail_steps": _number("l2gain.mjls.tail_steps", m["tail_steps"],
                                             integer=True, positive=False, minimum=0),
                       "initial_mode": _number("l2gain.mjls.initial_mode",
                                               m["initial_mode"], integer=True)}
    return out


def load_design(controller: str, phase: str, variant: str, gains: str,
                arm: model.ArmParameters) -> Design:
    """The :class:`~replicate.studies.l2gain.arm.Design` of a row; a clear error for a design that
    does not exist (unknown controller, phase or Markovian target)."""
    if controller not in CONTROLLERS:
        raise ValueError(f"controller = {controller!r}: expected one of {', '.join(CONTROLLERS)}")
    if controller in PHASE_GAINS:
        if phase not in PHASES:
            raise ValueError(f"phase = {phase!r}: a {controller} design has one of "
                             f"{', '.join(PHASES)}")
        build = game_theory_design if controller == "game_theory" else quasi_lpv_design
        return build(gains, phase, arm, variant)
    if phase != L2GAIN_ALL_PHASES or variant != L2GAIN_ARM:
        raise ValueError(f"markovian: phase {phase!r}, variant {variant!r}: the arm row is "
                         f"phase {L2GAIN_ALL_PHASES!r}, variant {L2GAIN_ARM!r} (the MJLS "
                         f"row, variant {L2GAIN_MJLS!r}, is measure_mjls)")
    return markov_design(gains, arm, variant)


def _horizon(design: Design, cfg: dict, p: dict) -> tuple[float, int, int]:
    """``(Ts, n_inputs, n_tail)``: the design's period and its horizons in whole samples
    (rounded; at least one sample of disturbance)."""
    exp = cfg["experiments"][l2gain_experiment(design.controller, design.phase)]
    Ts = float(exp.get("Ts", cfg["simulation"]["Ts"]))
    a = p["arm"]
    pre = "" if design.controller in PHASE_GAINS else "markov_"
    return Ts, max(1, round(a[f"{pre}horizon_s"] / Ts)), round(a[f"{pre}tail_s"] / Ts)


def _loop(design: Design, cfg: dict, arm, p: dict) -> tuple[ArmLoop, float]:
    Ts, n_in, n_tail = _horizon(design, cfg, p)
    sim = scenario(design, cfg, arm, (n_in + n_tail) * Ts)
    a = p["arm"]
    stride = max(1, round(a["jacobian_step_s"] / sim.Ts))
    loop = ArmLoop(sim, design, n_in, stride=stride, fd_step=a["fd_step"],
                   dense_s=a["jacobian_dense_s"])
    return loop, n_in * Ts


def _estimate(loop: ArmLoop, H: float, p: dict, seed: int, levels=None):
    problem = GainProblem(loop)
    e = p["estimator"]

    def scale(level, d):  # RMS torque `level` for the direction d along the undisturbed run
        return level * math.sqrt(H) / loop.torque_norm(problem.undisturbed, d)

    est = estimate_gain(problem, levels or p["arm"]["amplitudes_Nm"],
                        iterations=e["iterations"], linear_maxiter=e["linear_iterations"],
                        rtol=e["rtol"], band_hz=tuple(e["chirp_band_hz"]), seed=seed,
                        scale=scale)
    return problem, est


def _frozen_rest(design: Design, loop: ArmLoop, lag: float) -> float:
    """H-infinity norm of the sampled loop linearized at rest at the scenario's start
    (10 brake lags later, the brake engaged, for a phase that locks a joint)."""
    if design.controller not in PHASE_GAINS:
        return float("nan")
    sim = loop.sim
    k = math.ceil(10 * lag / sim.Ts) if PARTITIONS[design.phase].locked else 0
    rest = rest_scenario(design, sim, (k + 1) * sim.Ts)
    A, B, C, D = frozen_model(design, rest, at_sample=k)
    if np.abs(np.linalg.eigvals(A)).max() >= 1.0:
        return float("inf")
    return hinf_norm(A, B, C, D, dt=sim.Ts)


def _worst_frame(loop: ArmLoop, ev):
    """The worst disturbance as a table: ``t, w1..wm, taud1..3`` (its joint torque)."""
    import pandas as pd

    w = ev.w
    taud = np.array([loop.design.channel(c) @ w[c.k] for c in ev.trace.data[: loop.n_inputs]])
    cols = {"t": np.arange(loop.n_inputs) * loop.Ts}
    cols.update({f"w{j + 1}": w[:, j] for j in range(w.shape[1])})
    cols.update({f"taud{j + 1}": taud[:, j] for j in range(3)})
    return pd.DataFrame(cols)


def _frozen_rest_with(design: Design, cfg: dict, arm, p: dict) -> float:
    """:func:`_frozen_rest` of the design's scenario built from another configuration."""
    loop, _ = _loop(design, cfg, arm, p)
    return _frozen_rest(design, loop, cfg["brakes"]["lag_s"])


# long: the diagnostics and the sentence that reports them, kept together so that every
# number of the sentence is computed right beside it
def diagnose(design: Design, cfg: dict, arm, p: dict, record: dict, worst,
             undisturbed) -> dict:
    """Why the empirical gain exceeds gamma, by computation (only for violated designs).

    Exact computations on the loop linearized at rest (:func:`_frozen_rest`), cheap:

    * sampling: its H-infinity norm with the controller sampled ``refine`` times faster
      (same integration step);
    * brake (phases with a locked joint): its norm with a brake ``brake_stiffness_factor``
      stiffer and ``brake_lag_factor`` times the lag, and the share of the worst
      disturbance's energy in the first five lag times, while the brake engages;
    * the Markovian design on the arm: the phase switches of the worst run against the
      undisturbed run's, and the gain of the 24-mode MJLS along the mode path the
      undisturbed run follows (:func:`_markov_reasons`).
    """
    d, gamma, parts, out = p["arm"]["diagnose"], design.gamma, [], {}
    info = record["worst"]
    if info.get("outside_velocity") or info.get("outside_box"):
        parts.append(f"the worst run leaves the certified envelope ({info['outside_velocity']:.0%}"
                     f" of its samples with a joint velocity outside the design's range, "
                     f"{info['outside_box']:.0%} with rho outside the box)")
    if design.controller not in PHASE_GAINS:  # by name: only its jobs import it
        parts += importlib.import_module(L2GAIN_MODULES[design.controller]).markov_reasons(
            design, record, undisturbed, out)
        out["reason"] = "; ".join(parts)
        return out
    rest, r = record["gamma_frozen_rest"], d["refine"]
    fine = copy.deepcopy(cfg)
    fine["simulation"]["Ts"] = cfg["simulation"]["Ts"] / r
    fine["simulation"]["substeps"] = max(1, round(cfg["simulation"]["substeps"] / r))
    out["gamma_frozen_rest_fine_sampling"] = g = _frozen_rest_with(design, fine, arm, p)
    head = "sampling" if g <= gamma < rest else "not the sampling alone"
    parts.append(f"{head}: the loop linearized at rest has H-inf norm {rest:.6g} at "
                 f"Ts = {cfg['simulation']['Ts']:g} s and {g:.6g} at Ts / {r} "
                 f"({'<=' if g <= gamma else '>'} gamma)")
    locked = PARTITIONS[design.phase].locked
    if locked:
        lag = cfg["brakes"]["lag_s"]
        t = worst["t"].to_numpy()
        e = (worst[[c for c in worst.columns if c.startswith("w")]].to_numpy() ** 2).sum(axis=1)
        out["worst_energy_share_brake_engaging"] = share = float(e[t < 5 * lag].sum() / e.sum())
        stiff = copy.deepcopy(cfg)
        stiff["brakes"]["stiffness_Nm_per_rad"] *= d["brake_stiffness_factor"]
        stiff["brakes"]["lag_s"] *= d["brake_lag_factor"]
        out["gamma_frozen_rest_rigid_brake"] = gb = _frozen_rest_with(design, stiff, arm, p)
        parts.append(f"{'' if gb <= gamma else 'not only '}the brake of the locked joint "
                     f"{', '.join(str(j + 1) for j in locked)} "
                     f"(a spring-damper that engages with a lag, A-SIM-3; the design takes "
                     f"the joint rigidly locked): {share:.0%} of the worst disturbance's "
                     f"energy acts in the first {5 * lag:g} s while it engages, and at rest "
                     f"the loop's norm is {gb:.6g} ({'<=' if gb <= gamma else '>'} gamma) "
                     f"with a brake {d['brake_stiffness_factor']:g}x stiffer and lag x "
                     f"{d['brake_lag_factor']:g}")
    out["reason"] = "; ".join(parts)
    return out


def result_row(design: Design, gamma_empirical: float) -> dict:
    return {"controller": design.controller, "phase": design.phase,
            "variant": design.variant, "gamma_certified": design.gamma,
            "gamma_empirical": gamma_empirical, "ratio": gamma_empirical / design.gamma,
            "violated": bool(gamma_empirical > design.gamma)}


def measure_design(design: Design, cfg: dict, arm, p: dict, seed: int):
    """The empirical L2 gain of a design on the arm: ``(record, worst)`` (module doc).

    ``cfg`` holds the sections ``experiments`` (the design's), ``simulation``, ``plant``
    and ``brakes``; ``p`` the checked ``l2gain`` sections (:func:`check_params`).
    """
    t0, c0 = time.perf_counter(), time.process_time()
    loop, H = _loop(design, cfg, arm, p)
    problem, est = _estimate(loop, H, p, seed)
    worst = _worst_frame(loop, est.worst)
    record = result_row(design, est.gain)
    lv = p["arm"]["amplitudes_Nm"]
    record.update({
        "experiment": l2gain_experiment(design.controller, design.phase),
        "gains": design.gains, "Ts_s": loop.Ts, "horizon_s": H,
        "tail_s": (loop.n_steps - loop.n_inputs) * loop.Ts,
        "amplitudes_Nm": lv, "amplitude_range_Nm": [lv[0], lv[-1]],
        "gamma_small_signal": est.small_signal_gain,
        "gamma_frozen_rest": _frozen_rest(design, loop, cfg["brakes"]["lag_s"]),
        "levels": est.levels, "velocity_mode": design.meta.get("velocity_mode"),
        "worst": {"label": est.worst.label, "norm_w": est.worst.norm_w, **est.worst.info,
                  "level_Nm": next(L["level"] for L in est.levels
                                   if L["best"] == max(x["best"] for x in est.levels))},
        "undisturbed_z_norm": math.sqrt(loop.Ts * float(np.sum(problem.baseline ** 2))),
        "undisturbed_switches": problem.undisturbed.info["switches"],
        "n_inputs": loop.n_inputs,
        "forward_runs": est.forward_runs, "linearizations": est.linearizations,
        "reason": ""})
    if record["violated"]:
        record.update(diagnose(design, cfg, arm, p, record, worst, problem.undisturbed))
    record["time_s"] = time.perf_counter() - t0
    record["cpu_s"] = time.process_time() - c0
    return record, worst
