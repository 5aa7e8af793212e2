"""Faults in any joint: the paper's Markovian extension to every joint."""
