"""The readings of the Markov design side by side, and the account of the paper's gamma = 10.

For every reading (:mod:`replicate.studies.markov_readings.readings`) this module computes, from
its gains file, its LMI check and its VII-C run:

* the design numbers: gamma_min of the coupled Riccati bisection, the LMI optimum (the
  independent oracle), whether the paper's gamma is feasible, the W scale factor that would
  make gamma_min equal to the paper's value (gamma_min is proportional to the scale of W
  with the same controller) and the nearest constant of the setup to that factor;
* three mean-square stability radii: the closed loop ``A_i + B_i F_i``, the preliminary
  PD alone (``u = 0``) and condition iii)'s operator, which includes the worst-case
  disturbance;
* the VII-C numbers beside the paper's: positions at the fault, final error of the passive
  joint, max torque, torque rate after the fault and the Table IV energy, with the claims
  of Section VII-C evaluated on the reading's run (:mod:`replicate.paper.claims`).

Every number of the paper is read from ``data/reference`` (:mod:`replicate.paper.reference`).

Examples
--------
>>> c = setup_constants(0.02, 4.4)
>>> round(c["1/Ts"], 3), round(c["1/sqrt(Ts)"], 3), c["alpha"]
(50.0, 7.071, 4.4)
>>> nearest_constant(5.0, c)
('alpha', 4.4, -0.12)
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["setup_constants", "nearest_constant", "lmi_check",
           "design_numbers", "run_numbers", "closest_readings"]


def setup_constants(Ts: float, alpha: float) -> dict[str, float]:
    """Physical and numerical constants of the setup that could scale the disturbance:
    the sampling period (``w`` as a rate or a density), the motor constant ``V = alpha tau``
    of Section VI (``w`` in volts) and their simple combinations."""
    return {"1/Ts": 1 / Ts, "1/sqrt(Ts)": 1 / math.sqrt(Ts), "alpha": alpha,
            "alpha^2": alpha**2, "sqrt(alpha)": math.sqrt(alpha), "alpha/sqrt(Ts)":
            alpha / math.sqrt(Ts), "1/(alpha Ts)": 1 / (alpha * Ts)}


def nearest_constant(factor: float, constants: dict[str, float]) -> tuple[str, float, float]:
    """``(name, value, relative difference value / factor - 1)`` of the nearest constant
    (nearest on a log scale)."""
    name = min(constants, key=lambda k: abs(math.log(constants[k] / factor)))
    return name, constants[name], round(constants[name] / factor - 1, 4)


def lmi_check(gains, paper_gamma: float) -> dict:
    """The checks of one reading's design that need a solver (for its ``lmi.json``);
    ``gains`` is the reading's :class:`~replicate.core.io.Gains`.

    * ``gamma_lmi``: the LMI optimum (:func:`replicate.theory.mjls_lmi.lmi_check` with the
      mode symmetry of :func:`replicate.controllers.markov.mode_symmetry`);
    * ``paper_gamma_feasible``: the coupled Riccati conditions i)-iii) at the paper's gamma;
    * ``gamma_at_scaled_w``: gamma_min again with ``W`` scaled by
      ``paper_gamma / gamma_min`` (should be the paper's gamma: the proportionality).
    """
    from replicate.controllers.markov import mjls_from_gains, mode_symmetry
    from replicate.theory import mjls
    from replicate.theory.mjls_lmi import lmi_check as mjls_lmi_check

    meta = gains.metadata
    sys = mjls_from_gains(gains)
    gamma = float(np.asarray(gains["gamma"]).ravel()[0])
    lmi = mjls_lmi_check(sys, gamma, float(meta["gamma_lower"]), [mode_symmetry()],
                         what=f"reading {meta['reading']!r}")
    at_paper = mjls.coupled_riccati(sys, paper_gamma)
    scale = paper_gamma / gamma
    scaled = mjls.MJLS(A=sys.A, B=sys.B, W=scale * sys.W, C=sys.C, D=sys.D, P=sys.P)
    s = meta["solver"]["extra"]
    res = mjls.synthesize(scaled, gamma_tol=s["gamma_tol"], gamma_max=max(
        s["gamma_max"], 10 * paper_gamma), riccati_tol=s["riccati_tol"], max_iter=s["max_iter"])
    return {"reading": meta["reading"], "gamma_min": gamma,
            **{k: lmi[k] for k in ("gamma_lmi", "lmi_status", "lmi_margin", "lmi_time_s")},
            "paper_gamma": paper_gamma,
            "paper_gamma_feasible": bool(at_paper.feasible),
            "paper_gamma_status": at_paper.status, "w_scale": scale,
            "gamma_at_scaled_w": res.gamma, "gamma_lower_at_scaled_w":
            res.info.extra["gamma_lower"]}


def design_numbers(meta: dict, lmi: dict, constants: dict[str, float],
                   match_rtol: float) -> dict:
    """The design columns of one reading's row of the readings table."""
    name, value, rel = nearest_constant(lmi["w_scale"], constants)
    return {
        "gamma_min": meta["gamma"], "gamma_lower": meta["gamma_lower"],
        "gamma_lmi": lmi["gamma_lmi"],
        "lmi_rel_diff": lmi["gamma_min"] / lmi["gamma_lmi"] - 1,
        "paper_gamma": lmi["paper_gamma"],
        "paper_gamma_feasible": lmi["paper_gamma_feasible"],
        "w_scale_for_paper_gamma": lmi["w_scale"],
        "gamma_at_scaled_w": lmi["gamma_at_scaled_w"],
        "nearest_constant": name, "nearest_constant_value": value,
        "nearest_constant_rel_diff": rel, "constant_explains": abs(rel) <= match_rtol,
        "rho_closed_loop": meta["rho_closed_loop"], "rho_pd_only": meta["rho_pd_only"],
        "rho_L_condition_iii": meta["rho_L"],
    }


def _position_at(df, t: float) -> np.ndarray:
    """Joint positions in deg at time ``t`` (linear interpolation of the samples)."""
    tt = df["t"].to_numpy(dtype=float)
    return np.degrees([np.interp(t, tt, df[f"q{j}"].to_numpy(dtype=float)) for j in (1, 2, 3)])


def run_numbers(df, exp: dict, paper: dict, claims: list) -> dict:
    """The VII-C columns of one reading's row, beside the paper's.

    ``exp`` is the experiment's config (set point, faulty joint), ``paper`` the paper's
    numbers (``t_fault_s``, ``q_fault_deg``, ``energy_Nms``), ``claims`` the
    :class:`~replicate.paper.claims.ClaimResult` of the claims evaluated on this run.
    """
    from replicate.paper.metrics import energy, joint_columns

    q_fault = _position_at(df, paper["t_fault_s"])
    qf = np.asarray(exp["qf_deg"], dtype=float)
    err = np.abs(np.degrees(joint_columns(df, "q")[-1]) - qf)
    passive = int(exp["fault_joint"]) - 1
    tau = joint_columns(df, "tau")
    out = {f"q{j + 1}_at_fault_deg": float(q_fault[j]) for j in range(3)}
    out.update({
        "paper_q_at_fault_deg": paper["q_fault_deg"],
        "final_error_passive_deg": float(err[passive]),
        "final_error_max_deg": float(err.max()),
        "max_torque_Nm": float(np.abs(tau).max()),
        "energy_Nms": energy(df["t"].to_numpy(dtype=float), tau),
        "paper_energy_Nms": paper["energy_Nms"],
    })
    for c in claims:
        own = [v for inp, v, _ in c.values if inp.startswith(paper["run"])]
        out[f"{c.id}_{c.metric}"] = own[0] if own else math.nan
        out[f"{c.id}_verdict"] = c.verdict
    return out


def closest_readings(rows: list[dict], paper: dict) -> dict[str, str]:
    """Quantity -> the reading that comes closest to the paper on it (ties: all named)."""
    targets = {
        "positions at the fault": lambda r: max(abs(r[f"q{j}_at_fault_deg"]
                                                    - paper["q_fault_deg"]) for j in (1, 2, 3)),
        "final error of the passive joint": lambda r: r["final_error_passive_deg"],
        "energy": lambda r: abs(r["energy_Nms"] - paper["energy_Nms"]),
        "gamma": lambda r: abs(math.log(r["gamma_min"] / r["paper_gamma"])),
    }
    out = {}
    for what, dist in targets.items():
        d = [dist(r) for r in rows]
        best = min(d)
        out[what] = ", ".join(r["reading"] for r, x in zip(rows, d, strict=True)
                              if x <= best * (1 + 1e-9))
    return out
