"""Markov-jump H-infinity control of the UArm II (Section VII, after Costa & do Val 1996).

Pipeline
--------
1. **Markov model** (Section VII-A). The arm is linearized, eq. (35)-(36)
   (:mod:`replicate.linearize`), at the eight points of Table III for the three phases
   AAA, APA_u and APA_l: 24 operation points, modes 1-8 AAA, 9-16 APA_u, 17-24 APA_l
   (mode = 8 * phase + point). Table III's point ``p = 1 + i1 + 2 i2 + 4 i3`` with
   ``i_j = 0`` for 5 deg and 1 for 15 deg.

   *Sign convention* (the printed one is inconsistent, notes section 2): the state is
   joint-indexed, ``x = [e1 e2 e3 de1 de2 de3]`` with ``e = q - q^d``; the preliminary PD
   acts as ``tau = u - K_P e_c - K_D de_c`` (stabilizing for the printed gains in all
   three phases); the performance output is ``z = [e; tau]``, i.e. ``C = [[I_c, 0], [-K]]``
   and ``D = [0; I_3]``. Each phase's reduced model is discretized with a zero-order hold
   at ``Ts`` and embedded with zero rows and columns for the joints outside ``q_c`` (the
   paper's "lines and columns of zeros"), except that by default (``padding = "hold"``,
   as in the authors' toolbox data) those joints' own diagonal entries of ``A`` are 1, so
   their error is carried, not erased, across a jump. The passive joint's input column
   is zero and ``W = B`` (the disturbance enters as a torque, eq. (36)).

2. **Transition matrix** 𝒫 of the block form (37), read from
   ``data/markov_transition.csv`` and validated (:func:`validate_transition`).

3. **Coupled Riccati synthesis** (Section VII-B, conditions i)-iii)). For a fixed gamma,
   the coupled Riccati equation ii) is solved by value iteration ``X <- R(E(X))`` from
   ``X = 0``; condition i) is checked at every iterate, iii) ``r_sigma(L) < 1`` at the
   limit. Gamma is bisected to its minimum. The cross term ``C_i' D_i != 0`` is removed
   by ``u = v - (D'D)^-1 D'C x`` and the gain is mapped back; input directions with
   ``D_i n = 0`` must also have ``B_i n = 0`` (dead inputs, gain 0).

4. :func:`controller_from_gains` builds the sampled controller used by the simulator.

Examples
--------
>>> import numpy as np
>>> operation_point(np.radians([12.0, 3.0, 18.0]))   # i = (1, 0, 1) -> 1 + 1 + 4
6
>>> mode_of("APA_u", 6)
14
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from replicate import model
from replicate.controllers.base import SolverInfo, SynthesisError
from replicate.linearize import linearize
from replicate.partition import PHASES

__all__ = [
    "PHASE_ORDER",
    "N_POINTS",
    "N_MODES",
    "MJLS",
    "MarkovModel",
    "RiccatiOutcome",
    "MarkovHinfResult",
    "linearization_points",
    "operation_point",
    "mode_of",
    "check_params",
    "transition_from_blocks",
    "validate_transition",
    "read_transition",
    "write_transition",
    "build_markov_model",
    "coupled_riccati",
    "operator_L_matrix",
    "spectral_radius_L",
    "synthesize",
    "lmi_synthesis",
    "lmi_closed_loop_norm",
    "MarkovController",
    "controller_from_gains",
    "cli",
]

PHASE_ORDER = ("AAA", "APA_u", "APA_l")
"""Phases in mode order: modes 1-8, 9-16, 17-24."""
N_POINTS = 8
N_MODES = len(PHASE_ORDER) * N_POINTS
N_JOINTS = 3
N_STATE = 2 * N_JOINTS

DEFAULTS = {
    "points_deg": [5.0, 15.0],
    "area_boundary_deg": 10.0,
    "gamma_bisection_tol": 0.01,
    "gamma_max": 1000.0,
    "riccati_tol": 1e-10,
    "riccati_max_iter": 20000,
    "pd_discretization": "sampled",
    "performance_output": "torque",
    "padding": "hold",
}
"""Values used for optional ``markov`` config keys that are absent."""

CONVENTIONS = (
    "x = [q - q^d; dq - dq^d] (joint-indexed, 6 states; joints outside q_c: zero rows and "
    "columns in A, B, C, K except A's diagonal = 1 for padding = hold, 0 for zero); "
    "tau = u - K x with K = [K_P K_D] embedded (rows: active joints, columns: q_c); "
    "x(k+1) = A x + B u + W w, z = C x + D u with z = [e_c; tau] (C = [[I_c, 0], [-K]], "
    "D = [0; I3]) for performance_output = torque; W = B; u = F x at mode "
    "8 * phase + point (phase 0 AAA, 1 APA_u, 2 APA_l; point of Table III)."
)


# --- operation points --------------------------------------------------------------
def linearization_points(points_deg=(5.0, 15.0)) -> np.ndarray:
    """The eight linearization points of Table III, shape (8, 3), in rad.

    Point ``p = 1 + i1 + 2 i2 + 4 i3`` (row ``p - 1``) has ``q_j = points_deg[i_j]``.

    >>> np.degrees(linearization_points())[[0, 1, 2, 7]].round(1).tolist()
    [[5.0, 5.0, 5.0], [15.0, 5.0, 5.0], [5.0, 15.0, 5.0], [15.0, 15.0, 15.0]]
    """
    lo, hi = (float(v) for v in points_deg)
    pts = np.empty((N_POINTS, N_JOINTS))
    for p in range(N_POINTS):
        bits = [(p >> j) & 1 for j in range(N_JOINTS)]
        pts[p] = [hi if b else lo for b in bits]
    return np.radians(pts)


def operation_point(q, boundary_deg: float = 10.0) -> int:
    """Table III point (1..8) of the area that holds the joint positions ``q`` (rad).

    Each joint is in area 1 (``i_j = 0``) when ``q_j < boundary`` and in area 2
    otherwise. Positions below 0 deg count as area 1 and above 20 deg as area 2: the
    nearest area (the paper's workspace map covers 0-20 deg only; A-MJ-7).
    """
    b = math.radians(boundary_deg)
    return 1 + sum((1 << j) for j in range(N_JOINTS) if q[j] >= b)


def mode_of(phase: str, point: int) -> int:
    """Markov mode (1..24) of a phase and a Table III point (1..8)."""
    if phase not in PHASE_ORDER:
        raise ValueError(f"phase = {phase!r}: expected one of {', '.join(PHASE_ORDER)}")
    if not 1 <= int(point) <= N_POINTS:
        raise ValueError(f"point = {point!r}: operation points are 1..{N_POINTS}")
    return PHASE_ORDER.index(phase) * N_POINTS + int(point)


# --- configuration -----------------------------------------------------------------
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


def check_params(cfg: dict) -> dict:
    """Check the semantics of the ``markov`` config slice; return it with defaults filled.

    Raises
    ------
    ValueError
        Naming the key, the value and the rule.

    >>> cfg = check_params({"Ts": 0.02, "pd_gains": {
    ...     "AAA": {"KP": np.eye(3).tolist(), "KD": np.eye(3).tolist()},
    ...     "APA_u": {"KP": np.eye(2).tolist(), "KD": np.eye(2).tolist()},
    ...     "APA_l": {"KP": np.eye(2).tolist(), "KD": np.eye(2).tolist()}}})
    >>> cfg["gamma_max"], cfg["pd_discretization"]
    (1000.0, 'sampled')
    """
    if not isinstance(cfg, dict):
        raise ValueError(f"markov = {cfg!r}: must be a mapping")
    out = dict(DEFAULTS)
    out.update(cfg)

    def positive(key):
        v = out.get(key)
        if isinstance(v, bool) or not isinstance(v, int | float) or not (
            math.isfinite(v) and v > 0
        ):
            raise ValueError(f"markov.{key} = {v!r}: must be a finite number > 0")
        return float(v)

    out["Ts"] = positive("Ts")
    out["gamma_max"] = positive("gamma_max")
    out["riccati_tol"] = positive("riccati_tol")
    tol = positive("gamma_bisection_tol")
    if tol >= 1:
        raise ValueError(f"markov.gamma_bisection_tol = {tol!r}: must be < 1 (relative)")
    out["gamma_bisection_tol"] = tol
    it = out["riccati_max_iter"]
    if isinstance(it, bool) or not isinstance(it, int) or it < 1:
        raise ValueError(f"markov.riccati_max_iter = {it!r}: must be an integer >= 1")
    pts = out["points_deg"]
    if (
        not isinstance(pts, list | tuple)
        or len(pts) != 2
        or not all(isinstance(v, int | float) and math.isfinite(v) for v in pts)
        or not pts[0] < pts[1]
    ):
        raise ValueError(f"markov.points_deg = {pts!r}: must be two increasing numbers")
    out["points_deg"] = [float(v) for v in pts]
    bnd = out["area_boundary_deg"]
    if not (isinstance(bnd, int | float) and pts[0] < bnd <= pts[1]):
        raise ValueError(
            f"markov.area_boundary_deg = {bnd!r}: must lie in ({pts[0]}, {pts[1]}] "
            "(between the two linearization points)"
        )
    out["area_boundary_deg"] = float(bnd)
    if out["pd_discretization"] not in ("sampled", "continuous"):
        raise ValueError(
            f"markov.pd_discretization = {out['pd_discretization']!r}: must be 'sampled' "
            "or 'continuous'"
        )
    if out["performance_output"] not in ("torque", "input"):
        raise ValueError(
            f"markov.performance_output = {out['performance_output']!r}: must be 'torque' "
            "or 'input'"
        )
    if out["padding"] not in ("hold", "zero"):
        raise ValueError(
            f"markov.padding = {out['padding']!r}: must be 'hold' or 'zero'"
        )
    gains = out.get("pd_gains")
    if not isinstance(gains, dict):
        raise ValueError(f"markov.pd_gains = {gains!r}: must map AAA, APA_u, APA_l to KP/KD")
    pd = {}
    for ph in PHASE_ORDER:
        part = PHASES[ph]
        shape = (len(part.active), len(part.controlled))
        entry = gains.get(ph)
        if not isinstance(entry, dict):
            raise ValueError(f"markov.pd_gains.{ph} = {entry!r}: needs KP and KD")
        pd[ph] = {
            k: _matrix(entry.get(k), f"markov.pd_gains.{ph}.{k}", shape).tolist()
            for k in ("KP", "KD")
        }
    out["pd_gains"] = pd
    return out


# --- transition matrix -------------------------------------------------------------
def transition_from_blocks(
    aaa_diag: float = 0.27,
    aaa_off: float = 0.09,
    fault: float = 0.10,
    apa_diag: float = 0.24,
    apa_off: float = 0.08,
    switch: float = 0.20,
    n_points: int = N_POINTS,
) -> np.ndarray:
    """The 24x24 matrix of the block form (37) from its block values.

    Defaults: the CERob toolbox values (notes section 3). ``P_AAA`` has ``aaa_diag`` on
    its diagonal and ``aaa_off`` elsewhere, ``P_f = fault I``, ``P_APAu = P_APAl`` use
    ``apa_diag``/``apa_off``, ``P_s = switch I`` and ``P_0 = 0``.

    >>> P = transition_from_blocks()
    >>> P.shape, bool(np.allclose(P.sum(axis=1), 1.0))
    ((24, 24), True)
    """
    n = n_points
    eye = np.eye(n)
    full = np.ones((n, n))
    p_aaa = aaa_off * (full - eye) + aaa_diag * eye
    p_apa = apa_off * (full - eye) + apa_diag * eye
    zero = np.zeros((n, n))
    return np.block(
        [
            [p_aaa, fault * eye, zero],
            [zero, p_apa, switch * eye],
            [zero, switch * eye, p_apa],
        ]
    )


def validate_transition(P, n_modes: int | None = N_MODES, atol: float = 1e-9) -> np.ndarray:
    """Check a transition matrix: square (``n_modes``), entries >= 0, rows summing to 1.

    Raises
    ------
    ValueError
        Naming the offending shape, entry (row/column, 1-based) or row and its sum.

    >>> validate_transition([[0.5, 0.5], [0.2, 0.7]], n_modes=2)
    Traceback (most recent call last):
    ...
    ValueError: transition matrix row 2 sums to 0.9 (must be 1 within 1e-09)
    """
    try:
        P = np.asarray(P, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"transition matrix: not numeric ({exc})") from exc
    if P.ndim != 2 or P.shape[0] != P.shape[1]:
        raise ValueError(f"transition matrix shape {P.shape}: must be square")
    if n_modes is not None and P.shape != (n_modes, n_modes):
        raise ValueError(
            f"transition matrix shape {P.shape}: must be {n_modes}x{n_modes} (one row and "
            "column per Markov mode)"
        )
    bad = np.argwhere(~np.isfinite(P))
    if bad.size:
        i, j = bad[0]
        raise ValueError(
            f"transition matrix entry ({i + 1}, {j + 1}) = {float(P[i, j])!r}: not finite"
        )
    neg = np.argwhere(P < 0)
    if neg.size:
        i, j = neg[0]
        raise ValueError(
            f"transition matrix entry ({i + 1}, {j + 1}) = {float(P[i, j])!r}: probabilities must "
            "be >= 0"
        )
    sums = P.sum(axis=1)
    for i, s in enumerate(sums):
        if abs(s - 1.0) > atol:
            raise ValueError(
                f"transition matrix row {i + 1} sums to {s:.12g} (must be 1 within {atol:g})"
            )
    return P


def read_transition(path, n_modes: int | None = N_MODES) -> np.ndarray:
    """Read and validate ``data/markov_transition.csv``.

    The file has a header ``from_mode,1,2,...,N`` and one row per origin mode
    ``i, p_i1, ..., p_iN`` (modes numbered from 1).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: transition matrix file not found")
    with open(path, newline="") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].startswith("#")]
    if not rows or rows[0][0].strip() != "from_mode":
        raise ValueError(f"{path}: the header must start with 'from_mode'")
    header = [h.strip() for h in rows[0][1:]]
    n = len(header)
    if header != [str(j) for j in range(1, n + 1)]:
        raise ValueError(f"{path}: header columns must be 1..{n}, got {header!r}")
    body = rows[1:]
    labels = [r[0].strip() for r in body]
    if labels != [str(i) for i in range(1, len(body) + 1)]:
        raise ValueError(f"{path}: from_mode column must be 1..{len(body)}, got {labels!r}")
    P = np.empty((len(body), n))
    for i, r in enumerate(body):
        if len(r) != n + 1:
            raise ValueError(f"{path}: row {i + 1} has {len(r) - 1} probabilities, expected {n}")
        try:
            P[i] = [float(v) for v in r[1:]]
        except ValueError as exc:
            raise ValueError(f"{path}: row {i + 1} holds a non-number ({exc})") from exc
    try:
        return validate_transition(P, n_modes)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc


def write_transition(path, P) -> None:
    """Write a validated transition matrix in the format read by :func:`read_transition`."""
    P = validate_transition(P, None)
    n = P.shape[0]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["from_mode", *range(1, n + 1)])
        for i in range(n):
            w.writerow([i + 1, *(f"{v:.10g}" for v in P[i])])


# --- the Markov jump linear system -------------------------------------------------
@dataclass(frozen=True)
class MJLS:
    """Discrete-time Markov jump linear system of eq. (38).

    ``x(k+1) = A_i x + B_i u + W_i w``, ``z = C_i x + D_i u``, ``i = Theta(k)`` with
    transition matrix ``P``. Arrays are stacked over the modes (leading axis N).
    """

    A: np.ndarray
    B: np.ndarray
    W: np.ndarray
    C: np.ndarray
    D: np.ndarray
    P: np.ndarray

    def __post_init__(self) -> None:
        A, B, W, C, D = (np.asarray(getattr(self, k), dtype=float) for k in "ABWCD")
        if A.ndim != 3 or A.shape[1] != A.shape[2]:
            raise ValueError(f"MJLS: A must have shape (N, n, n), got {A.shape}")
        N, n = A.shape[0], A.shape[1]
        for key, arr in (("B", B), ("W", W), ("C", C), ("D", D)):
            if arr.ndim != 3 or arr.shape[0] != N:
                raise ValueError(f"MJLS: {key} must have shape (N={N}, ., .), got {arr.shape}")
        if B.shape[1] != n or W.shape[1] != n or C.shape[2] != n:
            raise ValueError("MJLS: B, W need n rows and C n columns")
        if D.shape[1] != C.shape[1] or D.shape[2] != B.shape[2]:
            raise ValueError(f"MJLS: D must have shape (N, {C.shape[1]}, {B.shape[2]})")
        for key, arr in (("A", A), ("B", B), ("W", W), ("C", C), ("D", D)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"MJLS: {key} holds non-finite entries")
            object.__setattr__(self, key, arr)
        object.__setattr__(self, "P", validate_transition(self.P, N))

    @property
    def N(self) -> int:
        """Number of modes."""
        return self.A.shape[0]

    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[1]


@dataclass(frozen=True)
class MarkovModel:
    """The 24-mode model of Section VII-A plus what the controller needs.

    Attributes
    ----------
    system : MJLS
        ``A, B, W, C, D, P`` of the design.
    K : ndarray, shape (24, 3, 6)
        Embedded preliminary PD gains ``[K_P K_D]`` (``tau = u - K x``).
    q_lin : ndarray, shape (24, 3)
        Linearization point of each mode in rad.
    phase_index, point : ndarray of int, shape (24,)
        Phase (0 AAA, 1 APA_u, 2 APA_l) and Table III point (1..8) of each mode.
    """

    system: MJLS
    K: np.ndarray
    q_lin: np.ndarray
    phase_index: np.ndarray
    point: np.ndarray
    Ts: float
    settings: dict = field(default_factory=dict)


def _zoh(A: np.ndarray, B: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretization (scipy.signal.cont2discrete)."""
    from scipy.signal import cont2discrete

    n, m = B.shape
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(n), np.zeros((n, m))), Ts, method="zoh")
    return Ad, Bd


def build_markov_model(
    cfg: dict, P, params: model.ArmParameters | None = None
) -> MarkovModel:
    """Linearize, discretize and embed the 24 modes of Section VII-A.

    Parameters
    ----------
    cfg : dict
        The ``markov`` config slice (checked with :func:`check_params`).
    P : array_like, shape (24, 24)
        Transition matrix of eq. (37).
    params : ArmParameters, optional
        Arm parameters (Table I by default).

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
    >>> import yaml
    >>> from replicate.model import data_dir
    >>> cfg = yaml.safe_load((data_dir().parent / "config" / "config.yaml").read_text())
    >>> mm = build_markov_model(cfg["markov"], transition_from_blocks())
    >>> mm.system.A.shape, mm.system.B.shape, int(mm.point[13]), int(mm.phase_index[13])
    ((24, 6, 6), (24, 6, 3), 6, 1)
    """
    cfg = check_params(cfg)
    Ts = cfg["Ts"]
    pts = linearization_points(cfg["points_deg"])
    A = np.zeros((N_MODES, N_STATE, N_STATE))
    B = np.zeros((N_MODES, N_STATE, N_JOINTS))
    C = np.zeros((N_MODES, N_STATE, N_STATE))
    D = np.zeros((N_MODES, N_STATE, N_JOINTS))
    K = np.zeros((N_MODES, N_JOINTS, N_STATE))
    q_lin = np.zeros((N_MODES, N_JOINTS))
    phase_index = np.zeros(N_MODES, dtype=int)
    point = np.zeros(N_MODES, dtype=int)
    for f, ph in enumerate(PHASE_ORDER):
        part = PHASES[ph]
        c, a = list(part.controlled), list(part.active)
        idx = c + [N_JOINTS + j for j in c]  # joint-indexed embedding of x_c
        Kred = np.hstack(
            (np.asarray(cfg["pd_gains"][ph]["KP"]), np.asarray(cfg["pd_gains"][ph]["KD"]))
        )
        for p in range(N_POINTS):
            i = f * N_POINTS + p
            lin = linearize(part, pts[p], params)
            if cfg["pd_discretization"] == "sampled":
                Ad, Bd = _zoh(lin.A, lin.B, Ts)
                Ared = Ad - Bd @ Kred
            else:
                Ared, Bd = _zoh(lin.A - lin.B @ Kred, lin.B, Ts)
            A[i][np.ix_(idx, idx)] = Ared
            if cfg["padding"] == "hold":  # joints outside q_c keep e and de (A-MJ-3)
                out_idx = [k for k in range(N_STATE) if k not in idx]
                A[i][out_idx, out_idx] = 1.0
            B[i][np.ix_(idx, a)] = Bd
            K[i][np.ix_(a, idx)] = Kred
            C[i][c, c] = 1.0  # z_1 = e_c (positions of the controlled joints)
            if cfg["performance_output"] == "torque":
                C[i][N_JOINTS:, :] = -K[i]  # z_2 = tau = u - K x
            D[i][N_JOINTS:, :] = np.eye(N_JOINTS)
            q_lin[i] = pts[p]
            phase_index[i] = f
            point[i] = p + 1
    system = MJLS(A=A, B=B, W=B.copy(), C=C, D=D, P=P)
    return MarkovModel(
        system=system,
        K=K,
        q_lin=q_lin,
        phase_index=phase_index,
        point=point,
        Ts=Ts,
        settings=cfg,
    )


# --- coupled Riccati equations (Section VII-B) ------------------------------------
@dataclass(frozen=True)
class _Prepared:
    """gamma-independent data: cross term removed, dead input directions regularized."""

    Abar: np.ndarray  # A - B R^-1 D'C
    Q: np.ndarray  # C'(I - D R^-1 D')C
    R: np.ndarray  # D'D (+ identity on dead directions)
    L: np.ndarray  # R^-1 D'C: u = v - L x
    dead: tuple[int, ...]  # number of dead input directions per mode


def _prepare(sys: MJLS, rtol: float = 1e-12) -> _Prepared:
    """Remove the cross term ``C'D`` and handle singular ``D'D`` (see module docstring).

    An input direction ``n`` with ``D_i n = 0`` is accepted only if ``B_i n = 0`` too (it
    acts on neither the state nor the output, e.g. the passive joint's torque when its
    D column is zero); it gets a unit fictitious weight, which is equivalent to removing
    it, and its gain comes out exactly 0. Otherwise ``ValueError``.
    """
    N = sys.N
    R = np.einsum("isa,isb->iab", sys.D, sys.D)
    Rfix = R.copy()
    dead = []
    for i in range(N):
        w, V = np.linalg.eigh(R[i])
        null = w <= rtol * max(1.0, float(w.max(initial=0.0)))
        if null.any():
            Nsp = V[:, null]
            leak = np.abs(sys.B[i] @ Nsp).max()
            scale = max(1.0, np.abs(sys.B[i]).max())
            if leak > 1e-10 * scale:
                raise ValueError(
                    f"mode {i + 1}: D_i'D_i is singular and an input direction with zero "
                    f"weight moves the state (|B_i n| = {leak:.3g}); give every input that "
                    "acts on the state a weight in D_i (the design needs D_i'D_i > 0 on "
                    "the inputs that matter)"
                )
            Rfix[i] = R[i] + Nsp @ Nsp.T
        dead.append(int(null.sum()))
    DtC = np.einsum("isa,isn->ian", sys.D, sys.C)
    L = np.linalg.solve(Rfix, DtC)
    Abar = sys.A - sys.B @ L
    CtC = np.einsum("isa,isb->iab", sys.C, sys.C)
    Q = CtC - np.einsum("ian,iam->inm", DtC, L)
    Q = 0.5 * (Q + Q.transpose(0, 2, 1))
    return _Prepared(Abar=Abar, Q=Q, R=Rfix, L=L, dead=tuple(dead))


def _expect(P: np.ndarray, X: np.ndarray) -> np.ndarray:
    """The operator ``E_i(X) = sum_j p_ij X_j``."""
    return np.tensordot(P, X, axes=(1, 0))


@dataclass
class RiccatiOutcome:
    """Result of the value iteration of condition ii) at one gamma.

    ``status`` is ``"converged"`` (and i), iii) and ``X >= 0`` hold), or one of
    ``"condition_i"``, ``"diverged"``, ``"max_iter"``, ``"not_stabilizing"``,
    ``"not_psd"``.
    """

    gamma: float
    status: str
    iterations: int
    X: np.ndarray
    F: np.ndarray | None = None  # gain of the original input u = F x
    G: np.ndarray | None = None  # worst-case disturbance gain, w = G x / gamma
    Acl: np.ndarray | None = None  # A + B F + W G / gamma (operator L of iii))
    cond_i_margin: float = float("nan")  # min eig of I - W'E(X)W / gamma^2
    residual: float = float("nan")  # max |X - R(E(X))| at the end

    @property
    def feasible(self) -> bool:
        return self.status == "converged"


def _gains(prep: _Prepared, sys: MJLS, gamma: float, E: np.ndarray):
    """Saddle-point gains ``[Fbar; G] = -S^-1 [B W/gamma]' E Abar`` and S, rhs."""
    m, r = sys.B.shape[2], sys.W.shape[2]
    Gm = np.concatenate((sys.B, sys.W / gamma), axis=2)
    N = sys.N
    J = np.zeros((N, m + r, m + r))
    J[:, :m, :m] = prep.R
    J[:, m:, m:] = -np.eye(r)
    GtE = Gm.transpose(0, 2, 1) @ E
    S = J + GtE @ Gm
    rhs = GtE @ prep.Abar
    Kgain = -np.linalg.solve(S, rhs)
    return Kgain[:, :m], Kgain[:, m:], rhs, Kgain


def _riccati_map(prep: _Prepared, sys: MJLS, gamma: float, E: np.ndarray) -> np.ndarray:
    """Right-hand side of condition ii) evaluated at ``E = E(X)``."""
    _, _, rhs, Kgain = _gains(prep, sys, gamma, E)
    Ab = prep.Abar
    Xn = prep.Q + Ab.transpose(0, 2, 1) @ E @ Ab + rhs.transpose(0, 2, 1) @ Kgain
    return 0.5 * (Xn + Xn.transpose(0, 2, 1))


def _cond_i_margin(sys: MJLS, gamma: float, E: np.ndarray) -> float:
    WtEW = sys.W.transpose(0, 2, 1) @ E @ sys.W
    r = sys.W.shape[2]
    return float(np.linalg.eigvalsh(np.eye(r) - WtEW / gamma**2).min())


def coupled_riccati(
    sys: MJLS,
    gamma: float,
    *,
    tol: float = 1e-10,
    max_iter: int = 20000,
    X0: np.ndarray | None = None,
    check_stability: bool = True,
    _prep: _Prepared | None = None,
) -> RiccatiOutcome:
    """Solve the coupled Riccati equation ii) at ``gamma`` by value iteration.

    ``X^{k+1}_i = R_i(E_i(X^k))`` from ``X^0 = 0`` (or a warm start ``X0`` that is a
    sub-solution, e.g. the solution at a larger gamma). The iterates are the values of
    the finite-horizon game and increase monotonically, so a violation of condition i)
    at an iterate is final. Stops when ``max|X^{k+1} - X^k| <= tol max(1, max|X|)``.

    Returns
    -------
    RiccatiOutcome
        With ``F`` mapped back to the original input (cross term restored).
    """
    if not (math.isfinite(gamma) and gamma > 0):
        raise ValueError(f"gamma = {gamma!r}: must be a finite number > 0")
    prep = _prep if _prep is not None else _prepare(sys)
    X = np.zeros_like(sys.A) if X0 is None else np.array(X0, dtype=float)
    status = "max_iter"
    it = 0
    for it in range(1, max_iter + 1):
        E = _expect(sys.P, X)
        margin = _cond_i_margin(sys, gamma, E)
        if margin <= 0:
            return RiccatiOutcome(gamma, "condition_i", it, X, cond_i_margin=margin)
        Xn = _riccati_map(prep, sys, gamma, E)
        scale = float(np.abs(Xn).max())
        if not math.isfinite(scale) or scale > 1e12:
            return RiccatiOutcome(gamma, "diverged", it, Xn)
        delta = float(np.abs(Xn - X).max())
        X = Xn
        if delta <= tol * max(1.0, scale):
            status = "converged"
            break
    E = _expect(sys.P, X)
    margin = _cond_i_margin(sys, gamma, E)
    Fbar, G, _, _ = _gains(prep, sys, gamma, E)
    Acl = prep.Abar + sys.B @ Fbar + sys.W @ G / gamma
    F = Fbar - prep.L
    residual = float(np.abs(X - _riccati_map(prep, sys, gamma, E)).max())
    out = RiccatiOutcome(gamma, status, it, X, F, G, Acl, margin, residual)
    if status != "converged":
        return out
    if margin <= 0:
        out.status = "condition_i"
    elif float(np.linalg.eigvalsh(X).min()) < -1e-9 * max(1.0, float(np.abs(X).max())):
        out.status = "not_psd"
    elif check_stability and not _mean_square_stable(Acl, sys.P, max_iter):
        out.status = "not_stabilizing"
    return out


# --- operator L of condition iii) ---------------------------------------------------
def operator_L_matrix(Acl: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Matrix of ``L_i(V) = Acl_i' E_i(V) Acl_i`` on ``H^n`` (row-major vec), N n^2 square.

    Block ``(i, j)`` is ``p_ij kron(Acl_i', Acl_i')``.
    """
    N, n = Acl.shape[0], Acl.shape[1]
    M = np.zeros((N * n * n, N * n * n))
    for i in range(N):
        k = np.kron(Acl[i].T, Acl[i].T)
        for j in range(N):
            if P[i, j] != 0.0:
                M[i * n * n : (i + 1) * n * n, j * n * n : (j + 1) * n * n] = P[i, j] * k
    return M


def _reduced_L(Acl: np.ndarray, P: np.ndarray, atol: float = 0.0) -> np.ndarray:
    """``L`` restricted to symmetric matrices on each mode's active coordinates.

    Coordinates ``(a, b)`` where column ``a`` or ``b`` of ``Acl_i`` is zero are zero rows
    of the Kronecker matrix; dropping them (and their columns) keeps every nonzero
    eigenvalue (block-triangular structure). The dominant eigenvalue of a positive
    operator has a symmetric PSD eigenvector, so the symmetric restriction keeps
    ``r_sigma(L)``. Size: ``sum_i n_i (n_i + 1) / 2`` (504 for the arm with hold
    padding, 328 with zero padding, instead of ``N n^2 = 864``).
    """
    N = Acl.shape[0]
    coords = []
    for i in range(N):
        act = np.flatnonzero(np.abs(Acl[i]).max(axis=0) > atol)
        coords.append([(a, b) for ii, a in enumerate(act) for b in act[ii:]])
    offs = np.cumsum([0] + [len(c) for c in coords])
    M = np.zeros((offs[-1], offs[-1]))
    for i in range(N):
        Ai = Acl[i]
        ra = np.array([a for a, _ in coords[i]], dtype=int)
        rb = np.array([b for _, b in coords[i]], dtype=int)
        for j in range(N):
            if P[i, j] == 0.0 or not coords[j]:
                continue
            ca = np.array([a for a, _ in coords[j]], dtype=int)
            cb = np.array([b for _, b in coords[j]], dtype=int)
            # L_i(V)_{ab} = sum_{cd} A[c,a] A[d,b] V[c,d]; V symmetric stored as c <= d
            blk = Ai[ca][:, ra].T * Ai[cb][:, rb].T
            off = ca != cb
            blk[:, off] += (Ai[cb][:, ra].T * Ai[ca][:, rb].T)[:, off]
            M[offs[i] : offs[i + 1], offs[j] : offs[j + 1]] = P[i, j] * blk
    return M


def _apply_L(Acl: np.ndarray, P: np.ndarray, V: np.ndarray) -> np.ndarray:
    """``L_i(V) = Acl_i' E_i(V) Acl_i`` for stacked ``V`` (N, n, n)."""
    return Acl.transpose(0, 2, 1) @ _expect(P, V) @ Acl


def spectral_radius_L(Acl: np.ndarray, P: np.ndarray, method: str = "arnoldi") -> float:
    """``r_sigma(L)`` of condition iii).

    ``method="arnoldi"`` (default) runs ARPACK on the operator applied with small
    batched products (the dominant eigenvalue of the positive operator L); it falls back
    to ``"dense"``: all eigenvalues of the reduced matrix of :func:`_reduced_L`.
    ``"kronecker"`` uses the full ``N n^2`` matrix of :func:`operator_L_matrix`.
    """
    Acl = np.asarray(Acl, dtype=float)
    P = np.asarray(P, dtype=float)
    if method == "arnoldi" and Acl.shape[0] * Acl.shape[1] ** 2 <= 64:
        method = "kronecker"  # tiny operator: ARPACK needs k < size - 1; dense is exact
    if method == "kronecker":
        return float(np.abs(np.linalg.eigvals(operator_L_matrix(Acl, P))).max())
    if method == "arnoldi":
        from scipy.sparse.linalg import ArpackError, ArpackNoConvergence, LinearOperator, eigs

        shape = Acl.shape[0], Acl.shape[1], Acl.shape[1]
        size = int(np.prod(shape))
        op = LinearOperator(
            (size, size),
            matvec=lambda v: _apply_L(Acl, P, np.reshape(v, shape)).ravel(),
            dtype=float,
        )
        try:
            vals = eigs(op, k=1, which="LM", v0=np.tile(np.eye(shape[1]), (shape[0], 1, 1))
                        .ravel(), return_eigenvectors=False, maxiter=10000, tol=1e-12)
            return float(np.abs(vals).max())
        except (ArpackNoConvergence, ArpackError):
            method = "dense"
    if method != "dense":
        raise ValueError(f"method = {method!r}: expected 'arnoldi', 'dense' or 'kronecker'")
    M = _reduced_L(Acl, P)
    if M.size == 0:
        return 0.0
    return float(np.abs(np.linalg.eigvals(M)).max())


def _mean_square_stable(Acl: np.ndarray, P: np.ndarray, max_iter: int = 20000) -> bool:
    """Certificate of ``r_sigma(L) < 1`` with small batched products only.

    Iterates ``V_k = L^k(I)``; as soon as ``V_k < I`` in every mode, ``Y = sum_{t<k}
    L^t(I) >= I`` satisfies ``L(Y) - Y = V_k - I < 0``, the coupled Lyapunov inequality,
    hence ``r_sigma(L) < 1``. If ``r_sigma(L) >= 1`` no such ``Y`` exists, so the test
    never passes; it gives up when ``V_k`` grows past 1e10 or after ``max_iter`` steps.
    """
    N, n = Acl.shape[0], Acl.shape[1]
    V = np.tile(np.eye(n), (N, 1, 1))
    for _ in range(max_iter):
        V = _apply_L(Acl, P, V)
        V = 0.5 * (V + V.transpose(0, 2, 1))
        top = float(np.linalg.eigvalsh(V).max())
        if top < 1.0:
            return True
        if not math.isfinite(top) or top > 1e10:
            return False
    return False


# --- gamma bisection ---------------------------------------------------------------
@dataclass
class MarkovHinfResult:
    """Outcome of :func:`synthesize`: gains at the smallest feasible gamma found."""

    F: np.ndarray
    X: np.ndarray
    G: np.ndarray
    gamma: float
    rho_L: float
    cond_i_margin: float
    info: SolverInfo
    history: list = field(default_factory=list)


def synthesize(
    sys: MJLS,
    *,
    gamma_tol: float = 0.01,
    gamma_max: float = 1000.0,
    riccati_tol: float = 1e-10,
    max_iter: int = 20000,
) -> MarkovHinfResult:
    """Minimum-gamma Markov-jump H-infinity state feedback by bisection on gamma.

    At each trial gamma the coupled Riccati equation ii) is solved by
    :func:`coupled_riccati` (warm-started from the solution at the current upper
    bound); the trial is feasible when the iteration converges and i), iii) hold. The
    bisection (geometric) stops when ``hi - lo <= gamma_tol * hi``; the gains are those
    at ``hi``.

    Raises
    ------
    SynthesisError
        If ``gamma_max`` itself is infeasible (status, gamma and settings in the message).

    Examples
    --------
    A scalar unstable plant ``x+ = 1.2 x + u + w``, ``z = [x; u]`` (the LMI optimum of
    :func:`lmi_synthesis` is 1.56205; the bisection brackets it):

    >>> s = MJLS(A=[[[1.2]]], B=[[[1.0]]], W=[[[1.0]]], C=[[[1.0], [0.0]]],
    ...          D=[[[0.0], [1.0]]], P=[[1.0]])
    >>> res = synthesize(s, gamma_tol=1e-4)
    >>> res.info.extra["gamma_lower"] < 1.56205 < res.gamma, bool(res.rho_L < 1)
    (True, True)
    """
    settings = {
        "gamma_tol": gamma_tol,
        "gamma_max": gamma_max,
        "riccati_tol": riccati_tol,
        "max_iter": max_iter,
    }
    t0 = time.perf_counter()
    prep = _prepare(sys)
    history = []
    total_iter = 0

    def trial(g, X0):
        nonlocal total_iter
        out = coupled_riccati(sys, g, tol=riccati_tol, max_iter=max_iter, X0=X0, _prep=prep)
        total_iter += out.iterations
        history.append({"gamma": g, "status": out.status, "iterations": out.iterations})
        return out

    best = trial(gamma_max, None)
    if not best.feasible:
        raise SynthesisError(
            f"Markov H-infinity synthesis: status {best.status!r} after {best.iterations} "
            f"iterations at gamma = gamma_max = {gamma_max:g}; settings {settings}"
        )
    hi, lo = gamma_max, 0.0
    while hi - lo > gamma_tol * hi:
        mid = math.sqrt(lo * hi) if lo > 0 else hi / 4.0
        out = trial(mid, best.X)
        if out.feasible:
            hi, best = mid, out
        else:
            lo = mid
    rho = spectral_radius_L(best.Acl, sys.P)
    elapsed = time.perf_counter() - t0
    if not rho < 1.0:  # pragma: no cover - the bisection only keeps stabilizing trials
        raise SynthesisError(
            f"Markov H-infinity synthesis: r_sigma(L) = {rho:.6g} >= 1 at gamma = {hi:g}; "
            f"settings {settings}"
        )
    info = SolverInfo(
        solver="coupled-riccati value iteration + gamma bisection",
        status="optimal",
        iterations=total_iter,
        solve_time_s=elapsed,
        extra={
            "gamma_lower": lo,
            "bisection_steps": len(history),
            "iterations_final": best.iterations,
            "residual": best.residual,
            "rho_L": rho,
            "cond_i_margin": best.cond_i_margin,
            "dead_inputs_per_mode": list(prep.dead),
            **settings,
        },
    )
    return MarkovHinfResult(
        F=best.F,
        X=best.X,
        G=best.G,
        gamma=hi,
        rho_L=rho,
        cond_i_margin=best.cond_i_margin,
        info=info,
        history=history,
    )


# --- independent check: LMIs (bounded-real lemma for MJLS) -------------------------
def _solve_quietly(prob, solver: str) -> None:
    """Solve a cvxpy problem; an "inaccurate" outcome is reported in ``prob.status``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        prob.solve(solver=_lmi_solver(solver))


def _lmi_solver(solver: str):
    import cvxpy as cp

    return getattr(cp, solver)


def lmi_synthesis(
    sys: MJLS, gamma: float | None = None, *, solver: str = "CLARABEL", eps: float = 1e-7
) -> dict:
    """State-feedback H-infinity synthesis LMIs for the MJLS (independent of the Riccati).

    With ``Q_i = P_i^-1`` and ``L_i = F_i Q_i``, ``||Z|| < gamma`` holds for
    ``u = F_i x`` iff for every mode i (Schur complement of the bounded-real lemma)::

        [ Q_i        0        *                                *        ]
        [ 0          g I      *                                *        ]  >  0
        [ sqrt(p_ij)(A_i Q_i + B_i L_i)  sqrt(p_ij) W_i  diag_j(Q_j)  0 ]
        [ C_i Q_i + D_i L_i  0  0                              I        ]

    (``j`` over the modes with ``p_ij > 0``, ``g = gamma^2``). With ``gamma=None``, ``g``
    is minimized.

    Returns
    -------
    dict
        ``status`` (cvxpy status), ``feasible`` (bool), ``gamma`` (optimal or given),
        ``F`` (N, m, n) or None, ``solve_time_s``, ``setup_time_s``.
    """
    import cvxpy as cp

    t0 = time.perf_counter()
    N, n, m, r = sys.N, sys.n, sys.B.shape[2], sys.W.shape[2]
    s = sys.C.shape[1]
    Qv = [cp.Variable((n, n), symmetric=True) for _ in range(N)]
    Lv = [cp.Variable((m, n)) for _ in range(N)]
    g = cp.Variable() if gamma is None else None
    gval = g if g is not None else float(gamma) ** 2
    cons = []
    for i in range(N):
        js = [j for j in range(N) if sys.P[i, j] > 0]
        AQ = sys.A[i] @ Qv[i] + sys.B[i] @ Lv[i]
        CQ = sys.C[i] @ Qv[i] + sys.D[i] @ Lv[i]
        k = len(js)
        rows = []
        # column blocks: [x (n), w (r), next states (k n), z (s)]
        top = [Qv[i], np.zeros((n, r))]
        top += [math.sqrt(sys.P[i, j]) * AQ.T for j in js]
        top += [CQ.T]
        rows.append(top)
        mid = [np.zeros((r, n)), gval * np.eye(r)]
        mid += [math.sqrt(sys.P[i, j]) * sys.W[i].T for j in js]
        mid += [np.zeros((r, s))]
        rows.append(mid)
        for a, j in enumerate(js):
            row = [math.sqrt(sys.P[i, j]) * AQ, math.sqrt(sys.P[i, j]) * sys.W[i]]
            row += [Qv[j] if b == a else np.zeros((n, n)) for b in range(k)]
            row += [np.zeros((n, s))]
            rows.append(row)
        rows.append([CQ, np.zeros((s, r))] + [np.zeros((s, n))] * k + [np.eye(s)])
        Mi = cp.bmat(rows)
        size = n + r + k * n + s
        cons.append(0.5 * (Mi + Mi.T) >> eps * np.eye(size))
        cons.append(Qv[i] >> eps * np.eye(n))
    obj = cp.Minimize(g) if g is not None else cp.Minimize(0)
    prob = cp.Problem(obj, cons)
    t1 = time.perf_counter()
    try:
        _solve_quietly(prob, solver)
    except cp.error.SolverError as exc:
        return {"status": f"solver_error: {exc}", "feasible": False, "gamma": gamma, "F": None,
                "solve_time_s": time.perf_counter() - t1, "setup_time_s": t1 - t0}
    t2 = time.perf_counter()
    ok = prob.status in ("optimal", "optimal_inaccurate")
    F = None
    gam = gamma
    if ok:
        F = np.array([Lv[i].value @ np.linalg.inv(Qv[i].value) for i in range(N)])
        if g is not None:
            gam = math.sqrt(max(float(g.value), 0.0))
    return {"status": prob.status, "feasible": ok, "gamma": gam, "F": F,
            "solve_time_s": t2 - t1, "setup_time_s": t1 - t0}


def lmi_closed_loop_norm(sys: MJLS, F, *, solver: str = "CLARABEL", eps: float = 1e-9) -> dict:
    """H-infinity norm of the closed loop ``u = F_i x`` by the MJLS bounded-real lemma.

    Minimizes ``g = gamma^2`` subject to, for every mode i, ``P_i > 0`` and::

        [ P_i - Acl' E_i(P) Acl - Ccl' Ccl      -Acl' E_i(P) W      ]
        [ -W' E_i(P) Acl                        g I - W' E_i(P) W   ]  > 0

    with ``Acl = A_i + B_i F_i``, ``Ccl = C_i + D_i F_i``.

    Returns
    -------
    dict
        ``status``, ``gamma`` (the norm, or None), ``solve_time_s``.
    """
    import cvxpy as cp

    F = np.asarray(F, dtype=float)
    N, n, r = sys.N, sys.n, sys.W.shape[2]
    Pv = [cp.Variable((n, n), symmetric=True) for _ in range(N)]
    g = cp.Variable()
    cons = []
    for i in range(N):
        Acl = sys.A[i] + sys.B[i] @ F[i]
        Ccl = sys.C[i] + sys.D[i] @ F[i]
        Ei = sum(sys.P[i, j] * Pv[j] for j in range(N) if sys.P[i, j] > 0)
        W = sys.W[i]
        blk = cp.bmat(
            [
                [Pv[i] - Acl.T @ Ei @ Acl - Ccl.T @ Ccl, -Acl.T @ Ei @ W],
                [-W.T @ Ei @ Acl, g * np.eye(r) - W.T @ Ei @ W],
            ]
        )
        cons.append(0.5 * (blk + blk.T) >> eps * np.eye(n + r))
        cons.append(Pv[i] >> eps * np.eye(n))
    prob = cp.Problem(cp.Minimize(g), cons)
    t1 = time.perf_counter()
    try:
        _solve_quietly(prob, solver)
    except cp.error.SolverError as exc:
        return {"status": f"solver_error: {exc}", "gamma": None,
                "solve_time_s": time.perf_counter() - t1}
    ok = prob.status in ("optimal", "optimal_inaccurate")
    return {
        "status": prob.status,
        "gamma": math.sqrt(max(float(g.value), 0.0)) if ok else None,
        "solve_time_s": time.perf_counter() - t1,
    }


# --- controller ---------------------------------------------------------------------
class MarkovController:
    """Sampled Markov-jump controller ``tau = (F_mode - K_mode) x`` of one phase.

    The mode is ``8 * phase + point`` with the point chosen from the *actual* joint
    positions (:func:`operation_point`); ``x = [q - q^d; dq - dq^d]``; ``u = F_mode x``
    and ``tau = u - K_mode x`` (preliminary PD, same convention as the design).

    Parameters
    ----------
    F, K : ndarray, shape (24, 3, 6)
        H-infinity gains and embedded PD gains.
    phase : str
        ``"AAA"``, ``"APA_u"`` or ``"APA_l"``.
    boundary_deg : float
        Area boundary of :func:`operation_point`.
    """

    def __init__(self, F, K, phase: str, boundary_deg: float = 10.0) -> None:
        if phase not in PHASE_ORDER:
            raise ValueError(f"phase = {phase!r}: expected one of {', '.join(PHASE_ORDER)}")
        F = np.asarray(F, dtype=float)
        K = np.asarray(K, dtype=float)
        if F.shape != (N_MODES, N_JOINTS, N_STATE) or K.shape != F.shape:
            raise ValueError(
                f"Markov gains: F {F.shape} and K {K.shape} must be ({N_MODES}, 3, 6)"
            )
        self.phase = phase
        self.offset = PHASE_ORDER.index(phase) * N_POINTS
        self._total = F - K  # tau = u - K x = (F - K) x
        self._boundary = math.radians(boundary_deg)
        self._mode = float("nan")
        self._x = np.empty(N_STATE)

    def __call__(self, t, q, dq, ref) -> np.ndarray:
        b = self._boundary
        point = 1 + (q[0] >= b) + 2 * (q[1] >= b) + 4 * (q[2] >= b)
        mode = self.offset + int(point)
        x = self._x
        x[:N_JOINTS] = q
        x[:N_JOINTS] -= ref.qd
        x[N_JOINTS:] = dq
        x[N_JOINTS:] -= ref.dqd
        self._mode = float(mode)
        return self._total[mode - 1] @ x

    def info(self) -> dict[str, float]:
        """``{"mode": 1..24}`` of the last call (NaN before the first)."""
        return {"mode": self._mode}


def controller_from_gains(path, phase: str) -> MarkovController:
    """Build the phase's controller from ``results/gains/markov/uarm2.parquet``.

    >>> controller_from_gains("missing.parquet", "AAA")
    Traceback (most recent call last):
    ...
    FileNotFoundError: missing.parquet: parquet input not found
    """
    from replicate.io import read_gains

    mats, meta = read_gains(path)
    for key in ("F", "K"):
        if key not in mats:
            raise ValueError(f"{path}: gains table has no {key!r} entry (Markov gains?)")
    boundary = float(meta.get("area_boundary_deg", DEFAULTS["area_boundary_deg"]))
    return MarkovController(mats["F"], mats["K"], phase, boundary_deg=boundary)


# --- command line -------------------------------------------------------------------
def cli(argv: list[str]) -> int:
    """``python -m replicate synth-markov --params JSON --transition CSV --out PARQUET``."""
    from replicate.io import write_gains

    ap = argparse.ArgumentParser(prog="python -m replicate synth-markov",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--params", required=True, help="JSON of config['markov']")
    ap.add_argument("--transition", required=True, help="transition matrix CSV")
    ap.add_argument("--out", required=True, help="output gains parquet")
    args = ap.parse_args(argv)
    try:
        raw = json.loads(args.params)
    except json.JSONDecodeError as exc:
        raise ValueError(f"--params: not valid JSON ({exc})") from exc
    cfg = check_params(raw)
    P = read_transition(args.transition)
    t0 = time.perf_counter()
    mm = build_markov_model(cfg, P)
    t_model = time.perf_counter() - t0
    res = synthesize(
        mm.system,
        gamma_tol=cfg["gamma_bisection_tol"],
        gamma_max=cfg["gamma_max"],
        riccati_tol=cfg["riccati_tol"],
        max_iter=cfg["riccati_max_iter"],
    )
    res.info.setup_time_s = t_model
    sys = mm.system
    entries = {
        "A": sys.A, "B": sys.B, "W": sys.W, "C": sys.C, "D": sys.D,
        "F": res.F, "X": res.X, "K": mm.K, "Gw": res.G, "P": sys.P,
        "gamma": res.gamma,
        "q_lin": mm.q_lin[:, None, :],
        "dq_lin": np.zeros_like(mm.q_lin)[:, None, :],  # Table III: linearized at rest
        "configuration": mm.phase_index.astype(float)[:, None, None],
        "point": mm.point.astype(float)[:, None, None],
    }
    arm = model.nominal_parameters()
    meta = {
        "controller": "markov",
        "paper": "Siqueira & Terra 2004, Section VII",
        "solver": res.info.as_dict(),
        "gamma": res.gamma,
        "gamma_paper": 10.0,
        "rho_L": res.rho_L,
        "Ts": cfg["Ts"],
        "conventions": CONVENTIONS,
        "phase_order": list(PHASE_ORDER),
        "configuration_index": {str(i): ph for i, ph in enumerate(PHASE_ORDER)},
        "points_deg": cfg["points_deg"],
        "area_boundary_deg": cfg["area_boundary_deg"],
        "pd_discretization": cfg["pd_discretization"],
        "performance_output": cfg["performance_output"],
        "padding": cfg["padding"],
        "transition_source": str(args.transition),
        "arm_parameters": {k: list(getattr(arm, k)) for k in ("m", "I", "L", "lc", "F")},
        "k_index": "k = mode - 1 (modes 1-8 AAA, 9-16 APA_u, 17-24 APA_l)",
    }
    write_gains(args.out, entries, metadata=meta)
    print(
        f"synth-markov: gamma_min = {res.gamma:.6g} (paper: 10), r_sigma(L) = {res.rho_L:.6f}, "
        f"{len(res.history)} bisection steps, {res.info.iterations} Riccati iterations, "
        f"{res.info.solve_time_s:.2f} s; wrote {args.out}"
    )
    for h in res.history:
        print(f"  gamma = {h['gamma']:.6g}: {h['status']} ({h['iterations']} iterations)")
    return 0
