"""The experiments of Sections VI and VII, rebuilt as simulations.

========================  =========  ==================================================
experiment                section    scenario
========================  =========  ==================================================
``fully_actuated``        VI-A       AAA, disturbance from 2.0 s (Figs. 2-5)
``underactuated``         VI-B       APA_u then APA_l, disturbance from 0.3 s (6-9)
``fault_no_brakes``       VI-C       AAA, fault of joint 2 at 2.5 s, APA without brakes
``fault_brakes``          VI-C       as above, all joints locked t_f = 1 s first (14-17)
``markov_fault``          VII-C      AAA, fault of joint 2 at 4.0 s, Markovian (19-21)
========================  =========  ==================================================

:func:`build_simulation` turns an experiment's configuration into a
:class:`~replicate.simulate.Simulation`, given a *controller factory* ``phase -> controller``
so that every controller faces exactly the same scenario.

Examples
--------
>>> from replicate.experiments import EXPERIMENTS
>>> sorted(EXPERIMENTS)[:2]
['fault_brakes', 'fault_no_brakes']
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from replicate import io
from replicate.config import plant_parameters
from replicate.simulate import (
    AfterDuration,
    AtTime,
    Brakes,
    Disturbance,
    Fault,
    FixedReference,
    JointSettled,
    Phase,
    Replan,
    Simulation,
)
from replicate.trajectory import Quintic

__all__ = ["EXPERIMENTS", "CONTROLLERS", "build_simulation", "controller_factory",
           "disturbance_ratios", "run_experiment", "cli"]

EXPERIMENTS = {
    "fully_actuated": ("AAA",),
    "underactuated": ("APA_u", "APA_l"),
    "fault_no_brakes": ("AAA", "APA_u", "APA_l"),
    "fault_brakes": ("AAA", "APA_u", "APA_l"),
    "markov_fault": ("AAA", "APA_u", "APA_l"),
}
"""Experiment name -> the control phases (and so the gain files) it needs."""

CONTROLLERS = {
    "game_theory": ("fully_actuated", "underactuated", "fault_no_brakes", "fault_brakes"),
    "quasi_lpv": ("fully_actuated", "underactuated", "fault_no_brakes", "fault_brakes"),
    "markovian": ("markov_fault",),
}
"""Controller name -> the experiments it runs in (as in the paper)."""


def _rad(values) -> np.ndarray:
    return np.radians(np.asarray(values, dtype=float))


def _disturbance(d: dict) -> Disturbance:
    return Disturbance(
        amplitude=tuple(d["amplitude_Nm"]),
        decay=tuple(d["decay_per_s"]),
        omega=float(d["omega_rad_s"]),
        start=float(d["start_s"]),
        time_base=d["time_base"],
    )


def _settled(exp: dict, qf: np.ndarray, min_duration: float) -> JointSettled:
    # A-EXP-3: the passive joint 2 "has reached the set point"
    return JointSettled(
        joint=1,
        target=float(qf[1]),
        pos_tol=math.radians(exp["settle_tol_deg"]),
        vel_tol=math.radians(exp["settle_tol_deg_s"]),
        min_duration=min_duration,
    )


def _apa_phases(exp: dict, qf: np.ndarray, ctrl, replan_first: bool, first_ref=None,
                t_start: float = 0.0):
    """Phases APA_u (q_c = [q2, q3]) then APA_l (q_c = [q1, q3], joint 2 locked).

    APA_u lasts at least until its reference has arrived (A-EXP-3): ``T1`` for a new
    quintic, or the rest of the running reference ``first_ref`` after ``t_start``.
    """
    T1, T2 = exp["phase1_durations_s"], exp["phase2_durations_s"]
    if replan_first:
        ref1 = Replan(target=qf, durations=(T1[0], T1[0], T1[1]), hold=(0,))
        min1 = max(T1)
    else:
        ref1, min1 = first_ref, max(0.0, first_ref.trajectory.end_time - t_start)
    ref2 = Replan(target=qf, durations=(T2[0], T2[0], T2[1]), hold=(1,))
    return [
        Phase("APA_u", ctrl("APA_u"), reference=ref1, until=_settled(exp, qf, min1)),
        Phase("APA_l", ctrl("APA_l"), reference=ref2, locked=(1,)),
    ]


def build_simulation(name: str, cfg: dict, ctrl: Callable[[str], object]) -> Simulation:
    """Build the simulation of experiment ``name``.

    Parameters
    ----------
    name : str
        One of :data:`EXPERIMENTS`.
    cfg : dict
        The whole configuration (``experiments``, ``simulation``, ``plant``, ``brakes``).
    ctrl : callable
        ``ctrl(phase) -> controller`` for phase in ``AAA``, ``APA_u``, ``APA_l``.
    """
    if name not in EXPERIMENTS:
        raise ValueError(f"experiment = {name!r}: expected one of {', '.join(EXPERIMENTS)}")
    exp = cfg["experiments"][name]
    sim_cfg = cfg["simulation"]
    Ts = float(exp.get("Ts", sim_cfg["Ts"]))
    h = sim_cfg["Ts"] / sim_cfg["substeps"]  # the integration step stays the same
    substeps = max(1, round(Ts / h))
    b = cfg["brakes"]
    brakes = Brakes(stiffness=b["stiffness_Nm_per_rad"], damping_ratio=b["damping_ratio"],
                    lag=b["lag_s"])
    q0, qf = _rad(exp["q0_deg"]), _rad(exp["qf_deg"])
    common = dict(t_end=float(exp["t_end_s"]), Ts=Ts, q0=tuple(q0), substeps=substeps,
                  plant=plant_parameters(cfg["plant"]), brakes=brakes)
    if name == "fully_actuated":
        ref = FixedReference(Quintic(q0, qf, exp["durations_s"]))
        return Simulation(phases=[Phase("AAA", ctrl("AAA"), reference=ref)],
                          configuration="AAA", disturbance=_disturbance(exp["disturbance"]),
                          **common)
    if name == "underactuated":
        return Simulation(phases=_apa_phases(exp, qf, ctrl, replan_first=True),
                          configuration="APA", disturbance=_disturbance(exp["disturbance"]),
                          **common)
    # the fault experiments: AAA until the fault, then APA
    joint = int(exp["fault_joint"]) - 1
    t_fault = float(exp["fault_time_s"])
    ref = FixedReference(Quintic(q0, qf, exp["durations_s"]))
    aaa = Phase("AAA", ctrl("AAA"), reference=ref, until=AtTime(t_fault))
    faults = (Fault(joint=joint, time=t_fault),)
    if name == "fault_no_brakes":
        # A-EXP-4: the APA_u controller takes over the running reference
        phases = [aaa, *_apa_phases(exp, qf, ctrl, replan_first=False, first_ref=ref,
                                    t_start=t_fault)]
    elif name == "fault_brakes":
        brake = Phase("brake", None, locked=(0, 1, 2), until=AfterDuration(exp["brake_time_s"]))
        phases = [aaa, brake, *_apa_phases(exp, qf, ctrl, replan_first=True)]
    else:  # markov_fault: the Markov chain keeps the reference (Section VII-C)
        phases = [
            aaa,
            Phase("APA_u", ctrl("APA_u"), reference=ref,
                  until=_settled(exp, qf, max(0.0, ref.trajectory.end_time - t_fault))),
            Phase("APA_l", ctrl("APA_l"), reference=ref, locked=(1,)),
        ]
    return Simulation(phases=phases, configuration="AAA", faults=faults, **common)


def controller_factory(controller: str, gains: dict[str, str]) -> Callable[[str], object]:
    """``phase -> controller`` built from gain files (``{phase: path}``).

    For ``markovian`` a single file (key ``markov``) serves every phase.
    """
    if controller == "game_theory":
        from replicate.controllers import game_theory as mod
    elif controller == "quasi_lpv":
        from replicate.controllers import quasi_lpv as mod
    elif controller == "markovian":
        from replicate.controllers import markov as mod
    else:
        raise ValueError(f"controller = {controller!r}: expected one of {', '.join(CONTROLLERS)}")

    def make(phase: str):
        key = "markov" if controller == "markovian" else phase
        if key not in gains:
            raise ValueError(f"controller {controller!r}, phase {phase!r}: no gains file given")
        return mod.controller_from_gains(gains[key], phase)

    return make


def disturbance_ratios(frame, dist_cfg: dict) -> dict:
    """Peak disturbance over the torque at the disturbance start, for both time bases.

    Section VI says the peak of ``tau_d`` is about 40 % (VI-A) or 30 % (VI-B) of "the
    torque value" at the start. The torque at the start is the same under both readings
    of the exponential's time base (the disturbance has not acted yet), and the peak of
    ``a exp(-lambda s) |sin(omega s)|`` over the run is computed on a fine grid. The
    ratio is reported per joint (on the joints the disturbance acts on) and as
    ``max_j peak_j / max_j |tau_j(t_s)|``.
    """
    t = frame["t"].to_numpy()
    ts = float(dist_cfg["start_s"])
    k = int(np.searchsorted(t, ts - 1e-12))
    tau_s = np.abs(np.array([frame[f"tau{j}"].iloc[k] for j in (1, 2, 3)]))
    a = np.asarray(dist_cfg["amplitude_Nm"], float)
    lam = np.asarray(dist_cfg["decay_per_s"], float)
    w = float(dist_cfg["omega_rad_s"])
    out = {"torque_at_start_Nm": tau_s.tolist(), "start_s": ts}
    tt = np.linspace(ts, t[-1], 20001)
    for base in ("absolute", "shifted"):
        s = tt if base == "absolute" else tt - ts
        peak = np.abs(a[:, None] * np.exp(-lam[:, None] * s) * np.sin(w * s)).max(axis=1)
        acts = a != 0
        per_joint = np.where(acts & (tau_s > 0), peak / np.where(tau_s > 0, tau_s, 1), np.nan)
        out[base] = {
            "peak_Nm": peak.tolist(),
            "ratio_per_joint": [None if np.isnan(v) else float(v) for v in per_joint],
            "ratio": float(peak[acts].max() / tau_s[acts].max()) if tau_s[acts].max() > 0
            else None,
        }
    return out


def run_experiment(name: str, controller: str, cfg: dict, gains: dict[str, str]):
    """Simulate ``name`` with ``controller``; return ``(frame, metadata)``."""
    if name not in CONTROLLERS.get(controller, ()):
        raise ValueError(f"experiment {name!r} is not run with controller {controller!r} "
                         f"(see replicate.experiments.CONTROLLERS)")
    sim = build_simulation(name, cfg, controller_factory(controller, gains))
    t0 = time.perf_counter()
    result = sim.run()
    elapsed = time.perf_counter() - t0
    frame = result.frame
    meta = {"experiment": name, "controller": controller, "events": result.events,
            "Ts": sim.Ts, "substeps": sim.substeps, "simulate_time_s": elapsed,
            "plant": cfg["plant"]}
    exp = cfg["experiments"][name]
    if "disturbance" in exp:
        meta["disturbance"] = exp["disturbance"]
        meta["disturbance_ratio"] = disturbance_ratios(frame, exp["disturbance"])
    return frame, meta


def cli(argv: list[str]) -> int:
    """``python -m replicate simulate --experiment E --controller C --gains PHASE=FILE ...``."""
    ap = argparse.ArgumentParser(prog="replicate simulate", description=cli.__doc__)
    ap.add_argument("--experiment", required=True, choices=list(EXPERIMENTS))
    ap.add_argument("--controller", required=True, choices=list(CONTROLLERS))
    ap.add_argument("--gains", nargs="+", required=True, metavar="PHASE=FILE")
    ap.add_argument("--params", required=True,
                    help="JSON with the keys experiments, simulation, plant, brakes")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    cfg = json.loads(args.params)
    gains = {}
    for item in args.gains:
        key, sep, path = item.partition("=")
        if not sep:
            raise ValueError(f"--gains {item!r}: expected PHASE=FILE")
        gains[key] = path
        if not Path(path).is_file():
            raise FileNotFoundError(f"gains file {path!r} (phase {key}) not found")
    frame, meta = run_experiment(args.experiment, args.controller, cfg, gains)
    io.write_trajectory(args.out, frame, metadata=meta)
    last = frame.iloc[-1]
    err = np.degrees([last[f"q{j}"] - last[f"qd{j}"] for j in (1, 2, 3)])
    print(f"{args.experiment}/{args.controller}: {len(frame)} samples in "
          f"{meta['simulate_time_s']:.2f} s; final error {np.round(err, 3).tolist()} deg; "
          f"phases {[(round(e['t'], 3), e['phase']) for e in meta['events']]}")
    return 0


PAPER_DISTURBANCE_RATIO = {"fully_actuated": 0.40, "underactuated": 0.30}
"""Section VI-A ("approximately 40 %") and VI-B ("approximately 30 %")."""


def cli_disturbance_ratio(argv: list[str]) -> int:
    """``python -m replicate disturbance-ratio --trajectories FILE... --out CSV``.

    Tabulates, for both readings of the disturbance's time base (A-EXP-1), the ratio of
    the peak disturbance to the torque at the disturbance start, beside the paper's.
    """
    import pandas as pd

    ap = argparse.ArgumentParser(prog="replicate disturbance-ratio",
                                 description=cli_disturbance_ratio.__doc__)
    ap.add_argument("--trajectories", nargs="+", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    rows = []
    for path in args.trajectories:
        _, meta = io.read_trajectory(path)
        if "disturbance_ratio" not in meta:
            raise ValueError(f"{path}: trajectory metadata has no disturbance_ratio")
        dr = meta["disturbance_ratio"]
        paper = PAPER_DISTURBANCE_RATIO[meta["experiment"]]
        for base in ("absolute", "shifted"):
            rows.append({
                "experiment": meta["experiment"],
                "controller": meta["controller"],
                "time_base": base,
                "used_in_simulation": base == meta["disturbance"]["time_base"],
                "ratio": dr[base]["ratio"],
                "paper_ratio": paper,
                "log10_distance": abs(math.log10(dr[base]["ratio"] / paper)),
            })
    frame = pd.DataFrame(rows)
    with io.atomic_write(args.out) as tmp:
        frame.to_csv(tmp, index=False, float_format="%.6g")
    print(frame.to_string(index=False))
    return 0
