"""docs/configuration.md is what `python -m symbolic.config_doc` writes now, and what it says is the configuration."""

from __future__ import annotations

import dataclasses
import difflib
import re
import sys
from pathlib import Path

import pytest

from symbolic import config_doc
from symbolic.config import Config
from tests.cli import refused

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 only
    import tomli as tomllib

pytestmark = pytest.mark.symbolic

PAGE = Path(__file__).resolve().parents[2] / "docs" / "configuration.md"


def test_configuration_page_is_fresh():
    new, old = config_doc.configuration_markdown(), PAGE.read_text()
    diff = "".join(
        difflib.unified_diff(old.splitlines(True), new.splitlines(True), "docs/configuration.md", "fresh", n=2)
    )
    assert new == old, f"docs/configuration.md is stale; refresh with `{config_doc.REFRESH}`:\n{diff[:4000]}"


def test_the_page_covers_every_section_and_field():
    assert [name for name, _ in config_doc.SECTIONS] == [f.name for f in dataclasses.fields(Config)]
    text = config_doc.configuration_markdown()
    for name, cls in config_doc.SECTIONS:
        table = text.split(f"## `[{name}]`", 1)[1].split("\n## ", 1)[0]
        rows = re.findall(r"^\| `(\w+)` \| `([^`]*)` \| ([^|]*) \|", table, re.M)
        fields = dataclasses.fields(cls)
        assert [r[0] for r in rows] == [f.name for f in fields]
        for (_, default, unit), f in zip(rows, fields):
            assert unit.strip() == f.metadata.get("unit", ""), f.name
            if "unset" in f.metadata:  # left out by default (options.tau_u_min): what it then stands for
                assert f.default is None and default == f.metadata["unset"], f.name
                continue
            assert tomllib.loads(f"x = {default}")["x"] == f.default, f.name


def test_the_pages_toml_file_loads_as_the_defaults():
    text = config_doc.configuration_markdown()
    block = text.split("```toml\n", 1)[1].split("```", 1)[0]
    assert Config.from_mapping(tomllib.loads(block)) == Config()


def test_the_cli_writes_the_page_and_refuses_a_missing_folder(tmp_path, capsys):
    out = tmp_path / "configuration.md"
    assert config_doc.main(["--out", str(out)]) == 0
    assert out.read_text() == config_doc.configuration_markdown()
    err = refused(config_doc.main, ["--out", str(tmp_path / "nope" / "c.md")], capsys)
    assert "--out" in err and "does not exist" in err
