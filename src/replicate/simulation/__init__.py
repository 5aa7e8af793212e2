"""The sampled-data simulators of the arm.

Single-plant and batched, and the control computer's I/O.
"""
