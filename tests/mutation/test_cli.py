"""`python -m validation.mutation` refuses bad arguments before building anything; its mutant lists are complete."""

from __future__ import annotations

import pytest

from tests.cli import forbid, refused
from validation.mutation import cli
from validation.mutation.python_mutants import config_default_lines
from validation.mutation.template import template_mutants

pytestmark = pytest.mark.mutation


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--sample", "-1"], "--sample -1: must be >= 0"),
        (["--seed", "-3"], "--seed -3: must be >= 0"),
        (["--timeout", "5"], "--timeout 5: must be in [10, 3600] s"),
        (["--files", "nope"], "invalid choice: 'nope'"),
        (["--workers", "0"], "--workers 0: must be in [1, 64]"),
        (["--only", "/nonexistent/survivors.txt"], "--only /nonexistent/survivors.txt: cannot read it"),
    ],
)
def test_bad_arguments_are_refused_before_any_work(monkeypatch, capsys, argv, words):
    forbid(monkeypatch, cli, "all_mutants", "Pool")
    assert words in refused(cli.main, argv, capsys)


def test_a_before_revision_outside_the_history_is_one_line_exit_2(monkeypatch, capsys):
    forbid(monkeypatch, cli, "all_mutants", "Pool")
    assert cli.main(["--before", "0123456789abcdef0123456789abcdef01234567"]) == 2
    err = capsys.readouterr().err
    assert "--before 0123456789abcdef0123456789abcdef01234567: no such commit" in err and "--no-before" in err, err


def test_template_mutants_skip_comments_and_placeholders():
    text = "/* a < b */\n#define X (1 < 2)\nif (a <= ${max}) return 0; /* c == d */\n"
    muts = template_mutants(text)
    assert {(m.line, m.old, m.new) for m in muts} == {(3, "<=", "<"), (3, "<=", ">="), (3, "0", "1")}
    assert muts[0].apply(text).split("\n")[2] == "if (a < ${max}) return 0; /* c == d */"


def test_config_mutants_are_the_field_defaults_only():
    src = "class Gains:\n    k1: float = _num(1.7)\n    def f(self):\n        return 2\nX = 3\n"
    assert config_default_lines(src) == {2}


def test_every_equivalence_names_a_mutant_of_todays_sources():
    # Names carry line numbers, so an edit above a mutated line renames its mutants; a stale key would
    # leave a survivor "not explained" and an explanation pointing at nothing. The template's mutants are
    # ours and always listed; the Python ones need cosmic-ray (the mutation extra; without it the next test).
    import importlib.util

    from validation.mutation.equivalent import EQUIVALENT

    with_python = importlib.util.find_spec("cosmic_ray") is not None
    muts = cli.all_mutants(list(cli.FILES)) if with_python else template_mutants((cli.ROOT / cli.TEMPLATE).read_text())
    names = {f"{cli.mutant_path(m)}: {m.label}" for m in muts}
    checked = {k for k in EQUIVALENT if with_python or k.startswith(cli.TEMPLATE + ":")}
    assert checked, "no equivalence key checked"
    stale = sorted(checked - names)
    assert not stale, f"equivalent.py names mutants that no longer exist: {stale}"


#: The source text a cosmic-ray operator mutates, by the operator's name (the first operand of its name).
_TOKENS = {
    "Eq": "==",
    "NotEq": "!=",
    "Lt": "<",
    "LtE": "<=",
    "Gt": ">",
    "GtE": ">=",
    "Is": " is ",
    "IsNot": " is not ",
    "In": " in ",
    "NotIn": " not in ",
    "Add": "+",
    "Sub": "-",
    "Mul": "*",
    "Div": "/",
    "FloorDiv": "//",
    "Mod": "%",
    "Pow": "**",
    "LShift": "<<",
    "RShift": ">>",
    "BitOr": "|",
    "BitAnd": "&",
    "BitXor": "^",
}


def _mutated_text(operator: str) -> str | None:
    """What must stand on the line of a mutant of ``operator`` (None: an operator this check does not know)."""
    kind, _, operands = operator.removeprefix("core/").partition("_")
    if kind in ("ReplaceComparisonOperator", "ReplaceBinaryOperator"):
        return _TOKENS.get(operands.split("_")[0])
    return {"ReplaceTrueWithFalse": "True", "ReplaceFalseWithTrue": "False"}.get(kind)


def test_every_python_equivalence_points_at_a_line_holding_what_it_mutates():
    """Without cosmic-ray (CI's case): each equivalence of a Python mutant names a line of today's source that
    holds the operator it mutates (a number for NumberReplacer). An edit above it moves the line, and a moved
    key almost always lands on a line without that operator: the check cosmic-ray's full list makes above, in
    the small."""
    import re

    from validation.mutation.equivalent import EQUIVALENT

    keys = [k for k in EQUIVALENT if not k.startswith(cli.TEMPLATE + ":")]
    assert keys, "no Python equivalence"
    wrong = []
    for key in keys:
        m = re.fullmatch(r"(\S+): line (\d+): (\S+) #\d+", key)
        assert m, key
        path, line, operator = m.group(1), int(m.group(2)), m.group(3)
        text = (cli.ROOT / path).read_text().splitlines()[line - 1]
        token = _mutated_text(operator)
        if operator == "core/NumberReplacer":
            ok = re.search(r"\d", text) is not None
        else:
            assert token is not None, f"{key}: an operator this check does not know"
            ok = token in text
        if not ok:
            wrong.append(f"{key}: line {line} is {text.strip()!r}")
    assert not wrong, "equivalences at lines that do not hold what they mutate:\n" + "\n".join(wrong)
