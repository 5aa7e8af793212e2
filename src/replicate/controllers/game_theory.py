"""Nonlinear H-infinity control by game theory (Section V, after Chen, Lee & Feng 1994).

Design (eq. (21)-(25)): from the weights ``Q1, Q2, Q12, R`` and the attenuation level
``gamma``,

* ``R1`` is the Cholesky factor ``R1^T R1 = (R^-1 - gamma^-2 I)^-1`` (24),
* ``T0 = [[R1^T Q1, R1^T Q2], [0, I]]`` (23),
* ``K = (Q1^T Q2 + Q2^T Q1)/2 - (Q12 + Q12^T)/2``,

subject to ``K > 0`` and ``R < gamma^2 I``, and the algebraic equation (21) must hold.
Control (eq. (16), (17), (22)): ``u* = -R^-1 B^T T0 x~`` and

    ddq = ddq^d - T11^-1 T12 dq~ - T11^-1 M^-1 (C B^T T0 x~ - u),
    tau = M ddq + C dq + F + G.

For an underactuated phase (Section V-A) the same law is written for the controlled
joints with ``M_cc, C_cc`` of the partition (27) (eq. (29)-(31), (34)), and the active
torques follow from eq. (33), ``tau_a = Mbar ddq_c + bbar``. With the fully actuated
partition ``Mbar = M_cc = M``, so one code path serves both.

Note that ``gamma`` does not enter the torque for diagonal weights (26): it only has to
satisfy ``R < gamma^2 I``, so the infimum of feasible levels is ``sqrt(lambda_max(R))``.

Examples
--------
>>> d = design(q1=1.0, q2=2.0, q12=0.0, r=3.5, gamma=1.9, n=3)
>>> round(d.gamma_infimum, 4), bool(d.residual < 1e-12)
(1.8708, True)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from replicate.arm import model
from replicate.arm.partition import GENERAL_PARTITIONS as PARTITIONS  # + issue 15 phases
from replicate.arm.partition import Partition, reduced_dynamics
from replicate.arm.state import error_state
from replicate.core.errors import SynthesisError
from replicate.core.io import Gains
from replicate.theory.result import SolverInfo, SynthesisResult

__all__ = ["GameTheoryDesign", "design", "design_matrices", "synthesize",
           "GameTheoryController", "controller_from_gains"]

WEIGHTS = ("Q1", "Q2", "Q12", "R", "gamma")
"""Keys of a phase's ``game_theory`` config slice: the scalar weights of Section V-A."""


@dataclass
class GameTheoryDesign:
    """Result of the game-theory design: the matrices of (21)-(25), gamma and solver info."""

    Q1: np.ndarray
    Q2: np.ndarray
    Q12: np.ndarray
    R: np.ndarray
    gamma: float
    R1: np.ndarray
    T0: np.ndarray
    K: np.ndarray
    Q: np.ndarray
    residual: float
    gamma_infimum: float
    info: SolverInfo = field(repr=False, default=None)

    @property
    def n(self) -> int:
        """Number of controlled joints."""
        return self.Q1.shape[0]

    def gains(self) -> dict:
        """Entries for :func:`replicate.core.io.write_gains`."""
        return {
            "Q": self.Q, "Q1": self.Q1, "Q2": self.Q2, "Q12": self.Q12, "R": self.R,
            "R1": self.R1, "T0": self.T0, "K": self.K, "gamma": self.gamma,
            "gamma_infimum": self.gamma_infimum, "residual": self.residual,
        }


def _sym_eigs(name: str, A: np.ndarray) -> np.ndarray:
    if not np.allclose(A, A.T, atol=1e-12):
        raise SynthesisError(f"game theory: {name} must be symmetric, got {A.tolist()}")
    return np.linalg.eigvalsh(A)


def _residual_21(K, T0, R, Q, gamma: float) -> float:
    """Relative residual of the algebraic equation (21) with ``B = [I; 0]``."""
    n = K.shape[0]
    B = np.vstack([np.eye(n), np.zeros((n, n))])
    lhs = (np.block([[np.zeros((n, n)), K], [K, np.zeros((n, n))]])
           - T0.T @ B @ (np.linalg.inv(R) - np.eye(n) / gamma**2) @ B.T @ T0 + Q)
    return float(np.abs(lhs).max() / max(1.0, np.abs(Q).max()))


def design_matrices(Q1, Q2, Q12, R, gamma: float) -> GameTheoryDesign:
    """Solve eq. (21)-(25) for general weight matrices.

    Raises
    ------
    SynthesisError
        If ``R < gamma^2 I`` or ``K > 0`` fails, if ``Q`` is not positive definite, or
        if the residual of (21) is not negligible. The message names the condition and
        the numbers.
    """
    t0 = time.perf_counter()
    Q1, Q2, Q12, R = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (Q1, Q2, Q12, R))
    n = Q1.shape[0]
    for name, M in (("Q1", Q1), ("Q2", Q2), ("Q12", Q12), ("R", R)):
        if M.shape != (n, n):
            raise SynthesisError(f"game theory: {name} has shape {M.shape}, expected {(n, n)}")
    if not (math.isfinite(gamma) and gamma > 0):
        raise SynthesisError(f"game theory: gamma = {gamma!r} must be > 0")
    eig_R = _sym_eigs("R", R)
    if eig_R.min() <= 0:  # R > 0
        raise SynthesisError(f"game theory: R must be positive definite, eigenvalues {eig_R}")
    gamma_inf = float(math.sqrt(eig_R.max()))
    # condition R < gamma^2 I
    if not eig_R.max() < gamma**2:
        raise SynthesisError(
            f"game theory: condition R < gamma^2 I violated: lambda_max(R) = {eig_R.max():.6g}"
            f" >= gamma^2 = {gamma**2:.6g} (gamma = {gamma}); the infimum is "
            f"gamma > {gamma_inf:.6g}"
        )
    S = np.linalg.inv(np.linalg.inv(R) - np.eye(n) / gamma**2)  # eq. (24)
    R1 = np.linalg.cholesky(0.5 * (S + S.T)).T  # upper factor: R1^T R1 = S
    T11, T12 = R1.T @ Q1, R1.T @ Q2  # eq. (23)
    T0 = np.block([[T11, T12], [np.zeros((n, n)), np.eye(n)]])
    K = 0.5 * (Q1.T @ Q2 + Q2.T @ Q1) - 0.5 * (Q12 + Q12.T)
    eig_K = np.linalg.eigvalsh(K)
    if eig_K.min() <= 0:
        raise SynthesisError(
            f"game theory: condition K > 0 violated: eigenvalues of K are {eig_K.round(6)} "
            f"(Q1 = {Q1.tolist()}, Q2 = {Q2.tolist()}, Q12 = {Q12.tolist()})"
        )
    Q = np.block([[Q1.T @ Q1, Q12], [Q12.T, Q2.T @ Q2]])  # eq. (25)
    eig_Q = np.linalg.eigvalsh(0.5 * (Q + Q.T))
    if eig_Q.min() <= 0:
        raise SynthesisError(f"game theory: Q of eq. (25) must be positive definite, "
                             f"eigenvalues {eig_Q.round(6)}")
    residual = _residual_21(K, T0, R, Q, gamma)
    if residual > 1e-9:
        raise SynthesisError(
            f"game theory: the algebraic equation (21) is not satisfied (relative residual "
            f"{residual:.3g}); Q1^T Q2 - Q12 must be symmetric"
        )
    info = SolverInfo(solver="closed-form (21)-(25)", status="optimal", iterations=0,
                      solve_time_s=time.perf_counter() - t0)
    return GameTheoryDesign(Q1=Q1, Q2=Q2, Q12=Q12, R=R, gamma=float(gamma), R1=R1, T0=T0,
                            K=K, Q=Q, residual=residual, gamma_infimum=gamma_inf, info=info)


def design(q1: float, q2: float, q12: float, r: float, gamma: float, n: int) -> GameTheoryDesign:
    """Design with the paper's diagonal weights ``Q1 = q1 I``, ``Q2 = q2 I``, ``R = r I``."""
    eye = np.eye(n)
    return design_matrices(q1 * eye, q2 * eye, q12 * eye, r * eye, gamma)


class GameTheoryController:
    """The torque law of eq. (16), (17), (22) (fully actuated) or (29)-(34) (underactuated).

    Parameters
    ----------
    T0, R : ndarray
        From the design; ``T0`` is ``2n x 2n`` and ``R`` is ``n x n``.
    partition : Partition
        ``PARTITIONS["AAA"]``, ``PARTITIONS["APA_u"]`` or ``PARTITIONS["APA_l"]``.
    params : ArmParameters
        The controller's (nominal) model, Table I.
    """

    def __init__(self, T0, R, partition: Partition, params: model.ArmParameters):
        n = partition.n_controlled
        T0 = np.asarray(T0, dtype=float)
        if T0.shape != (2 * n, 2 * n):
            raise ValueError(f"T0 has shape {T0.shape}; phase {partition.label} needs {(2*n, 2*n)}")
        self.partition = partition
        self.params = params
        self.T11, self.T12 = T0[:n, :n], T0[:n, n:]
        self.T11_inv = np.linalg.inv(self.T11)
        self.T11_inv_T12 = self.T11_inv @ self.T12
        # u* = -R^-1 B^T T0 x~  (22), (34)
        self.R_inv = np.linalg.inv(np.asarray(R, dtype=float))
        self.c = list(partition.controlled)
        self.a = list(partition.active)
        self.locked = list(partition.locked)

    def _held(self, dq):
        if not self.locked:
            return dq
        dq = np.array(dq, dtype=float)
        dq[self.locked] = 0.0  # a locked joint is modelled at rest
        return dq

    def __call__(self, t, q, dq, ref) -> np.ndarray:
        c = self.c
        x = error_state(q, dq, ref.qd, ref.dqd, c)  # [q~_c; dq~_c]
        e, e_dot = x[: len(c)], x[len(c):]
        s = self.T11 @ e_dot + self.T12 @ e  # B^T T0 x~_c with x~ = [dq~; q~] of (16)
        u = -self.R_inv @ s  # (22) / (34)
        dq = self._held(dq)
        M = model.inertia(q, self.params)
        C = model.coriolis(q, dq, self.params)
        cc = self.partition.blocks["cc"]
        M_cc, C_cc = M[cc], C[cc]
        # eq. (17) / (31): the acceleration the controlled joints need
        ddq_c = ref.ddqd[c] - self.T11_inv_T12 @ e_dot - self.T11_inv @ np.linalg.solve(
            M_cc, C_cc @ s - u
        )
        red = reduced_dynamics(self.partition, q, dq, self.params, M=M, C=C)
        tau = np.zeros(3)
        tau[self.a] = red.active_torque(ddq_c)  # eq. (33); = (16) when fully actuated
        return tau


def synthesize(phase: str, params: dict) -> SynthesisResult:
    """The game-theory design of one phase from its config slice ``{Q1, Q2, Q12, R, gamma}``.

    >>> res = synthesize("APA_u", {"Q1": 1.0, "Q2": 4.0, "Q12": 0.0, "R": 3.5, "gamma": 1.9})
    >>> res.gamma, res.info.status, res.gains["T0"].shape
    (1.9, 'optimal', (4, 4))
    """
    if phase not in PARTITIONS:
        raise ValueError(f"phase = {phase!r}: expected one of {', '.join(PARTITIONS)}")
    missing = [k for k in WEIGHTS if k not in params]
    if missing:
        raise ValueError(f"game_theory.{phase}: keys {missing} missing")
    part = PARTITIONS[phase]
    d = design(params["Q1"], params["Q2"], params["Q12"], params["R"], params["gamma"],
               part.n_controlled)
    meta = {"method": "game_theory", "weights": {k: params[k] for k in WEIGHTS},
            "solver": d.info.as_dict(), "partition": part.label,
            "gamma_infimum": d.gamma_infimum, "residual": d.residual}
    return SynthesisResult("game_theory", phase, d.gamma, d.gains(), d.info, meta, design=d)


def controller_from_gains(gains: Gains, phase: str,
                          arm: model.ArmParameters) -> GameTheoryController:
    """Build the controller of ``phase`` from a stored design
    (:func:`replicate.core.io.load_gains`); ``arm`` is Table I.

    >>> controller_from_gains(Gains({"T0": np.eye(6)}, path="g.parquet"), "AAA", None)
    Traceback (most recent call last):
    ...
    ValueError: g.parquet: gains table lacks 'R'
    """
    if phase not in PARTITIONS:
        raise ValueError(f"phase = {phase!r}: expected one of {', '.join(PARTITIONS)}")
    for name in ("T0", "R"):
        if name not in gains:
            raise ValueError(f"{gains.path or 'game-theory gains'}: gains table lacks {name!r}")
    return GameTheoryController(gains["T0"], gains["R"], PARTITIONS[phase], arm)
