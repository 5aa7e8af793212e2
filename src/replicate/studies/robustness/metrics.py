"""Per-plant metrics of a batched run (the columns of ``results/robustness/metrics.parquet``).

One row per plant of a :class:`replicate.simulation.batch.BatchResult`; the definitions (A-ROB-12):

==========================  ==============================================================
column                      definition
==========================  ==============================================================
``diverged``                the plant was flagged diverged (A-ROB-11); every metric below
                            is then NaN, by this rule and no other
``final_error_deg``         ``max_j |q_j(t_end) - qf_j|``, the experiment's set point (as
                            the pinned runs and A-CMP-7)
``rms_error_deg``           ``sqrt(mean_k mean_j (q_j(t_k) - q^d_j(t_k))^2)`` over every
                            sample and joint, the reference of the running phase
``settling_time_s``         :func:`replicate.paper.metrics.settling_time` of ``max_j |q_j -
                            qf_j|`` from t = 0 with the band ``settling_band_deg``; inf if
                            outside the band at the end
``energy_Nms``              :func:`replicate.paper.metrics.energy` (Table IV, A-CMP-1) of the
                            applied torque: saturated, quantized, delayed, zero on passive
                            and faulty joints
``max_torque_Nm``           ``max_{k,j} |tau_j(t_k)|`` of the applied torque
``max_torque_rate_Nm_s``    ``max_{k,j} |tau_j(t_{k+1}) - tau_j(t_k)| / Ts`` (applied)
``saturated_s``             time the *commanded* torque exceeds the actuator limit
                            ``V_max / alpha`` on some joint (whether or not saturation is
                            simulated): ``Ts`` times the number of such samples before
                            ``t_end``
``outside_box_s``           time the state is outside the controller's design region:
                            quasi-LPV scheduling box (A-QLPV-8), Markov Table III workspace
                            (A-MJ-7); 0 for the global game-theory law
==========================  ==============================================================

plus ``diverged_time_s`` (NaN if not diverged), ``diverged_joint`` (1-3, 0 if not) and
``diverged_reason``.

Examples
--------
>>> import numpy as np
>>> float(np.max(max_rate(np.array([[0.0], [1.0], [1.0], [0.0], [0.0]]), 0.5)))
2.0
"""

from __future__ import annotations

import math

import numpy as np

from replicate.core.vocabulary import ROBUSTNESS_METRICS
from replicate.paper.metrics import energy, settling_time

__all__ = ["ROBUSTNESS_METRICS", "DIVERGENCE_COLUMNS", "max_rate", "plant_metrics",
           "check_metrics"]

DIVERGENCE_COLUMNS = ("diverged_time_s", "diverged_joint", "diverged_reason")


def max_rate(tau: np.ndarray, Ts: float) -> np.ndarray:
    """``max_k |tau(k+1) - tau(k)| / Ts`` per column of an (n, m) signal."""
    return np.abs(np.diff(tau, axis=0)).max(axis=0) / Ts


def _one(t, q, qd, tau, sat, out, Ts, qf, band_deg) -> dict:
    """The metrics of one plant that did not diverge (arrays (n, 3) / (n,))."""
    err_f = np.degrees(q - qf)
    return {
        "final_error_deg": float(np.abs(err_f[-1]).max()),
        "rms_error_deg": float(np.sqrt(np.mean(np.degrees(q - qd) ** 2))),
        "settling_time_s": settling_time(t, err_f, 0.0, band_deg),
        "energy_Nms": energy(t, tau),
        "max_torque_Nm": float(np.abs(tau).max()),
        "max_torque_rate_Nm_s": float(max_rate(tau, Ts).max()),
        "saturated_s": float(Ts * np.count_nonzero(sat[:-1])),
        "outside_box_s": float(Ts * np.count_nonzero(out[:-1])),
    }


def plant_metrics(res, qf, band_deg: float):
    """The metrics table of a :class:`~replicate.simulation.batch.BatchResult` (one row per plant).

    ``qf`` is the experiment's set point (rad, 3), ``band_deg`` the settling band.
    """
    import pandas as pd

    qf = np.asarray(qf, dtype=float)
    rows = []
    for i in range(res.size):
        row = {"plant": int(res.ids[i]), "diverged": bool(res.diverged[i])}
        if res.diverged[i]:
            row.update({k: math.nan for k in ROBUSTNESS_METRICS if k != "diverged"})
        else:
            row.update(_one(res.t, res.q[:, i], res.qd[:, i], res.tau[:, i],
                            res.saturated[:, i], res.outside[:, i], res.Ts, qf, band_deg))
        row.update({"diverged_time_s": float(res.diverged_time[i]),
                    "diverged_joint": int(res.diverged_joint[i]),
                    "diverged_reason": res.diverged_reason[i]})
        rows.append(row)
    df = pd.DataFrame(rows, columns=["plant", *ROBUSTNESS_METRICS, *DIVERGENCE_COLUMNS])
    return check_metrics(df)


def check_metrics(df):
    """Raise if a metric is NaN for a plant that did not diverge; return ``df``."""
    cols = [c for c in ROBUSTNESS_METRICS if c != "diverged"]
    ok = df[~df["diverged"].astype(bool)]
    bad = ok[cols].isna().to_numpy()
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise FloatingPointError(f"metric {cols[c]} is NaN for plant {ok['plant'].iloc[r]}, "
                                 "which did not diverge")
    return df
