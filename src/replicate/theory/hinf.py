"""The H-infinity norm of a stable LTI system, with numpy and scipy.linalg only.

The two-step algorithm of Boyd & Balakrishnan (1990) / Bruinsma & Steinbuch (1990): a lower
bound ``g`` from the frequency response at a few frequencies; the Hamiltonian of level
``(1 + 2 tol) g`` has purely imaginary eigenvalues ``i w`` exactly where the largest singular
value crosses that level, so the midpoints of those frequencies give a better lower bound;
when there are none, the norm lies in ``[g, (1 + 2 tol) g]``. A discrete-time system is
mapped to continuous time by the bilinear transform, which keeps the norm.

It serves the L2-gain check (the frozen loops of :mod:`replicate.studies.l2gain.study`) without
python-control, whose import costs about 2 s per job; ``tests/theory/test_hinf.py`` checks it
against python-control.

Examples
--------
>>> round(hinf_norm([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), 6)      # 1 / (s + 1)
1.0
>>> round(hinf_norm([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=0.1), 6)  # 1 / (z - 0.5)
2.0
"""

from __future__ import annotations

import numpy as np

__all__ = ["hinf_norm"]


def _sigma(A, B, C, D, w: float) -> float:
    G = C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) + D
    return float(np.linalg.svd(G, compute_uv=False)[0])


def _bilinear(A, B, C, D):
    """z = (1 + s) / (1 - s): a stable discrete system to a stable continuous one."""
    n = A.shape[0]
    M = A + np.eye(n)
    if abs(np.linalg.det(M)) < 1e-12:
        raise ValueError("hinf_norm: an eigenvalue at z = -1 (bilinear transform undefined)")
    Mi = np.linalg.inv(M)
    return (Mi @ (A - np.eye(n)), np.sqrt(2.0) * Mi @ B, np.sqrt(2.0) * C @ Mi,
            D - C @ Mi @ B)


def _crossings(A, B, C, D, g: float) -> np.ndarray:
    """Frequencies where sigma_max(G(i w)) = g: imaginary eigenvalues of the Hamiltonian."""
    R = g**2 * np.eye(D.shape[1]) - D.T @ D
    Ri = np.linalg.inv(R)
    F = A + B @ Ri @ D.T @ C
    H = np.block([[F, B @ Ri @ B.T],
                  [-C.T @ (np.eye(D.shape[0]) + D @ Ri @ D.T) @ C, -F.T]])
    lam = np.linalg.eigvals(H)
    imag = lam[np.abs(lam.real) <= 1e-8 * np.maximum(1.0, np.abs(lam))]
    return np.sort(np.abs(imag.imag))


def hinf_norm(A, B, C, D, dt: float | None = None, tol: float = 1e-9,
              max_iter: int = 100) -> float:
    """``sup_w sigma_max(G(i w))`` of ``(A, B, C, D)``; discrete time with period ``dt``.

    Raises ``ValueError`` for an unstable system (the norm is infinite).
    """
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
    lam = np.linalg.eigvals(A)
    if dt is not None:
        if np.abs(lam).max(initial=0.0) >= 1.0:
            raise ValueError("hinf_norm: the discrete-time system is not stable")
        A, B, C, D = _bilinear(A, B, C, D)
        lam = np.linalg.eigvals(A)
    elif lam.size and lam.real.max() >= 0.0:
        raise ValueError("hinf_norm: the continuous-time system is not stable")
    cands = [0.0] + [abs(x) for x in lam if x.real != 0 and abs(x.imag / x.real) > 1e-9]
    if lam.size:  # the lightest-damped mode's frequency
        cands.append(abs(lam[np.argmax(np.abs(lam.imag) / np.abs(lam.real))]))
    g = max([float(np.linalg.svd(D, compute_uv=False)[0])] + [_sigma(A, B, C, D, w)
                                                              for w in cands])
    for _ in range(max_iter):
        w = _crossings(A, B, C, D, (1 + 2 * tol) * g)
        if w.size < 2:
            return g
        mids = 0.5 * (w[:-1] + w[1:])
        g_new = max(g, max(_sigma(A, B, C, D, m) for m in mids))
        if g_new <= g * (1 + 1e-14):
            return g
        g = g_new
    return g
