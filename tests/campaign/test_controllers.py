"""--config: any controller configuration runs on the spec's draws; its variant rule, hash, digest; bad files exit 2."""

from __future__ import annotations

import pytest

from symbolic.config import Config, ConfigError
from validation.campaign.controllers import DEFAULT_NAME, config_differences, load_controller, unique_labels

pytestmark = pytest.mark.campaign


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_a_config_that_sets_the_variant_pins_it_and_one_that_does_not_leaves_the_draw(tmp_path, small_runs):
    pinned = load_controller(str(_write(tmp_path, "pinned.toml", '[options]\nvariant = "corrected"\n')))
    drawn = load_controller(str(_write(tmp_path, "gains.toml", "[gains]\nk1 = 2.0\n")))
    assert pinned.pins_variant and not drawn.pins_variant
    variants = {r.variant for r in small_runs}
    assert variants == {"paper", "corrected"}  # the small spec draws both
    for r in small_runs:
        assert pinned.apply(r).controller.options.variant == "corrected"
        assert drawn.apply(r).controller.options.variant == r.variant
        assert drawn.apply(r).controller.gains.k1 == 2.0
        # only the controller changes: every drawn field is the run's own (common random numbers)
        drawn_cols = {k: v for k, v in r.columns().items() if not k.startswith("controller")}
        assert {k: v for k, v in pinned.apply(r).columns().items() if not k.startswith("controller")} == drawn_cols
    # --variant pins every controller, the default one included
    assert load_controller(DEFAULT_NAME, "paper").pins_variant
    assert not load_controller(DEFAULT_NAME).pins_variant


def test_hash_and_digest_name_what_differs_from_the_default(tmp_path):
    default = load_controller(DEFAULT_NAME)
    assert default.digest() == "variant drawn per run" and config_differences(default.config) == []
    c = load_controller(str(_write(tmp_path, "mine.toml", "[gains]\nk1 = 2.5\n[options]\ntau_u_max = 1500.0\n")))
    assert c.label == "mine"
    assert c.digest() == "gains.k1=2.5; options.tau_u_max=1500; variant drawn per run"
    assert [d[0] for d in config_differences(c.config)] == ["gains.k1", "options.tau_u_max"]
    assert c.key != default.key and len(c.key) == 12
    # the same configuration pinned to its variant is another controller (its runs differ)
    assert load_controller(str(tmp_path / "mine.toml"), "paper").key != c.key


def test_labels_are_made_unique_and_a_controller_given_twice_is_refused(tmp_path):
    (tmp_path / "a").mkdir()
    one = load_controller(str(_write(tmp_path, "tuned.toml", "[gains]\nk1 = 2.0\n")))
    two = load_controller(str(_write(tmp_path / "a", "tuned.toml", "[gains]\nk1 = 3.0\n")))
    assert [c.label for c in unique_labels([one, two])] == ["tuned", "tuned-2"]
    with pytest.raises(ConfigError, match="the same controller as --config"):
        unique_labels([one, load_controller(str(tmp_path / "tuned.toml"))])


def test_a_bad_config_is_refused_naming_the_key(tmp_path):
    with pytest.raises(ConfigError, match=r"gains.k1 = -1.0: must be > 0"):
        load_controller(str(_write(tmp_path, "bad.toml", "[gains]\nk1 = -1.0\n")))
    with pytest.raises(ConfigError, match="does not exist"):
        load_controller(str(tmp_path / "missing.toml"))
    assert Config() == load_controller(DEFAULT_NAME).config


def test_the_spec_s_compensation_sets_delay_steps_unless_the_config_pins_it(tmp_path):
    # compensation 'matched': each run's controller compensates its own drawn delay; a config that sets
    # delay_steps pins it (compensated against uncompensated on the same draws, one campaign); 'config' (the
    # default spec's) leaves every controller as configured. The drawn columns are the same for all (paired).
    from validation.campaign.spec import load_spec

    spec_file = _write(tmp_path, "matched.toml", '[draw]\ncompensation = { value = "matched" }\n')
    spec = load_spec(spec_file)
    runs = [spec.draw(i, spec.seed) for i in range(30)]
    assert {r.delay for r in runs} == {0, 1, 2} and all(r.compensation == "matched" for r in runs)
    default = load_controller(DEFAULT_NAME)
    nocomp = load_controller(str(_write(tmp_path, "nocomp.toml", "[options]\ndelay_steps = 0\n")))
    assert nocomp.pins_delay_steps and not default.pins_delay_steps
    assert "delay_steps pinned: 0" in nocomp.digest() and nocomp.key != default.key
    for r in runs:
        assert default.apply(r).controller.options.delay_steps == r.delay
        assert nocomp.apply(r).controller.options.delay_steps == 0
        assert default.apply(r).columns()["controller_delay_steps"] == r.delay
        drawn = {k: v for k, v in r.columns().items() if not k.startswith("controller")}
        assert {k: v for k, v in nocomp.apply(r).columns().items() if not k.startswith("controller")} == drawn
    plain = load_spec(None).draw(3, 2015)
    assert plain.compensation == "config" and default.apply(plain).controller == Config().with_options(
        variant=plain.variant
    )
