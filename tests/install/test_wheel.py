"""A real install: the wheel holds every file of the packages and the committed C, and its commands run from any folder.

The wheel is built from a copy of the project's files (so the checkout gets no
build/ or egg-info) and installed into a fresh venv. The dependencies (CasADi,
NumPy, SymPy, z3, pip) are not downloaded: a .pth file puts the running
interpreter's site-packages *after* the venv's own, as plain folders (their
.pth files, such as an editable install's finder, are not run), which works
whether the tests run in a venv or not. The project's own modules must come
from the venv's site-packages, which the test checks before it trusts any
command.
"""

from __future__ import annotations

import filecmp
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from codegen.paths import CHECKOUT, GENERATED

pytestmark = pytest.mark.install

PACKAGES = ("symbolic", "codegen", "validation")


def _project_files() -> list[str]:
    """The checkout's files as git sees them (tracked, and new ones not ignored), relative to the root."""
    if CHECKOUT is None or shutil.which("git") is None or not (CHECKOUT / ".git").exists():
        pytest.skip("needs a git checkout of the repository to build the wheel from")
    out = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard"], cwd=CHECKOUT, capture_output=True, text=True, check=True
    ).stdout
    return [f for f in out.splitlines() if (CHECKOUT / f).is_file()]


def _clean_env() -> dict[str, str]:
    """The environment without PYTHONPATH, so that nothing points back at the checkout."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}


@pytest.fixture(scope="module")
def project_files() -> list[str]:
    return _project_files()


@pytest.fixture(scope="module")
def wheel(tmp_path_factory, project_files) -> Path:
    src, dist = tmp_path_factory.mktemp("src"), tmp_path_factory.mktemp("dist")
    for f in project_files:
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(CHECKOUT / f, src / f)
    # No build isolation and no index: setuptools and wheel come from the test extra, nothing is downloaded.
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "-q",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-w",
            str(dist),
            str(src),
        ],
        check=True,
        capture_output=True,
        env=_clean_env(),
    )
    (whl,) = dist.glob("uuv_dsmc-*.whl")
    return whl


@pytest.fixture(scope="module")
def venv_python(tmp_path_factory, wheel) -> Path:
    venv = tmp_path_factory.mktemp("venv")
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    purelib = Path(
        subprocess.run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    )
    # The running interpreter's packages, behind the venv's; its pip then installs into the venv (sys.prefix).
    deps = [p for p in site.getsitepackages() + [sysconfig.get_paths()["purelib"]] if Path(p).is_dir()]
    (purelib / "_uuv_dsmc_test_dependencies.pth").write_text("\n".join(dict.fromkeys(deps)) + "\n")
    subprocess.run(
        [str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-index", "--ignore-installed", str(wheel)],
        check=True,
        capture_output=True,
        env=_clean_env(),
    )
    return python


def _tree_differences(a: Path, b: Path) -> list[str]:
    """Files only in ``a``, only in ``b``, or different, in every subfolder too (analysis/ included)."""
    cmp = filecmp.dircmp(a, b)
    out = [f"only in {a}: {n}" for n in cmp.left_only] + [f"only in {b}: {n}" for n in cmp.right_only]
    out += [f"differs: {a / n}" for n in cmp.diff_files]
    for sub in cmp.common_dirs:
        out += _tree_differences(a / sub, b / sub)
    return out


def _run(python: Path, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    proc = subprocess.run([str(python), *args], cwd=cwd, env=_clean_env(), capture_output=True, text=True)
    assert proc.returncode == 0, f"{' '.join(args)} exited {proc.returncode}:\n{proc.stderr[-3000:]}"
    return proc


def test_wheel_holds_every_package_file_and_the_committed_c(wheel, project_files):
    """Nothing lost: every file under the packages (modules, templates, csrc) and generated/ as codegen/generated/."""
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {f for f in project_files if f.split("/", 1)[0] in PACKAGES}
    expected |= {"codegen/" + f for f in project_files if f.startswith("generated/")}
    assert any(f.startswith("codegen/generated/uuv_dsmc") for f in expected)  # the rule below has something to check
    missing = sorted(expected - names)
    assert not missing, f"not in the wheel (add them to [tool.setuptools.package-data] in pyproject.toml): {missing}"
    assert not [n for n in names if "__pycache__" in n or n.startswith(("tests/", "generated/"))]


def test_installed_modules_come_from_the_venv(venv_python, tmp_path):
    code = (
        "import codegen, symbolic, validation, codegen.paths as p; "
        "print(codegen.__file__, symbolic.__file__, validation.__file__, p.CHECKOUT, p.GENERATED, sep='\\n')"
    )
    lines = _run(venv_python, ["-c", code], tmp_path).stdout.splitlines()
    purelib = subprocess.run(
        [str(venv_python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    assert purelib != sysconfig.get_paths()["purelib"]
    for module_file in lines[:3]:
        assert Path(module_file).is_relative_to(purelib), (module_file, purelib)
    assert lines[3] == "None"  # installed: not a checkout
    installed_c = Path(lines[4])
    assert installed_c == Path(purelib) / "codegen" / "generated"
    assert not _tree_differences(GENERATED, installed_c), "the installed C is not the committed C"


def test_installed_commands_run_from_a_temporary_folder(venv_python, tmp_path):
    out = tmp_path / "export"
    _run(venv_python, ["-m", "codegen.export", "--out", str(out)], tmp_path)
    # The installed generator writes exactly the committed C (same law, same CasADi as the checkout).
    diff = _tree_differences(GENERATED, out)
    assert not diff, diff
    # Outside a checkout the default output is ./generated of the current folder.
    _run(venv_python, ["-m", "codegen.export"], tmp_path)
    assert (tmp_path / "generated" / "uuv_dsmc_f32_api.h").is_file()
    proc = _run(venv_python, ["-m", "symbolic.prove", "--samples", "2000", "--report", "proof.md"], tmp_path)
    assert (tmp_path / "proof.md").read_text().startswith("#")
    assert proc.stdout.strip()


def test_installed_closed_loop_finds_its_c_sources(venv_python, tmp_path):
    """The C closed loop, installed: validation/sim/csrc/ and the committed C come from the wheel (one short run)."""
    proc = _run(
        venv_python,
        ["-m", "validation.reproduce", "--scenario", "circle", "--heading", "-0.3", "--no-crosscheck", "--out", "rep"],
        tmp_path,
    )
    assert "e RMS last 1/4" in proc.stdout, proc.stdout[-2000:]
    assert (tmp_path / "rep" / "circle.png").is_file() and (tmp_path / "rep" / "metrics.md").is_file()


def test_installed_bench_runs_without_the_test_suite(venv_python, tmp_path):
    """The bench, installed: every row but the two numpy ones, which time tests/spec_numpy.py (not in the wheel)."""
    import json

    _run(venv_python, ["-m", "validation.bench", "--quick", "--no-prove", "--out", "bench"], tmp_path)
    rows = {r["key"]: r for r in json.loads((tmp_path / "bench" / "bench.json").read_text())["rows"]}
    for key in ("numpy_call", "numpy_vector"):
        assert rows[key]["value"] is None and "tests/spec_numpy.py" in rows[key]["note"], rows[key]
    # The C rows and the peers' agreement do not need the test suite.
    assert rows["c_double"]["value"] > 0 and rows["chain_c_double_noguards"]["value"] > 0
    assert (
        "| numpy per call (tests/spec_numpy.py + Euler step), 1-row arrays | n/a"
        in (tmp_path / "bench" / "bench.md").read_text()
    )


def test_the_console_script_lists_and_runs_the_commands(venv_python, tmp_path):
    """`uuv-dsmc`, installed by the wheel next to the venv's python: --help lists every command, one runs."""
    from validation.console import COMMANDS

    script = venv_python.parent / "uuv-dsmc"
    assert script.is_file(), "the wheel installs no uuv-dsmc script ([project.scripts] in pyproject.toml)"
    proc = subprocess.run([str(script), "--help"], cwd=tmp_path, env=_clean_env(), capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for c in COMMANDS:
        assert f"  {c.name} " in proc.stdout and f"python -m {c.module}" in proc.stdout, c.name
    proc = subprocess.run([str(script), "config-doc"], cwd=tmp_path, env=_clean_env(), capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.startswith("<!-- GENERATED"), proc.stderr[-3000:]
    proc = subprocess.run(
        [str(script), "export", "--no-such-flag"], cwd=tmp_path, env=_clean_env(), capture_output=True, text=True
    )
    assert proc.returncode == 2 and proc.stderr.startswith("uuv-dsmc export: error: unrecognized arguments")
