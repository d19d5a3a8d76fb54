"""symbolic.cli, the one command shape: exit codes, one-line usage errors, --config/--variant, --generated,
whole files."""

from __future__ import annotations

import os
import signal
from collections.abc import Mapping
from pathlib import Path

import pytest

from symbolic import cli
from symbolic.config import Config

pytestmark = pytest.mark.symbolic


def test_the_exit_code_table():
    assert [(e.name, int(e)) for e in cli.Exit] == [("OK", 0), ("FAILED", 1), ("USAGE", 2), ("INTERRUPTED", 130)]


def test_a_usage_error_is_one_line_and_exit_2(capsys):
    ap = cli.parser("python -m x", "X.")
    ap.add_argument("--n", type=int)
    with pytest.raises(SystemExit) as exc:
        ap.parse_args(["--n", "many"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err == "python -m x: error: argument --n: invalid int value: 'many' (see python -m x --help)\n"
    with cli.invoked_as("uuv-dsmc x"):
        ap = cli.parser("python -m x")
    with pytest.raises(SystemExit):
        ap.parse_args(["--bogus"])
    assert capsys.readouterr().err.startswith("uuv-dsmc x: error: unrecognized arguments: --bogus")


def test_the_command_decorator_maps_usage_errors_and_ctrl_c(capsys):
    @cli.command
    def main(what: str) -> int:
        if what == "usage":
            raise cli.UsageError("--x 3: must be in [0, 2]")
        if what == "interrupt":
            raise KeyboardInterrupt
        if what == "help":
            raise SystemExit(0)
        return cli.Exit.FAILED

    assert main("usage") == 2 and capsys.readouterr().err == "error: --x 3: must be in [0, 2]\n"
    assert main("interrupt") == 130 and "interrupted" in capsys.readouterr().err
    assert main("fail") == 1
    with pytest.raises(SystemExit):  # argparse's own exits pass through
        main("help")


def _args(argv: list[str], **kw) -> object:
    ap = cli.parser("t")
    cli.add_config_arguments(ap, **kw)
    return ap.parse_args(argv)


def test_config_and_variant(tmp_path):
    assert cli.configuration(_args([])) == Config()
    assert cli.configuration(_args(["--variant", "corrected"])).options.variant == "corrected"
    f = tmp_path / "a.toml"
    f.write_text("[gains]\nk1 = 2.0\n")
    cfg = cli.configuration(_args(["--config", str(f), "--variant", "corrected"]))
    assert cfg.gains.k1 == 2.0 and cfg.options.variant == "corrected"
    assert not hasattr(_args([], variant=False), "variant")


def test_a_repeatable_config_keeps_the_order(tmp_path):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text("[gains]\nk1 = 2.0\n")
    b.write_text("[gains]\nk1 = 3.0\n")
    args = _args(["--config", str(b), "--config", str(a)], repeatable=True)
    assert [c.gains.k1 for c in cli.configurations(args)] == [3.0, 2.0]
    assert cli.configurations(_args([], repeatable=True)) == [Config()]
    with pytest.raises(cli.UsageError, match="given 2 times"):
        cli.configuration(args)


def test_a_bad_config_names_the_flag_and_the_problem(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[gains]\nk1 = -1.0\n")
    with pytest.raises(cli.UsageError) as exc:
        cli.configuration(_args(["--config", str(bad)]))
    assert str(exc.value).startswith(f"--config {bad}: ") and "gains.k1 = -1.0" in str(exc.value)
    assert cli.config_from_args(_args(["--config", str(tmp_path / "none.toml")])) is None
    err = capsys.readouterr().err
    assert err.startswith("error: --config ") and "does not exist" in err and err.count("\n") == 1


def test_generated_folder(tmp_path):
    (tmp_path / "a.c").write_text("")
    assert cli.generated_folder(tmp_path, ["a.c"]) == tmp_path
    with pytest.raises(cli.UsageError, match=r"--generated .*: lacks b\.c, d\.c \("):
        cli.generated_folder(tmp_path, ["a.c", "b.c", "d.c"])
    with pytest.raises(cli.UsageError, match="no such folder"):
        cli.generated_folder(tmp_path / "none", ["a.c"])


def test_a_file_is_whole_or_untouched(tmp_path):
    path = tmp_path / "t.md"
    cli.write_text(path, "old")
    with pytest.raises(KeyboardInterrupt):
        with cli.replacing(path) as tmp:
            tmp.write_text("half")
            raise KeyboardInterrupt
    assert path.read_text() == "old" and os.listdir(tmp_path) == ["t.md"]
    cli.write_bytes(path, b"new")
    assert path.read_bytes() == b"new" and os.listdir(tmp_path) == ["t.md"]
    # The partial file keeps the suffix (matplotlib's savefig picks the format from it).
    with cli.replacing(tmp_path / "p.png") as tmp:
        assert tmp.suffix == ".png" and tmp.parent == tmp_path
        tmp.write_bytes(b"png")
    assert (tmp_path / "p.png").read_bytes() == b"png"
    with pytest.raises(OSError) as exc:  # an error names the file asked for, not the partial one
        cli.write_text(tmp_path / "no" / "t.md", "x")
    assert exc.value.filename == str(tmp_path / "no" / "t.md")


def test_write_files_holds_a_real_ctrl_c_until_every_file_is_in_place(tmp_path, monkeypatch):
    for name in ("a", "b", "c"):
        (tmp_path / name).write_text("old")
    real = os.replace
    calls = []

    def replace_and_interrupt(src, dst):
        if not calls:
            os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C between the first and the second rename
        calls.append(dst)
        real(src, dst)

    monkeypatch.setattr(os, "replace", replace_and_interrupt)
    with pytest.raises(KeyboardInterrupt):
        cli.write_files(tmp_path, {"a": "new", "b": "new", "c": "new"})
    assert len(calls) == 3
    assert sorted(os.listdir(tmp_path)) == ["a", "b", "c"]
    assert all((tmp_path / n).read_text() == "new" for n in "abc")


def test_write_files_interrupted_while_writing_leaves_the_folder_as_it_was(tmp_path):
    (tmp_path / "a").write_text("old")

    class Interrupting(Mapping):
        def __getitem__(self, key):
            if key == "b":
                raise KeyboardInterrupt
            return "new"

        def __iter__(self):
            return iter(["a", "b"])

        def __len__(self):
            return 2

    with pytest.raises(KeyboardInterrupt):
        cli.write_files(tmp_path, Interrupting())
    assert os.listdir(tmp_path) == ["a"] and (tmp_path / "a").read_text() == "old"


def test_write_files_names_the_file_it_cannot_write_and_writes_none(tmp_path):
    (tmp_path / "b").mkdir()  # a folder where a file goes
    with pytest.raises(OSError) as exc:
        cli.write_files(tmp_path, {"a": "x", "b": "y"})
    assert Path(exc.value.filename) == tmp_path / "b"
    assert os.listdir(tmp_path) == ["b"]


def test_a_ctrl_c_swallowed_inside_a_command_still_ends_it_interrupted(capsys):
    # An extension module's signal check or a __del__ can swallow the KeyboardInterrupt that the handler
    # raised; the handler's INTERRUPTED flag still makes the command exit 130, between stages or at its end.
    @cli.command
    def swallowing(argv=None) -> int:
        try:
            cli.interrupt_handler(signal.SIGINT, None)  # what a Ctrl-C does, inside a call that swallows it
        except KeyboardInterrupt:
            pass
        return cli.Exit.OK

    @cli.command
    def staged(argv=None) -> int:
        try:
            cli.interrupt_handler(signal.SIGINT, None)
        except KeyboardInterrupt:
            pass
        cli.stop_if_interrupted()
        raise AssertionError("the stage after the Ctrl-C ran")

    assert swallowing() == cli.Exit.INTERRUPTED and "interrupted" in capsys.readouterr().err
    assert staged() == cli.Exit.INTERRUPTED

    @cli.command
    def plain(argv=None) -> int:
        return cli.Exit.OK

    assert plain() == cli.Exit.OK  # the flag is cleared at each command's start
