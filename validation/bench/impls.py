"""The C implementations of the step, built with the timing driver, and their agreement with our C double."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from codegen.emit import CodegenOptions, emit_c
from codegen.functions import step_function
from symbolic.config import Config

from validation.host.build import BuildError, find_compiler
from validation.host.sampling import random_inputs
from validation.host.sil import GENERATED
from .sympy_peer import sympy_peer_source
from .python_rows import numpy_step
from .toolchain import BENCH_FLAGS, run_checked

DRIVER = Path(__file__).resolve().parent / "csrc" / "bench_driver.c"

#: Largest relative difference to our C double step each implementation may show (checked before timing).
AGREEMENT_LIMITS = {"c_double_noguards": 1e-12, "sympy_peer": 1e-9, "c_float32": 1e-3, "numpy_spec": 1e-9,
                    "diag_casadi_raw": 0.0, "diag_recip": 1e-12, "diag_finite": 0.0, "diag_nonull": 0.0}  # fmt: skip


@dataclass
class Impl:
    """One C implementation of the step: source, entry point, precision, built driver."""

    key: str
    label: str
    source: Path
    entry: str  # the function the driver calls
    body: str  # the symbol holding the step's code (for its size)
    real: str = "double"
    flags: tuple[str, ...] = ()  # extra compile flags (diagnostic variants only)
    exe: Path | None = None


def _casadi_body(c_text: str, entry: str) -> str:
    """The static casadi_fN that ``entry`` forwards to, as its object-file symbol (PREFIX_fN)."""
    m = re.search(rf"int {entry}\(const casadi_real\*\* arg[^)]*\)\{{\n  return casadi_(f\d+)\(", c_text)
    p = re.search(r"#define CASADI_PREFIX\(ID\) (\w+) ## ID", c_text)
    if not (m and p):
        raise BuildError(f"cannot find the body of {entry} in the generated C")
    return p.group(1) + m.group(1)


def _write_diagnostic_sources(build: Path, cfg: Config) -> None:
    """build/uuv_dsmc_nonull.c and build/casadi_raw.c: the variants the diagnostics rows time."""
    # Diagnostic variant: generated/uuv_dsmc.c without CasADi's null-pointer tests on arg/res.
    gen = (GENERATED / "uuv_dsmc.c").read_text()
    nonull = re.sub(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0", r"arg[\1][\2]", gen)
    nonull = re.sub(r"if \(res\[(\d+)\]!=0\) ", "", nonull)
    (build / "uuv_dsmc_nonull.c").write_text(nonull)

    # Diagnostic variant: the default step as CasADi emits it, before codegen.emit's rewrites.
    raw = ca.CodeGenerator("casadi_raw.c", {"casadi_int": "int"})
    raw.add(step_function(cfg, "casadi_raw_step"))
    raw.generate(str(build) + "/")


def _impl_list(build: Path, ng: Path, peer_name: str) -> list[Impl]:
    """The four compared implementations, then the four diagnostic variants (run_bench splits them there)."""
    return [
        Impl("c_double", "our C double, generated/uuv_dsmc.c", GENERATED / "uuv_dsmc.c", "uuv_dsmc_step", ""),
        Impl("c_float32", "our C float32, generated/uuv_dsmc_f32.c", GENERATED / "uuv_dsmc_f32.c", "uuv_dsmc_f32_step", "", "float"),
        Impl("c_double_noguards", "our C double, guards off (build folder)", ng / "bench_ng.c", "bench_ng_step", ""),
        Impl("sympy_peer", "SymPy cse + C99CodePrinter, guards off", build / "sympy_peer.c", peer_name, peer_name),
        Impl("diag_casadi_raw", "the default step as CasADi emits it, without codegen.emit's rewrites (libm fmin/fmax, branchy sign)",
             build / "casadi_raw.c", "casadi_raw_step", ""),
        Impl("diag_recip", "our C double + -freciprocal-math (divisions by a constant or a shared divisor become multiplications)",
             GENERATED / "uuv_dsmc.c", "uuv_dsmc_step", "", flags=("-freciprocal-math",)),
        Impl("diag_finite", "our C double + -ffinite-math-only -fno-math-errno (no NaN or errno handling left anywhere)",
             GENERATED / "uuv_dsmc.c", "uuv_dsmc_step", "", flags=("-ffinite-math-only", "-fno-math-errno")),
        Impl("diag_nonull", "our C double without CasADi's `arg[i]? arg[i][j] : 0` and `if (res[i]!=0)` tests",
             build / "uuv_dsmc_nonull.c", "uuv_dsmc_step", ""),
    ]  # fmt: skip


def _compile_drivers(impls: list[Impl], build: Path) -> None:
    """One driver executable per implementation (build/bench_KEY), the SIL flags plus the variant's own."""
    cc = find_compiler()
    for im in impls:
        if not im.body:
            im.body = _casadi_body(im.source.read_text(), im.entry)
        im.exe = build / f"bench_{im.key}"
        # -z now: bind libm at load time, so callgrind does not count the lazy binding of the first call.
        run_checked([cc, *BENCH_FLAGS, *im.flags, f"-DREAL={im.real}", f"-DSTEP={im.entry}", str(DRIVER), str(im.source),
                     "-o", str(im.exe), "-Wl,-z,now", "-lm"])  # fmt: skip


def prepare_impls(build: Path) -> tuple[list[Impl], dict]:
    """Our C (generated/ double, float32; guards off into ``build``) and the SymPy peer, built with the driver."""
    cfg = Config()
    cfg_ng = cfg.with_options(guards=False)
    extra: dict = {}

    ng = build / "noguards"
    ng.mkdir(parents=True, exist_ok=True)
    f_ng = step_function(cfg_ng, "bench_ng_step")
    for fname, text in emit_c([f_ng], cfg_ng, CodegenOptions(name="bench_ng"), "Benchmark build, guards off.").items():
        (ng / fname).write_text(text)

    peer = sympy_peer_source(cfg_ng)
    (build / "sympy_peer.c").write_text(peer.c_text)
    extra["peer"] = peer

    _write_diagnostic_sources(build, cfg)
    impls = _impl_list(build, ng, peer.name)
    _compile_drivers(impls, build)
    extra["functions"] = {"default": step_function(cfg), "noguards": f_ng}
    return impls, extra


def save_inputs(path: Path, inp) -> None:
    """The controller inputs as the driver reads them: one row of float64 per call (eta, nu, ctrl, ref, dt)."""
    rows = np.hstack([inp.eta, inp.nu, inp.ctrl, inp.ref, inp.dt])
    np.ascontiguousarray(rows, dtype=np.float64).tofile(path)


def write_random_inputs(path: Path, n: int, seed: int = 6):
    inp = random_inputs(n, np.random.default_rng(seed))
    save_inputs(path, inp)
    return inp


def check_agreement(impls: list[Impl], inputs: Path, n: int, build: Path, inp, tag: str = "") -> dict[str, float]:
    """Every implementation's outputs against our C double; the peer must agree before it is timed.

    Returns the largest relative difference per implementation (scaled by max(1, |ours|)).
    """
    outs = {}
    for im in impls:
        dst = build / f"eval{tag}_{im.key}.bin"
        run_checked([str(im.exe), "eval", str(inputs), str(n), str(dst)])
        outs[im.key] = np.fromfile(dst, dtype=np.float64).reshape(n, 7)
    ref = outs["c_double"]
    scale = np.maximum(1.0, np.abs(ref))
    diff = {k: float(np.max(np.abs(v - ref) / scale)) for k, v in outs.items()}
    # Independent check of both C doubles: the spec's numpy law (guards inactive on these inputs).
    ctrl_next = numpy_step(inp.eta, inp.nu, inp.ctrl, inp.ref, inp.dt)
    diff["numpy_spec"] = float(np.max(np.abs(ctrl_next - ref[:, :5]) / scale[:, :5]))
    limits = {k: v for k, v in AGREEMENT_LIMITS.items() if k in diff}
    for k, lim in limits.items():
        if not diff[k] <= lim:
            raise AssertionError(f"{k} disagrees with our C double step: max rel. difference {diff[k]:.3g} > {lim:g}")
    return diff
