"""The UArm II arm.

Model (Table I, Appendix), partitions (Section III), linearization, the error-state convention,
references, faults and the simulated plant family.
"""
