"""Robot-agnostic theory.

LMI programs and their solvers, the X-N iteration, the MJLS coupled-Riccati solver and its LMI
checks, Markov chains, H-infinity and L2-gain norms.
"""
