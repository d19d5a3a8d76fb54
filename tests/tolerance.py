"""The one comparison rule the numeric tests share: validation.host.compare's, with an assertion.

Its reasoning is in :mod:`validation.host.compare`: each output column is compared
relative to the size the quantity has in the sample, since outputs cross zero.
"""

from __future__ import annotations

import numpy as np

from validation.host.compare import column_scaled_error


def assert_close_columns(actual: np.ndarray, expected: np.ndarray, rtol: float, names: tuple[str, ...]) -> None:
    expected = np.atleast_2d(expected)
    assert np.all(np.isfinite(expected)), "reference has non-finite values: sample outside the domain"
    err = column_scaled_error(actual, expected)
    worst = err.max(axis=0)
    bad = [
        f"{n}: {w:.2e} (row {int(err[:, k].argmax())})" for k, (n, w) in enumerate(zip(names, worst)) if not w <= rtol
    ]
    assert not bad, f"outputs beyond rtol {rtol:g}: " + "; ".join(bad)
