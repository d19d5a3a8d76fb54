"""[options] tau_u_min (issue 25) in the exported files: the headers' define and box,
the Eva driver's box and assertions.

Left out (every committed file of generated/), nothing names TAU_U_MIN; set, the lower surge
limit is the define everywhere the symmetric export writes -TAU_U_MAX.
"""

from __future__ import annotations

from codegen.export import export
from codegen.paths import GENERATED
from symbolic.config import Config, Options

TWIN = Config(options=Options(tau_u_max=239.0, tau_u_min=-133.0))


def test_the_default_export_has_no_lower_surge_define():
    for path in GENERATED.rglob("*"):
        if path.is_file():
            assert "TAU_U_MIN" not in path.read_text(), path.name


def test_an_asymmetric_export_states_its_interval(tmp_path):
    export(TWIN, tmp_path)
    for P, lit in (("UUV_DSMC", "-133.0"), ("UUV_DSMC_F32", "-133.0f")):
        header = (tmp_path / f"{P.lower()}_api.h").read_text()
        assert f"#define {P}_TAU_U_MIN ({lit}) /* N: astern surge force limit, <= 0 */" in header
        assert "Box of the controller state st->ctrl: TAU_U_MIN <= tau_u <= TAU_U_MAX" in header
        assert f"{P}_TAU_U_MIN <= tau_u <= {P}_TAU_U_MAX" in header  # the output struct's comment
        eva = (tmp_path / "analysis" / f"{P.lower()}_eva.c").read_text()
        for line in (
            f"st.ctrl[0] = between({P}_TAU_U_MIN, {P}_TAU_U_MAX);",
            f"st.tau_last[0] = between({P}_TAU_U_MIN, {P}_TAU_U_MAX);",
            f"out_within_limits: {P}_TAU_U_MIN <= o.tau_u <= {P}_TAU_U_MAX",
            f"state_tau_in_box: {P}_TAU_U_MIN <= st.ctrl[0] <= {P}_TAU_U_MAX",
        ):
            assert line in eva, line
        assert f"-{P}_TAU_U_MAX" not in eva
    # The configuration listing of the C files names it (and only where set: see the test above).
    assert " *   options.tau_u_min = -133.0 N (uuv-dsmc guard)" in (tmp_path / "uuv_dsmc.c").read_text()
