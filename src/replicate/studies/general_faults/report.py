"""The result matrix and the report section of the general-fault study (issue 15).

One row per faulty joint x controller x brakes (the cases of
:data:`replicate.studies.general_faults.names.GENERAL_CASES`); a case without a design is a row with
``designed = False`` and the reason, not a missing row. Columns (A-GF-6):

* ``stable``: the run did not diverge and every speed is within the settle tolerance
  (5 deg/s) at the last sample -- possibly away from the set point;
* ``final_error_deg``: ``max_j |q_j - q^d_j|`` at the last sample;
* ``max_torque_Nm``: ``max |tau_j|`` over the run;
* ``energy_Nms``: Table IV's ``sum_j integral |tau_j| dt`` (:func:`replicate.paper.metrics.energy`);
* ``time_to_set_point_s``: the time after the fault from which every joint stays within
  the settle tolerance (1 deg) of its final set point (inf: never).

Examples
--------
>>> import pandas as pd
>>> t = [0.0, 1.0, 2.0, 3.0]
>>> df = pd.DataFrame({"t": t, **{f"q{j}": [0.0, 0.5, 1.0, 1.0] for j in (1, 2, 3)},
...                    **{f"qd{j}": [1.0] * 4 for j in (1, 2, 3)},
...                    **{f"dq{j}": [0.0] * 4 for j in (1, 2, 3)},
...                    **{f"tau{j}": [1.0, 0.0, 0.0, 0.0] for j in (1, 2, 3)}})
>>> m = run_metrics(df, {"diverged_at_s": None}, qf=[1.0, 1.0, 1.0], t_fault=0.5,
...                 band=0.01, speed_band=0.01)
>>> m["stable"], m["time_to_set_point_s"], m["energy_Nms"]
(True, 1.5, 3.0)
"""

from __future__ import annotations

import math

import numpy as np

from replicate.arm.faults import FAULT_JOINTS, FAULT_PHASES, GENERAL_PHASES, markov_mode
from replicate.core.vocabulary import AAA as AAA_PHASE
from replicate.core.vocabulary import OPERATION_POINTS, PHASE_GAINS
from replicate.paper.metrics import energy, settling_time
from replicate.studies.general_faults.names import (
    GENERAL_CASES,
    NOT_DESIGNED,
    SCENARIO_BASE,
    designed,
)

__all__ = ["MATRIX_COLUMNS", "run_metrics", "envelope_note", "result_matrix",
           "design_flags", "phase_wise_answer", "qlpv_design_lines",
           "phase_radii", "matrix_markdown", "markov_run_facts", "held_equilibrium", "section"]

MATRIX_COLUMNS = ("fault_joint", "controller", "brakes", "scenario", "designed", "stable",
                  "final_error_deg", "max_torque_Nm", "energy_Nms", "time_to_set_point_s",
                  "note", "outcome", "lock_time_s")
"""Columns of ``results/general_faults/matrix.csv`` (``outcome``, ``lock_time_s``: the run's
task outcome, A-LOCK-5; empty and NaN for a run not designed)."""


def run_metrics(df, meta: dict, qf, t_fault: float, band: float, speed_band: float) -> dict:
    """The matrix columns of one run (``band`` rad, ``speed_band`` rad/s; see module)."""
    t = df["t"].to_numpy(dtype=float)
    q = np.column_stack([df[f"q{j}"].to_numpy(dtype=float) for j in FAULT_JOINTS])
    qd = np.column_stack([df[f"qd{j}"].to_numpy(dtype=float) for j in FAULT_JOINTS])
    dq = np.column_stack([df[f"dq{j}"].to_numpy(dtype=float) for j in FAULT_JOINTS])
    tau = np.column_stack([df[f"tau{j}"].to_numpy(dtype=float) for j in FAULT_JOINTS])
    diverged = meta.get("diverged_at_s") is not None
    return {
        "stable": bool(not diverged and np.abs(dq[-1]).max() <= speed_band),
        "final_error_deg": float(np.degrees(np.abs(q[-1] - qd[-1]).max())),
        "max_torque_Nm": float(np.abs(tau).max()),
        "energy_Nms": float(energy(t, tau)),
        "time_to_set_point_s": float(settling_time(t, q - np.asarray(qf, dtype=float),
                                                   t0=t_fault, band=band)),
    }


def envelope_note(frame) -> str:
    """A quasi-LPV run's share of samples outside the certified envelope (the controller's
    ``lpv_outside_envelope`` column, A-QLPV-14); empty for other runs.

    >>> import pandas as pd
    >>> envelope_note(pd.DataFrame({"lpv_outside_envelope": [0.0, 1.0, 0.0, 0.0]}))
    'outside the certified envelope in 25.0% of the samples'
    """
    if "lpv_outside_envelope" not in frame:
        return ""
    share = float(np.nanmean(frame["lpv_outside_envelope"].to_numpy(dtype=float)))
    return f"outside the certified envelope in {100 * share:.1f}% of the samples"


def result_matrix(runs: dict, cfg: dict, design_notes: dict | None = None):
    """The matrix (pandas DataFrame, :data:`MATRIX_COLUMNS`) from ``{(joint, scenario,
    controller): (frame, metadata)}`` of the runs; ``cfg`` holds ``experiments``;
    ``design_notes`` maps ``(controller, joint)`` to a flag of its designs (e.g. a failed
    certificate), written into the note of that controller's rows."""
    import pandas as pd

    design_notes = design_notes or {}

    rows = []
    for joint, scenario, controller in GENERAL_CASES:
        exp = cfg["experiments"][SCENARIO_BASE[scenario]]
        row = {"fault_joint": joint, "controller": controller,
               "brakes": scenario == "brakes", "scenario": scenario,
               "designed": designed(controller, joint), "note": ""}
        if not row["designed"]:
            reasons = {NOT_DESIGNED[(controller, p)] for p in FAULT_PHASES[joint]
                       if (controller, p) in NOT_DESIGNED}
            row.update(stable=None, final_error_deg=math.nan, max_torque_Nm=math.nan,
                       energy_Nms=math.nan, time_to_set_point_s=math.nan,
                       note="; ".join(sorted(reasons)), outcome="", lock_time_s=math.nan)
        else:
            frame, meta = runs[(joint, scenario, controller)]
            row.update(run_metrics(frame, meta, np.radians(exp["qf_deg"]),
                                   float(exp["fault_time_s"]),
                                   math.radians(exp["settle_tol_deg"]),
                                   math.radians(exp["settle_tol_deg_s"])))
            phases = [e["phase"] for e in meta["events"]]
            notes = [design_notes.get((controller, joint), ""), envelope_note(frame)]
            if FAULT_PHASES[joint][1] not in phases:
                notes.insert(0, f"never left {FAULT_PHASES[joint][0]}: joint {joint} did not "
                                "reach its set point")
            if meta.get("diverged_at_s") is not None:
                notes.insert(0, f"diverged at {meta['diverged_at_s']:.2f} s")
            row["note"] = "; ".join(n for n in notes if n)
            row["outcome"] = meta.get("outcome", "")  # A-LOCK-5
            row["lock_time_s"] = float(meta.get("lock_time_s", math.nan))
        rows.append(row)
    return pd.DataFrame(rows, columns=list(MATRIX_COLUMNS))


def design_flags(qlpv_meta: dict) -> dict:
    """``{("quasi_lpv", joint): note}`` for each faulty joint with a quasi-LPV design of a
    new phase (``{phase: gains metadata}``) whose certificate failed (A-QLPV-11)."""
    out = {}
    for j in FAULT_JOINTS:
        bad = [f"{p} not certified (max eig {qlpv_meta[p]['certificate_max_eig']:.3g})"
               for p in FAULT_PHASES[j] if p in qlpv_meta
               and not qlpv_meta[p]["certificate_passed"]]
        if bad:
            out[(PHASE_GAINS[1], j)] = "; ".join(bad)
    return out


def qlpv_design_lines(qlpv_meta: dict) -> list[str]:
    """One line per quasi-LPV design of a new phase: rho, gamma, infimum, certificate, the
    LMI count and the time (from each gains file's metadata)."""
    out = []
    for p, m in qlpv_meta.items():
        cert = m["certificate"]
        out.append(
            f"- {p} ({m['partition']}, rho = [{', '.join(m['scheduling'])}]): gamma = "
            f"**{m['gamma']:.4g}** (X-N optimum {m['gamma_xn']:.4g}, infimum "
            f"{m['gamma_infimum']:.7f}); certificate "
            f"{'passed' if m['certificate_passed'] else '**FAILED**'} (max eig "
            f"{m['certificate_max_eig']:.3g} on {cert['n_points']} points); {m['n_lmis']} "
            f"LMIs ({m['velocity']['velocity_mode']} mode); {m['timings_s']['total_s']:.1f} s.")
    return out


def phase_wise_answer(matrix) -> list[str]:
    """Per phase-wise controller (VI-C): the faults and scenarios it kept stable and brought
    to the set point, and the ones it did not (from the matrix)."""
    out = []
    for c in PHASE_GAINS:
        rows = matrix[(matrix["controller"] == c) & matrix["designed"].astype(bool)]
        ok = [r for r in rows.to_dict("records")
              if r["stable"] and math.isfinite(r["time_to_set_point_s"])]
        bad = [r for r in rows.to_dict("records") if r not in ok]
        undesigned = matrix[(matrix["controller"] == c) & ~matrix["designed"].astype(bool)]

        def cases(rs):
            return ", ".join(f"joint {r['fault_joint']} {r['scenario'].replace('_', ' ')}"
                             for r in rs) or "none"

        out.append(f"- {c}: stable and at the set point in {len(ok)} of {len(rows)} runs "
                   f"(not: {cases(bad)}); cases without a design: {len(undesigned)}.")
    return out


def phase_radii(A, B, F) -> dict:
    """Per phase of the 56-mode design: the largest spectral radius over its eight modes
    of ``A_i + B_i F_i`` on the states of ``q_c`` (the closed loop if the chain stayed in
    that mode; the held joints' states add eigenvalues 1 that no input reaches)."""
    from replicate.arm.partition import GENERAL_PARTITIONS

    Acl = np.asarray(A) + np.asarray(B) @ np.asarray(F)
    out = {}
    for k, ph in enumerate(GENERAL_PHASES):
        c = list(GENERAL_PARTITIONS[ph].controlled)
        idx = c + [len(FAULT_JOINTS) + j for j in c]
        blk = Acl[k * OPERATION_POINTS:(k + 1) * OPERATION_POINTS][:, idx][:, :, idx]
        out[ph] = float(np.abs(np.linalg.eigvals(blk)).max())
    return out


def _fmt(v, digits=3) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "never" if math.isinf(v) else f"{v:.{digits}g}"
    return str(v)


def matrix_markdown(matrix) -> str:
    """The matrix as a Markdown table."""
    from replicate.core.markdown import markdown_table

    cols = [c for c in MATRIX_COLUMNS if c not in ("scenario", "designed")]
    rows = [[_fmt(r[c]) for c in cols] for r in matrix.to_dict("records")]
    return markdown_table(cols, rows)


def _equilibrium_text(j: int, eq: dict | None) -> str:
    if eq is None:
        return ""
    c = eq["controlled"]
    return (f" Computed reason: at the end the controller is in mode {eq['mode']}, where the "
            f"error of the held joint ({eq['held_error_deg'][0]:.1f} deg) is a state no "
            f"input reaches (eigenvalue 1) and the closed loop's fixed point of the "
            f"controlled errors e{c[0]}, e{c[1]} given it is "
            f"{eq['model_equilibrium_deg'][0]:.2f}, {eq['model_equilibrium_deg'][1]:.2f} deg; "
            f"the run's are {eq['run_error_deg'][0]:.2f}, {eq['run_error_deg'][1]:.2f} deg. "
            f"Joint {j} therefore never comes within the settle tolerance, the switch to the "
            "locked phase (where the held joint is controlled again) never happens, and the "
            "offset stays: the model's chain leaves the unlocked set with probability 0.2 per "
            "sample whatever the state, the arm only once the passive joint has arrived.")


def _markov_answer(matrix, radii: dict, check: dict, runs_info: dict,
                   equilibria: dict) -> list[str]:
    """The plain answer to the conclusion's claim, one sentence per faulty joint, from the
    Markovian rows of the matrix, the per-phase radii and the per-joint sub-model gammas."""
    mk = matrix[matrix["scenario"] == "markov"].set_index("fault_joint")
    syn = check["synthesis"]
    out = []
    for j in FAULT_JOINTS:
        r = mk.loc[j]
        unl, lck = FAULT_PHASES[j]
        reached = math.isfinite(r["time_to_set_point_s"])
        facts = (f"gamma of its own 24-mode model {syn[f'joint{j}']['gamma']:.4g}; largest "
                 f"per-mode radius on q_c {radii[unl]:.3f} ({unl}), {radii[lck]:.3f} ({lck}); "
                 f"{runs_info[j]}")
        if r["stable"] and reached:
            verdict = (f"**joint {j}: kept stable without brakes**, at the set point "
                       f"{r['time_to_set_point_s']:.2f} s after the fault (final error "
                       f"{r['final_error_deg']:.2f} deg)")
        elif r["stable"]:
            verdict = (f"**joint {j}: bounded, but not brought to the set point** (final error "
                       f"{r['final_error_deg']:.1f} deg; {r['note']})")
        else:
            verdict = (f"**joint {j}: not kept stable** (final error "
                       f"{r['final_error_deg']:.1f} deg; {r['note'] or 'still moving'})")
        out.append(f"- {verdict}; {facts}.{_equilibrium_text(j, equilibria.get(j))}")
    return out


# long: the section's text, number by number from the matrix and the check
def section(matrix, check: dict, radii: dict, runs_info: dict, equilibria: dict,
            figures: dict, qlpv_meta: dict) -> str:
    """The report section (Markdown, starting with ``## Title``); ``qlpv_meta`` holds the
    gains metadata of the quasi-LPV designs of the new phases."""
    c, syn = check["check"], check["synthesis"]
    lines = [
        "## A fault in any joint (the conclusion's general case)",
        "",
        "The paper's conclusion says the Markovian model, built for a fault of joint 2 only, "
        "\"can be easily extended to the general case where a fault can occur in any "
        "joint\". Built here (issue 15, `snakemake --cores 2 general_faults`; "
        "docs/assumptions.md A-GF-1..8): the 56-mode model (AAA plus, per faulty joint, its "
        "unlocked and locked sets at the Table III points; matrix "
        "`data/markov_transition_general.csv`, the paper's 0.10 fault probability shared "
        "equally by the joints), the game-theory and quasi-LPV designs of the new phases, "
        "and the VI-C and VII-C scenarios with the fault in each joint.",
        "",
        "### The 56-mode design",
        "",
        f"- gamma_min (coupled Riccati, bisection bracket [{c['gamma_lower']:.5g}, "
        f"{c['gamma_riccati']:.5g}]) = **{c['gamma_riccati']:.4g}**, against "
        f"{syn['24']['gamma']:.4g} for the paper's 24 modes.",
        f"- Independent LMI check: gamma = {c['gamma_lmi']:.5g} "
        f"({'on the exact lumped 28-mode reduction' if c['lumped'] else 'on all 56 modes'}, "
        f"{c['lmi_time_s']:.0f} s, status {c['lmi_status']}); inside the bracket: "
        f"{_fmt(c['bracketed'])}.",
        f"- Synthesis time, same process one after the other: 24 modes "
        f"{syn['24']['time_s']:.2f} s ({syn['24']['iterations']} Riccati iterations), 56 "
        f"modes {syn['56']['time_s']:.2f} s ({syn['56']['iterations']}): x"
        f"{syn['56']['time_s'] / syn['24']['time_s']:.1f} for x{56 / 24:.2f} modes.",
        "- gamma of each fault alone (AAA plus that joint's sets, the paper's matrix (37)): "
        + ", ".join(f"joint {j} {syn[f'joint{j}']['gamma']:.4g}" for j in FAULT_JOINTS)
        + " (joint 2 is the paper's model).",
        "",
        "### Quasi-LPV designs of the new phases",
        "",
        "Chosen by the rules of the paper's APA phases (A-GF-7); the velocity vertices "
        "(60 deg/s) and the other settings are the stored designs' (A-QLPV-3):",
        "",
        *qlpv_design_lines(qlpv_meta),
        "",
        "### Result matrix",
        "",
        "Rows: faulty joint x controller x brakes (VI-C: fault at 2.5 s, with brakes all joints "
        "locked for t_f = 1 s first; the Markovian rows are VII-C: fault at 4.0 s, no brakes). "
        "stable: no divergence and every speed within 5 deg/s at the end (possibly away from "
        "the set point); time_to_set_point_s: after the fault, "
        "every joint within 1 deg of its set point from then on. Joint 2 runs through the "
        "general code are the paper's runs sample for sample "
        "(tests/studies/general_faults/test_general_faults.py).",
        "",
        matrix_markdown(matrix),
        "",
        "### The phase-wise controllers (VI-C)",
        "",
        *phase_wise_answer(matrix),
        "",
        "### Does the Markovian approach extend \"easily\"?",
        "",
        *_markov_answer(matrix, radii, check, runs_info, equilibria),
        "",
        "In short: the model and the synthesis extend mechanically (the block structure "
        "(37) generalises, the coupled Riccati equations are solved for 56 modes in seconds, "
        "and the LMI oracle agrees), and every per-mode closed loop on q_c is stable (radii "
        "above). What does not carry over \"easily\" is the switching rule: the design "
        "assumes the chain jumps between the unlocked and locked sets at random, the arm "
        "stays unlocked until the passive joint has reached its set point, and in the "
        "unlocked mode the joint outside q_c is not controlled, so a passive joint that does "
        "not arrive at once can stay away for good (joint 1 here). Hypothesis, not computed "
        "here: a fault at a moment when the passive joint of a joint-2 or joint-3 fault is "
        "farther from its set point would end in the same kind of offset.",
        "",
        "Figures (joint positions, controllers overlaid): "
        + ", ".join(f"joint {j}: `{p}`" for j, p in figures.items()) + ".",
        "",
    ]
    return "\n".join(lines)


def markov_run_facts(frame, meta: dict, joint: int) -> str:
    """What the Markovian run of a fault of ``joint`` did: each joint's error at the fault,
    the time spent in the unlocked phase, whether it reached the locked one, each joint's
    final error and the largest final speed."""
    unl, lck = FAULT_PHASES[joint]
    ph = frame["phase"].astype(str).to_numpy()
    t = frame["t"].to_numpy(dtype=float)
    Ts = float(t[1] - t[0])
    k_fault = int(np.argmax(ph != AAA_PHASE))
    err = [[float(np.degrees(frame[f"q{j}"].iloc[k] - frame[f"qd{j}"].iloc[k]))
            for j in FAULT_JOINTS] for k in (k_fault, len(frame) - 1)]
    speed = max(abs(float(np.degrees(frame[f"dq{j}"].iloc[-1]))) for j in FAULT_JOINTS)
    t_unl = float(np.sum(ph == unl) * Ts)
    at_once = (f" (locked at once: joint {joint} was within the tolerance at the fault, the "
               f"{unl} modes were not used)") if t_unl == 0.0 else ""
    return ("errors at the fault " + ", ".join(f"{e:.2f}" for e in err[0]) + " deg; the run "
            f"spent {t_unl:.2f} s in {unl}{at_once}"
            + ("" if lck in set(ph) else f" and never reached {lck}")
            + "; final errors " + ", ".join(f"{e:.2f}" for e in err[1])
            + f" deg, largest final speed {speed:.2f} deg/s")


def held_equilibrium(mats: dict, frame, joint: int, boundary_deg: float) -> dict | None:
    """If the Markovian run of a fault of ``joint`` ends in the unlocked phase: the fixed
    point of that mode's closed loop ``x_c = Acl_cc x_c + Acl_ch x_h`` given the held
    joints' states ``x_h`` at the end of the run, beside the run's own ``x_c`` (deg). In the
    unlocked mode the held joint's error is an uncontrolled state (eigenvalue 1, A-MJ-3) and
    sets a nonzero equilibrium of the controlled errors; None if the run left the phase.
    ``boundary_deg`` is the design's area boundary (its gains metadata)."""
    from replicate.arm.partition import GENERAL_PARTITIONS
    from replicate.controllers.markov import operation_point

    unl = FAULT_PHASES[joint][0]
    last = frame.iloc[-1]
    if str(last["phase"]) != unl:
        return None
    q = np.array([last[f"q{j}"] for j in FAULT_JOINTS], dtype=float)
    qd = np.array([last[f"qd{j}"] for j in FAULT_JOINTS], dtype=float)
    dq = np.array([last[f"dq{j}"] for j in FAULT_JOINTS], dtype=float)
    point = operation_point(q, boundary_deg)  # the mode the controller used at the end
    k = markov_mode(unl, point) - 1  # 0-based mode of the 56-mode design
    Acl = mats["A"][k] + mats["B"][k] @ mats["F"][k]
    n = len(FAULT_JOINTS)
    c = list(GENERAL_PARTITIONS[unl].controlled)
    idx = c + [n + j for j in c]
    held = [i for i in range(2 * n) if i not in idx]
    x = np.r_[q - qd, dq]
    xc = np.linalg.solve(np.eye(len(idx)) - Acl[np.ix_(idx, idx)], Acl[np.ix_(idx, held)]
                         @ x[held])
    return {"mode": k + 1, "controlled": [j + 1 for j in c],
            "run_error_deg": np.degrees(x[idx][:len(c)]).tolist(),
            "model_equilibrium_deg": np.degrees(xc[:len(c)]).tolist(),
            "held_error_deg": np.degrees(x[held][:n - len(c)]).tolist()}
