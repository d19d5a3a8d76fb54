"""docs/plants.md's route from M and D matrices to firmware C and tuned gains runs as written, step by step."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.toolchains import require_tools

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.closedloop


def route_steps() -> list[str]:
    """The ```sh blocks between docs/plants.md's route markers, dedented, in order."""
    text = (ROOT / "docs" / "plants.md").read_text()
    route = text.split("<!-- route: begin -->", 1)[1].split("<!-- route: end -->", 1)[0]
    blocks = re.findall(r"```sh\n(.*?)```", route, re.S)
    return ["\n".join(line[3:] if line.startswith("   ") else line for line in b.splitlines()) for b in blocks]


def test_the_route_has_its_five_numbered_steps():
    assert len(route_steps()) == 5
    assert [s.split()[0] for s in route_steps()] == ["cat", "python", "cat", "python", "python"]


def test_the_route_runs_as_written(tmp_path):
    require_tools("make")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    for k, step in enumerate(route_steps(), 1):
        proc = subprocess.run(
            ["bash", "-euo", "pipefail", "-c", step], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900
        )
        assert proc.returncode == 0, f"step {k} exited {proc.returncode}:\n{step}\n{proc.stderr[-3000:]}"
        if k == 2:  # the export names the matrices' neglected terms
            assert "vehicle.M[1][2] = 19.0" in proc.stderr and "neglected by model (1)" in proc.stderr
    tuned = (tmp_path / "tune" / "tuned.toml").read_text()
    assert "tau_u_min = -130.0" in tuned and "m = 205.0" in tuned  # the vehicle and its limits survive the tuning
    header = (tmp_path / "my_controller_tuned" / "uuv_dsmc_f32_api.h").read_text()
    assert "#define UUV_DSMC_F32_TAU_U_MIN (-130.0f)" in header
    assert (tmp_path / "my_controller" / "build" / "shared").is_dir()
