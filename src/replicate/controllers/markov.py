"""Markov-jump H-infinity control of the UArm II (Section VII, after Costa & do Val 1996).

The arm's side of the design; the MJLS H-infinity solver itself is robot-agnostic and lives
in :mod:`replicate.theory.mjls` (LMI cross-checks: :mod:`~replicate.theory.mjls_lmi`).

1. **Markov model** (Section VII-A). The arm is linearized, eq. (35)-(36)
   (:mod:`replicate.arm.linearize`), at the eight points of Table III for the three phases
   AAA, APA_u and APA_l: 24 operation points, modes 1-8 AAA, 9-16 APA_u, 17-24 APA_l
   (mode = 8 * phase + point). Table III's point ``p = 1 + i1 + 2 i2 + 4 i3`` with
   ``i_j = 0`` for 5 deg and 1 for 15 deg.

   *Sign convention* (the printed one is inconsistent, notes section 2): the state is the
   joint-indexed tracking error of :mod:`replicate.arm.state`, ``x = [e1 e2 e3 de1 de2 de3]``
   with ``e = q - q^d``; the preliminary PD acts as ``tau = u - K_P e_c - K_D de_c``
   (stabilizing for the printed gains in all three phases); the performance output is
   ``z = [e; tau]``, i.e. ``C = [[I_c, 0], [-K]]`` and ``D = [0; I_3]``. Each phase's
   reduced model is discretized with a zero-order hold at ``Ts`` and embedded with zero
   rows and columns for the joints outside ``q_c`` (the paper's "lines and columns of
   zeros"), except that by default (``padding = "hold"``, as in the authors' toolbox data)
   those joints' own diagonal entries of ``A`` are 1, so their error is carried, not
   erased, across a jump. The passive joint's input column is zero and ``W = B`` (the
   disturbance enters as a torque, eq. (36)).

   The same code path builds the model of a fault in any joint (issue 15): the faulty
   joints are an argument (``faulty_joints``; joint 2 alone, the default, is the paper's 24
   modes; joints 1-3 the 56 modes of :data:`replicate.arm.faults.GENERAL_PHASES`), the
   phases are :func:`replicate.arm.faults.markov_phases` and their partitions
   :data:`replicate.arm.partition.GENERAL_PARTITIONS`; mode = 8 * phase index + point.

2. **Transition matrix** of the block form (37) and its generalisation:
   :mod:`replicate.arm.fault_transition` (checked and read by
   :mod:`replicate.theory.transition`).

3. **Synthesis** (:func:`synthesize`): the coupled Riccati equations of Section VII-B with a
   gamma bisection (:func:`replicate.theory.mjls.synthesize`), as a
   :class:`~replicate.theory.result.SynthesisResult`.

4. :func:`controller_from_gains` builds the sampled controller used by the simulator from
   a :class:`~replicate.core.io.Gains` object; :func:`mjls_from_gains` gives the stored
   design model; its independent LMI check is
   :func:`replicate.theory.mjls_lmi.lmi_check` with the symmetry :func:`mode_symmetry`.

Examples
--------
>>> import numpy as np
>>> operation_point(np.radians([12.0, 3.0, 18.0]), 10.0)   # i = (1, 0, 1) -> 1 + 1 + 4
6
>>> mode_of("APA_u", 6)
14
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from replicate.arm import model
from replicate.arm.faults import PAPER_FAULT_JOINTS, markov_mode, markov_phases
from replicate.arm.linearize import linearize
from replicate.arm.partition import GENERAL_PARTITIONS
from replicate.arm.state import error_state
from replicate.core.io import Gains
from replicate.core.vocabulary import OPERATION_POINTS, PHASES
from replicate.theory.mjls import MJLS, spectral_radius_L
from replicate.theory.mjls import synthesize as mjls_synthesize
from replicate.theory.result import SynthesisResult

__all__ = [
    "N_POINTS",
    "N_MODES",
    "CONVENTIONS",
    "MarkovModel",
    "RHO_L_MEANING",
    "mode_symmetry",
    "linearization_points",
    "operation_point",
    "mode_of",
    "check_params",
    "check_pd_gains",
    "build_markov_model",
    "synthesize",
    "MarkovController",
    "controller_from_gains",
    "mjls_from_gains",
]

N_POINTS = OPERATION_POINTS
N_MODES = len(PHASES) * N_POINTS
N_JOINTS = 3
N_STATE = 2 * N_JOINTS

CONVENTIONS = (
    "x = [q - q^d; dq - dq^d] (joint-indexed, 6 states; joints outside q_c: zero rows and "
    "columns in A, B, C, K except A's diagonal = 1 for padding = hold, 0 for zero); "
    "tau = u - K x with K = [K_P K_D] embedded for sign = consistent, -[K_P K_D] for "
    "sign = printed (rows: active joints, columns: q_c); "
    "x(k+1) = A x + B u + W w, z = C x + D u with z = [e_c; tau] (C = [[I_c, 0], [-K]], "
    "D = [0; I3]) for performance_output = torque, z = [e_c; u] (C = [[I_c, 0], [0]]) for "
    "input; W = disturbance_scale * B; u = F x at mode "
    "8 * phase + point (phase 0 AAA, 1 APA_u, 2 APA_l; point of Table III)."
)


RHO_L_MEANING = (
    "rho_L: r_sigma of the operator L of condition iii), built on A_i + B_i F_i + "
    "W_i G_i / gamma, the closed loop under the worst-case disturbance w = G x / gamma; "
    "rho_closed_loop: r_sigma of the actual closed loop A_i + B_i F_i (w = 0); "
    "rho_pd_only: r_sigma of A_i (u = 0, the preliminary PD alone)."
)


def mode_symmetry(n_phases: int = len(PHASES)) -> list[int]:
    """The symmetry of the ``8 n_phases`` modes (0-based permutation; default the 24 modes):
    Table III points ``p`` and ``p xor 1`` (only q1 differs) swapped in every phase.

    ``M`` does not depend on ``q1`` (Appendix), so the two points have the same model, and
    the transition matrix (37) (and its generalisation) treats the points of a phase
    alike; the LMI oracle uses it to halve its size
    (:func:`replicate.theory.mjls_lmi.lump`, which checks it).

    >>> mode_symmetry()[:4], mode_symmetry()[16:18], mode_symmetry(7)[54:]
    ([1, 0, 3, 2], [17, 16], [55, 54])
    """
    return [N_POINTS * (k // N_POINTS) + ((k % N_POINTS) ^ 1)
            for k in range(n_phases * N_POINTS)]


def linearization_points(points_deg) -> np.ndarray:
    """The eight linearization points of Table III, shape (8, 3), in rad.

    Point ``p = 1 + i1 + 2 i2 + 4 i3`` (row ``p - 1``) has ``q_j = points_deg[i_j]``.

    >>> np.degrees(linearization_points([5.0, 15.0]))[[0, 1, 2, 7]].round(1).tolist()
    [[5.0, 5.0, 5.0], [15.0, 5.0, 5.0], [5.0, 15.0, 5.0], [15.0, 15.0, 15.0]]
    """
    lo, hi = (float(v) for v in points_deg)
    pts = np.empty((N_POINTS, N_JOINTS))
    for p in range(N_POINTS):
        bits = [(p >> j) & 1 for j in range(N_JOINTS)]
        pts[p] = [hi if b else lo for b in bits]
    return np.radians(pts)


def operation_point(q, boundary_deg: float) -> int:
    """Table III point (1..8) of the area that holds the joint positions ``q`` (rad).

    Each joint is in area 1 (``i_j = 0``) when ``q_j < boundary`` and in area 2
    otherwise. Positions below 0 deg count as area 1 and above 20 deg as area 2: the
    nearest area (the paper's workspace map covers 0-20 deg only; A-MJ-7).
    """
    b = math.radians(boundary_deg)
    return 1 + sum((1 << j) for j in range(N_JOINTS) if q[j] >= b)


def mode_of(phase: str, point: int) -> int:
    """Markov mode (1..24) of a phase and a Table III point (1..8) in the paper's model
    (:func:`replicate.arm.faults.markov_mode` of its phases)."""
    return markov_mode(phase, point, PHASES)


def _matrix(value, key: str, shape: tuple[int, int]) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{key} = {value!r}: must be a numeric matrix") from exc
    if arr.shape != shape:
        raise ValueError(f"{key} = {value!r}: must be a {shape[0]}x{shape[1]} matrix")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{key} = {value!r}: entries must be finite")
    return arr


REQUIRED_KEYS = ("Ts", "points_deg", "area_boundary_deg", "gamma_bisection_tol",
                 "gamma_max", "riccati_tol", "riccati_max_iter", "pd_discretization",
                 "performance_output", "padding", "pd_gains", "sign", "disturbance_scale",
                 "reading")
"""Keys of the ``markov`` config slice (defaults: ``config/schema.yaml``)."""

CHOICES = {"pd_discretization": ("sampled", "continuous"),
           "performance_output": ("torque", "input"), "padding": ("hold", "zero"),
           "sign": ("consistent", "printed")}


def check_params(cfg: dict, phases=PHASES) -> dict:
    """Check the semantics of the validated ``markov`` config slice; return a copy.

    The schema (``config/schema.yaml``) gives the structure and the defaults; this adds the
    rules it cannot express (the area boundary between the two points, the shape of each
    phase's PD gains, for every phase of ``phases``) and names a missing key when the slice
    was written by hand.

    Raises
    ------
    ValueError
        Naming the key, the value and the rule.

    >>> from replicate.config import load_config
    >>> cfg = check_params(load_config()["markov"])
    >>> cfg["gamma_max"], cfg["pd_discretization"]
    (1000.0, 'sampled')
    """
    if not isinstance(cfg, dict):
        raise ValueError(f"markov = {cfg!r}: must be a mapping")
    missing = [k for k in REQUIRED_KEYS if k not in cfg]
    if missing:
        raise ValueError(f"markov: keys {missing} missing (the validated configuration "
                         "holds every key; see config/schema.yaml for the defaults)")
    out = dict(cfg)
    for key in ("Ts", "gamma_max", "riccati_tol", "gamma_bisection_tol", "disturbance_scale"):
        v = out[key]
        if isinstance(v, bool) or not isinstance(v, int | float) or not (
                math.isfinite(v) and v > 0):
            raise ValueError(f"markov.{key} = {v!r}: must be a finite number > 0")
        out[key] = float(v)
    if out["gamma_bisection_tol"] >= 1:
        raise ValueError(f"markov.gamma_bisection_tol = {out['gamma_bisection_tol']!r}: must "
                         "be < 1 (relative)")
    it = out["riccati_max_iter"]
    if isinstance(it, bool) or not isinstance(it, int) or it < 1:
        raise ValueError(f"markov.riccati_max_iter = {it!r}: must be an integer >= 1")
    pts = out["points_deg"]
    if (not isinstance(pts, list | tuple) or len(pts) != 2 or not all(
            isinstance(v, int | float) and math.isfinite(v) for v in pts) or not pts[0] < pts[1]):
        raise ValueError(f"markov.points_deg = {pts!r}: must be two increasing numbers")
    bnd = out["area_boundary_deg"]
    if not (isinstance(bnd, int | float) and pts[0] < bnd <= pts[1]):
        raise ValueError(f"markov.area_boundary_deg = {bnd!r}: must lie in ({pts[0]}, "
                         f"{pts[1]}] (between the two linearization points)")
    out["points_deg"], out["area_boundary_deg"] = [float(v) for v in pts], float(bnd)
    for key, allowed in CHOICES.items():
        if out[key] not in allowed:
            raise ValueError(f"markov.{key} = {out[key]!r}: must be one of {list(allowed)}")
    if not isinstance(out["reading"], str) or not out["reading"]:
        raise ValueError(f"markov.reading = {out['reading']!r}: must be a reading's name")
    out["pd_gains"] = check_pd_gains(out["pd_gains"], phases)
    return out


def check_pd_gains(gains, phases=PHASES, key: str = "markov.pd_gains") -> dict:
    """The preliminary PD gains ``{phase: {KP, KD}}`` of ``phases``, checked (each an
    ``n_active x n_controlled`` matrix of the phase's partition) and as lists.

    >>> check_pd_gains({"AAP_l": {"KP": [[1, 0], [0, 1], [0, 0]]}}, ["AAP_l"], "pd")
    Traceback (most recent call last):
    ...
    ValueError: pd.AAP_l.KP = [[1, 0], [0, 1], [0, 0]]: must be a 2x2 matrix
    """
    if not isinstance(gains, dict):
        raise ValueError(f"{key} = {gains!r}: must map {', '.join(phases)} to KP/KD")
    pd = {}
    for ph in phases:
        part = GENERAL_PARTITIONS[ph]
        shape = (len(part.active), len(part.controlled))
        entry = gains.get(ph)
        if not isinstance(entry, dict):
            raise ValueError(f"{key}.{ph} = {entry!r}: needs KP and KD")
        pd[ph] = {k: _matrix(entry.get(k), f"{key}.{ph}.{k}", shape).tolist()
                  for k in ("KP", "KD")}
    return pd


@dataclass(frozen=True)
class MarkovModel:
    """The N-mode model of Section VII-A (N = 24 for the paper) plus what the controller
    needs.

    Attributes
    ----------
    system : MJLS
        ``A, B, W, C, D, P`` of the design.
    K : ndarray, shape (N, 3, 6)
        Embedded preliminary PD gains ``[K_P K_D]`` (``tau = u - K x``).
    q_lin : ndarray, shape (N, 3)
        Linearization point of each mode in rad.
    phase_index, point : ndarray of int, shape (N,)
        Phase (index in ``phases``: 0 AAA, 1 APA_u, 2 APA_l for the paper) and Table III
        point (1..8) of each mode.
    phases : tuple of str
        The phases in mode order (:func:`replicate.arm.faults.markov_phases`).
    """

    system: MJLS
    K: np.ndarray
    q_lin: np.ndarray
    phase_index: np.ndarray
    point: np.ndarray
    Ts: float
    settings: dict = field(default_factory=dict)
    phases: tuple[str, ...] = PHASES


def _zoh(A: np.ndarray, B: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretization (scipy.signal.cont2discrete)."""
    from scipy.signal import cont2discrete

    n, m = B.shape
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(n), np.zeros((n, m))), Ts, method="zoh")
    return Ad, Bd


def build_markov_model(cfg: dict, P, params: model.ArmParameters,
                       faulty_joints=PAPER_FAULT_JOINTS) -> MarkovModel:
    """Linearize, discretize and embed the modes of Section VII-A (24 for the paper).

    Parameters
    ----------
    cfg : dict
        The ``markov`` config slice (checked with :func:`check_params`), with the PD gains
        of every phase of the model.
    P : array_like, shape (N, N)
        Transition matrix of eq. (37) (:mod:`replicate.arm.fault_transition`).
    params : ArmParameters
        Arm parameters (Table I).
    faulty_joints : sequence of int
        The joints that can fail: ``(2,)`` is the paper's model, eq. (37); ``(1, 2, 3)``
        the 56-mode general model (issue 15). The phases are
        :func:`replicate.arm.faults.markov_phases` of them.

    Returns
    -------
    MarkovModel

    Notes
    -----
    For ``pd_discretization = "sampled"`` (default) the open-loop reduced model is
    discretized with a ZOH and the PD is applied at the samples, ``A_i = A_d - B_d K``:
    the exact sampled-data model of ``tau(k) = u(k) - K x(k)`` held over a period. With
    ``"continuous"`` the printed order is followed: ``A~ = A - B K`` in continuous time,
    then ZOH. The 4 (APA) states are embedded at their joints' indices; for
    ``padding = "hold"`` the other joints' diagonal entries of ``A`` are 1 (their error
    and its rate are held while they are outside ``q_c``), for ``"zero"`` all their rows
    and columns are zero (the next state has them erased).

    Examples
    --------
    >>> from replicate.config import load_config
    >>> from replicate.arm.fault_transition import transition_from_blocks
    >>> mm = build_markov_model(load_config()["markov"], transition_from_blocks(),
    ...                         model.load_parameters())
    >>> mm.system.A.shape, mm.system.B.shape, int(mm.point[13]), int(mm.phase_index[13])
    ((24, 6, 6), (24, 6, 3), 6, 1)
    """
    phases = markov_phases(faulty_joints)
    cfg = check_params(cfg, phases)
    pts = linearization_points(cfg["points_deg"])
    modes = [_mode(GENERAL_PARTITIONS[ph], pts[p], cfg["pd_gains"][ph], cfg, params)
             for ph in phases for p in range(N_POINTS)]
    A, B, K, C, D = (np.stack(m) for m in zip(*modes, strict=True))
    # W = s B: the disturbance enters as a torque, eq. (36), scaled by disturbance_scale
    system = MJLS(A=A, B=B, W=cfg["disturbance_scale"] * B, C=C, D=D, P=P)
    n_ph = len(phases)
    return MarkovModel(system=system, K=K, q_lin=np.tile(pts, (n_ph, 1)),
                       phase_index=np.repeat(np.arange(n_ph), N_POINTS),
                       point=np.tile(np.arange(1, N_POINTS + 1), n_ph),
                       Ts=cfg["Ts"], settings=cfg, phases=phases)


def _mode(part, q0, pd: dict, cfg: dict, params) -> tuple[np.ndarray, ...]:
    """``A, B, K, C, D`` of one mode: the phase's linearization at ``q0``, sampled with a
    ZOH, with the preliminary PD, embedded in the joint-indexed 6-state model (A-MJ-1..3).

    ``K`` is the embedded gain of ``tau = u - K x``: ``[K_P K_D]`` for ``sign =
    "consistent"``, ``-[K_P K_D]`` for ``"printed"`` (the printed ``+M^-1 K_P`` of A~,
    A-MJ-1), so that the design model is the arm's linearization under the applied law.
    """
    c, a = list(part.controlled), list(part.active)
    idx = c + [N_JOINTS + j for j in c]  # joint-indexed embedding of x_c
    Kred = np.hstack((np.asarray(pd["KP"]), np.asarray(pd["KD"])))
    if cfg["sign"] == "printed":
        Kred = -Kred  # A~ = A + B [K_P K_D] (VII-A, printed): tau = u + [K_P K_D] x
    lin = linearize(part, q0, params)
    if cfg["pd_discretization"] == "sampled":
        Ad, Bd = _zoh(lin.A, lin.B, cfg["Ts"])
        Ared = Ad - Bd @ Kred
    else:
        Ared, Bd = _zoh(lin.A - lin.B @ Kred, lin.B, cfg["Ts"])
    A, B = np.zeros((N_STATE, N_STATE)), np.zeros((N_STATE, N_JOINTS))
    K, C = np.zeros((N_JOINTS, N_STATE)), np.zeros((N_STATE, N_STATE))
    D = np.zeros((N_STATE, N_JOINTS))
    A[np.ix_(idx, idx)] = Ared
    if cfg["padding"] == "hold":  # joints outside q_c keep e and de (A-MJ-3)
        out_idx = [k for k in range(N_STATE) if k not in idx]
        A[out_idx, out_idx] = 1.0
    B[np.ix_(idx, a)] = Bd
    K[np.ix_(a, idx)] = Kred
    C[c, c] = 1.0  # z_1 = e_c (positions of the controlled joints)
    if cfg["performance_output"] == "torque":
        C[N_JOINTS:, :] = -K  # z_2 = tau = u - K x
    D[N_JOINTS:, :] = np.eye(N_JOINTS)  # input: z_2 = u, C'D = 0 (VII-B normalisation)
    return A, B, K, C, D


class MarkovController:
    """Sampled Markov-jump controller ``tau = (F_mode - K_mode) x`` of one phase.

    The mode is ``8 * phase index + point`` with the point chosen from the *actual* joint
    positions (:func:`operation_point`); ``x = [q - q^d; dq - dq^d]``; ``u = F_mode x``
    and ``tau = u - K_mode x`` (preliminary PD, same convention as the design).

    Parameters
    ----------
    F, K : ndarray, shape (N, 3, 6)
        H-infinity gains and embedded PD gains (N = 8 x the number of phases).
    phase : str
        One of ``phases``: ``"AAA"``, ``"APA_u"`` or ``"APA_l"`` for the paper's design.
    boundary_deg : float
        Area boundary of :func:`operation_point`.
    phases : sequence of str
        The design's phases in mode order (default: the paper's three;
        :func:`replicate.arm.faults.markov_phases`).
    """

    def __init__(self, F, K, phase: str, boundary_deg: float, phases=PHASES) -> None:
        self.phases = tuple(phases)
        if phase not in self.phases:
            raise ValueError(f"phase = {phase!r}: expected one of {', '.join(self.phases)}")
        F = np.asarray(F, dtype=float)
        K = np.asarray(K, dtype=float)
        shape = (len(self.phases) * N_POINTS, N_JOINTS, N_STATE)
        if F.shape != shape or K.shape != F.shape:
            raise ValueError(f"Markov gains: F {F.shape} and K {K.shape} must be {shape}")
        self.phase = phase
        self.offset = self.phases.index(phase) * N_POINTS
        self._total = F - K  # tau = u - K x = (F - K) x
        self._boundary = math.radians(boundary_deg)
        self._mode = float("nan")

    def __call__(self, t, q, dq, ref) -> np.ndarray:
        b = self._boundary
        point = 1 + (q[0] >= b) + 2 * (q[1] >= b) + 4 * (q[2] >= b)
        mode = self.offset + int(point)
        self._mode = float(mode)
        return self._total[mode - 1] @ error_state(q, dq, ref.qd, ref.dqd)

    def info(self) -> dict[str, float]:
        """``{"mode": 1..n_modes}`` of the last call (NaN before the first)."""
        return {"mode": self._mode}


def controller_from_gains(gains: Gains, phase: str, arm=None) -> MarkovController:
    """Build the phase's controller from a Markov design's gains
    (``results/gains/markov/uarm2.parquet``, or the 56-mode ``uarm2_general.parquet``:
    the design's phases are its ``phase_order``), read by
    :func:`replicate.core.io.load_gains`.

    ``arm`` is accepted for the common controller interface and not used: the Markov-jump
    law is linear in the tracking error and needs no model.

    >>> controller_from_gains(Gains({"F": np.zeros((24, 3, 6))}, path="g.parquet"), "AAA")
    Traceback (most recent call last):
    ...
    ValueError: g.parquet: gains table has no 'K' entry (Markov gains?)
    """
    where = gains.path or "Markov gains"
    for key in ("F", "K"):
        if key not in gains:
            raise ValueError(f"{where}: gains table has no {key!r} entry (Markov gains?)")
    meta = gains.metadata
    if "area_boundary_deg" not in meta:
        raise ValueError(f"{where}: gains metadata has no 'area_boundary_deg'")
    return MarkovController(gains["F"], gains["K"], phase,
                            boundary_deg=float(meta["area_boundary_deg"]),
                            phases=meta.get("phase_order", PHASES))


def mjls_from_gains(gains) -> MJLS:
    """The design's MJLS ``A, B, W, C, D, P`` as stored in a Markov gains file (a
    :class:`~replicate.core.io.Gains` or a mapping of its matrices)."""
    return MJLS(A=gains["A"], B=gains["B"], W=gains["W"], C=gains["C"], D=gains["D"],
                P=gains["P"])


def synthesize(cfg: dict, P, arm: model.ArmParameters, *, faulty_joints=PAPER_FAULT_JOINTS,
               transition_source: str = "", arm_source: str = "") -> SynthesisResult:
    """The Markov-jump H-infinity design of Section VII: model, bisection, gains.

    Parameters
    ----------
    cfg : dict
        The validated ``markov`` config slice (with the PD gains of every phase).
    P : array_like, shape (N, N)
        Transition matrix of eq. (37) or its generalisation.
    arm : ArmParameters
        Table I.
    faulty_joints : sequence of int
        ``(2,)``: the paper's 24 modes (phase ``all``); ``(1, 2, 3)``: the 56-mode design
        of issue 15 (phase ``general``; the metadata add its phase order, partitions and
        ``n_modes``). See :func:`build_markov_model`.
    transition_source, arm_source : str
        Where ``P`` and ``arm`` were read from (recorded in the metadata).

    Notes
    -----
    The metadata hold three mean-square stability radii (A-MJ-9): ``rho_L``, condition
    iii)'s ``r_sigma(L)`` of ``A_i + B_i F_i + W_i G_i / gamma`` (the loop under the
    worst-case disturbance); ``rho_closed_loop``, ``r_sigma`` of the actual closed loop
    ``A_i + B_i F_i``; and ``rho_pd_only``, that of the preliminary PD alone (``u = 0``).

    Raises
    ------
    SynthesisError
        If ``gamma_max`` is infeasible (status, gamma and settings in the message).
    """
    t0 = time.perf_counter()
    mm = build_markov_model(cfg, P, arm, faulty_joints)
    cfg = mm.settings
    t_model = time.perf_counter() - t0
    res = mjls_synthesize(mm.system, gamma_tol=cfg["gamma_bisection_tol"],
                          gamma_max=cfg["gamma_max"], riccati_tol=cfg["riccati_tol"],
                          max_iter=cfg["riccati_max_iter"])
    res.info.setup_time_s = t_model
    gains, meta = _gains_and_metadata(mm, res, arm, transition_source, arm_source)
    paper = mm.phases == PHASES
    if not paper:
        meta.update(_general_metadata(mm.phases))
    return SynthesisResult("markovian", "all" if paper else "general", res.gamma, gains,
                           res.info, meta, design=(mm, res))


def _general_metadata(phases) -> dict:
    """The metadata a design of faults beyond joint 2 adds (issue 15): phase order, mode
    indexing, partitions and the number of modes."""
    return {
        "paper": "Siqueira & Terra 2004, Section VII, generalised to a fault in any joint "
                 "(issue 15)",
        "phase_order": list(phases),
        "configuration_index": {str(i): ph for i, ph in enumerate(phases)},
        "partitions": {ph: GENERAL_PARTITIONS[ph].label for ph in phases},
        "k_index": f"k = mode - 1 (mode = {N_POINTS} * phase index + point; phases "
                   f"{', '.join(phases)})",
        "n_modes": len(phases) * N_POINTS,
    }


def _gains_and_metadata(mm: MarkovModel, res, arm, transition_source: str,
                        arm_source: str) -> tuple[dict, dict]:
    """The tidy gains and the metadata of the Markov design (see :func:`synthesize`)."""
    cfg = mm.settings
    s = mm.system
    rho_pd = spectral_radius_L(s.A, s.P)  # u = 0: the preliminary PD alone
    gains = {
        "A": s.A, "B": s.B, "W": s.W, "C": s.C, "D": s.D,
        "F": res.F, "X": res.X, "K": mm.K, "Gw": res.G, "P": s.P,
        "gamma": res.gamma,
        "q_lin": mm.q_lin[:, None, :],
        "dq_lin": np.zeros_like(mm.q_lin)[:, None, :],  # Table III: linearized at rest
        "configuration": mm.phase_index.astype(float)[:, None, None],
        "point": mm.point.astype(float)[:, None, None],
    }
    meta = {
        "paper": "Siqueira & Terra 2004, Section VII",
        "solver": res.info.as_dict(),
        "rho_L": res.rho_L,
        "rho_L_meaning": RHO_L_MEANING,
        "rho_closed_loop": res.rho_closed_loop,
        "rho_pd_only": rho_pd,
        "gamma_lower": res.info.extra["gamma_lower"],
        "Ts": cfg["Ts"],
        "conventions": CONVENTIONS,
        "phase_order": list(PHASES),
        "configuration_index": {str(i): ph for i, ph in enumerate(PHASES)},
        "points_deg": cfg["points_deg"],
        "area_boundary_deg": cfg["area_boundary_deg"],
        "pd_discretization": cfg["pd_discretization"],
        "performance_output": cfg["performance_output"],
        "padding": cfg["padding"],
        "sign": cfg["sign"],
        "disturbance_scale": cfg["disturbance_scale"],
        "pd_gains": cfg["pd_gains"],
        # the reading's name (replicate.studies.markov_readings.readings)
        "reading": cfg["reading"],
        "transition_source": transition_source,
        "arm_source": arm_source,
        "arm_parameters": {k: list(getattr(arm, k)) for k in ("m", "I", "L", "lc", "F")},
        "k_index": "k = mode - 1 (modes 1-8 AAA, 9-16 APA_u, 17-24 APA_l)",
        "bisection": res.history,
    }
    return gains, meta
