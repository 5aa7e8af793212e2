"""The congruence LMI program: its operators and its structured Schur complement against the
dense formulas (every coefficient matrix written out)."""

from __future__ import annotations

import numpy as np
import pytest

from replicate.theory.congruence_lmi import (
    CongruenceProgram,
    Group,
    MatrixVariable,
    Term,
    sym_units,
)

SEED = 20040601


def _sym(a):
    return a + np.swapaxes(a, -1, -2)


def random_program(rng) -> CongruenceProgram:
    """Two groups; a symmetric 3x3, a rectangular 2x3 and a symmetric 2x2 variable (one of
    them twice in a group, one with a shared R), and two scalars."""
    variables = [MatrixVariable((3, 3), True), MatrixVariable((2, 3)),
                 MatrixVariable((2, 2), True)]
    J1, s1, J2, s2 = 7, 5, 4, 3
    g1 = Group(C=_sym(rng.standard_normal((J1, s1, s1))), terms=[
        Term(0, rng.standard_normal((J1, s1, 3)), rng.standard_normal((J1, s1, 3))),
        Term(1, rng.standard_normal((J1, s1, 2)), rng.standard_normal((s1, 3))),  # shared R
        Term(0, rng.standard_normal((J1, s1, 3)), rng.standard_normal((J1, s1, 3))),
    ], scalars={0: _sym(rng.standard_normal((J1, s1, s1))),
                1: _sym(rng.standard_normal((J1, s1, s1)))})
    g2 = Group(C=_sym(rng.standard_normal((J2, s2, s2))), terms=[
        Term(2, rng.standard_normal((J2, s2, 2)), rng.standard_normal((J2, s2, 2))),
        Term(1, rng.standard_normal((J2, s2, 2)), rng.standard_normal((J2, s2, 3))),
    ], scalars={1: _sym(rng.standard_normal((J2, s2, s2)))})
    nvar = 6 + 6 + 3 + 2
    return CongruenceProgram(variables, 2, [g1, g2], rng.standard_normal(nvar))


@pytest.fixture(scope="module")
def prog():
    return random_program(np.random.default_rng(SEED))


def test_apply_is_the_affine_map_of_the_written_out_terms(prog):
    """``G theta`` equals the terms written with explicit matrices, and ``dense()`` holds
    the same coefficients."""
    rng = np.random.default_rng(1)
    theta = rng.standard_normal(prog.nvar)
    Ys = prog.matrices(theta)
    assert np.allclose(Ys[0], Ys[0].T) and Ys[1].shape == (2, 3)
    for g, got in zip(prog.groups, prog.apply(theta), strict=True):
        want = np.zeros_like(g.C)
        for t in g.terms:
            R = np.broadcast_to(t.R, (g.count, *t.R.shape[-2:]))
            want += _sym(t.L @ Ys[t.var] @ np.swapaxes(R, 1, 2))
        for m, S in g.scalars.items():
            want += theta[prog.scalar_index(m)] * S
        np.testing.assert_allclose(got, want, atol=1e-12)
    dense = prog.dense()
    for F, got in zip(dense, prog.apply(theta), strict=True):
        np.testing.assert_allclose(np.tensordot(theta, F[:, 1:], axes=([0], [1])), got,
                                   atol=1e-12)


def test_adjoint_is_the_transpose_of_apply(prog):
    """``<G theta, Z> = <theta, G' Z>`` for random theta and symmetric Z."""
    rng = np.random.default_rng(2)
    theta = rng.standard_normal(prog.nvar)
    Z = [_sym(rng.standard_normal(g.C.shape)) for g in prog.groups]
    lhs = sum(float(np.vdot(a, b)) for a, b in zip(prog.apply(theta), Z, strict=True))
    assert lhs == pytest.approx(float(theta @ prog.adjoint(Z)), rel=1e-12)


def test_structured_schur_complement_equals_the_dense_one(prog):
    """``H_uv = sum_j <F_u, W F_v W>`` from the Kronecker sums equals the same sum over the
    written-out coefficients (scalars only: the dense path of the same class) and the
    direct trace formula."""
    rng = np.random.default_rng(3)
    Winv = []
    for g in prog.groups:
        A = rng.standard_normal(g.C.shape)
        Winv.append(A @ np.swapaxes(A, 1, 2) + 0.1 * np.eye(g.size))
    H = prog.schur(Winv)
    dense = CongruenceProgram.from_dense(prog.dense(), prog.c)
    np.testing.assert_allclose(H, dense.schur(Winv), rtol=1e-10, atol=1e-10)
    F = prog.dense()
    direct = sum(np.einsum("juab,jbc,jvcd,jda->uv", f[:, 1:], w, f[:, 1:], w)
                 for f, w in zip(F, Winv, strict=True))
    np.testing.assert_allclose(H, direct, rtol=1e-10, atol=1e-10)
    assert np.all(np.linalg.eigvalsh(H) > -1e-9)


def test_symmetric_variable_layout_is_the_upper_triangle():
    v = MatrixVariable((3, 3), True)
    free = np.arange(1.0, 7.0)
    Y = v.matrix(free)
    np.testing.assert_array_equal(Y[np.triu_indices(3)], free)
    np.testing.assert_array_equal(Y, Y.T)
    np.testing.assert_array_equal(sym_units(3)[1], [[0, 1, 0], [1, 0, 0], [0, 0, 0]])


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="square if symmetric"):
        MatrixVariable((2, 3), True)
    g = Group(C=np.zeros((2, 3, 3)), terms=[Term(0, np.zeros((2, 3, 2)), np.zeros((2, 3, 2)))])
    with pytest.raises(ValueError, match="term of variable 0"):
        CongruenceProgram([MatrixVariable((3, 3), True)], 0, [g], np.zeros(6))
    with pytest.raises(ValueError, match="objective of length"):
        CongruenceProgram([MatrixVariable((2, 2), True)], 0, [], np.zeros(4))
