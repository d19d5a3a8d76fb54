"""The [tune] table: defaults, overrides from a campaign spec, errors that name the key and the range."""

from __future__ import annotations

import pytest

from validation.tune.settings import SettingsError, load_settings

pytestmark = pytest.mark.tune


def test_a_spec_overrides_only_the_keys_it_names(tmp_path):
    spec = tmp_path / "campaign.toml"
    spec.write_text("[tune]\ntraining_runs = 4\n[tune.weights]\nreversal = 3.5\n")
    base, s = load_settings(), load_settings(spec)
    assert s.training_runs == 4 and s.weights.reversal == 3.5
    assert s.budget == base.budget and s.weights.effort == base.weights.effort


def test_a_spec_without_tune_table_gives_the_defaults(tmp_path):
    spec = tmp_path / "campaign.toml"
    spec.write_text("[other]\nx = 1\n")
    assert load_settings(spec) == load_settings()


@pytest.mark.parametrize(
    "text, words",
    [
        ("[tune]\nbudgt = 3\n", ["unknown key", "budgt", "budget"]),
        ("[tune]\ntraining_runs = 0\n", ["tune.training_runs = 0", "[1, 100000]"]),
        ("[tune]\npopsize = 2.5\n", ["tune.popsize", "integer"]),
        ("[tune.weights]\nreversal = -1.0\n", ["tune.weights.reversal = -1.0", "[0, 1e+06]"]),
        ("[tune.weights]\nsaturation_allowed = 1.5\n", ["saturation_allowed", "[0, 1]"]),
        ("[tune]\nsigma0 = true\n", ["tune.sigma0", "number"]),
        ("[tune\n", ["not valid TOML"]),
    ],
)
def test_bad_values_name_key_and_range(tmp_path, text, words):
    spec = tmp_path / "campaign.toml"
    spec.write_text(text)
    with pytest.raises(SettingsError) as exc:
        load_settings(spec)
    for w in words:
        assert w in str(exc.value)


def test_a_missing_spec_file_is_a_settings_error(tmp_path):
    with pytest.raises(SettingsError, match="does not exist"):
        load_settings(tmp_path / "nope.toml")


def test_the_campaign_accepts_a_spec_with_a_tune_table(tmp_path):
    """One file serves both commands: the campaign ignores [tune], the tuner reads it."""
    from validation.campaign.spec import load_spec

    spec = tmp_path / "campaign.toml"
    spec.write_text("[campaign]\nruns = 7\n[tune]\nbudget = 36\n")
    assert load_spec(spec).runs == 7
    assert load_settings(spec).budget == 36


def test_the_default_spec_by_name_is_the_packaged_one():
    assert load_settings("default.toml") == load_settings()
