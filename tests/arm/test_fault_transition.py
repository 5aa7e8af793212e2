"""Tests of replicate.arm.fault_transition: the block form (37) and the shipped data file.

The general (56-mode) matrix is tested with the general-fault study
(``tests/studies/general_faults/test_general_faults.py``).
"""

from __future__ import annotations

import numpy as np
import pytest

from replicate.arm.fault_transition import fault_transition, transition_from_blocks
from replicate.core.errors import ConfigError
from replicate.theory.transition import read_transition


@pytest.fixture(scope="module")
def blocks():
    return transition_from_blocks()


# --- block form and the data file ---------------------------------------------------------
def test_block_form_of_eq_37(blocks):
    P = blocks
    assert P.shape == (24, 24)
    np.testing.assert_allclose(P.sum(axis=1), 1.0, atol=1e-12)
    aaa, apa_u, apa_l = slice(0, 8), slice(8, 16), slice(16, 24)
    eye, off = np.eye(8), np.ones((8, 8)) - np.eye(8)
    np.testing.assert_array_equal(P[aaa, aaa], 0.27 * eye + 0.09 * off)  # P_AAA
    np.testing.assert_array_equal(P[aaa, apa_u], 0.10 * eye)  # P_f: fault, same point
    np.testing.assert_array_equal(P[aaa, apa_l], 0.0)
    for blk in (apa_u, apa_l):
        np.testing.assert_array_equal(P[blk, blk], 0.24 * eye + 0.08 * off)  # P_APA
        np.testing.assert_array_equal(P[blk, aaa], 0.0)  # P_0: no return to AAA
    np.testing.assert_array_equal(P[apa_u, apa_l], 0.20 * eye)  # P_s: switch, same point
    np.testing.assert_array_equal(P[apa_l, apa_u], 0.20 * eye)
    # other block values and sizes
    Q = transition_from_blocks(aaa_diag=0.7, aaa_off=0.1, fault=0.2, apa_diag=0.4,
                               apa_off=0.3, switch=0.3, n_points=2)
    assert Q.shape == (6, 6)
    np.testing.assert_allclose(Q.sum(axis=1), 1.0)
    assert Q[0, 0] == 0.7 and Q[0, 1] == 0.1 and Q[0, 2] == 0.2 and Q[0, 3] == 0.0
    assert Q[2, 2] == 0.4 and Q[2, 3] == 0.3 and Q[2, 4] == 0.3 and Q[4, 2] == 0.3


def test_data_file_matches_block_form(root, blocks):
    P = read_transition(root / "data" / "markov_transition.csv", 24)
    np.testing.assert_allclose(P, blocks, atol=1e-15)
    assert P[0, 0] == 0.27 and P[0, 1] == 0.09 and P[0, 8] == 0.10 and P[0, 16] == 0.0
    assert P[8, 8] == 0.24 and P[8, 16] == 0.20 and P[16, 8] == 0.20 and P[8, 0] == 0.0
    np.testing.assert_allclose(P.sum(axis=1), 1.0, atol=1e-12)
    # the file is in the from_mode format
    header = (root / "data" / "markov_transition.csv").read_text().splitlines()[0]
    assert header == "from_mode," + ",".join(str(j) for j in range(1, 25))


def test_one_builder_gives_both_matrices():
    """The 24-mode matrix is the chain of joint 2 alone, the 56-mode one of joints 1-3: the
    joint-2 rows and columns of the general matrix are (37) but for the shared fault
    probability."""
    P24, P56 = fault_transition((2,)), fault_transition()
    np.testing.assert_array_equal(P24, transition_from_blocks())
    sub = np.r_[0:8, 24:40]  # AAA and joint 2's two sets in the general order
    Q = P56[np.ix_(sub, sub)]
    np.testing.assert_array_equal(Q[8:, 8:], P24[8:, 8:])
    np.testing.assert_array_equal(Q[:8, :8], P24[:8, :8])
    np.testing.assert_allclose(Q[:8, 8:16], P24[:8, 8:16] / 3, rtol=1e-15)


def test_bad_blocks_raise_a_config_error_naming_the_key():
    with pytest.raises(ConfigError, match="markov.transition.*row 1"):
        transition_from_blocks(fault=0.2)
    with pytest.raises(ValueError, match="faulty joints"):
        fault_transition((2, 2))
    with pytest.raises(ValueError, match="one per faulty joint"):
        fault_transition((1, 3), (0.1,))
