"""The oracle comparison, shared by the SIL tests and the in-process mutant tests: what differs, by name."""

from __future__ import annotations

import numpy as np

from validation.host.compare import column_scaled_error

from . import cases, spec
from validation.host.sampling import random_inputs

__all__ = ["RTOL_F64", "RTOL_F32", "CTRL", "rows", "problems"]

CTRL = ("tau_u", "tau_r", "F1_hat", "F2_hat", "F3_hat")

# Double: the oracle reaches the same real numbers by other formulas (body-frame
# closed forms, (25) instead of differentiated code), so the two roundings differ
# by a few ulp of the terms summed, amplified by the floored divisions (1/rd_den_min
# = 20 in rd, 1/vp_min^2 = 400 in psi_d_dot): measured 6e-14 (column-scaled,
# all three builds; tests.tolerance). 1e-11 keeps over two orders of margin; a changed term shows at 1e-4 or more.
RTOL_F64 = 1e-11
# float32 against the double oracle fed the float-rounded inputs: float rounding
# (u = 6e-8) of ~200 operations, with cancellation in vp cos(psi_e) near the rd
# floor (terms of size vp = 1 summing to 0.05: x20) and the same divisions:
# measured 3.8e-7 (default build) and 1.1e-6 (corrected-sat, gamma3 = 3: larger
# F3_hat steps), both at the reverse threshold rows (vp = 100 m/s); 5e-6 is ~5x
# the worst and still 1e3 below a changed term.
RTOL_F32 = 5e-6


def rows(law: spec.Law, offsets) -> tuple[list[str], tuple[np.ndarray, ...]]:
    """Threshold rows of every family plus random rows of the non-singular domain and of the whole heading circle."""
    r = cases.threshold_rows(law, offsets)
    labels, arrays = list(r.label), list(r.arrays())
    for k, min_cos in enumerate((0.2, 0.0)):
        x = random_inputs(400, np.random.default_rng(16 + k), min_cos=min_cos)
        for a, new in enumerate((x.eta, x.nu, x.ctrl, x.ref, x.dt[:, 0])):
            arrays[a] = np.concatenate([arrays[a], new])
        labels += [f"random min_cos {min_cos} #{i}" for i in range(len(x))]
    return labels, tuple(arrays)


def _columns(actual, expected, rtol, names) -> list[str]:
    err = column_scaled_error(np.asarray(actual), expected)
    return [
        f"{n}: {err[:, k].max():.2e} (row {int(err[:, k].argmax())})"
        for k, n in enumerate(names)
        if not err[:, k].max() <= rtol
    ]


def problems(
    labels, expected_next, expected_flags, got_next, got_flags, rtol, got_rhs=None, expected=None
) -> list[str]:
    """Every way the implementation differs from the oracle: columns beyond rtol, flags that differ by row."""
    out = _columns(got_next, expected_next, rtol, CTRL)
    bad = np.flatnonzero(np.any(np.asarray(got_flags) != expected_flags, axis=1))
    out += [f"flags at {labels[i]}: got {np.asarray(got_flags)[i]}, oracle {expected_flags[i]}" for i in bad[:10]]
    if got_rhs is not None:
        out += _columns(got_rhs[0], expected.ctrl_dot, rtol, spec.CTRL_DOT)
        out += _columns(got_rhs[1], expected.diag, rtol, spec.DIAG)
    return out
