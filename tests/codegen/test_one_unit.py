"""codegen.one_unit: the step's body in PREFIX_api.c is the body of PREFIX_step_status, statement for statement.

The C API compiles its own copy of the body (so it is inlined into ctl_step);
tests/generated_c/test_api.py checks its results bit for bit against the CasADi
Function. Here the committed texts: the copy differs from the body in the
step's file only by the names of the static functions.
"""

from __future__ import annotations

import re

import pytest

from codegen.one_unit import BODY_NAME, step_body_copy
from codegen.paths import GENERATED as GEN
from codegen.rewrite import RewriteError

pytestmark = pytest.mark.codegen


@pytest.mark.parametrize("prefix", ["uuv_dsmc", "uuv_dsmc_f32"])
def test_api_copy_is_the_step_status_body(prefix):
    c_text = (GEN / f"{prefix}.c").read_text()
    api = (GEN / f"{prefix}_api.c").read_text()
    fn = re.search(
        rf"int {prefix}_step_status\(const casadi_real\*\* arg[^)]*\)\{{\n  return (casadi_f\d+)\(", c_text
    ).group(1)
    body = re.search(rf"^static int {fn}\(.*?\n\}}\n", c_text, re.M | re.S).group(0)
    copy = re.search(rf"^static int {BODY_NAME}\(.*?\n\}}\n", api, re.M | re.S).group(0)
    renamed = re.sub(r"\bcasadi_(sq|sign|fabs|fmax|fmin)\(", rf"{BODY_NAME}_\1(", body.replace(fn, BODY_NAME))
    assert copy == renamed
    assert f"{prefix}_step_status(" not in api  # ctl_step calls the copy, not the other file's function
    assert "step_status_body(arg, res, iw, w, 0)" in api


def test_missing_body_is_refused():
    with pytest.raises(RewriteError, match="forwarded_body: expected uuv_dsmc_step_status to forward"):
        step_body_copy("int unrelated(void) { return 0; }\n", "uuv_dsmc_step_status")
