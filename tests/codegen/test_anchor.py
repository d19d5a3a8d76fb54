"""codegen's rhs Function (after its CSE and reciprocal rewrites) computes the proof's SymPy law, where no guard acts.

The proof (symbolic/proof) imports nothing of codegen: it anchors the SymPy law
to law_quantities over CasADi and takes the Function to compare as an argument,
which this test gives it: the one the C is emitted from.
"""

from __future__ import annotations

import casadi as ca
import pytest

from codegen.functions import rhs_function
from symbolic.config import VARIANTS, Config
from symbolic.proof.numeric import RTOL_ANCHOR, casadi_anchor

pytestmark = pytest.mark.codegen

#: States per variant: 2,000 random ones exercise every term of ctrl_dot (the proof's own run takes 20,000).
N = 2000


def test_emitted_rhs_is_the_proof_law():
    anchors = casadi_anchor(Config(), rhs_function, n=N)
    assert [a.variant for a in anchors] == list(VARIANTS)
    for a in anchors:
        assert a.function == "codegen.functions.rhs_function"
        # the guards are inactive on almost all sampled states (|cos psi_e| >= 0.2, vp >= 0.5 m/s)
        assert a.n_compared > 0.9 * N and a.passed, (a.variant, a.worst)


def test_the_anchor_sees_a_wrong_function():
    """A Function off by 1e-9 relative (a hundred times the tolerance) fails the anchor."""

    def off(cfg: Config) -> ca.Function:
        f = rhs_function(cfg)
        args = [ca.SX.sym(f.name_in(i), f.size1_in(i)) for i in range(f.n_in())]
        ctrl_dot, diag = f(*args)
        return ca.Function("off", args, [ctrl_dot * (1 + 100 * RTOL_ANCHOR), diag])

    assert not any(a.passed for a in casadi_anchor(Config(), off, n=200))
