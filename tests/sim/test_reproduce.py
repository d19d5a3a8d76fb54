"""`python -m validation.reproduce` writes the figures and the table."""

from __future__ import annotations

import csv

import pytest

from validation.sim import reproduce

pytestmark = pytest.mark.closedloop


def test_reproduce_writes_figures_and_table(tmp_path, capsys):
    # One start and no CasADi cross-check, to keep the test short (the
    # cross-check is tested in test_scenarios); all three scenarios, full horizon.
    assert reproduce.main(["--out", str(tmp_path), "--heading", "-0.3", "--no-crosscheck"]) == 0
    out = capsys.readouterr().out
    for name in ("circle", "dubins", "sinusoid"):
        png = tmp_path / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 50_000
        assert f"] {name}" in out, "a progress line per scenario"
    md = (tmp_path / "metrics.md").read_text()
    assert md.count("\n| ") == 4 and "e RMS last 1/4" in md  # header + 3 rows
    rows = list(csv.DictReader((tmp_path / "metrics.csv").open()))
    assert [r["scenario"] for r in rows] == ["circle", "dubins", "sinusoid"]
    assert all(float(r["e_rms_last_quarter"]) < 1 for r in rows)


def test_reproduce_options(tmp_path, capsys):
    assert reproduce.main(["--out", str(tmp_path), "--scenario", "circle", "--heading", "0.3", "--dt", "0.02",
                           "--variant", "corrected", "--no-crosscheck"]) == 0  # fmt: skip
    assert (tmp_path / "circle.png").is_file()
    assert "dt = 0.02 s, variant 'corrected'" in (tmp_path / "metrics.md").read_text()
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        reproduce.main(["--dt", "-1", "--out", str(tmp_path / "refused")])
    assert exc.value.code == 2
    assert "--dt -1.0: must be in [0.001, 1] s" in capsys.readouterr().err
