"""The SymForce peer: its header is cached by the law's hash, and without SymForce every row says why.

The measured rows themselves are covered by test_bench (CI installs SymForce
through the `test` extra, so there they must be measured).
"""

from __future__ import annotations

import dataclasses
import importlib.util

import pytest

from symbolic.config import Config
from validation.bench import c_timing, code_size, impls, op_counts, report

pytestmark = pytest.mark.bench

needs_symforce = pytest.mark.skipif(importlib.util.find_spec("symforce") is None, reason="SymForce not installed")


@needs_symforce
def test_generation_is_cached_by_the_law_hash(tmp_path):
    from validation.bench.symforce_peer import law_hash, symforce_peer_source

    cfg = Config().with_options(guards=False)
    first = symforce_peer_source(cfg, tmp_path)
    second = symforce_peer_source(cfg, tmp_path)
    assert not first.cached and second.cached and second.generate_seconds == 0.0
    assert first.header == second.header and first.law_hash == second.law_hash == law_hash(cfg)
    assert first.total_ops > 0 and 'extern "C" int symforce_step' in first.wrapper.read_text()
    # Another configuration is another law: its own cache entry.
    other = dataclasses.replace(cfg, gains=dataclasses.replace(cfg.gains, k1=cfg.gains.k1 * 2))
    assert law_hash(other) != law_hash(cfg)


@needs_symforce
def test_the_peer_refuses_the_law_with_guards(tmp_path):
    from validation.bench.symforce_peer import symforce_peer_source

    with pytest.raises(ValueError, match="without guards"):
        symforce_peer_source(Config(), tmp_path)


def test_without_symforce_every_row_is_na_with_the_reason(monkeypatch, tmp_path):
    why = "SymForce not installed (python -m pip install symforce)"
    monkeypatch.setattr(impls, "symforce_missing", lambda: why)
    im, sfp = impls._symforce_impl(tmp_path, Config().with_options(guards=False))
    assert sfp is None and not im.available and im.unavailable == why
    ours = impls.Impl("c_double_noguards", "ours", tmp_path / "x.c", "f", "f")
    ref = impls.Impl("c_double", "ref", tmp_path / "x.c", "f", "f")
    ns = {"c_double": [50.0], "c_double_noguards": [45.0], "symforce_peer": []}
    rows = [
        *c_timing.tight_loop_rows([ref, ours, im], ns, {}, 50.0),
        *c_timing.chained_rows([ref, ours, im], ns, 50.0),
        *c_timing.recorded_rows([ref, ours, im], ns, 10, 50.0),
    ]
    sf_rows = [r for r in rows if r.key.endswith("symforce_peer")]
    assert [r.key for r in sf_rows] == ["symforce_peer", "chain_symforce_peer", "rec_symforce_peer"]
    assert all(r.value is None and r.note == f"n/a ({why})" for r in sf_rows)
    assert op_counts._symforce_ops_row(None, why, 210).note == f"n/a ({why})"
    assert code_size._pow_row({"symforce_peer": im}, tmp_path).note == f"n/a ({why})"
    assert code_size._host_size_row(im, None, 3000).note == f"n/a ({why})"
    # The SymForce targets are then not measured (met: None), not failed.
    t = report._ratio_target("x", ns, "symforce_peer", 0.6)
    assert t[1] is None and t[3] is None
