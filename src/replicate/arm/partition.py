"""Underactuated configurations and the partitioned dynamics of Sections III and V-A.

A *configuration* is a string of ``A`` (active: its motor works) and ``P`` (passive:
free-torque joint) per joint, e.g. ``"APA"``. A :class:`Partition` adds the choice of the
controlled joints ``q_c`` and of the joints kept locked by their brakes, following the
three possibilities of Section III:

1. ``q_c`` only passive joints (needs ``n_p >= n_a``), all other passive joints locked;
2. ``q_c`` passive and active joints, all other passive joints locked;
3. ``q_c`` only active joints (passive joints locked or free).

Joints are numbered from 1 as in the paper; internally indices start at 0.

The partitions of every phase: :data:`PARTITIONS`, the paper's three control phases, and
:data:`GENERAL_PARTITIONS`, all seven phases of the fault in any joint
(:data:`replicate.arm.faults.GENERAL_PHASES`: the paper's three, the very same objects, and
the four of faults in joints 1 and 3, checked against the rules of Section III by
:meth:`Partition.from_spec`).

Examples
--------
>>> p = Partition.from_spec("APA", controlled=[2, 3])   # phase APA_u of Section VI-B
>>> p.active, p.unlocked_passive, p.controlled, p.remaining
((0, 2), (1,), (1, 2), (0,))
>>> Partition.from_spec("APA", controlled=[1, 3], locked=[2]).possibility
3
>>> GENERAL_PARTITIONS["PAA_u"].label, GENERAL_PARTITIONS["AAP_l"].label
('PAA[c=1,3;l=]', 'AAP[c=1,2;l=3]')
>>> GENERAL_PARTITIONS["APA_u"] is PARTITIONS["APA_u"]
True
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from replicate.arm import model
from replicate.arm.faults import FAULT_PHASE_PARTITIONS, GENERAL_PHASES
from replicate.core.vocabulary import CONFIGURATIONS, PHASE_PARTITIONS

__all__ = ["CONFIGURATIONS", "Partition", "ReducedDynamics", "reduced_dynamics", "PARTITIONS",
           "GENERAL_PARTITIONS"]


def _joint_list(name: str, joints, n: int) -> tuple[int, ...]:
    out = []
    for j in joints:
        if isinstance(j, bool) or not isinstance(j, int | np.integer):
            raise ValueError(f"{name} = {list(joints)!r}: joints are integers 1..{n}")
        if not 1 <= int(j) <= n:
            raise ValueError(f"{name} = {list(joints)!r}: joint {j} is outside 1..{n}")
        out.append(int(j) - 1)
    if len(set(out)) != len(out):
        raise ValueError(f"{name} = {list(joints)!r}: a joint is listed twice")
    return tuple(out)


def _check_section_iii(configuration, controlled_t, locked_t, active, passive) -> None:
    """The rules of Section III for ``q_c``: ``n_a`` joints, and every other passive joint
    locked when ``q_c`` holds a passive one (possibilities 1-2)."""
    ctrl = [c + 1 for c in controlled_t]
    n_a = len([i for i in active if i not in locked_t])
    if n_a == 0:
        raise ValueError(
            f"configuration {configuration!r} with locked = {[j + 1 for j in locked_t]}: "
            "no unlocked active joint is left to apply torque")
    if len(controlled_t) > n_a:
        raise ValueError(
            f"controlled = {ctrl}: {len(controlled_t)} controlled joints but only {n_a} "
            f"unlocked active joints in {configuration!r}; at most n_a joints can be "
            "controlled (Section III)")
    if len(controlled_t) < n_a:
        raise ValueError(
            f"controlled = {ctrl}: {len(controlled_t)} controlled joints for {n_a} unlocked "
            f"active joints in {configuration!r}; q_c needs exactly n_a joints so that M_bar "
            "of eq. (6) is square")
    ctrl_passive = [c for c in controlled_t if c in passive]
    if ctrl_passive:
        free_other = [p for p in passive if p not in controlled_t and p not in locked_t]
        if free_other:
            raise ValueError(
                f"controlled = {ctrl} contains passive joint {ctrl_passive[0] + 1}, so every "
                "other passive joint must be locked (Section III, possibilities 1-2); joint "
                f"{free_other[0] + 1} is free")


@dataclass(frozen=True)
class Partition:
    """A configuration plus the controlled and the locked joints (0-based indices).

    Build it with :meth:`from_spec`, which checks the rules of Section III.

    Attributes
    ----------
    configuration : str
        One of :data:`CONFIGURATIONS`.
    controlled : tuple of int
        The joints of ``q_c``, in the order of the controlled state ``x_c``.
    locked : tuple of int
        Joints held by their brakes (zero velocity and acceleration).
    """

    configuration: str
    controlled: tuple[int, ...]
    locked: tuple[int, ...] = ()

    @classmethod
    def from_spec(cls, configuration: str, controlled=None, locked=()) -> Partition:
        """Validate and build a partition; joints are numbered from 1.

        Parameters
        ----------
        configuration : str
            ``"AAA"``, ``"APA"``, ... (case-sensitive).
        controlled : sequence of int, optional
            Joints of ``q_c``. Defaults to all active joints (possibility 3).
        locked : sequence of int
            Joints kept locked by their brakes.

        Raises
        ------
        ValueError
            Naming the rule that the choice breaks.
        """
        if not isinstance(configuration, str) or configuration not in CONFIGURATIONS:
            raise ValueError(
                f"configuration = {configuration!r}: unknown; expected one of "
                f"{', '.join(CONFIGURATIONS)}"
            )
        n = len(configuration)
        active = tuple(i for i, c in enumerate(configuration) if c == "A")
        passive = tuple(i for i, c in enumerate(configuration) if c == "P")
        locked_t = _joint_list("locked", locked, n)
        if controlled is None:
            controlled_t = tuple(i for i in active if i not in locked_t)
        else:
            controlled_t = _joint_list("controlled", controlled, n)
        both = sorted(set(controlled_t) & set(locked_t))
        if both:
            raise ValueError(
                f"controlled = {[c + 1 for c in controlled_t]}, locked = "
                f"{[j + 1 for j in locked_t]}: joint {both[0] + 1} cannot be locked and "
                "controlled (a controlled joint must move)"
            )
        _check_section_iii(configuration, controlled_t, locked_t, active, passive)
        return cls(configuration, controlled_t, tuple(sorted(locked_t)))

    # --- joint sets -------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.configuration)

    @property
    def active(self) -> tuple[int, ...]:
        """Unlocked active joints ``a`` (rows of tau_a), increasing."""
        return tuple(
            i for i, c in enumerate(self.configuration) if c == "A" and i not in self.locked
        )

    @property
    def unlocked_passive(self) -> tuple[int, ...]:
        """Free passive joints ``u`` of eq. (5), increasing."""
        return tuple(
            i for i, c in enumerate(self.configuration) if c == "P" and i not in self.locked
        )

    @property
    def remaining(self) -> tuple[int, ...]:
        """Unlocked joints outside ``q_c``: the vector ``q_r`` of eq. (5)."""
        return tuple(
            i for i in range(self.n) if i not in self.controlled and i not in self.locked
        )

    @property
    def possibility(self) -> int:
        """Which possibility of Section III this choice of ``q_c`` is (1, 2 or 3)."""
        kinds = {self.configuration[c] for c in self.controlled}
        if kinds == {"P"}:
            return 1
        if kinds == {"A"}:
            return 3
        return 2

    @property
    def n_controlled(self) -> int:
        """``n_a``: the size of ``q_c``."""
        return len(self.controlled)

    @cached_property
    def blocks(self) -> dict[str, tuple]:
        """``np.ix_`` index pairs of the blocks used by eq. (5)-(8), cached."""
        a, u = list(self.active), list(self.unlocked_passive)
        c, r = list(self.controlled), list(self.remaining)
        return {"ur": np.ix_(u, r), "ar": np.ix_(a, r), "ac": np.ix_(a, c),
                "uc": np.ix_(u, c), "cc": np.ix_(c, c), "a": a, "u": u, "c": c, "r": r}

    @property
    def label(self) -> str:
        """Short label, e.g. ``APA[c=2,3;l=]``."""
        c = ",".join(str(i + 1) for i in self.controlled)
        lk = ",".join(str(i + 1) for i in self.locked)
        return f"{self.configuration}[c={c};l={lk}]"


@dataclass(frozen=True)
class ReducedDynamics:
    """The reduced dynamics of eq. (5)-(8) at one state, nominal (delta = 0).

    ``tau_a = Mbar ddq_c + Cbar dq_c + Dbar dq_r + Fbar + Gbar`` and, equivalently with
    ``b = C dq + F + G`` (eq. (32)-(33)), ``tau_a = Mbar ddq_c + bbar``.
    ``coupling = M_ar M_ur^-1`` and ``ddq_r = -M_ur^-1 (M_uc ddq_c + b_u)``.
    """

    Mbar: np.ndarray
    Cbar: np.ndarray
    Dbar: np.ndarray
    Fbar: np.ndarray
    Gbar: np.ndarray
    bbar: np.ndarray
    coupling: np.ndarray
    M_ur_inv: np.ndarray
    M_uc: np.ndarray
    b_u: np.ndarray

    def active_torque(self, ddq_c) -> np.ndarray:
        """Active-joint torques of eq. (33) that produce ``ddq_c`` (delta = 0)."""
        return self.Mbar @ np.asarray(ddq_c, dtype=float) + self.bbar

    def remaining_acceleration(self, ddq_c) -> np.ndarray:
        """``ddq_r`` from the second row of eq. (5) with zero passive torque."""
        return -self.M_ur_inv @ (self.M_uc @ np.asarray(ddq_c, dtype=float) + self.b_u)


def reduced_dynamics(
    part: Partition,
    q,
    dq,
    params: model.ArmParameters | None = None,
    *,
    M: np.ndarray | None = None,
    C: np.ndarray | None = None,
) -> ReducedDynamics:
    """Evaluate the partitioned dynamics of eq. (5)-(8) and (32)-(33) at ``(q, dq)``.

    Locked joints are assumed held: their velocity is taken as zero and their rows
    (the brake reaction) are dropped. ``M`` and ``C`` may be passed when the caller has
    already evaluated them at ``(q, dq)`` (with locked velocities zeroed).

    Raises
    ------
    ValueError
        If ``M_ur`` is singular at ``q`` (the passive joints cannot be driven).
    """
    q = np.asarray(q, dtype=float)
    dq = np.array(dq, dtype=float)
    if part.locked:
        dq[list(part.locked)] = 0.0
    M = model.inertia(q, params) if M is None else M
    C = model.coriolis(q, dq, params) if C is None else C
    F = model.friction(dq, params)
    G = model.gravity(q, params)
    ix = part.blocks
    a, u = ix["a"], ix["u"]
    b = C @ dq + F + G
    if u:
        M_ur = M[ix["ur"]]
        if abs(np.linalg.det(M_ur)) < 1e-12 * max(1.0, np.abs(M_ur).max() ** len(u)):
            raise ValueError(
                f"partition {part.label}: M_ur is singular at q = {q.tolist()} rad; the "
                "passive joints cannot be driven through the dynamic coupling"
            )
        M_ur_inv = np.linalg.inv(M_ur)
        coupling = M[ix["ar"]] @ M_ur_inv
    else:
        M_ur_inv = np.zeros((0, 0))
        coupling = np.zeros((len(a), 0))
    M_uc = M[ix["uc"]]
    Mbar = M[ix["ac"]] - coupling @ M_uc
    Cbar = C[ix["ac"]] - coupling @ C[ix["uc"]]
    Dbar = C[ix["ar"]] - coupling @ C[ix["ur"]]
    Fbar = F[a] - coupling @ F[u]
    Gbar = G[a] - coupling @ G[u]
    bbar = b[a] - coupling @ b[u]
    return ReducedDynamics(Mbar=Mbar, Cbar=Cbar, Dbar=Dbar, Fbar=Fbar, Gbar=Gbar, bbar=bbar,
                           coupling=coupling, M_ur_inv=M_ur_inv, M_uc=M_uc, b_u=b[u])


PARTITIONS = {
    phase: Partition.from_spec(conf, controlled=ctrl, locked=locked)
    for phase, (conf, ctrl, locked) in PHASE_PARTITIONS.items()
}
"""Phase name -> :class:`Partition` of the three control phases of Sections VI-VII
(from :data:`replicate.core.vocabulary.PHASE_PARTITIONS`)."""

GENERAL_PARTITIONS = {
    ph: PARTITIONS[ph] if ph in PARTITIONS else Partition.from_spec(
        FAULT_PHASE_PARTITIONS[ph][0], controlled=list(FAULT_PHASE_PARTITIONS[ph][1]),
        locked=list(FAULT_PHASE_PARTITIONS[ph][2]))
    for ph in GENERAL_PHASES
}
"""Phase -> :class:`Partition` of all seven phases (a fault in any joint, issue 15), in the
mode order of the general Markov model (:data:`replicate.arm.faults.GENERAL_PHASES`)."""
