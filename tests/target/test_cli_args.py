"""`python -m validation.pil` and `python -m validation.fuzz` refuse bad arguments with exit 2 and a message,
before any build."""

from __future__ import annotations

import shutil

import pytest

from tests.cli import forbid, refused
from validation.target import fuzz
from validation.target import pil
from validation.host.sil import GENERATED


@pytest.fixture
def no_heavy_work(monkeypatch):
    """An argument error must stop the command before it builds or runs anything."""

    forbid(monkeypatch, pil, "run_pil")
    forbid(monkeypatch, fuzz, "build_fuzzer", "run_fuzzer")


@pytest.mark.pil
def test_pil_refuses_a_missing_generated_folder(tmp_path, capsys, no_heavy_work):
    err = refused(pil.main, ["--generated", str(tmp_path / "nonexistent")], capsys)
    assert "--generated" in err and "no such folder" in err
    assert "python -m codegen.export --out DIR" in err and "Traceback" not in err


@pytest.mark.pil
def test_pil_refuses_an_incomplete_generated_folder(tmp_path, capsys, no_heavy_work):
    src = tmp_path / "src"
    shutil.copytree(GENERATED, src)
    (src / "uuv_dsmc_f32.c").unlink()
    (src / "Makefile").unlink()
    err = refused(pil.main, ["--generated", str(src)], capsys)
    assert "--generated" in err and "lacks Makefile, uuv_dsmc_f32.c " in err
    assert "python -m codegen.export --out DIR" in err


@pytest.mark.pil
def test_generated_holds_what_pil_requires():
    assert pil.missing_sources(GENERATED) == []


@pytest.mark.sil
@pytest.mark.parametrize(
    "argv, flag, allowed",
    [
        (["--steps", "-1"], "--steps -1", "[1, 100000000]"),
        (["--steps", "0"], "--steps 0", "[1, 100000000]"),
        (["--steps", str(10**9)], f"--steps {10**9}", "[1, 100000000]"),
        (["--seed", "-1"], "--seed -1", "[0, 2^64-1]"),
        (["--seed", str(2**64)], f"--seed {2**64}", "[0, 2^64-1]"),
    ],
)
def test_fuzz_refuses_out_of_range_arguments(argv, flag, allowed, capsys, no_heavy_work):
    err = refused(fuzz.main, argv, capsys)
    assert f"{flag}: must be in {allowed}" in err


@pytest.mark.sil
def test_fuzz_help_and_unknown_arguments(capsys, no_heavy_work):
    with pytest.raises(SystemExit) as exc:
        fuzz.main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "--steps" in out and "--seed" in out
    # The old positional form is gone (nothing in the repository used it): refused, not misread.
    assert "unrecognized arguments: 1000" in refused(fuzz.main, ["1000"], capsys)
    assert "--steps: invalid int value" in refused(fuzz.main, ["--steps", "many"], capsys)
