"""Random controller inputs in the law's non-singular domain, for SIL, PIL and benchmarks.

Defined in :mod:`symbolic.sampling` (the proof's numeric cross-check samples
them too, and the symbolic layer does not depend on validation); re-exported
here for the validation tools and the tests.
"""

from __future__ import annotations

from symbolic.sampling import ControllerInputs, random_inputs

__all__ = ["ControllerInputs", "random_inputs"]
