"""Where a quasi-LPV design is certified, and how much of a run stays there (A-QLPV-14).

A design's certificate -- LMI (12) on the rho box, at every rate vertex and every A-vertex --
covers a set of states, its *certified envelope* (stored as ``certified_envelope`` in the
gains metadata by :func:`replicate.controllers.quasi_lpv.certified_envelope`): rho in the
box, ``|d rho/dt|`` within the rate bounds, and each unlocked joint's velocity in the range
``A(rho)`` was evaluated on (``+-bound`` for the ``vertices`` mode, ``0`` for the ``zero``
mode, the rho box for a scheduled velocity). This module

* gives the controller its per-sample flags (:func:`velocity_ranges`,
  :func:`outside_velocity`, :func:`outside`): the trajectory columns
  ``lpv_outside_velocity`` and ``lpv_outside_envelope`` (rho outside the box, or a velocity
  outside its range -- the envelope the issue defines);
* checks a run sample by sample (:func:`sample_checks`): the flags again, the rate of rho
  against the rate bounds, and the largest eigenvalue of LMI (12) *at the state the arm is
  in* -- ``X(rho)`` and ``N(rho)`` of the stored design, ``A`` from the arm's ``M(q)``,
  ``C(q, dq)`` at the measured ``q, dq`` (not at ``q = design_q + rho``, A-QLPV-2), and the
  actual ``d rho/dt``. Where that eigenvalue is negative the dissipation inequality
  ``dV/dt + |z|^2 - gamma^2 |w|^2 <= 0`` of ``V = x' X(rho)^-1 x`` holds at that instant
  for the continuous-time loop; where it is positive the certificate says nothing;
* summarises per run and phase (:func:`run_rows`).

Examples
--------
>>> import numpy as np
>>> meta = {"certified_envelope": {"velocity_range_rad_s": [[-1.0, 1.0], None, [0.0, 0.0]]}}
>>> r = velocity_ranges(meta)
>>> outside_velocity(np.array([0.5, 9.0, 0.0]), r), outside_velocity(np.array([0.5, 0, 0.1]), r)
(0.0, 1.0)
>>> outside(0.0, 1.0), outside(1.0, float("nan"))
(1.0, nan)
"""

from __future__ import annotations

import math

import numpy as np

from replicate.arm import model as arm
from replicate.arm.partition import PARTITIONS, reduced_dynamics
from replicate.arm.state import error_state, velocity_first
from replicate.theory import lmi

__all__ = ["velocity_ranges", "outside_velocity", "outside", "sample_checks", "run_rows",
           "FLAGS"]

FLAGS = ("outside_box", "outside_velocity", "outside_envelope", "outside_rate",
         "lmi_violated")
"""Per-sample flags of :func:`sample_checks` (1 = true), averaged by :func:`run_rows`."""


def velocity_ranges(meta: dict) -> np.ndarray:
    """(3, 2) velocity range per joint, rad/s, from the gains metadata; NaN rows for a joint
    whose velocity is not in A (locked), all NaN when the file records no envelope."""
    env = meta.get("certified_envelope")  # gains metadata, not configuration
    out = np.full((3, 2), np.nan)
    if env is None:
        return out
    for j, r in enumerate(env["velocity_range_rad_s"]):
        if r is not None:
            out[j] = r
    return out


def outside_velocity(dq, ranges: np.ndarray) -> float:
    """1.0 if a joint velocity with a range lies outside it, 0.0 if none does, NaN if no
    joint has a range (no envelope recorded)."""
    has = ~np.isnan(ranges[:, 0])
    if not has.any():
        return math.nan
    dq = np.asarray(dq, dtype=float)[has]
    return float(np.any((dq < ranges[has, 0]) | (dq > ranges[has, 1])))


def outside(clipped: float, velocity: float) -> float:
    """Outside the envelope: rho clipped to the box, or a velocity outside its range."""
    if math.isnan(velocity):
        return math.nan
    return float(clipped or velocity)


class _Design:
    """What the pointwise check needs from one stored design."""

    def __init__(self, gains: dict, meta: dict, params: arm.ArmParameters) -> None:
        self.phase = meta["phase"]
        self.part = PARTITIONS[self.phase]
        self.params = params
        box = np.atleast_2d(gains["box"])
        m = box.shape[0]
        Xc = np.asarray(gains["X_i"], dtype=float)
        self.Xc = Xc if Xc.ndim == 3 else Xc[None]
        self.Nc = None
        if "N_i" in gains:  # stored as (Q, n, pairs); Nc is (Q, pairs, n)
            Ni = np.asarray(gains["N_i"], dtype=float)
            self.Nc = np.swapaxes(Ni if Ni.ndim == 3 else Ni[:, :, None], 1, 2)
        self.gamma = float(np.asarray(gains["gamma"]).ravel()[0])
        rate = np.asarray(meta["rate_bound_rad_s"], dtype=float)
        sched = tuple(int(i) for i in meta["sched_state"])
        self.model = lmi.LPVModel(
            A_of=None, B1=gains["B1"], B2=gains["B2"], C1=gains["C1"], C2=gains["C2"],
            box=box, rate_lower=-rate, rate_upper=rate,
            fbasis=lmi.Basis(tuple(meta["basis"]), m),
            gbasis=lmi.Basis(tuple(meta["n_basis"]), m), sched_state=sched)
        self.sched = np.asarray(sched)
        self.ranges = velocity_ranges(meta)
        self.rate = rate

    def states(self, q, dq, qd, dqd) -> np.ndarray:
        """The paper's ``x_c = [dq~_c; q~_c]`` per sample (K, n)."""
        c = self.part.controlled
        return np.array([velocity_first(error_state(a, b, e, f, c))
                         for a, b, e, f in zip(q, dq, qd, dqd, strict=True)])

    def frozen_A(self, q, dq) -> np.ndarray:
        """``A = [[-Mbar^-1 Cbar, 0], [I, 0]]`` of eq. (4)/(7) at the measured states."""
        na = self.part.n_controlled
        out = np.zeros((len(q), 2 * na, 2 * na))
        for k, (a, b) in enumerate(zip(q, dq, strict=True)):
            rd = reduced_dynamics(self.part, a, b, self.params)
            out[k, :na, :na] = -np.linalg.solve(rd.Mbar, rd.Cbar)
            out[k, na:, :na] = np.eye(na)
        return out

    def rho_rate(self, x: np.ndarray, t: np.ndarray) -> np.ndarray:
        """``d rho / dt``: a velocity error for a position parameter (exact), the finite
        difference of the sampled velocity error for a velocity parameter."""
        na = self.part.n_controlled
        out = np.empty((x.shape[0], self.sched.size))
        for i, s in enumerate(self.sched):
            if s >= na:
                out[:, i] = x[:, s - na]
            else:
                out[:, i] = np.gradient(x[:, s], t) if x.shape[0] > 1 else 0.0
        return out

    def lmi_max_eig(self, rho, A, rates) -> np.ndarray:
        """Largest eigenvalue of LMI (12) per sample at ``rho`` (clipped), ``A``, ``rates``."""
        m = self.model
        Ahat = (A - m.B2 @ m.C2)[:, None]
        pts = lmi.PointData(rho=rho, Ahat=Ahat, f=m.fbasis.values(rho),
                            df=m.fbasis.gradients(rho), g=m.gbasis.values(rho),
                            r=lmi.null_rows(rho, m.sched_state, m.n))
        X, dX = lmi.x_of(pts, self.Xc)
        N = lmi.n_of(pts, self.Nc) if self.Nc is not None and m.n_pairs else np.zeros_like(X)
        F = lmi.lmi12(m, pts, X, dX, N, self.gamma**2, rates=rates[:, None, :])
        return np.linalg.eigvalsh(F)[..., -1].reshape(rho.shape[0])


def _cols(frame, key: str) -> np.ndarray:
    return frame[[f"{key}{j}" for j in (1, 2, 3)]].to_numpy(dtype=float)


def sample_checks(frame, designs: dict, params: arm.ArmParameters):
    """Per-sample envelope flags and LMI (12) at the actual state, for every sample of a
    trajectory whose phase has a design in ``designs`` (``{phase: (gains, meta)}``).

    Returns a DataFrame with ``t``, ``phase``, the :data:`FLAGS` (0/1) and
    ``lmi_max_eig``; samples of other phases (e.g. the brake phase) are left out.
    """
    import pandas as pd

    parts = []
    for phase, (gains, meta) in designs.items():
        sel = (frame["phase"] == phase).to_numpy()
        if not sel.any():
            continue
        d = _Design(gains, meta, params)
        sub = frame.loc[sel]
        t = sub["t"].to_numpy(dtype=float)
        q, dq = _cols(sub, "q"), _cols(sub, "dq")
        x = d.states(q, dq, _cols(sub, "qd"), _cols(sub, "dqd"))
        rho_raw = x[:, d.sched]
        box = d.model.box
        rho = np.clip(rho_raw, box[:, 0], box[:, 1])
        rates = d.rho_rate(x, t)
        out_box = np.any(rho != rho_raw, axis=1)
        has = ~np.isnan(d.ranges[:, 0])
        out_vel = np.any((dq[:, has] < d.ranges[has, 0]) | (dq[:, has] > d.ranges[has, 1]),
                         axis=1)
        out_rate = np.any(np.abs(rates) > d.rate, axis=1)
        eig = d.lmi_max_eig(rho, d.frozen_A(q, dq), rates)
        parts.append(pd.DataFrame({
            "t": t, "phase": phase, "outside_box": out_box.astype(float),
            "outside_velocity": out_vel.astype(float),
            "outside_envelope": (out_box | out_vel).astype(float),
            "outside_rate": out_rate.astype(float), "lmi_violated": (eig >= 0).astype(float),
            "lmi_max_eig": eig}))
    if not parts:
        return pd.DataFrame(columns=["t", "phase", *FLAGS, "lmi_max_eig"])
    return pd.concat(parts).sort_values("t", kind="stable").reset_index(drop=True)


def run_rows(checks, experiment: str, controller: str, variant: str) -> list[dict]:
    """One row per phase of the run and one for the whole run (``phase = all``): the number
    of samples under quasi-LPV control, the fraction of each flag, the largest eigenvalue of
    LMI (12) at the actual state."""
    rows = []
    groups = [(ph, checks[checks["phase"] == ph]) for ph in dict.fromkeys(checks["phase"])]
    for phase, sub in [*groups, ("all", checks)]:
        row = {"experiment": experiment, "controller": controller, "variant": variant,
               "phase": phase, "samples": int(len(sub))}
        for flag in FLAGS:
            row[f"fraction_{flag}"] = float(sub[flag].mean()) if len(sub) else math.nan
        row["max_lmi_eig"] = float(sub["lmi_max_eig"].max()) if len(sub) else math.nan
        rows.append(row)
    return rows


def design_row(meta: dict) -> dict:
    """One design's LMI count, gamma and certificates, from its gains metadata."""
    cert, cv = meta["certificate"], meta["certificate_velocity_box"]
    env = meta["certified_envelope"]
    over_box = cert if env["velocity_mode"] == "vertices" else cv
    return {"phase": meta["phase"], "variant": meta["variant"],
            "velocity_mode": env["velocity_mode"], "n_lmis": int(meta["n_lmis"]),
            "gamma": float(meta["gamma"]), "certificate_max_eig": float(cert["max_eig"]),
            "certificate_passed": bool(cert["passed"]),
            "velocity_box_deg_s": math.degrees(max(meta["velocity"]["bound_rad_s"])),
            "velocity_box_max_eig": float(over_box["max_eig"]),
            "velocity_box_passed": bool(over_box["passed"]),
            "synthesis_s": float(meta["timings_s"]["total_s"])}


def max_velocity_row(frame, experiment: str, controller: str) -> dict:
    """The largest ``|dq_j|`` of a run (deg/s) and its joint."""
    dq = np.abs(_cols(frame, "dq"))
    k, j = np.unravel_index(int(np.argmax(dq)), dq.shape)
    return {"experiment": experiment, "controller": controller,
            "max_abs_dq_deg_s": math.degrees(float(dq[k, j])), "joint": int(j) + 1,
            "t_s": float(frame["t"].iloc[k])}


def section(designs: list[dict], runs: list[dict], velocities: list[dict]) -> str:
    """The report section (Markdown, starting with ``## ``)."""
    from replicate.core.markdown import markdown_table

    bound = max(d["velocity_box_deg_s"] for d in designs)
    vmax = max(v["max_abs_dq_deg_s"] for v in velocities)
    out = ["## Quasi-LPV certificate over the envelope the runs visit", "",
           "The stored quasi-LPV designs (`certified`) impose LMI (12) at every vertex of the "
           f"joint-velocity box |dq_j| <= {bound:g} deg/s (A-QLPV-3, exact since A is affine "
           "in dq); the paper's LMI count (`zero_velocity`, A at dq = 0) is kept as a "
           "labelled variant. Both are checked a posteriori over the velocity box "
           "(A-QLPV-11).", "",
           markdown_table(
               ["phase", "variant", "velocity in A", "LMIs", "gamma", "certificate (own "
                "envelope)", "max eig (12) over the velocity box", "certified over the box",
                "synthesis s"],
               [[d["phase"], d["variant"], d["velocity_mode"], d["n_lmis"], d["gamma"],
                 "pass" if d["certificate_passed"] else "FAIL", d["velocity_box_max_eig"],
                 "yes" if d["velocity_box_passed"] else "no", d["synthesis_s"]]
                for d in designs],
               formats={"gamma": ".4f", "max eig (12) over the velocity box": ".3g",
                        "synthesis s": ".1f"}), "",
           f"Largest joint velocity of the quasi-LPV runs: {vmax:.1f} deg/s (bound {bound:g} "
           "deg/s):", "",
           markdown_table(["experiment", "controller", "largest abs(dq), deg/s", "joint",
                           "at t, s"],
                          [[v["experiment"], v["controller"], v["max_abs_dq_deg_s"],
                            v["joint"], v["t_s"]] for v in velocities],
                          formats={"largest abs(dq), deg/s": ".1f", "at t, s": ".3f"}), "",
           "Fraction of the samples under quasi-LPV control outside the certified envelope "
           "(rho outside the design box, or a joint velocity outside the range A covered), "
           "with two further conditions of the certificate: abs(d rho/dt) beyond the rate "
           "bound, and LMI (12) violated at the state the arm is in (X(rho) of the design, "
           "A from M(q), C(q, dq) at the measured q, dq, the actual d rho/dt; A-QLPV-14):", "",
           markdown_table(
               ["experiment", "phase", "samples", "outside box", "velocity outside",
                "outside envelope", "rate beyond bound", "LMI (12) violated",
                "max eig (12)"],
               [[r["experiment"], r["phase"], r["samples"], r["fraction_outside_box"],
                 r["fraction_outside_velocity"], r["fraction_outside_envelope"],
                 r["fraction_outside_rate"], r["fraction_lmi_violated"], r["max_lmi_eig"]]
                for r in runs],
               formats={k: ".3f" for k in ("outside box", "velocity outside",
                                           "outside envelope", "rate beyond bound",
                                           "LMI (12) violated")} | {"max eig (12)": ".3g"}),
           ""]
    return "\n".join(out)
