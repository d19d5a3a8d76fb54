"""The linter and the formatter configured in pyproject.toml ([tool.ruff]) pass over the whole project, as CI runs
them: ``ruff check`` finds nothing (line length included) and ``ruff format --check`` would change no file."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    "command", [["check", "--no-cache"], ["format", "--check", "--no-cache"]], ids=["lint", "format"]
)
def test_ruff_finds_nothing(command):
    res = subprocess.run([sys.executable, "-m", "ruff", *command, str(ROOT)], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
