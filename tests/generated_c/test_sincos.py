"""The float32 C's fused sin/cos (codegen/sincos.py) against double libm, its Eva spelling, and its NumPy model.

The helper ``uuv_dsmc_f32_sincos`` is taken from the generated file as it
is and compiled twice: as compilers read it, and with its ``__FRAMAC__``
branches (the range compares, the clamp of r that Frama-C/Eva analyses).
Both must give the same bits; sin and cos must be within
``codegen.sincos.ULP_BOUND`` ulps of double libm's (glibc's sin/cos, whose
own error, below one double ulp, is 2^-29 of a float32 ulp). CI runs a fixed
slice: every edge (0, -0, subnormals, FLT_MIN, the float32 values next to each
multiple of pi/4 over the domain, PSI_MAX and its neighbours, +-Inf, NaN,
values beyond) and 2^21 seeded values (uniform over the domain, and
log-uniform magnitudes down to 2^-40 PSI_MAX), and the exhaustive sweep of every float32
|x| <= PSI_MAX (about 2.35e9 values; ``python -m validation.formal.sweep``, docs/formal.md).
The driver is validation/formal/csrc/sincos_sweep.c, shared with that command.
"""

from __future__ import annotations

import numpy as np
import pytest

from codegen.paths import GENERATED as GEN
from codegen.sincos import PSI_LIMIT, ULP_BOUND, sincos_f32
from tests.toolchains import require_tools
from validation.formal.sweep import TOP, build_sweep, run_slice, run_sweep

pytestmark = pytest.mark.sil


@pytest.fixture(scope="module")
def sweep_exe(tmp_path_factory):
    require_tools("gcc")
    return build_sweep(GEN, tmp_path_factory.mktemp("sincos"))


def test_within_the_ulp_bound_and_the_eva_spelling_agrees(sweep_exe):
    res = run_slice(sweep_exe)
    assert res.n > 2_000_000, res.n
    assert res.differ == 0, f"{res.differ} values where the __FRAMAC__ spelling differs (or sin(-0) is not -0)"
    assert res.libm_bad == 0, f"{res.libm_bad} values beyond PSI_MAX not libm's"
    # ULP_BOUND is the max over every float32 |x| <= PSI_MAX (the exhaustive walk); the slice's
    # edges (next to multiples of pi/2, where the reduction is hardest) must not exceed it.
    assert res.max_s <= ULP_BOUND, f"sin: {res.max_s} ulp at {res.worst_s}"
    assert res.max_c <= ULP_BOUND, f"cos: {res.max_c} ulp at {res.worst_c}"


def test_every_float32_psi_in_the_domain_gives_both_spellings_the_same_bits(sweep_exe):
    # The exhaustive sweep (python -m validation.formal.sweep): every float32 |psi| <= PSI_MAX, both
    # signs, what the float32 Eva proof rests on (its __FRAMAC__ clamps are the identity there).
    res, done = run_sweep(sweep_exe, jobs=2, chunks=8, progress=lambda _s: None)
    assert done == 8 and res.n == 2 * (TOP + 1), res.n
    assert res.differ == 0 and res.libm_bad == 0, res.summary()
    assert res.max_s <= ULP_BOUND and res.max_c <= ULP_BOUND, res.summary()


def test_numpy_model_is_the_c_bit_for_bit(sweep_exe, tmp_path):
    # validation.host.trace replays the float32 step with codegen.sincos.sincos_f32: it must be the C's.
    dump = tmp_path / "dump.bin"
    run_slice(sweep_exe, dump)
    rows = np.fromfile(dump, dtype=np.uint32).reshape(-1, 3)
    pick = np.r_[np.arange(0, min(len(rows), 3000)), np.random.default_rng(14).integers(0, len(rows), 2000)]
    bad = []
    for x_bits, s_bits, c_bits in rows[pick]:
        x = x_bits.view(np.float32)
        if not abs(x) <= PSI_LIMIT:
            continue  # libm's there (checked by the C driver), which the model only approximates
        s, c = sincos_f32(x)
        if (np.float32(s).view(np.uint32), np.float32(c).view(np.uint32)) != (s_bits, c_bits):
            bad.append(float(x))
    assert not bad, f"{len(bad)} values where the model differs from the C, e.g. {bad[:5]}"


def test_the_sweep_sees_a_clamp_that_changes_a_value(tmp_path):
    # Not vacuous: with the __FRAMAC__ clamp of r tightened below the reduced arguments that occur
    # (|r| reaches 0.786), the two spellings differ and the sweep's check fails.
    require_tools("gcc")
    text = (GEN / "uuv_dsmc_f32.c").read_text()
    assert "r = r < -0.7862f ? -0.7862f : (r > 0.7862f ? 0.7862f : r);" in text  # the clamp of r
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / "uuv_dsmc_f32.c").write_text(text.replace("0.7862f", "0.7f"))
    res = run_slice(build_sweep(tmp_path / "src", tmp_path / "build"))
    assert res.differ > 0 and not res.ok
