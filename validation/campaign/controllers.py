"""The controllers a campaign runs: a configuration (vehicle, gains, options) with a label, a hash and a digest.

``--config FILE.toml`` names a controller by the configuration the export
takes (``python -m codegen.export --config``); ``--config default`` (or no
--config) is the default configuration. The whole :class:`~symbolic.config.Config`
travels with each run (``RunSpec.controller``) and every worker builds its C
(:mod:`.build_cache`), so any option the configuration gains later runs too.

The law variant: a campaign spec draws ``variant`` per run. A configuration
that sets ``[options] variant`` (or ``--variant``) *pins* it: every run of that
controller runs it, whatever was drawn. One that does not leaves the variant
to the draw. Either way the draw consumes its number, so the other factors are
drawn alike (common random numbers), the table's ``variant`` column keeps the
drawn value and ``controller_variant`` says what ran.

The delay compensation, the same way: the spec's ``compensation`` factor sets
each run's ``[options] delay_steps`` ('matched': the run's drawn delay; a fixed
N; 'config': the controller's own), unless the controller's configuration
file sets ``delay_steps``, which pins it. So ``--config default --config
nocomp.toml`` (``[options] delay_steps = 0``) with ``compensation = {value =
"matched"}`` compares compensated against uncompensated on the same draws;
``controller_delay_steps`` says what ran.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from symbolic.config import Config, ConfigError, load_config

from .spec import RunSpec

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["DEFAULT_NAME", "Controller", "load_controller", "config_differences", "unique_labels"]

#: What ``--config`` takes for the default configuration.
DEFAULT_NAME = "default"
_SECTIONS = ("vehicle", "gains", "options")


@dataclass(frozen=True)
class Controller:
    """A controller of a campaign: ``config`` (pinning its variant or not), named ``label``, read from ``source``."""

    label: str
    config: Config
    pins_variant: bool
    source: str  # "default" or the file as given on the command line
    pins_delay_steps: bool = False  # the file sets [options] delay_steps: the spec's compensation does not apply

    @property
    def key(self) -> str:
        """Hash of what decides the controller's runs: the whole configuration and what it pins."""
        pins = [self.pins_variant] + (
            [True] if self.pins_delay_steps else []
        )  # the former key where nothing new is pinned
        text = json.dumps([repr(self.config), *pins])
        return hashlib.sha256(text.encode()).hexdigest()[:12]

    @property
    def variant_rule(self) -> str:
        return f"pinned: {self.config.options.variant}" if self.pins_variant else "drawn per run"

    @property
    def compensation_rule(self) -> str:
        if self.pins_delay_steps:
            return f"pinned: {self.config.options.delay_steps}"
        return "the spec's compensation"

    def digest(self) -> str:
        """What differs from the default configuration, one line (the table's ``config_diff``)."""
        diffs = [f"{name}={_fmt(value)}" for name, value, _, _ in config_differences(self.config)]
        pinned = [f"delay_steps {self.compensation_rule}"] if self.pins_delay_steps else []
        return "; ".join([*diffs, f"variant {self.variant_rule}", *pinned])

    def apply(self, run: RunSpec) -> RunSpec:
        """``run`` with this controller: its configuration, with the run's drawn variant unless it pins one and
        the run's compensation (delay_steps) unless it pins that."""
        cfg = self.config if self.pins_variant else _with_variant(self.config, run.variant)
        if not self.pins_delay_steps:
            cfg = run.compensated(cfg)
        return dataclasses.replace(run, controller=cfg)

    def columns(self) -> dict[str, str]:
        """The table's columns naming this controller (``controller`` goes first, the others last)."""
        return {"controller": self.label, "config_hash": self.key, "config_diff": self.digest()}

    def args(self) -> list[str]:
        """The --config argument that names this controller again."""
        return ["--config", self.source]


@lru_cache(maxsize=64)
def _with_variant(cfg: Config, variant: str) -> Config:
    return cfg if cfg.options.variant == variant else cfg.with_options(variant=variant)


def _fmt(v: object) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def config_differences(cfg: Config) -> list[tuple[str, object, object, str]]:
    """(section.name, value, default, unit) of every field of ``cfg`` that differs from the default, the variant
    aside (a campaign's controller states its variant rule)."""
    default = Config()
    out = []
    for section in _SECTIONS:
        mine, theirs = getattr(cfg, section), getattr(default, section)
        for f in dataclasses.fields(mine):
            if section == "options" and f.name == "variant":
                continue
            value, default_value = getattr(mine, f.name), getattr(theirs, f.name)
            if value != default_value:
                out.append((f"{section}.{f.name}", value, default_value, f.metadata.get("unit", "")))
    return out


def _sets_option(path: Path, name: str) -> bool:
    with path.open("rb") as fh:  # load_config has read and validated it: this re-read cannot fail differently
        data = tomllib.load(fh)
    options = data.get("options", {})
    return isinstance(options, dict) and name in options


def load_controller(arg: str, variant: str | None = None, notes: list[str] | None = None) -> Controller:
    """The controller ``--config ARG`` names (``default`` or a TOML file); ``variant`` (--variant) pins every one.

    :class:`~symbolic.config.ConfigError` (one line naming the file, key and allowed values) if the file is refused;
    ``notes`` receives what the file says that model (1) neglects, as :func:`~symbolic.config.load_config`'s do.
    """
    if arg == DEFAULT_NAME:
        cfg = load_config(None, variant)
        return Controller(DEFAULT_NAME, cfg, variant is not None, DEFAULT_NAME)
    path = Path(arg)
    cfg = load_config(path, variant, notes)
    return Controller(
        _label(path.stem),
        cfg,
        variant is not None or _sets_option(path, "variant"),
        arg,
        _sets_option(path, "delay_steps"),
    )


def _label(stem: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", stem) or "config"


def unique_labels(controllers: list[Controller]) -> list[Controller]:
    """The controllers with labels made unique (a repeated label gets -2, -3, ...); ConfigError for a
    controller given twice (the same configuration and variant rule)."""
    seen_keys: dict[str, Controller] = {}
    labels: set[str] = set()
    out = []
    for c in controllers:
        if c.key in seen_keys:
            raise ConfigError(
                f"--config {c.source}: the same controller as --config {seen_keys[c.key].source} "
                "(identical configuration and variant rule); give each controller once"
            )
        seen_keys[c.key] = c
        label, k = c.label, 2
        while label in labels:
            label, k = f"{c.label}-{k}", k + 1
        labels.add(label)
        out.append(dataclasses.replace(c, label=label))
    return out
