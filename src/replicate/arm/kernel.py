"""The arm's M(q), C(q, dq) and forward dynamics, written once (the Appendix, corrected).

Every simulator and model function of the project evaluates the UArm II through these
functions: :func:`replicate.arm.model.inertia`, :func:`~replicate.arm.model.coriolis` and
:func:`~replicate.arm.model.forward_dynamics` (one state, Python floats),
:mod:`replicate.arm.batch_model` (a batch of states, numpy arrays) and the batched
integrator :mod:`replicate.simulation.batch_integrator` (numba-compiled or numpy arrays).
An Appendix correction (A-MODEL-1, A-MODEL-3, ``data/errata.csv``) is therefore made here
and nowhere else.

The functions are pure arithmetic on their arguments: the trigonometric values are
computed by the caller (``math`` for one state, ``numpy`` for arrays, numba's intrinsics in
compiled code), so the same expressions serve scalars and arrays and give the same bits in
every engine. ``p`` is a *parameter row*: any sequence indexed as
:data:`PARAMETER_ROW` (``ArmParameters.row`` or a row of
:func:`replicate.simulation.batch_integrator.parameter_rows`).

This module does not import numba (0.3 s at each start of a job that never compiles): the
compiled integrator registers :data:`JITABLE` with numba itself. numba note: the compiled
integrator caches its machine code on disk and checks only its own file's timestamp; after
editing this module, remove ``src/replicate/simulation/__pycache__`` (or touch
``batch_integrator.py``) so the cache is rebuilt.

Examples
--------
>>> import math
>>> from replicate.arm.model import nominal_parameters
>>> p = nominal_parameters().row
>>> m11, m12, m13, m22, m23, m33 = inertia_entries(1.0, 1.0, 1.0, p)
>>> round(m33, 6)   # I3 + m3 lc3^2
0.013706
>>> a = accelerations(1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, p)
>>> a
(0.0, 0.0, 0.0)
"""

from __future__ import annotations

__all__ = ["PARAMETER_ROW", "JITABLE", "inertia_entries", "coriolis_coefficients",
           "coriolis_entries", "accelerations"]

PARAMETER_ROW = ("m1", "m2", "m3", "I1", "I2", "I3", "L1", "L2", "lc1", "lc2", "lc3",
                 "F1", "F2", "F3")
"""The entries of a parameter row read here (SI units, Table I)."""


def inertia_entries(cos2, cos3, cos23, p):
    """The six distinct entries ``(M11, M12, M13, M22, M23, M33)`` of M(q) (Appendix).

    ``cos2, cos3, cos23`` are ``cos q2``, ``cos q3`` and ``cos(q2 + q3)``. M12 carries
    ``m2 (lc2^2 + l1 lc2 cos q2)``: the Appendix prints a factor 2 (A-MODEL-1).
    """
    m1, m2, m3 = p[0], p[1], p[2]
    i1, i2, i3 = p[3], p[4], p[5]
    l1, l2 = p[6], p[7]
    c1, c2, c3 = p[8], p[9], p[10]
    m33 = i3 + m3 * c3 * c3
    m23 = i3 + m3 * (c3 * c3 + l2 * c3 * cos3)
    m22 = i2 + i3 + m2 * c2 * c2 + m3 * (l2 * l2 + c3 * c3 + 2 * l2 * c3 * cos3)
    m13 = i3 + m3 * (c3 * c3 + l1 * c3 * cos23 + l2 * c3 * cos3)
    m12 = (
        m2 * (c2 * c2 + l1 * c2 * cos2)  # eq. (A) corrected: the Appendix prints 2 l1 lc2
        + m3 * (l2 * l2 + l1 * l2 * cos2)
        + m3 * (c3 * c3 + l1 * c3 * cos23 + 2 * l2 * c3 * cos3)
        + i2
        + i3
    )
    m11 = (
        m1 * c1 * c1
        + m2 * (l1 * l1 + c2 * c2 + 2 * l1 * c2 * cos2)
        + m3 * (l1 * l1 + l2 * l2 + c3 * c3 + 2 * l1 * l2 * cos2 + 2 * l2 * c3 * cos3)
        + 2 * m3 * l1 * c3 * cos23
        + i1
        + i2
        + i3
    )
    return m11, m12, m13, m22, m23, m33


def coriolis_coefficients(s2, s3, s23, p):
    """The three position factors ``(a, b, c)`` of C(q, dq) (Christoffel form).

    ``s2, s3, s23`` are ``sin q2``, ``sin q3``, ``sin(q2 + q3)``.
    """
    m2, m3 = p[1], p[2]
    l1, l2 = p[6], p[7]
    c2, c3 = p[9], p[10]
    a = m2 * l1 * c2 * s2 + m3 * l1 * l2 * s2 + m3 * l1 * c3 * s23
    b = m3 * l1 * c3 * s23 + m3 * l2 * c3 * s3
    c = m3 * l2 * c3 * s3
    return a, b, c


def coriolis_entries(a, b, c, d1, d2, d3):
    """The eight non-zero entries ``(C11, C12, C13, C21, C22, C23, C31, C32)`` of C(q, dq);
    ``C33 = 0``. C13 reads ``q3`` and C31 multiplies by ``dq2`` (A-MODEL-3)."""
    dsum = d1 + d2 + d3
    return (-(a * d2 + b * d3), -(a * (d1 + d2) + b * d3), -b * dsum,
            a * d1 - c * d3, -c * d3, -c * dsum,
            b * d1 + c * d2, c * (d1 + d2))  # C31: dq2, not the printed dq3


def accelerations(cos2, cos3, cos23, s2, s3, s23, d1, d2, d3, t1, t2, t3, p):
    """``M^-1 (tau - C dq - F dq)`` of eq. (1) with G = 0 (A-MODEL-2): the free arm's joint
    accelerations under joint torque ``(t1, t2, t3)``, by a cofactor solve of the symmetric
    3x3 system."""
    a, b, cc, d, e, f = inertia_entries(cos2, cos3, cos23, p)
    ha, hb, hc = coriolis_coefficients(s2, s3, s23, p)
    c11, c12, c13, c21, c22, c23, c31, c32 = coriolis_entries(ha, hb, hc, d1, d2, d3)
    # tau - C dq - F dq (C33 = 0)
    r1 = t1 - (c11 * d1 + c12 * d2 + c13 * d3) - p[11] * d1
    r2 = t2 - (c21 * d1 + c22 * d2 + c23 * d3) - p[12] * d2
    r3 = t3 - (c31 * d1 + c32 * d2) - p[13] * d3  # G = 0 (A-MODEL-2)
    k11, k12, k13 = d * f - e * e, cc * e - b * f, b * e - cc * d
    k22, k23, k33 = a * f - cc * cc, b * cc - a * e, a * d - b * b
    det = a * k11 + b * k12 + cc * k13
    return ((k11 * r1 + k12 * r2 + k13 * r3) / det,
            (k12 * r1 + k22 * r2 + k23 * r3) / det,
            (k13 * r1 + k23 * r2 + k33 * r3) / det)


JITABLE = (inertia_entries, coriolis_coefficients, coriolis_entries, accelerations)
"""The functions compiled code calls, which :mod:`replicate.simulation.batch_integrator`
registers with ``numba.extending.register_jitable`` (each calls only the ones before it)."""
