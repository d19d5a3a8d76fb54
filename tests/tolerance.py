"""The one comparison rule the numeric tests share, with its reasoning.

Two evaluations of the same formula in double precision, by different
operation orders, differ by a few ulp of the *terms summed*, not of the
result: where an output crosses zero a pure relative test is meaningless. So
each output column k is compared as |a - b| <= rtol * (|b| + scale_k), with
scale_k the column's RMS over the sample, i.e. relative to the size the
quantity has in this sample.
"""

from __future__ import annotations

import numpy as np


def assert_close_columns(actual: np.ndarray, expected: np.ndarray, rtol: float, names: tuple[str, ...]) -> None:
    actual, expected = np.atleast_2d(actual), np.atleast_2d(expected)
    assert actual.shape == expected.shape, (actual.shape, expected.shape)
    assert np.all(np.isfinite(expected)), "reference has non-finite values: sample outside the domain"
    scale = np.sqrt(np.mean(expected**2, axis=0))
    err = np.abs(actual - expected) / (np.abs(expected) + scale)
    worst = err.max(axis=0)
    bad = [f"{n}: {w:.2e} (row {int(err[:, k].argmax())})" for k, (n, w) in enumerate(zip(names, worst)) if not w <= rtol]
    assert not bad, f"outputs beyond rtol {rtol:g}: " + "; ".join(bad)
