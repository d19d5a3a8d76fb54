"""The C implementations of the step, built with the timing driver, and their agreement with our C double."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from codegen.emit import CodegenOptions, emit_c
from codegen.functions import step_function
from codegen.precision import DOUBLE, FLOAT32
from codegen.rewrite import RewriteError
from codegen.rewrite.diagnostic import tau_from_dt, trig_as_products
from codegen.rewrite.frame import unchecked_outputs
from codegen.rewrite.read import body_symbol
from symbolic.config import Config

from validation.host.build import BuildError, find_compiler
from validation.host.sampling import random_inputs
from validation.host.sil import GENERATED
from .sympy_peer import sympy_peer_source
from .symforce_peer import SymforcePeer, symforce_missing, symforce_peer_source
from .python_rows import numpy_spec_missing, numpy_step
from .toolchain import BENCH_CXX_FLAGS, BENCH_FLAGS, eigen_include, find_cxx_compiler, run_checked

DRIVER = Path(__file__).resolve().parent / "csrc" / "bench_driver.c"

#: Largest relative difference to our C double step each implementation may show (checked before timing).
# The two peers evaluate the same double expressions in another order (their own CSE): 1e-9 leaves room for
# cancellation on the random inputs (both measure ~1e-14) while a wrong term would show at O(1e-3) or more.
AGREEMENT_LIMITS = {
    "c_double_noguards": 1e-12,
    "sympy_peer": 1e-9,
    "symforce_peer": 1e-9,
    "c_float32": 1e-3,
    "numpy_spec": 1e-9,
    "diag_casadi_raw": 0.0,
    "diag_recip": 1e-12,
    "diag_finite": 0.0,
    "diag_nonull": 0.0,
}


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
    cxx: bool = False  # C++ source (the SymForce peer): compiled with BENCH_CXX_FLAGS, linked with the C++ compiler
    unavailable: str = ""  # why it cannot be built here (its rows are n/a); '' when it can
    timing_only: str = (
        ""  # how its outputs differ from ours on purpose (not checked for agreement); '' when they must agree
    )

    @property
    def available(self) -> bool:
        return not self.unavailable


def _casadi_body(c_text: str, entry: str) -> str:
    """The static casadi_fN that ``entry`` forwards to, as its object-file symbol (PREFIX_fN)."""
    try:
        return body_symbol(c_text, entry)
    except RewriteError as exc:
        raise BuildError(f"cannot find the body of {entry} in the generated C: {exc}") from exc


def _write_diagnostic_sources(build: Path, cfg: Config, ng_text: str) -> None:
    """The variants the diagnostics rows time: build/uuv_dsmc_nonull.c, build/casadi_raw.c, and from the
    guards-off C ``ng_text`` build/bench_ng_cut.c and build/bench_ng_notrig.c."""
    # Diagnostic variant: generated/uuv_dsmc.c without CasADi's null-pointer tests on res (those on arg the
    # export already removed, codegen.rewrite.frame.required_inputs).
    try:
        nonull = unchecked_outputs((GENERATED / DOUBLE.source).read_text())
        ng_cut, ng_notrig = tau_from_dt(ng_text), trig_as_products(ng_text)
    except RewriteError as exc:
        raise BuildError(f"diagnostic variant: {exc}") from exc
    (build / "uuv_dsmc_nonull.c").write_text(nonull)

    # Diagnostic variant: the default step as CasADi emits it, before codegen.emit's rewrites.
    raw = ca.CodeGenerator("casadi_raw.c", {"casadi_int": "int"})
    raw.add(step_function(cfg, "casadi_raw_step"))
    raw.generate(str(build) + "/")

    (build / "bench_ng_cut.c").write_text(ng_cut)
    (build / "bench_ng_notrig.c").write_text(ng_notrig)


#: The compared implementations' keys, in table order (the rest are diagnostic variants).
MAIN_KEYS = ("c_double", "c_float32", "c_double_noguards", "sympy_peer", "symforce_peer")
#: The peers: code generators other than ours, timed against our guards-off C.
PEER_KEYS = ("sympy_peer", "symforce_peer")


def _symforce_impl(build: Path, cfg_ng: Config) -> tuple[Impl, SymforcePeer | None]:
    """The SymForce peer's Impl (unavailable, with the reason, when SymForce, a C++ compiler or Eigen is missing)."""
    label = "SymForce Codegen + CppConfig (C++, Eigen), guards off"
    why = symforce_missing() or ("" if find_cxx_compiler() else "no C++ compiler (g++, c++, clang++ or $CXX)")
    why = why or ("" if eigen_include() else "no Eigen headers (CasADi's include/eigen3 or /usr/include/eigen3)")
    if why:
        return Impl("symforce_peer", label, Path(), "symforce_step", "", unavailable=why), None
    import symforce

    sfp = symforce_peer_source(cfg_ng, build)
    label = f"SymForce {symforce.__version__} Codegen + CppConfig (C++, Eigen), guards off"
    return Impl("symforce_peer", label, sfp.wrapper, sfp.name, sfp.name, cxx=True), sfp


def _impl_list(build: Path, ng: Path, peer_name: str, symforce: Impl) -> list[Impl]:
    """The five compared implementations (MAIN_KEYS), then the six diagnostic variants (two of them timing only)."""
    return [
        Impl(
            "c_double", f"our C double, generated/{DOUBLE.source}", GENERATED / DOUBLE.source, DOUBLE.symbol("step"), ""
        ),
        Impl(
            "c_float32",
            f"our C float32, generated/{FLOAT32.source}",
            GENERATED / FLOAT32.source,
            FLOAT32.symbol("step"),
            "",
            FLOAT32.real,
        ),
        Impl("c_double_noguards", "our C double, guards off (build folder)", ng / "bench_ng.c", "bench_ng_step", ""),
        Impl("sympy_peer", "SymPy cse + C99CodePrinter, guards off", build / "sympy_peer.c", peer_name, peer_name),
        symforce,
        Impl(
            "diag_casadi_raw",
            "the default step as CasADi emits it, without codegen.emit's rewrites (libm fmin/fmax, branchy sign)",
            build / "casadi_raw.c",
            "casadi_raw_step",
            "",
        ),
        Impl(
            "diag_recip",
            "our C double + -freciprocal-math (divisions by a constant or a shared divisor become multiplications)",
            GENERATED / DOUBLE.source,
            DOUBLE.symbol("step"),
            "",
            flags=("-freciprocal-math",),
        ),
        Impl(
            "diag_finite",
            "our C double + -ffinite-math-only -fno-math-errno (no NaN or errno handling left anywhere)",
            GENERATED / DOUBLE.source,
            DOUBLE.symbol("step"),
            "",
            flags=("-ffinite-math-only", "-fno-math-errno"),
        ),
        Impl(
            "diag_nonull",
            "our C double without CasADi's `arg[i]? arg[i][j] : 0` and `if (res[i]!=0)` tests",
            build / "uuv_dsmc_nonull.c",
            DOUBLE.symbol("step"),
            "",
        ),
        Impl(
            "diag_ng_cut",
            "our C double, guards off, with tau written from dt "
            "(chained calls no longer wait for the law's arithmetic)",
            build / "bench_ng_cut.c",
            "bench_ng_step",
            "",
            timing_only="tau = dt",
        ),
        Impl(
            "diag_ng_notrig",
            "our C double, guards off, with cos(psi), sin(psi) replaced by psi/2, psi/4 (no libm sincos call)",
            build / "bench_ng_notrig.c",
            "bench_ng_step",
            "",
            timing_only="no sin/cos",
        ),
    ]


def _compile_drivers(impls: list[Impl], build: Path) -> None:
    """One driver executable per implementation (build/bench_KEY), the SIL flags plus the variant's own."""
    cc = find_compiler()
    for im in impls:
        if not im.available:
            continue
        if not im.body:
            im.body = _casadi_body(im.source.read_text(), im.entry)
        im.exe = build / f"bench_{im.key}"
        defs = (f"-DREAL={im.real}", f"-DSTEP={im.entry}")
        # -z now: bind libm at load time, so callgrind does not count the lazy binding of the first call.
        if not im.cxx:
            run_checked(
                [
                    cc,
                    *BENCH_FLAGS,
                    *im.flags,
                    *defs,
                    str(DRIVER),
                    str(im.source),
                    "-o",
                    str(im.exe),
                    "-Wl,-z,now",
                    "-lm",
                ]
            )
            continue
        # The C++ peer: the same driver compiled as C, its wrapper as C++, linked by the C++ compiler.
        cxx, drv = find_cxx_compiler(), build / f"driver_{im.key}.o"
        run_checked([cc, *BENCH_FLAGS, *defs, "-c", str(DRIVER), "-o", str(drv)])
        run_checked([cxx, *cxx_flags(im), "-c", str(im.source), "-o", str(im.source.with_suffix(".o"))])
        run_checked([cxx, str(drv), str(im.source.with_suffix(".o")), "-o", str(im.exe), "-Wl,-z,now", "-lm"])


def cxx_flags(im: Impl) -> tuple[str, ...]:
    """Compile flags of a C++ implementation: BENCH_CXX_FLAGS, Eigen and the generated header's folder."""
    return (*BENCH_CXX_FLAGS, *im.flags, f"-I{eigen_include()}", f"-I{im.source.parent}")


def prepare_impls(build: Path) -> tuple[list[Impl], dict]:
    """Our C (generated/ double, float32; guards off into ``build``) and the two peers, built with the driver.

    The SymForce peer is in the list even where it cannot be built (``unavailable`` says why).
    """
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

    symforce, sfp = _symforce_impl(build, cfg_ng)
    extra["symforce"] = sfp

    _write_diagnostic_sources(build, cfg, (ng / "bench_ng.c").read_text())
    impls = _impl_list(build, ng, peer.name, symforce)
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

    The timing-only diagnostic variants (``Impl.timing_only``) compute other numbers on purpose and are skipped.

    Returns the largest relative difference per implementation (scaled by max(1, |ours|)).
    """
    outs = {}
    for im in (im for im in impls if im.available and not im.timing_only):
        dst = build / f"eval{tag}_{im.key}.bin"
        run_checked([str(im.exe), "eval", str(inputs), str(n), str(dst)])
        outs[im.key] = np.fromfile(dst, dtype=np.float64).reshape(n, 7)
    ref = outs["c_double"]
    scale = np.maximum(1.0, np.abs(ref))
    diff = {k: float(np.max(np.abs(v - ref) / scale)) for k, v in outs.items()}
    # Independent check of both C doubles: the spec's numpy law (guards inactive on these inputs), where a
    # checkout has it; elsewhere the peers are still checked against our C double.
    if not numpy_spec_missing():
        ctrl_next = numpy_step(inp.eta, inp.nu, inp.ctrl, inp.ref, inp.dt)
        diff["numpy_spec"] = float(np.max(np.abs(ctrl_next - ref[:, :5]) / scale[:, :5]))
    unlimited = sorted(set(outs) - set(AGREEMENT_LIMITS) - {"c_double"})
    if unlimited:  # an implementation that must agree but has no limit would be timed unchecked
        raise AssertionError(
            f"no agreement limit for {', '.join(unlimited)}: add one to AGREEMENT_LIMITS or set timing_only"
        )
    limits = {k: v for k, v in AGREEMENT_LIMITS.items() if k in diff}
    for k, lim in limits.items():
        if not diff[k] <= lim:
            raise AssertionError(f"{k} disagrees with our C double step: max rel. difference {diff[k]:.3g} > {lim:g}")
    return diff
