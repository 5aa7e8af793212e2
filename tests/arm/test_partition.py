"""Partitions of Section III and the reduced dynamics of eq. (5)-(8), (27), (32)-(33)."""

from __future__ import annotations

import itertools
import zlib

import numpy as np
import pytest

from replicate.arm import model
from replicate.arm.partition import CONFIGURATIONS, PARTITIONS, Partition, reduced_dynamics


def legal_partitions():
    """Every legal (configuration, controlled, locked) choice for the 3-joint arm."""
    out = []
    for conf in CONFIGURATIONS:
        for locked in itertools.chain.from_iterable(
            itertools.combinations(range(1, 4), k) for k in range(3)
        ):
            for ctrl in itertools.permutations(range(1, 4), 3 - len(locked)):
                for k in range(1, 4):
                    for c in itertools.combinations(ctrl, k):
                        try:
                            out.append(Partition.from_spec(conf, controlled=list(c),
                                                           locked=list(locked)))
                        except ValueError:
                            pass
    return sorted(set(out), key=lambda p: p.label)


LEGAL = legal_partitions()


def test_all_seven_configurations_have_legal_choices():
    assert {p.configuration for p in LEGAL} == set(CONFIGURATIONS)
    assert {p.possibility for p in LEGAL} == {1, 2, 3}


def test_paper_phases():
    assert list(PARTITIONS) == ["AAA", "APA_u", "APA_l"]
    assert PARTITIONS["AAA"].controlled == (0, 1, 2) and PARTITIONS["AAA"].possibility == 3
    assert PARTITIONS["APA_u"].controlled == (1, 2) and PARTITIONS["APA_u"].possibility == 2
    assert PARTITIONS["APA_l"].locked == (1,) and PARTITIONS["APA_l"].possibility == 3
    assert PARTITIONS["AAA"].remaining == ()


@pytest.mark.parametrize("part", LEGAL, ids=lambda p: p.label)
def test_reduced_dynamics_reproduce_full_accelerations(part):
    """With zero passive torque, (5)-(8) give the accelerations of the full model."""
    # seeded from the label with a stable hash (hash() of a str changes per process)
    rng = np.random.default_rng(zlib.crc32(part.label.encode()))
    q = rng.uniform(-1.2, 1.2, 3)
    dq = rng.uniform(-2, 2, 3)
    dq[list(part.locked)] = 0.0
    ddq_c = rng.uniform(-3, 3, part.n_controlled)
    red = reduced_dynamics(part, q, dq)
    tau_a = red.active_torque(ddq_c)
    # same torque via eq. (6): Mbar ddq_c + Cbar dq_c + Dbar dq_r + Fbar + Gbar
    c, r = list(part.controlled), list(part.remaining)
    tau6 = red.Mbar @ ddq_c + red.Cbar @ dq[c] + red.Dbar @ dq[r] + red.Fbar + red.Gbar
    np.testing.assert_allclose(tau_a, tau6, atol=1e-12)
    # the full model, with the locked joints held (solve with their accelerations = 0)
    free = [i for i in range(3) if i not in part.locked]
    tau = np.zeros(3)
    tau[list(part.active)] = tau_a
    M = model.inertia(q)
    rhs = tau - model.coriolis(q, dq) @ dq - model.friction(dq)
    ddq = np.zeros(3)
    ddq[free] = np.linalg.solve(M[np.ix_(free, free)], rhs[free])
    np.testing.assert_allclose(ddq[c], ddq_c, atol=1e-9)
    np.testing.assert_allclose(ddq[r], red.remaining_acceleration(ddq_c), atol=1e-9)
    assert np.all(ddq[list(part.locked)] == 0.0)


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        (("XYZ", [1, 2, 3], []), "unknown; expected one of AAA"),
        (("PPP", [1], []), "unknown"),
        (("APA", [1, 2, 3], []), "3 controlled joints but only 2 unlocked active joints"),
        (("APA", [1, 3], [1]), "joint 1 cannot be locked and controlled"),
        (("APA", [2], []), "exactly n_a joints"),
        (("APP", [2], []), "every other passive joint must be locked"),
        (("AAA", [1, 4, 2], []), "joint 4 is outside 1..3"),
        (("AAA", [1, 1, 2], []), "listed twice"),
        (("APP", [1], [1]), "cannot be locked and controlled"),
    ],
)
def test_illegal_partitions_raise_clear_errors(spec, match):
    conf, ctrl, locked = spec
    with pytest.raises(ValueError, match=match):
        Partition.from_spec(conf, controlled=ctrl, locked=locked)


def test_possibility_one_only_passive_joints():
    p = Partition.from_spec("PAP", controlled=[1], locked=[3])
    assert p.possibility == 1 and p.remaining == (1,)


def test_every_single_fault_phase_is_a_legal_partition():
    """The phases of the general-fault study (issue 15: PAA, APA, AAP, each unlocked and
    locked) are legal partitions, so the acceleration test above covers each of them."""
    from replicate.arm.partition import GENERAL_PARTITIONS

    assert set(GENERAL_PARTITIONS.values()) <= set(LEGAL)
    assert {p.configuration for p in GENERAL_PARTITIONS.values()} == {"AAA", "PAA", "APA",
                                                                        "AAP"}
