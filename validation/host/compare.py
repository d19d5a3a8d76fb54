"""The comparison rule of every numeric check of the generated C: error relative to the column's size.

Two evaluations of one formula in floating point, by different operation
orders or precisions, differ by a few ulp of the *terms summed*, not of the
result: where an output crosses zero a pure relative test is meaningless. So
column k is compared as |a - b| / (|b| + scale_k), with scale_k the column's
RMS over the sample, i.e. relative to the size the quantity has there.
"""

from __future__ import annotations

import numpy as np

__all__ = ["column_scaled_error"]


def column_scaled_error(actual: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """Per row and column, |actual - expected| / (|expected| + RMS of the expected column)."""
    actual, expected = np.atleast_2d(actual), np.atleast_2d(expected)
    if actual.shape != expected.shape:
        raise ValueError(f"shapes differ: {actual.shape} vs {expected.shape}")
    scale = np.sqrt(np.mean(expected**2, axis=0))
    return np.abs(actual - expected) / (np.abs(expected) + scale)
