"""validation.forward: the campaign's loop over a candidate controller (the evidence of docs/forward.md).

The harness must be the campaign with another controller: the paper law and
the supervisor through the shim give the campaign engine's rows (double: bit
for bit; the supervisor now runs through the campaign itself, its exported C
API), and the mode counters count what the step does.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from validation.campaign.engine import simulate
from validation.campaign.spec import load_spec
from validation.forward.__main__ import main
from validation.forward.candidates import parse_candidate
from validation.forward.compare import START_CLASSES, start_class, stratified_ids
from validation.forward.harness import run_row, shim_row

pytestmark = pytest.mark.closedloop

SPEC = load_spec(None)


def _short(run_id: int, **changes):
    """Run ``run_id`` of the default campaign cut to 120 s at dt = 0.1 s (1,200 periods: milliseconds of C)."""
    return dataclasses.replace(SPEC.draw(run_id, SPEC.seed), **{"duration": 120.0, "dt": 0.1, **changes})


@pytest.mark.parametrize("precision", ["double", "float32"])
def test_paper_law_through_the_shim_is_the_campaign_row(tmp_path, precision):
    # Same draw, same loop, same metrics; only the controller's C differs (CasADi's plain emission
    # against generated/). Double: identical to the last bit (no fused multiply-add on the host, same
    # operation order). Float32: the shim computes in float with float libm calls like generated/,
    # which emits its own fused sin/cos (within 0.96 ulp): over 163 float32 draws of the default
    # campaign e RMS differed by 1.3e-3 relative at most, hence 5e-3.
    cand = parse_candidate("paper")
    for run_id in (0, 1, 2):
        run = _short(run_id, precision=precision)
        ours, _ = shim_row(cand, run, tmp_path)
        ref = simulate(run, traces=False, cache_dir=tmp_path / "campaign").metrics
        assert (ours["reversed"], ours["converged"], ours["finite"]) == (
            ref["reversed"],
            ref["converged"],
            ref["finite"],
        )
        if precision == "double":
            assert ours["e_rms_last_quarter"] == ref["e_rms_last_quarter"]
        else:
            assert ours["e_rms_last_quarter"] == pytest.approx(ref["e_rms_last_quarter"], rel=5e-3)


def test_supervisor_counts_its_handover(tmp_path):
    # A start facing away from the reference: approach first (APPROACH for the first periods), then one
    # handover; never stern first at the end.
    run = _short(
        4,
        along=-5.0,
        cross=0.0,
        heading=math.pi,
        delay=0,
        lag=0.0,
        noise_scale=0.0,
        duration=300.0,
        precision="double",
        noise_x=0.0,
        noise_y=0.0,
        noise_psi=0.0,
        noise_u=0.0,
        noise_v=0.0,
        noise_r=0.0,
    )
    cand = parse_candidate("supervisor")
    row, tr = run_row(cand, run, tmp_path, traces=True)  # the campaign: the exported C API, the loop's counters
    approach = (tr.status >> 6) & 1
    assert approach[0] == 1 and approach[-1] == 0
    assert row["switches"] == 1 and not row["reversed"]
    assert row["first_track_t"] == pytest.approx(run.dt * int(approach.argmin()), abs=1e-9)
    assert row["approach_time"] == pytest.approx(run.dt * int(approach.sum()), abs=1e-9)
    # the phase-1 shim over CasADi's plain emission of the same step counts the same, double to the last bit
    shim, _ = shim_row(cand, run, tmp_path)
    assert (shim["switches"], shim["first_track_t"], shim["approach_time"]) == (
        row["switches"],
        row["first_track_t"],
        row["approach_time"],
    )
    assert shim["e_rms_last_quarter"] == row["e_rms_last_quarter"]


def test_stratified_ids_take_each_class_equally():
    ids = stratified_ids(SPEC, 3, SPEC.seed)
    classes = [start_class(SPEC.draw(i, SPEC.seed).heading, SPEC.draw(i, SPEC.seed).along) for i in ids]
    assert sorted(classes) == sorted(START_CLASSES * 3) and ids == sorted(ids)


@pytest.mark.parametrize(
    "text, says",
    [
        ("nonsense", "kind 'nonsense' is not one of"),
        ("supervisor:e_on", "needs the form key=value"),
        ("supervisor:e_on=x", "neither a number nor true/false"),
        ("supervisor:e_onn=1", "e_onn"),
        ("supervisor:e_on=9", "must be below forward.e_off"),
        ("heading", "exactly one parameter, beta"),
        ("paper:beta=1", "paper takes no parameters"),
    ],
)
def test_bad_candidates_are_refused_with_the_reason(text, says):
    with pytest.raises(ValueError, match=None) as exc:
        parse_candidate(text)
    assert says in str(exc.value)


@pytest.mark.parametrize(
    "argv",
    [["--runs", "0"], ["--candidate", "nope"], ["--per-class", "-1"], ["--candidate", "paper", "--candidate", "paper"]],
)
def test_bad_arguments_exit_2(argv, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--out", str(tmp_path)])
    assert exc.value.code == 2 and "error:" in capsys.readouterr().err
