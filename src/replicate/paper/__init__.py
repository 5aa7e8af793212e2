"""The paper's experiments (Sections VI-VII).

Metrics, claims, reference numbers, figures, tables and the comparison report.
"""
