"""The emitted C as an embedded engineer receives it: strict warnings, true float32, builds, memory claims."""

from __future__ import annotations

import re
import shlex
import subprocess
from pathlib import Path

import pytest

from codegen.api import LIBM_STACK_ALLOWANCE
from codegen.compiler import find_compiler, strict_host_flags
from codegen.rewrite.float32 import FLOAT_LITERAL, MATH_CALL
from codegen.paths import GENERATED as GEN
from tests.toolchains import require_tools
from validation.target.m4f import double_routines, find_toolchain, makefile_flags

pytestmark = pytest.mark.codegen

WARN = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2"]
# The target flags as the generated Makefile builds with (warnings included).
M4F = list(makefile_flags())
SOURCES = ["uuv_dsmc.c", "uuv_dsmc_api.c", "uuv_dsmc_f32.c", "uuv_dsmc_f32_api.c", "example_main.c"]


def _code_of(path: Path) -> str:
    """The C after CasADi's #include <math.h>: what is compiled, without the banner's prose or comments."""
    return re.sub(r"/\*.*?\*/", "", path.read_text().partition("#include <math.h>\n")[2], flags=re.S)


def test_float32_source_has_only_float_math_and_constants():
    code = _code_of(GEN / "uuv_dsmc_f32.c")
    assert not MATH_CALL.findall(code), "double math call left in the float32 source"
    unsuffixed = [m.group(0) for m in FLOAT_LITERAL.finditer(code) if code[m.end() : m.end() + 1] != "f"]
    assert not unsuffixed, f"double constants left: {unsuffixed[:5]}"
    assert "sinf(" in code and "cosf(" in code and "sqrtf(" in code
    # sinf/cosf only in the fused helper's fallback beyond PSI_MAX (codegen/sincos.py): one call each.
    assert code.count("sinf(") == 1 and code.count("cosf(") == 1, "a sinf/cosf pair not fused into uuv_dsmc_f32_sincos"
    assert code.count("uuv_dsmc_f32_sincos(") == 4  # the helper and one call in each of the 3 functions


def test_step_uses_no_atan2():
    # psi_e enters the law through sin/cos only; atan2 is for the reported psi_e (rhs diag) alone.
    for prefix in ("uuv_dsmc", "uuv_dsmc_f32"):
        text = (GEN / f"{prefix}.c").read_text()
        for fn in ("rhs", "step", "step_status"):
            body = re.search(rf"/\* {prefix}_{fn}:\(.*?\*/\nstatic int casadi_f\d+\((.*?)\n\}}\n", text, flags=re.S)
            assert body, f"{prefix}_{fn} body not found"
            assert ("atan2" in body.group(1)) == (fn == "rhs"), f"{prefix}_{fn}: atan2 only where psi_e is reported"


@pytest.mark.parametrize("src", SOURCES)
def test_warning_free_on_host(tmp_path, src):
    require_tools("gcc")
    proc = subprocess.run(
        ["gcc", *WARN, "-c", str(GEN / src), "-o", str(tmp_path / "x.o")], capture_output=True, text=True
    )
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


def test_every_c_file_of_the_folder_compiles_as_a_users_glob(tmp_path):
    """What a firmware engineer does first: ``cc <the Makefile's strict flags> -c generated/*.c``, the shell's glob.

    Only firmware lies at the top of generated/ (the Frama-C/Eva drivers, which include Frama-C's own headers,
    are in analysis/); the flags are the Makefile's WARN and HOST_FLAGS, read from its template.
    """
    require_tools("gcc")
    flags = " ".join(shlex.quote(f) for f in strict_host_flags())
    sources = sorted(p.name for p in GEN.glob("*.c"))
    assert set(SOURCES) <= set(sources)  # the glob covers the controller and the example
    cmd = f"{shlex.quote(find_compiler())} {flags} -c {shlex.quote(str(GEN))}/*.c"
    proc = subprocess.run(["sh", "-c", cmd], cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stderr == "", f"{cmd}:\n{proc.stderr}"
    assert sorted(p.name for p in tmp_path.glob("*.o")) == sorted(n.replace(".c", ".o") for n in sources)
    assert {"-std=c99", "-Wall", "-Wextra", "-Werror"} <= set(strict_host_flags())


def test_makefile_target_flags_are_the_strict_ones():
    for flag in (*WARN, "-Wdouble-promotion", "-Wfloat-conversion", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"):
        assert flag in M4F, flag


@pytest.mark.parametrize("src", SOURCES)
def test_warning_free_on_cortex_m4f(tmp_path, src):
    require_tools("arm-none-eabi-gcc")
    cmd = ["arm-none-eabi-gcc", *M4F, "-c", str(GEN / src), "-o", str(tmp_path / "x.o")]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


@pytest.fixture(scope="module")
def make_build(tmp_path_factory):
    """generated/Makefile run as a user would, into a temporary build folder."""
    require_tools("make", "gcc", "arm-none-eabi-gcc")
    build = tmp_path_factory.mktemp("make")
    proc = subprocess.run(["make", "-C", str(GEN), f"BUILD={build}"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "warning" not in (proc.stdout + proc.stderr).lower()
    return build


def test_makefile_builds_libraries_and_example(make_build):
    for path in ("host/libuuv_dsmc.a", "host/example", "m4f/libuuv_dsmc.a", "m4f/example.elf"):
        assert (make_build / path).is_file(), path
    run = subprocess.run([str(make_build / "host/example")], capture_output=True, timeout=30)
    assert run.returncode == 0, "the example loop reported controller errors"


def test_m4f_image_links_no_double_routine(make_build):
    require_tools("arm-none-eabi-nm")
    elf = make_build / "m4f/example.elf"
    nm = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    assert "uuv_dsmc_f32_ctl_step" in nm and " sinf" in nm  # the check looks at a real image
    assert double_routines(find_toolchain(), elf) == []


def _header_define(header: str, name: str) -> int:
    m = re.search(rf"#define {name} (\d+)", (GEN / header).read_text())
    assert m, name
    return int(m.group(1))


@pytest.mark.parametrize(
    "prefix, cc, flags",
    [
        ("uuv_dsmc", "gcc", []),
        ("uuv_dsmc_f32", "gcc", []),
        ("uuv_dsmc", "arm-none-eabi-gcc", M4F),
        ("uuv_dsmc_f32", "arm-none-eabi-gcc", M4F),
    ],
)
def test_stated_stack_bound_holds(tmp_path, prefix, cc, flags):
    # ctl_step's chain: every frame of the API object except init (ctl_step and
    # any helper not inlined), the exported step_status, every generated body
    # casadi_fN that was not inlined (summed: conservative), and the largest
    # leaf helper (sq, sign, fmin, ...). libm is outside -fstack-usage and has
    # its own allowance in the bound. The Makefile's -O2 is the build measured.
    require_tools(cc)
    frames: dict[str, dict[str, int]] = {}
    for src in (f"{prefix}.c", f"{prefix}_api.c"):
        subprocess.run(
            [cc, *WARN, *flags, "-fstack-usage", "-c", str(GEN / src), "-o", str(tmp_path / (src + ".o"))],
            check=True,
            cwd=tmp_path,
        )
        su = [line.split("\t") for line in (tmp_path / (src + ".su")).read_text().splitlines()]
        assert all(q == "static" for _, _, q in su), su  # no dynamic (alloca/VLA) frames
        frames[src] = {where.rsplit(":", 1)[-1]: int(size) for where, size, _ in su}
    api = frames[f"{prefix}_api.c"]
    ctl = frames[f"{prefix}.c"]
    bodies = sum(v for k, v in ctl.items() if re.fullmatch(rf"{prefix}_f\d+", k))
    leaves = max([v for k, v in ctl.items() if re.fullmatch(rf"{prefix}_(sq|sign|fmin|fmax|fabs)", k)], default=0)
    used = (
        sum(v for k, v in api.items() if not k.endswith("_ctl_init")) + ctl[f"{prefix}_step_status"] + bodies + leaves
    )
    stated = _header_define(f"{prefix}_api.h", f"{prefix.upper()}_STACK_BYTES")
    assert used <= stated - LIBM_STACK_ALLOWANCE, (used, stated)


def test_state_size_is_stated_and_compile_checked():
    # The header's RAM figure is a compile-time assertion in the API source:
    # every build above would have failed on a mismatch.
    assert _header_define("uuv_dsmc_api.h", "UUV_DSMC_STATE_BYTES") == 7 * 8 + 8
    assert _header_define("uuv_dsmc_f32_api.h", "UUV_DSMC_F32_STATE_BYTES") == 7 * 4 + 8
    assert "sizeof(uuv_dsmc_f32_state) == UUV_DSMC_F32_STATE_BYTES" in (GEN / "uuv_dsmc_f32_api.c").read_text()


def test_no_allocation_or_recursion_in_generated_code():
    for src in SOURCES[:4]:
        code = _code_of(GEN / src) if "api" not in src else (GEN / src).read_text()
        assert not re.search(r"\b(malloc|calloc|realloc|free|alloca)\s*\(", code), src
        # No mutable data at file scope: every file-scope static object is const.
        statics = re.findall(r"^static (?!const\b)[^(\n]*[;=]", code, flags=re.M)
        assert not statics, (src, statics)


def test_call_graph_has_no_cycle(tmp_path):
    # gcc's own call graph of every generated translation unit: no function
    # reaches itself (no recursion, direct or mutual), so the stack bound holds.
    require_tools("gcc")
    edges: dict[str, set[str]] = {}
    for src in SOURCES[:4]:
        obj = tmp_path / (src + ".o")
        subprocess.run(
            ["gcc", *WARN, "-fcallgraph-info", "-c", str(GEN / src), "-o", str(obj)], check=True, cwd=tmp_path
        )
        ci = (tmp_path / (src + ".ci")).read_text()
        for a, b in re.findall(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', ci):
            edges.setdefault(a, set()).add(b)
    # The graph was read, and at -O2 ctl_step has the step's body (copied into its file, codegen/one_unit.py)
    # inlined: it calls libm only, no function of the generated files.
    callees = edges.get("uuv_dsmc_f32_ctl_step", set())
    assert callees and callees <= {"sincosf", "sinf", "cosf", "sqrtf", "fabsf", "copysignf", "fmaf"}, callees

    def reaches(start: str, goal: str, seen: set[str]) -> bool:
        for nxt in edges.get(start, ()):
            if nxt == goal or (nxt not in seen and reaches(nxt, goal, seen | {nxt})):
                return True
        return False

    assert not [f for f in edges if reaches(f, f, {f})]
