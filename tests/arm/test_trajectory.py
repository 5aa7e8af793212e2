"""Fifth-degree polynomial references."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from replicate.arm.trajectory import Quintic


@given(
    st.lists(st.floats(-1, 1), min_size=3, max_size=3),
    st.lists(st.floats(-1, 1), min_size=3, max_size=3),
    st.lists(st.floats(0.2, 6), min_size=3, max_size=3),
    st.floats(0, 3),
)
def test_boundary_conditions(q0, qf, T, t0):
    ref = Quintic(q0, qf, T, t0=t0)
    p0, v0, a0 = ref(t0)
    np.testing.assert_allclose(p0, q0, atol=1e-12)
    assert not np.any(v0) and not np.any(a0)
    pf, vf, af = ref(t0 + max(T) + 0.1)
    np.testing.assert_allclose(pf, qf, atol=1e-12)
    assert not np.any(vf) and not np.any(af)
    # each joint arrives at its own duration
    for j, Tj in enumerate(T):
        pj, vj, aj = ref(t0 + Tj)
        assert pj[j] == pytest.approx(qf[j], abs=1e-12)
        assert abs(vj[j]) < 1e-9 and abs(aj[j]) < 1e-6 * (1 + abs(qf[j] - q0[j]) / Tj**2)


def test_derivatives_are_consistent():
    ref = Quintic([0, 0, 0], [0.3, -0.5, 1.0], [3.4, 4.0, 4.0])
    h = 1e-6
    for t in (0.5, 1.7, 3.0):
        p1, v1, a1 = ref(t - h)
        p2, v2, a2 = ref(t + h)
        _, v, a = ref(t)
        np.testing.assert_allclose((p2 - p1) / (2 * h), v, atol=1e-8)
        np.testing.assert_allclose((v2 - v1) / (2 * h), a, atol=1e-6)


def test_bad_durations():
    with pytest.raises(ValueError, match="every duration must be > 0"):
        Quintic([0, 0, 0], [1, 1, 1], [1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="same length"):
        Quintic([0, 0, 0], [1, 1], [1.0, 1.0, 1.0])
