"""Every command that takes --config refuses every malformed file the same way: exit 2, one line naming the file.

The cases and the commands are in ``tests/bad_inputs.py``; each command's
main runs in-process as the shell runs it, the working directory a fresh
folder holding the file. The table of docs/testing.md is a run of it.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from tests import bad_inputs as B

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def reference():
    """codegen.export's outcome per case: what every other command must say too."""
    return B.outcomes(B.COMMANDS[0])


@pytest.mark.parametrize("command", B.COMMANDS, ids=[c[0] for c in B.COMMANDS])
def test_every_command_refuses_every_malformed_file(command, reference):
    got = reference if command is B.COMMANDS[0] else B.outcomes(command)
    problems = []
    for case in B.CASES:
        o = got[case.name]
        lines = o.stderr.strip().splitlines()
        if o.code != 2 or len(lines) != 1 or "Traceback" in o.stderr:
            problems.append(f"{case.name}: exit {o.code}, stderr {o.stderr[-300:]!r}")
            continue
        missing = [w for w in (case.name, *case.words, *([case.field] if case.field else [])) if w not in lines[0]]
        if missing:
            problems.append(f"{case.name}: {missing} not in {lines[0]!r}")
        elif o.message != reference[case.name].message:
            problems.append(
                f"{case.name}: {o.message!r} differs from codegen.export's {reference[case.name].message!r}"
            )
    assert not problems, f"{command[0]}:\n" + "\n".join(problems)


def test_the_list_of_commands_is_every_command_with_a_config_option():
    # A new entry point with --config must join COMMANDS (and so this test's cases).
    found = set()
    for top in ("symbolic", "codegen", "validation"):
        for path in (ROOT / top).rglob("*.py"):
            text = path.read_text()
            nodes = list(ast.walk(ast.parse(text)))
            names = {n.name for n in nodes if isinstance(n, ast.FunctionDef)}
            # a call of (cli.)add_config_arguments, however the formatter lays its arguments out
            adds = any(
                isinstance(n, ast.Call)
                and getattr(n.func, "attr", getattr(n.func, "id", None)) == "add_config_arguments"
                for n in nodes
            )
            if "main" in names and ('"--config"' in text or adds):
                rel = path.relative_to(ROOT).with_suffix("")
                found.add(".".join(rel.parts))
    assert found == {module for _, module, _ in B.COMMANDS}


@pytest.mark.parametrize("case", ["binary.toml", "digits400.toml"])
def test_the_shell_sees_exit_2_and_no_traceback(tmp_path, case):
    # The two tracebacks, through `python -m` itself.
    c = next(c for c in B.CASES if c.name == case)
    B.write_case(c, tmp_path)
    proc = subprocess.run(
        [sys.executable, "-m", "codegen.export", "--config", case, "--out", "gen"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "gen").exists()


def test_the_table_in_testing_md_is_a_run_of_now():
    text = B.DOC.read_text()
    assert B.replaced_section(text, B.table_markdown()) == text, "refresh with `python -m tests.bad_inputs --write`"
