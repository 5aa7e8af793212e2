"""Simulated replication of Siqueira & Terra (2004), IEEE TCST 12(6).

The package is light to import: heavy dependencies (cvxpy, matplotlib, pandas) are
imported only by the modules that need them, so the Snakefile can import
:mod:`replicate.config` at DAG-build time.
"""

__version__ = "0.1.0"
