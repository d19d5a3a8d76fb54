"""`python -m validation.reproduce` writes the figures and the table."""

from __future__ import annotations

import csv

import pytest

from validation.sim import reproduce
from validation.sim.closed_loop import build_closed_loop
from validation.sim.metrics import compute_metrics
from validation.sim.references import get_reference
from validation.sim.reproduce import start_label
from validation.sim.simulate import InitialOffset, Setup, run_c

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


def _run(tmp_path, name, *args):
    """reproduce.main on the circle, one start, no cross-check; its metrics.csv rows and metrics.md."""
    out = tmp_path / name
    assert reproduce.main(["--out", str(out), "--scenario", "circle", "--no-crosscheck", *args]) == 0
    return list(csv.DictReader((out / "metrics.csv").open())), (out / "metrics.md").read_text()


def _direct(cfg, **setup_kw):
    """The same run without the CLI: the C loop for ``cfg`` on the circle from the given setup."""
    s = Setup.paper(get_reference("circle"), cfg, **setup_kw)
    return compute_metrics(run_c(s, build_closed_loop(cfg, s.plant)), "circle", start_label(s.offset))


def _same(row, m):
    # The CLI's row is the direct run's, to the digits the csv prints (repr: exact).
    return all(
        float(row[k]) == getattr(m, k) for k in ("e_rms_last_quarter", "peak_tau_u", "peak_tau_r", "settle_time")
    )


def _differs(a, b):
    return any(a[k] != b[k] for k in ("e_rms_last_quarter", "peak_tau_u", "peak_tau_r"))


def test_reproduce_options_are_applied(tmp_path, capsys, cfg):
    # Each option changes the run the way it says: the CLI's figures equal a
    # direct run with that setting and differ from the default's.
    (base,), _ = _run(tmp_path, "base", "--heading", "-0.3")
    assert _same(base, _direct(cfg, offset=InitialOffset(heading=-0.3)))

    (dt2,), md = _run(tmp_path, "dt", "--heading", "-0.3", "--dt", "0.02")
    assert float(dt2["dt"]) == 0.02 and "dt = 0.02 s" in md
    assert _same(dt2, _direct(cfg, offset=InitialOffset(heading=-0.3), dt=0.02)) and _differs(dt2, base)

    (h,), _ = _run(tmp_path, "heading", "--heading", "0.5")
    assert h["start"].endswith("+0.50 rad") and float(h["max_abs_psi_e"]) >= 0.5  # starts 0.5 rad off
    assert _same(h, _direct(cfg, offset=InitialOffset(heading=0.5))) and _differs(h, base)

    (v,), md = _run(tmp_path, "variant", "--heading", "-0.3", "--variant", "corrected")
    assert "variant 'corrected'" in md
    corrected = cfg.with_options(variant="corrected")
    assert _same(v, _direct(corrected, offset=InitialOffset(heading=-0.3))) and _differs(v, base)

    # --config: a yaw torque limit of 5 N m (the default run peaks at 9.6 N m) holds tau_r at 5 N m.
    toml = tmp_path / "limit.toml"
    toml.write_text("[options]\ntau_r_max = 5.0\n")
    (c,), _ = _run(tmp_path, "config", "--heading", "-0.3", "--config", str(toml))
    assert float(base["peak_tau_r"]) > 9 and float(c["peak_tau_r"]) == 5.0
    capsys.readouterr()


def test_reproduce_refuses_a_negative_dt(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        reproduce.main(["--dt", "-1", "--out", str(tmp_path / "refused")])
    assert exc.value.code == 2
    assert "--dt -1.0: must be in [0.001, 1] s" in capsys.readouterr().err
