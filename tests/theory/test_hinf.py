"""The H-infinity norm of replicate.theory.hinf against python-control (the independent oracle the
L2-gain tests use, ``pc_norm``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from replicate.theory.hinf import hinf_norm


def pc_norm(A, B, C, D, dt=None) -> float:
    """python-control's Hamiltonian bisection (``control.norm(..., 'inf', method='scipy')``).

    Its implementation needs a square D: the system is padded with zero inputs or outputs,
    which leaves the norm unchanged.
    """
    import control

    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
    p, m = D.shape
    if m < p:
        B, D = np.hstack((B, np.zeros((B.shape[0], p - m)))), np.hstack((D, np.zeros((p, p - m))))
    elif p < m:
        C, D = np.vstack((C, np.zeros((m - p, C.shape[1])))), np.vstack((D, np.zeros((m - p, m))))
    sys = control.ss(A, B, C, D) if dt is None else control.ss(A, B, C, D, dt)
    return float(control.norm(sys, "inf", tol=1e-9, method="scipy", print_warning=False))


def _random_stable(seed, n=4, m=2, p=3, dt=None, feedthrough=True):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    if dt is None:
        A = A - (np.linalg.eigvals(A).real.max() + 0.3) * np.eye(n)
    else:
        A = 0.9 * A / np.abs(np.linalg.eigvals(A)).max()
    D = rng.normal(size=(p, m)) * 0.3 if feedthrough else np.zeros((p, m))
    return A, rng.normal(size=(n, m)), rng.normal(size=(p, n)), D


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("dt", [None, 0.05])
def test_agrees_with_python_control(seed, dt):
    A, B, C, D = _random_stable(seed, dt=dt)
    assert hinf_norm(A, B, C, D, dt=dt) == pytest.approx(pc_norm(A, B, C, D, dt), rel=1e-6)


def test_lightly_damped_resonance():
    wn, z = 3.0, 0.01
    A = np.array([[0, 1.0], [-wn**2, -2 * z * wn]])
    B, C, D = np.array([[0.0], [wn**2]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))
    assert hinf_norm(A, B, C, D) == pytest.approx(1 / (2 * z * math.sqrt(1 - z**2)), rel=1e-8)


def test_unstable_system_is_rejected():
    with pytest.raises(ValueError, match="not stable"):
        hinf_norm([[0.1]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(ValueError, match="not stable"):
        hinf_norm([[1.0]], [[1.0]], [[1.0]], [[0.0]], dt=0.1)
