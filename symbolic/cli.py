"""The ``--config``/``--variant`` pair every command that builds the controller takes, and its one error rule.

A bad configuration file is a user's mistake, not a bug: the command prints one
line naming the file, the key, the value and the allowed range (the message of
:class:`~symbolic.config.ConfigError`) and exits with status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .config import VARIANTS, Config, ConfigError, load_config

__all__ = ["add_config_arguments", "config_from_args"]


def add_config_arguments(ap: argparse.ArgumentParser) -> None:
    """``--config FILE.toml`` and ``--variant paper|corrected`` (the variant overrides the file's)."""
    ap.add_argument("--config", type=Path, default=None, help="TOML configuration (default: the paper's values)")
    ap.add_argument("--variant", choices=VARIANTS, default=None, help="F2 adaptive law (overrides the config)")


def config_from_args(args: argparse.Namespace) -> Config | None:
    """The configuration ``args.config``/``args.variant`` name; None (after one line on stderr) if it is refused."""
    try:
        return load_config(args.config, variant=args.variant)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return None
