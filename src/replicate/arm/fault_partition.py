"""The partitions of every phase of the general-fault study (issue 15).

:data:`GENERAL_PARTITIONS` maps each phase of
:data:`replicate.arm.faults.GENERAL_PHASES` to its
:class:`~replicate.arm.partition.Partition`: the paper's three (the very objects of
:data:`replicate.arm.partition.PARTITIONS`) and the four phases of faults in joints 1 and 3,
checked against the rules of Section III by :meth:`Partition.from_spec`.

>>> GENERAL_PARTITIONS["PAA_u"].label, GENERAL_PARTITIONS["AAP_l"].label
('PAA[c=1,3;l=]', 'AAP[c=1,2;l=3]')
>>> GENERAL_PARTITIONS["APA_u"] is PARTITIONS["APA_u"]
True
"""

from __future__ import annotations

from replicate.arm.faults import FAULT_PHASE_PARTITIONS, GENERAL_PHASES
from replicate.arm.partition import PARTITIONS, Partition

__all__ = ["GENERAL_PARTITIONS", "PARTITIONS"]

GENERAL_PARTITIONS = {
    ph: PARTITIONS[ph] if ph in PARTITIONS else Partition.from_spec(
        FAULT_PHASE_PARTITIONS[ph][0], controlled=list(FAULT_PHASE_PARTITIONS[ph][1]),
        locked=list(FAULT_PHASE_PARTITIONS[ph][2]))
    for ph in GENERAL_PHASES
}
"""Phase -> partition, in the general model's mode order."""
