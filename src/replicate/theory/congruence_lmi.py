"""LMI programs whose matrix variables enter by congruence terms, with a structured Schur
complement.

A *congruence LMI program* is

    minimise  c' theta   subject to, for every block j of every group,
    F_j(theta) = C_j + sum_t (L_jt Y_k(t) R_jt' + R_jt Y_k(t)' L_jt') + sum_m y_m S_jm <= 0,

where the ``Y_k`` are matrix variables (symmetric or rectangular), the ``y_m`` scalar
variables, and ``L_jt``, ``R_jt``, ``S_jm``, ``C_j`` data. Lyapunov-type LMIs have this form:
in LMI (12) ``X_i`` enters as ``Q X_i E' + E X_i Q'`` with ``Q = f_i(rho) [A; C1; 0] -
(rate term) E`` and ``E = [I; 0; 0]``. Few variables (64 for the arm's X-step) but many small
blocks (800 of size 15) is the case where an interior-point method should work on the
*Schur complement* ``H = G' (W^-1 (.) W^-1) G`` (``nvar x nvar``), not on the KKT system
of every block (what Clarabel does). With the congruence structure, ``H`` is a sum over
blocks of Kronecker products of small matrices ``R' W L``, ``L' W L``, ... (one matrix
product over the block index per pair of terms) instead of ``nvar`` congruences per block.

The variable vector ``theta`` lists each matrix variable in turn (a symmetric ``n x n``
one by its upper triangle in :func:`numpy.triu_indices` order, the off-diagonal entry
standing for both ``(a, b)`` and ``(b, a)``; a rectangular one row-major), then the scalars.
Scalar terms ``y_m S_jm`` are general dense coefficients, so any affine LMI program can be
written with scalars only (used to test the structured parts against the dense formula).

Robot-agnostic; solved by :mod:`replicate.theory.hsd_ipm`.

Examples
--------
>>> import numpy as np
>>> # one symmetric 1x1 variable Y and a scalar y: [[-2 + 2 Y + y]] <= 0 and [[-Y]] <= 0
>>> g1 = Group(C=np.array([[[-2.0]]]), terms=[Term(0, np.ones((1, 1, 1)), np.ones((1, 1, 1)))],
...            scalars={0: np.ones((1, 1, 1))})
>>> g2 = Group(C=np.zeros((1, 1, 1)), terms=[Term(0, -0.5 * np.ones((1, 1, 1)),
...                                               np.ones((1, 1, 1)))])
>>> prog = CongruenceProgram([MatrixVariable((1, 1), True)], 1, [g1, g2], np.array([0.0, -1.0]))
>>> prog.nvar, [b.shape for b in prog.apply(np.array([1.0, 0.5]))]
(2, [(1, 1, 1), (1, 1, 1)])
>>> float(prog.apply(np.array([1.0, 0.5]))[0][0, 0, 0])
2.5
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["MatrixVariable", "Term", "Group", "CongruenceProgram", "sym_units"]


def sym_units(n: int) -> np.ndarray:
    """Unit symmetric matrices for the upper-triangle free entries: (n(n+1)/2, n, n)."""
    iu = np.triu_indices(n)
    E = np.zeros((len(iu[0]), n, n))
    t = np.arange(len(iu[0]))
    E[t, iu[0], iu[1]] = 1.0
    E[t, iu[1], iu[0]] = 1.0
    return E


@dataclass(frozen=True)
class MatrixVariable:
    """A matrix variable ``Y`` of ``shape`` (symmetric: square, upper triangle free)."""

    shape: tuple[int, int]
    symmetric: bool = False

    def __post_init__(self) -> None:
        a, b = self.shape
        if a < 1 or b < 1 or (self.symmetric and a != b):
            raise ValueError(f"matrix variable of shape {self.shape} (symmetric = "
                             f"{self.symmetric}): needs positive sizes, square if symmetric")

    @property
    def size(self) -> int:
        a, b = self.shape
        return a * (a + 1) // 2 if self.symmetric else a * b

    def expand(self) -> np.ndarray:
        """``T`` (a*b, size): the entries of ``Y`` (row-major) from the free entries."""
        a, b = self.shape
        if not self.symmetric:
            return np.eye(a * b)
        return sym_units(a).reshape(self.size, a * b).T

    def matrix(self, free: np.ndarray) -> np.ndarray:
        """``Y`` from its free entries."""
        return (self.expand() @ np.asarray(free, dtype=float)).reshape(self.shape)


@dataclass
class Term:
    """``L Y_var R' + R Y_var' L'`` in every block of a group: ``L`` (J, s, a), ``R``
    (J, s, b), or ``R`` (s, b) shared by all blocks (cheaper)."""

    var: int
    L: np.ndarray
    R: np.ndarray


@dataclass
class Group:
    """``J`` blocks of one size ``s``: constant ``C`` (J, s, s), congruence terms, and scalar
    coefficients ``scalars[m]`` (J, s, s) of the scalar variable ``m``."""

    C: np.ndarray
    terms: list[Term] = field(default_factory=list)
    scalars: dict[int, np.ndarray] = field(default_factory=dict)

    @property
    def count(self) -> int:
        return self.C.shape[0]

    @property
    def size(self) -> int:
        return self.C.shape[-1]


def _sym(a: np.ndarray) -> np.ndarray:
    return a + np.swapaxes(a, -1, -2)


def _rzl(R: np.ndarray, Z: np.ndarray, L: np.ndarray) -> np.ndarray:
    """``sum_j R_j' Z_j L_j``: (b, a) (``R`` per block or shared)."""
    if R.ndim == 2:
        return R.T @ (Z @ L).sum(axis=0)
    return (np.swapaxes(R, 1, 2) @ (Z @ L)).sum(axis=0)


def _lyr(L: np.ndarray, Y: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``L_j Y R_j'`` for every block (``R`` per block or shared)."""
    LY = L @ Y
    if R.ndim == 2:
        J, s, b = LY.shape
        return (LY.reshape(J * s, b) @ R.T).reshape(J, s, R.shape[0])
    return LY @ np.swapaxes(R, 1, 2)


class CongruenceProgram:
    """``min c' theta`` s.t. ``F_j(theta) <= 0`` for the blocks of every group (see module).

    In the conic form of :mod:`replicate.theory.hsd_ipm`, ``G theta + s = h`` with
    ``G theta`` the variable part of ``F`` (:meth:`apply`) and ``h = -C``.

    Parameters
    ----------
    variables : sequence of MatrixVariable
    n_scalars : int
    groups : sequence of Group
    c : ndarray (nvar,)
    """

    def __init__(self, variables: Sequence[MatrixVariable], n_scalars: int,
                 groups: Sequence[Group], c) -> None:
        self.variables = list(variables)
        self.n_scalars = int(n_scalars)
        self.groups = list(groups)
        sizes = [v.size for v in self.variables]
        self.offsets = np.concatenate(([0], np.cumsum(sizes))).astype(int)
        self.nvar = int(self.offsets[-1]) + self.n_scalars
        self.c = np.asarray(c, dtype=float).reshape(-1)
        if self.c.size != self.nvar:
            raise ValueError(f"objective of length {self.c.size} for {self.nvar} variables")
        self._T = [v.expand() for v in self.variables]
        for g in self.groups:
            self._check_group(g)

    def _check_group(self, g: Group) -> None:
        J, s = g.count, g.size
        if g.C.shape != (J, s, s):
            raise ValueError(f"group constant of shape {g.C.shape}: expected (J, s, s)")
        for t in g.terms:
            if not 0 <= t.var < len(self.variables):
                raise ValueError(f"term of variable {t.var}: only {len(self.variables)} exist")
            a, b = self.variables[t.var].shape
            if t.L.shape != (J, s, a) or t.R.shape not in ((J, s, b), (s, b)):
                raise ValueError(f"term of variable {t.var}: L {t.L.shape}, R {t.R.shape}; "
                                 f"expected {(J, s, a)} and {(J, s, b)} or {(s, b)}")
        for m, S in g.scalars.items():
            if not 0 <= m < self.n_scalars or S.shape != (J, s, s):
                raise ValueError(f"scalar coefficient {m} of shape {S.shape} in a group of "
                                 f"{J} blocks of size {s} ({self.n_scalars} scalars)")

    # ------------------------------------------------------------------ variables
    def scalar_index(self, m: int) -> int:
        """Position of scalar ``m`` in ``theta``."""
        return int(self.offsets[-1]) + m

    def matrices(self, theta) -> list[np.ndarray]:
        """The matrix variables ``Y_k`` of ``theta``."""
        theta = np.asarray(theta, dtype=float)
        return [v.matrix(theta[self.offsets[k]:self.offsets[k + 1]])
                for k, v in enumerate(self.variables)]

    @property
    def h(self) -> list[np.ndarray]:
        """``h = -C`` per group."""
        return [-g.C for g in self.groups]

    # ------------------------------------------------------------------ operators
    def apply(self, theta) -> list[np.ndarray]:
        """``G theta``: the variable part of ``F_j`` per group, (J, s, s) each."""
        theta = np.asarray(theta, dtype=float)
        Ys = self.matrices(theta)
        return [self._apply_group(gi, theta, Ys) for gi in range(len(self.groups))]

    def adjoint(self, Z: Sequence[np.ndarray]) -> np.ndarray:
        """``G' Z``: ``<F_u, Z>`` for every variable ``u`` (Z symmetric, per group)."""
        out = np.zeros(self.nvar)
        for g, Zg in zip(self.groups, Z, strict=True):
            for t in g.terms:
                # <L U R' + R U' L', Z> = 2 (R' Z L)[q, p] for the unit U = e_p e_q'
                M = _rzl(t.R, Zg, t.L)
                out[self.offsets[t.var]:self.offsets[t.var + 1]] += 2.0 * (
                    M.T.reshape(-1) @ self._T[t.var])
            for m, S in g.scalars.items():
                out[self.scalar_index(m)] += float(np.vdot(S, Zg))
        return out

    # long: one pass over the groups fills the three kinds of Schur-complement entries
    # (term-term, scalar-term, scalar-scalar); splitting would repeat the W products
    def schur(self, Winv: Sequence[np.ndarray]) -> np.ndarray:
        """``H_uv = sum_j <F_u, Winv_j F_v Winv_j>`` from the congruence structure.

        For ``F_u = L U R' + R U' L'`` (``U = e_p e_q'`` of variable ``k``) and ``F_v`` of
        variable ``k'`` with ``(L2, R2)``, ``V = e_s e_t'``, with ``W = Winv_j``:
        ``<F_u, W F_v W> = 2 (alpha[q, s] beta[t, p] + gamma[q, t] delta[s, p])`` where
        ``alpha = R' W L2``, ``beta = R2' W L``, ``gamma = R' W R2``, ``delta = L2' W L``;
        the sum over blocks of these products is one matrix product per pair of terms.
        """
        H = np.zeros((self.nvar, self.nvar))
        off = self.offsets
        for g, W in zip(self.groups, Winv, strict=True):
            WL = [W @ t.L for t in g.terms]
            WR = [W @ t.R for t in g.terms]
            for i1, t1 in enumerate(g.terms):
                a1, b1 = self.variables[t1.var].shape
                for i2 in range(i1, len(g.terms)):
                    t2 = g.terms[i2]
                    a2, b2 = self.variables[t2.var].shape
                    alpha = np.swapaxes(t1.R, -1, -2) @ WL[i2]  # (J, b1, a2)
                    beta = np.swapaxes(t2.R, -1, -2) @ WL[i1]  # (J, b2, a1)
                    gamma = np.swapaxes(t1.R, -1, -2) @ WR[i2]  # (J, b1, b2)
                    delta = np.swapaxes(t2.L, 1, 2) @ WL[i1]  # (J, a2, a1)
                    J = alpha.shape[0]
                    # sum over blocks: one matrix product each, then the axes to (p, q, s, t)
                    full = ((alpha.reshape(J, -1).T @ beta.reshape(J, -1))
                            .reshape(b1, a2, b2, a1).transpose(3, 0, 1, 2)
                            + (gamma.reshape(J, -1).T @ delta.reshape(J, -1))
                            .reshape(b1, b2, a2, a1).transpose(3, 0, 2, 1))
                    blk = 2.0 * (self._T[t1.var].T @ full.reshape(a1 * b1, a2 * b2)
                                 @ self._T[t2.var])
                    s1 = slice(off[t1.var], off[t1.var + 1])
                    s2 = slice(off[t2.var], off[t2.var + 1])
                    H[s1, s2] += blk
                    if i2 != i1:
                        H[s2, s1] += blk.T
            WSW = {m: W @ S @ W for m, S in g.scalars.items()}
            for m, Z in WSW.items():
                u = self.scalar_index(m)
                for t in g.terms:
                    M = _rzl(t.R, Z, t.L)
                    row = 2.0 * (M.T.reshape(-1) @ self._T[t.var])
                    H[u, off[t.var]:off[t.var + 1]] += row
                    H[off[t.var]:off[t.var + 1], u] += row
                for m2, S2 in g.scalars.items():
                    H[u, self.scalar_index(m2)] += float(np.vdot(Z, S2))
        return 0.5 * (H + H.T)

    # ------------------------------------------------------------------ dense form
    def dense(self) -> list[np.ndarray]:
        """Coefficient arrays (J, nvar + 1, s, s) per group: index 0 the constant ``C``,
        ``v + 1`` the coefficient of ``theta_v`` (the format of
        :class:`~replicate.theory.lmi_program.AffineLMIProgram`)."""
        out = []
        for gi, g in enumerate(self.groups):
            F = np.zeros((g.count, self.nvar + 1, g.size, g.size))
            F[:, 0] = g.C
            for v in range(self.nvar):
                e = np.zeros(self.nvar)
                e[v] = 1.0
                F[:, v + 1] = self._apply_group(gi, e)
            out.append(F)
        return out

    def _apply_group(self, gi: int, theta: np.ndarray, Ys=None) -> np.ndarray:
        g = self.groups[gi]
        Ys = self.matrices(theta) if Ys is None else Ys
        acc = np.zeros_like(g.C)
        for t in g.terms:
            acc += _lyr(t.L, Ys[t.var], t.R)
        acc = _sym(acc)
        for m, S in g.scalars.items():
            acc += theta[self.scalar_index(m)] * S
        return acc

    @classmethod
    def from_dense(cls, arrays: Sequence[np.ndarray], c) -> CongruenceProgram:
        """A program with scalar variables only from coefficient arrays (J, nvar+1, s, s)."""
        c = np.asarray(c, dtype=float).reshape(-1)
        groups = []
        for F in arrays:
            F = np.asarray(F, dtype=float)
            if F.ndim != 4 or F.shape[1] != c.size + 1 or F.shape[2] != F.shape[3]:
                raise ValueError(f"LMI group of shape {F.shape} for {c.size} variables")
            scalars = {v: F[:, v + 1].copy() for v in range(c.size)
                       if np.any(F[:, v + 1] != 0.0)}
            groups.append(Group(C=F[:, 0].copy(), scalars=scalars))
        return cls([], c.size, groups, c)
