"""validation.tune.training: the candidate's runs carry the compensation each run's spec factor asks for."""

from __future__ import annotations

import pytest

from symbolic.config import Config
from validation.campaign.spec import load_spec
from validation.tune.training import with_controller

pytestmark = pytest.mark.closedloop


def _runs(tmp_path, compensation, n: int = 30):
    """Runs 0..n-1 of the default spec with the compensation factor set to ``compensation``."""
    f = tmp_path / "spec.toml"
    f.write_text(f"[draw]\ncompensation = {{ value = {compensation!r} }}\n".replace("'", '"'))
    spec = load_spec(f)
    return [spec.draw(i, 2015) for i in range(n)]


def test_a_matched_spec_tunes_the_compensated_controller(tmp_path):
    # The issue-23 bug this guards: the candidate's config replaced the run's controller, and with it the
    # delay_steps the spec's 'matched' had set, so "tuning with compensation" tuned without it.
    cand = Config.from_mapping({"gains": {"k1": 3.0}})
    runs = with_controller(_runs(tmp_path, "matched"), cand)
    assert {r.delay for r in runs} == {0, 1, 2}  # every delay drawn among the 30
    assert all(r.controller.options.delay_steps == r.delay for r in runs)
    assert all(r.controller.gains.k1 == 3.0 for r in runs)


def test_a_fixed_or_own_compensation_is_kept(tmp_path):
    cand = Config.from_mapping({"options": {"delay_steps": 1}})
    assert all(r.controller.options.delay_steps == 1 for r in with_controller(_runs(tmp_path, "config"), cand))
    assert all(r.controller.options.delay_steps == 2 for r in with_controller(_runs(tmp_path, 2), Config()))
    assert all(r.controller.options.delay_steps == 0 for r in with_controller(_runs(tmp_path, "off"), cand))
