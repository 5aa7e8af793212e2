"""The package's ground floor.

Typed errors, parquet I/O, the Markdown writer, the domain vocabulary.
"""
