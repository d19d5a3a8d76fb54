"""`python -m codegen.export` answers an unwritable --out with exit 2 and a message, not a traceback."""

from __future__ import annotations

import pytest

from codegen import export as E
from tests.cli import forbid

pytestmark = pytest.mark.codegen


def test_export_refuses_an_out_folder_it_cannot_create(capsys, monkeypatch):
    forbid(monkeypatch, E, "export")
    assert E.main(["--out", "/proc/x"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --out /proc/x: cannot write (") and "Traceback" not in err


def test_export_reports_a_file_it_cannot_write(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "uuv_dsmc.c").mkdir(parents=True)  # a folder where a file goes: the write itself fails
    assert E.main(["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --out {out}: cannot write (") and "uuv_dsmc.c" in err
