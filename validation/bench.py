"""`python -m validation.bench`: how fast and how small the generated step is, next to what a user would use instead.

    python -m validation.bench [--out DIR] [--quick] [--calls N] [--rounds R] [--no-prove]

One run measures, for the controller step of the default law, and reports as
ratios to our compiled C double step (shared machines drift; ratios within
one run hold):

- our C from generated/ (double, float32), and our C for the law without
  guards (emitted into the build folder), in a tight C loop
  (csrc/bench/bench_driver.c, one executable per implementation, same flags);
- the peer code generator: SymPy's cse + C99 printer on the SymPy form of the
  law without guards (:mod:`validation.sympy_peer`), same driver, same flags,
  checked to compute our numbers before it is timed;
- what a Python user would otherwise do: a plain numpy evaluation per call
  and vectorised, and the CasADi Function called from Python;
- operation counts (CasADi instructions, SymPy count_ops after cse),
  instructions per call on the host (callgrind) and on the Cortex-M4F (from
  validation.pil's QEMU run when it is there), code size of the step on both;
- closed-loop throughput (600 s circle, dt 0.01 s; one run and a batch);
- the time of `python -m symbolic.prove` and `python -m codegen.export`.

Timings of the C rows are interleaved: each round runs every driver once
(after one warm-up repeat in the same process), so drift on a shared machine
hits all implementations alike; the table gives the median over rounds and
the min and max. Writes bench.md and bench.json into --out (default
out/bench/); never writes into generated/.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import casadi as ca
import numpy as np

from codegen.emit import CodegenOptions, emit_c
from codegen.functions import step_function
from symbolic import guards
from symbolic.backend import NUMPY
from symbolic.config import Config

from .build import HOST_FLAGS, BuildError, find_compiler
from .sampling import random_inputs
from .sil import GENERATED
from .sympy_peer import sympy_peer_source

__all__ = ["DEFAULT_OUT", "BENCH_FLAGS", "ROW_KEYS", "Row", "run_bench", "markdown", "main"]

REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUT = Path("out/bench")
DRIVER = Path(__file__).resolve().parent / "csrc" / "bench" / "bench_driver.c"
#: validation.build.HOST_FLAGS without -fPIC/-shared: the SIL flags, for executables.
BENCH_FLAGS = tuple(f for f in HOST_FLAGS if f not in ("-fPIC", "-shared"))


def makefile_m4f_flags(makefile: Path = GENERATED / "Makefile") -> tuple[str, ...]:
    """M4F_FLAGS of generated/Makefile with $(WARN) expanded, minus -Werror (a size probe, not a lint)."""
    text = (makefile).read_text().replace("\\\n", " ")
    var = {m.group(1): m.group(2).split() for m in re.finditer(r"^(\w+)\s*\??=\s*(.*)$", text, re.M)}
    flags: list[str] = []
    for f in var["M4F_FLAGS"]:
        flags += var.get(f[2:-1], []) if f.startswith("$(") else [f]
    return tuple(f for f in flags if f != "-Werror")



@dataclass
class Row:
    """One line of the table: what was measured, against what, its value and its ratio to our C double step."""

    key: str
    group: str
    what: str
    value: float | None
    unit: str
    lo: float | None = None  # min over repeats (timings)
    hi: float | None = None  # max over repeats
    ratio: float | None = None  # value / (the same metric for our C double step)
    note: str = ""


#: Every row the table has, in order (the test checks these).
ROW_KEYS = (
    "c_double", "c_float32", "c_double_noguards", "sympy_peer",
    "chain_c_double", "chain_c_float32", "chain_c_double_noguards", "chain_sympy_peer",
    "rec_c_double", "rec_c_float32", "rec_c_double_noguards", "rec_sympy_peer",
    "diag_casadi_raw", "diag_recip", "diag_finite", "diag_nonull",
    "numpy_call", "numpy_vector", "casadi_call", "casadi_buffer", "casadi_map",
    "ops_casadi", "ops_casadi_noguards", "ops_sympy_peer",
    "ir_c_double", "ir_c_float32", "ir_c_double_noguards", "ir_sympy_peer", "ir_m4f", "ir_m4f_double",
    "size_c_double", "size_c_double_noguards", "size_sympy_peer", "size_m4f_float32",
    "loop_single", "loop_batch", "time_prove", "time_export",
)  # fmt: skip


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


@dataclass
class Sizes:
    n_rows: int = 4096  # ring of random inputs
    calls: int = 200_000  # per repeat of a C driver
    rounds: int = 15  # interleaved repeats of the C drivers
    py_calls: int = 2000  # per repeat of a per-call Python row
    py_rounds: int = 5
    vec_rows: int = 100_000  # vectorised rows
    grind_calls: int = 2000
    batch: int = 100
    loop_rounds: int = 5
    loop_duration: float | None = None  # None: the circle's 600 s
    prove: bool = True

    @classmethod
    def quick(cls) -> "Sizes":
        return cls(n_rows=256, calls=5000, rounds=3, py_calls=100, py_rounds=2, vec_rows=2000,
                   grind_calls=200, batch=3, loop_rounds=1, loop_duration=20.0, prove=False)  # fmt: skip


def _stats(xs: list[float]) -> tuple[float, float, float]:
    return statistics.median(xs), min(xs), max(xs)


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if proc.returncode != 0:
        raise BuildError(f"{' '.join(map(str, cmd))} failed ({proc.returncode}):\n{proc.stderr.strip()}")
    return proc


# --- the C implementations -----------------------------------------------------------------------


def _casadi_body(c_text: str, entry: str) -> str:
    """The static casadi_fN that ``entry`` forwards to, as its object-file symbol (PREFIX_fN)."""
    m = re.search(rf"int {entry}\(const casadi_real\*\* arg[^)]*\)\{{\n  return casadi_(f\d+)\(", c_text)
    p = re.search(r"#define CASADI_PREFIX\(ID\) (\w+) ## ID", c_text)
    if not (m and p):
        raise BuildError(f"cannot find the body of {entry} in the generated C")
    return p.group(1) + m.group(1)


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

    # Diagnostic variant: generated/uuv_dsmc.c without CasADi's null-pointer tests on arg/res.
    gen = (GENERATED / "uuv_dsmc.c").read_text()
    nonull = re.sub(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0", r"arg[\1][\2]", gen)
    nonull = re.sub(r"if \(res\[(\d+)\]!=0\) ", "", nonull)
    (build / "uuv_dsmc_nonull.c").write_text(nonull)

    # Diagnostic variant: the default step as CasADi emits it, before codegen.emit's rewrites.
    raw = ca.CodeGenerator("casadi_raw.c", {"casadi_int": "int"})
    raw.add(step_function(cfg, "casadi_raw_step"))
    raw.generate(str(build) + "/")

    impls = [
        Impl("c_double", "our C double, generated/uuv_dsmc.c", GENERATED / "uuv_dsmc.c", "uuv_dsmc_step", ""),
        Impl("c_float32", "our C float32, generated/uuv_dsmc_f32.c", GENERATED / "uuv_dsmc_f32.c", "uuv_dsmc_f32_step", "", "float"),
        Impl("c_double_noguards", "our C double, guards off (build folder)", ng / "bench_ng.c", "bench_ng_step", ""),
        Impl("sympy_peer", "SymPy cse + C99CodePrinter, guards off", build / "sympy_peer.c", peer.name, peer.name),
        Impl("diag_casadi_raw", "the default step as CasADi emits it, without codegen.emit's rewrites (libm fmin/fmax, branchy sign)",
             build / "casadi_raw.c", "casadi_raw_step", ""),
        Impl("diag_recip", "our C double + -freciprocal-math (divisions by a constant or a shared divisor become multiplications)",
             GENERATED / "uuv_dsmc.c", "uuv_dsmc_step", "", flags=("-freciprocal-math",)),
        Impl("diag_finite", "our C double + -ffinite-math-only -fno-math-errno (no NaN or errno handling left anywhere)",
             GENERATED / "uuv_dsmc.c", "uuv_dsmc_step", "", flags=("-ffinite-math-only", "-fno-math-errno")),
        Impl("diag_nonull", "our C double without CasADi's `arg[i]? arg[i][j] : 0` and `if (res[i]!=0)` tests",
             build / "uuv_dsmc_nonull.c", "uuv_dsmc_step", ""),
    ]  # fmt: skip
    cc = find_compiler()
    for im in impls:
        if not im.body:
            im.body = _casadi_body(im.source.read_text(), im.entry)
        im.exe = build / f"bench_{im.key}"
        # -z now: bind libm at load time, so callgrind does not count the lazy binding of the first call.
        _run([cc, *BENCH_FLAGS, *im.flags, f"-DREAL={im.real}", f"-DSTEP={im.entry}", str(DRIVER), str(im.source),
              "-o", str(im.exe), "-Wl,-z,now", "-lm"])  # fmt: skip
    extra["functions"] = {"default": step_function(cfg), "noguards": f_ng}
    return impls, extra


def _write_inputs(path: Path, n: int, seed: int = 6):
    inp = random_inputs(n, np.random.default_rng(seed))
    rows = np.hstack([inp.eta, inp.nu, inp.ctrl, inp.ref, inp.dt])
    np.ascontiguousarray(rows, dtype=np.float64).tofile(path)
    return inp


def check_agreement(impls: list[Impl], inputs: Path, n: int, build: Path, inp, tag: str = "") -> dict[str, float]:
    """Every implementation's outputs against our C double; the peer must agree before it is timed.

    Returns the largest relative difference per implementation (scaled by max(1, |ours|)).
    """
    outs = {}
    for im in impls:
        dst = build / f"eval{tag}_{im.key}.bin"
        _run([str(im.exe), "eval", str(inputs), str(n), str(dst)])
        outs[im.key] = np.fromfile(dst, dtype=np.float64).reshape(n, 7)
    ref = outs["c_double"]
    scale = np.maximum(1.0, np.abs(ref))
    diff = {k: float(np.max(np.abs(v - ref) / scale)) for k, v in outs.items()}
    # Independent check of both C doubles: the spec's numpy law (guards inactive on these inputs).
    ctrl_next = _numpy_step(inp.eta, inp.nu, inp.ctrl, inp.ref, inp.dt)
    diff["numpy_spec"] = float(np.max(np.abs(ctrl_next - ref[:, :5]) / scale[:, :5]))
    limits = {"c_double_noguards": 1e-12, "sympy_peer": 1e-9, "c_float32": 1e-3, "numpy_spec": 1e-9,
              "diag_casadi_raw": 0.0, "diag_recip": 1e-12, "diag_finite": 0.0, "diag_nonull": 0.0}  # fmt: skip
    limits = {k: v for k, v in limits.items() if k in diff}
    for k, lim in limits.items():
        if not diff[k] <= lim:
            raise AssertionError(f"{k} disagrees with our C double step: max rel. difference {diff[k]:.3g} > {lim:g}")
    return diff


def time_c(runs: list[tuple[str, str, Path, list[Impl]]], sz: Sizes) -> dict[str, dict[str, list[float]]]:
    """ns per call per round, {run name: {impl key: [...]}} for runs (name, driver mode, input file, impls).

    Rounds are interleaved over every run and implementation, so machine drift hits all alike.
    """
    per: dict[str, dict[str, list[float]]] = {name: {im.key: [] for im in ims} for name, _, _, ims in runs}
    for _ in range(sz.rounds):
        for name, mode, inputs, ims in runs:
            for im in ims:
                out = _run([str(im.exe), mode, str(inputs), str(sz.n_rows), str(sz.calls), "2"]).stdout
                ns = [float(ln.split()[1]) for ln in out.splitlines() if ln.startswith("ns_per_call")]
                per[name][im.key].append(ns[-1])  # the first repeat is the warm-up
    return per


def callgrind(im: Impl, inputs: Path, sz: Sizes, build: Path) -> tuple[float | None, dict[str, float]]:
    """Instructions per call of the step (inclusive of libm), and the per-function share, or (None, {})."""
    if shutil.which("valgrind") is None:
        return None, {}
    out = build / f"callgrind_{im.key}.out"
    cmd = ["valgrind", "--tool=callgrind", f"--toggle-collect={im.entry}", f"--callgrind-out-file={out}",
           str(im.exe), "count", str(inputs), str(sz.n_rows), str(sz.grind_calls)]  # fmt: skip
    proc = _run(cmd)
    m = re.search(r"Collected\s*:\s*(\d+)", proc.stderr)
    if not m:
        return None, {}
    per_call = int(m.group(1)) / sz.grind_calls
    shares: dict[str, float] = {}
    if shutil.which("callgrind_annotate"):
        ann = subprocess.run(["callgrind_annotate", "--inclusive=no", str(out)], capture_output=True, text=True).stdout
        for ln in ann.splitlines():
            mm = re.match(r"\s*([\d,]+)\s+\(\s*[\d.]+%\)\s+(\S+)", ln)
            if mm:
                fn = mm.group(2).split(":")[-1]
                shares[fn] = shares.get(fn, 0.0) + int(mm.group(1).replace(",", "")) / sz.grind_calls
    return per_call, shares


def _symbol_sizes(nm: str, obj: Path) -> dict[str, int]:
    out = subprocess.run([nm, "-S", str(obj)], capture_output=True, text=True).stdout
    sizes = {}
    for ln in out.splitlines():
        parts = ln.split()
        if len(parts) == 4 and parts[2].lower() == "t":
            sizes[parts[3]] = int(parts[1], 16)
    return sizes


def code_size(im: Impl, build: Path, cc: str, flags: tuple[str, ...], nm: str, tag: str) -> int | None:
    """Bytes of machine code of the step: its entry point plus its body if that was not inlined into it."""
    obj = build / f"size_{tag}_{im.key}.o"
    proc = subprocess.run([cc, *flags, "-c", str(im.source), "-o", str(obj)], capture_output=True, text=True)
    if proc.returncode != 0:
        return None
    sizes = _symbol_sizes(nm, obj)
    if im.entry not in sizes:
        return None
    return sizes[im.entry] + (sizes.get(im.body, 0) if im.body != im.entry else 0)


def m4f_static_ops(obj: Path, entry: str) -> dict[str, int]:
    """Costly instructions and calls in the M4F disassembly of the step (static counts, not per call)."""
    objdump = shutil.which("arm-none-eabi-objdump")
    if objdump is None:
        return {}
    text = subprocess.run([objdump, "-d", str(obj)], capture_output=True, text=True).stdout
    m = re.search(rf"<{entry}>:\n(.*?)(?:\n\n|\Z)", text, re.S)
    if not m:
        return {}
    body = m.group(1)
    ops: dict[str, int] = {"instructions": len(re.findall(r"^\s+[0-9a-f]+:\s", body, re.M))}
    for mnemonic in ("vdiv", "vsqrt", "vldr", "vstr"):
        ops[mnemonic] = len(re.findall(rf"\t{mnemonic}\b", body))
    for callee in re.findall(r"\tbl\s+[0-9a-f]+ <(\w+)>", body):
        ops[f"bl {callee}"] = ops.get(f"bl {callee}", 0) + 1
    return ops


def m4f_instructions(build: Path) -> dict[str, tuple[float | None, str]]:
    """Instructions per step on the Cortex-M4F from the PIL run (validation.pil), float32 and double.

    {'f32': (mean, note), 'f64': (mean, note)}: the mean over the PIL's
    recorded closed-loop inputs of ``uuv_dsmc*_step`` (SysTick under QEMU
    -icount, null-call baseline subtracted, as validation.pil measures it).
    """
    na = lambda why: {"f32": (None, why), "f64": (None, why)}  # noqa: E731
    if importlib.util.find_spec("validation.pil") is None:
        return na("n/a (PIL not available)")
    try:
        import validation.pil as pil

        rep = pil.run_pil(build / "pil")
        out = {}
        for prec in ("f32", "f64"):
            mean, longest = rep.instructions(prec)["step"]
            out[prec] = (float(mean), f"validation.pil.run_pil: mean over {rep.n_recorded} recorded inputs, longest {longest:.0f}")
        return out
    except Exception as exc:  # another module's harness (or a missing QEMU): report it, do not fail the bench
        return na(f"n/a (validation.pil: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})")


# --- Python rows -----------------------------------------------------------------------------------


def _numpy_step(eta, nu, ctrl, ref, dt):
    """ctrl_next by the plain numpy law (tests/spec_numpy.py) and the Euler step with the input clamp.

    tests/spec_numpy.py is the independent numpy transcription of the spec the
    tests use; the bench runs from the repository root and imports it from
    there rather than keeping a second copy. It is the law without guards; on
    the benchmark's inputs the guards are inactive, so it computes the default
    step's numbers (checked in check_agreement).
    """
    from tests.spec_numpy import controller  # the bench runs from the repo root (see docstring)

    ctrl_dot, _ = controller(eta, nu, ctrl, ref)
    return np.column_stack(guards.euler_step(NUMPY, Config().options, list(ctrl.T), list(ctrl_dot.T), dt[:, 0]))


def _time_per_call(call: Callable[[int], None], n: int, rounds: int) -> list[float]:
    """ns per call over ``rounds`` repeats of ``n`` calls (one unmeasured warm-up call first)."""
    call(0)
    out = []
    for _ in range(rounds):
        t0 = time.perf_counter_ns()
        for i in range(n):
            call(i)
        out.append((time.perf_counter_ns() - t0) / n)
    return out


def python_rows(inp, step: ca.Function, sz: Sizes) -> dict[str, list[float]]:
    from .simulate import casadi_step

    m = len(inp)
    rows = [tuple(a[i : i + 1] for a in (inp.eta, inp.nu, inp.ctrl, inp.ref, inp.dt)) for i in range(m)]
    flat = [inp.row(i) for i in range(m)]
    res: dict[str, list[float]] = {}
    res["numpy_call"] = _time_per_call(lambda i: _numpy_step(*rows[i % m]), sz.py_calls, sz.py_rounds)
    res["casadi_call"] = _time_per_call(lambda i: step(*flat[i % m]), sz.py_calls, sz.py_rounds)
    buf = casadi_step(step)
    res["casadi_buffer"] = _time_per_call(lambda i: buf(*flat[i % m]), 10 * sz.py_calls, sz.py_rounds)

    big = random_inputs(sz.vec_rows, np.random.default_rng(7))
    vec = []
    for _ in range(sz.py_rounds):
        t0 = time.perf_counter_ns()
        _numpy_step(big.eta, big.nu, big.ctrl, big.ref, big.dt)
        vec.append((time.perf_counter_ns() - t0) / sz.vec_rows)
    res["numpy_vector"] = vec
    fmap = step.map(sz.vec_rows)
    args = [ca.DM(a.T) for a in (big.eta, big.nu, big.ctrl, big.ref, big.dt)]
    fmap(*args)
    mp = []
    for _ in range(sz.py_rounds):
        t0 = time.perf_counter_ns()
        fmap(*args)
        mp.append((time.perf_counter_ns() - t0) / sz.vec_rows)
    res["casadi_map"] = mp
    return res


# --- closed loop, prove, export ------------------------------------------------------------------


def _build_loop(build: Path):
    """The closed loop in C (validation.closed_loop) for the default configuration and the paper's plant."""
    from .closed_loop import build_closed_loop
    from .plant import PlantSpec

    cfg = Config()
    return build_closed_loop(cfg, PlantSpec.paper(cfg.vehicle), build_dir=build / "closed_loop")


def _circle_setup(duration: float | None):
    from .references import circle
    from .simulate import Setup

    return Setup.paper(circle(), Config(), dt=0.01, duration=duration)


def _write_recorded_inputs(path: Path, n: int, loop):
    """The controller's inputs at the first ``n`` periods of the circle run, in order (realistic branch patterns)."""
    from .sampling import ControllerInputs
    from .simulate import run_c

    tr = run_c(_circle_setup(n * 0.01), loop)
    if tr.completed < n:
        raise RuntimeError("the circle run stopped early")
    inp = ControllerInputs(tr.X[:n, :3], tr.X[:n, 3:], tr.ctrl[:n], tr.ref[:n], np.full((n, 1), tr.setup.dt))
    rows = np.hstack([inp.eta, inp.nu, inp.ctrl, inp.ref, inp.dt])
    np.ascontiguousarray(rows, dtype=np.float64).tofile(path)
    return inp


def closed_loop_rows(sz: Sizes, loop) -> dict:
    from .simulate import run_c, run_c_batch

    setup = _circle_setup(sz.loop_duration)
    run_c(setup, loop)  # warm-up
    single = []
    for _ in range(sz.loop_rounds):
        tr = run_c(setup, loop)
        if not tr.finished:
            raise RuntimeError("the circle run stopped early")
        single.append(tr.realtime_factor)
    setups = [setup.with_(seed=2015 + i) for i in range(sz.batch)]
    t0 = time.perf_counter()
    trs = run_c_batch(setups, loop)
    wall = time.perf_counter() - t0
    simulated = sum(t.completed * t.setup.dt for t in trs)
    return {
        "single": single, "n_steps": setup.n_steps, "horizon": setup.horizon,
        "batch_rtf": simulated / wall, "batch_wall": wall, "batch_steps": sum(t.completed for t in trs),
        "batch_loop_only_rtf": simulated / sum(t.wall_time for t in trs),
    }  # fmt: skip


def time_module(args: list[str], cwd: Path) -> tuple[float | None, str]:
    """Wall time of ``python -m ARGS`` run from ``cwd`` (outputs land there, never in generated/)."""
    if importlib.util.find_spec(args[0]) is None:
        return None, "n/a (not available)"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", *args], cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        return wall, f"exit status {proc.returncode}: {(proc.stderr.strip().splitlines() or [''])[-1]}"
    return wall, ""


# --- the table -----------------------------------------------------------------------------------


def _casadi_ops(f: ca.Function) -> tuple[int, dict[str, int]]:
    """Operations of a CasADi Function (instructions without input loads, constants, outputs), by kind."""
    names = {}
    for n in dir(ca):
        if n.startswith("OP_"):
            names.setdefault(getattr(ca, n), n[3:])
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}
    hist: dict[str, int] = {}
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op not in skip:
            hist[names.get(op, str(op))] = hist.get(names.get(op, str(op)), 0) + 1
    return sum(hist.values()), dict(sorted(hist.items()))


def machine() -> dict[str, str]:
    cpu = ""
    try:
        for ln in Path("/proc/cpuinfo").read_text().splitlines():
            if ln.startswith("model name"):
                cpu = ln.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cc = find_compiler()
    ccv = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout.splitlines()
    return {
        "cpu": cpu or platform.processor(), "nproc": str(os.cpu_count()), "system": platform.platform(),
        "python": platform.python_version(), "numpy": np.__version__, "casadi": ca.__version__,
        "cc": ccv[0] if ccv else cc, "flags": " ".join(BENCH_FLAGS),
    }  # fmt: skip


def run_bench(sz: Sizes, build: Path, log: Callable[[str], None] = print) -> dict:
    """Measure everything; returns {'rows': [Row...], 'machine': ..., 'targets': [...], 'details': ...}."""
    build.mkdir(parents=True, exist_ok=True)
    log("building the C implementations ...")
    impls, extra = prepare_impls(build)
    by = {im.key: im for im in impls}
    inputs = build / "inputs.bin"
    inp = _write_inputs(inputs, sz.n_rows)
    agreement = check_agreement(impls, inputs, sz.n_rows, build, inp)
    log("agreement with our C double (max rel. diff): " + ", ".join(f"{k} {v:.2g}" for k, v in agreement.items()))
    main_impls, diag_impls = impls[:4], impls[4:]
    loop = _build_loop(build)
    recorded = build / "recorded.bin"
    rec = _write_recorded_inputs(recorded, sz.n_rows, loop)
    rec_agreement = check_agreement(main_impls, recorded, sz.n_rows, build, rec, "_rec")
    log("on the recorded closed-loop inputs: " + ", ".join(f"{k} {v:.2g}" for k, v in rec_agreement.items()))

    log(f"timing the C step: {sz.rounds} rounds x {sz.calls} calls per implementation and mode ...")
    c_all = time_c([("time", "time", inputs, impls), ("chain", "chain", inputs, impls), ("rec", "chain", recorded, main_impls)], sz)
    c_ns, c_chain, c_rec = c_all["time"], c_all["chain"], c_all["rec"]
    ref_ns = statistics.median(c_ns["c_double"])
    ref_chain = statistics.median(c_chain["c_double"])
    ref_rec = statistics.median(c_rec["c_double"])
    rows: list[Row] = []

    def timing(key, group, what, xs, unit="ns/call", note=""):
        med, lo, hi = _stats(xs)
        rows.append(Row(key, group, what, med, unit, lo, hi, med / ref_ns, note))

    notes = {
        "c_double": "reference row: the default law (guards on), as committed",
        "c_float32": "float32 on the host (sinf, cosf, sqrtf)",
        "c_double_noguards": "like for like with the peer: same law, same inputs/outputs",
        "sympy_peer": "",
    }
    for im in main_impls:
        timing(im.key, "C step, tight loop (independent calls)", im.label, c_ns[im.key], note=notes[im.key])
    ours_ng, peer_ns = statistics.median(c_ns["c_double_noguards"]), statistics.median(c_ns["sympy_peer"])
    rows[-1].note = f"ours guards off / peer = {ours_ng / peer_ns:.2f}; agrees to {agreement['sympy_peer']:.1e} (rel.)"
    for im in main_impls:
        timing(f"chain_{im.key}", "C step, chained calls (latency)", im.label, c_chain[im.key],
               note="each call waits for the previous result" + (f"; ratio vs our chained C double: "
               f"{statistics.median(c_chain[im.key]) / ref_chain:.2f}" if im.key != "c_double" else ""))  # fmt: skip
    ng_chain, peer_chain = statistics.median(c_chain["c_double_noguards"]), statistics.median(c_chain["sympy_peer"])
    rows[-1].note += f"; ours guards off / peer = {ng_chain / peer_chain:.2f}"
    for im in main_impls:
        timing(f"rec_{im.key}", "C step, recorded closed loop (chained)", im.label, c_rec[im.key],
               note=f"first {sz.n_rows} periods of the circle run, in order, chained" + (f"; ratio vs our C double here: "
               f"{statistics.median(c_rec[im.key]) / ref_rec:.2f}" if im.key != "c_double" else ""))  # fmt: skip
    ng_rec, peer_rec = statistics.median(c_rec["c_double_noguards"]), statistics.median(c_rec["sympy_peer"])
    rows[-1].note += f"; ours guards off / peer = {ng_rec / peer_rec:.2f}"
    for im in diag_impls:
        ch = statistics.median(c_chain[im.key])
        timing(im.key, "diagnostics (what limits the step)", im.label, c_ns[im.key],
               note=f"chained {ch:.1f} ns ({ch / ref_chain:.2f}x our chained C double)")  # fmt: skip

    log("timing the Python rows ...")
    py = python_rows(inp, extra["functions"]["default"], sz)
    timing("numpy_call", "Python", "numpy per call (tests/spec_numpy.py + Euler step), 1-row arrays", py["numpy_call"])
    timing("numpy_vector", "Python", f"numpy vectorised over {sz.vec_rows} rows, per row", py["numpy_vector"], "ns/row")
    timing("casadi_call", "Python", "CasADi Function uuv_dsmc_step called per call with numpy inputs", py["casadi_call"])
    timing("casadi_buffer", "Python", "CasADi Function per call via its buffer interface (simulate.casadi_step)", py["casadi_buffer"])
    timing("casadi_map", "Python", f"CasADi Function .map({sz.vec_rows}), per row", py["casadi_map"], "ns/row")

    ops, hists = {}, {}
    for k, f in extra["functions"].items():
        ops[k], hists[k] = _casadi_ops(f)
    peer = extra["peer"]
    n_instr = extra["functions"]["default"].n_instructions()
    rows.append(Row("ops_casadi", "operation counts", "our step, CasADi SX operations (guards on)", ops["default"], "ops", ratio=1.0,
                    note=f"{n_instr} SX instructions incl. input loads, constants, outputs"))  # fmt: skip
    rows.append(Row("ops_casadi_noguards", "operation counts", "our step, CasADi SX operations (guards off)", ops["noguards"], "ops",
                    ratio=ops["noguards"] / ops["default"], note=f"{extra['functions']['noguards'].n_instructions()} SX instructions"))  # fmt: skip
    rows.append(Row("ops_sympy_peer", "operation counts", "SymPy peer, count_ops after cse (guards off)", peer.count_ops, "ops",
                    ratio=peer.count_ops / ops["default"], note=f"{peer.n_cse} cse assignments; a*b*c counts 2"))  # fmt: skip

    log("callgrind ...")
    grind, shares = {}, {}
    for im in main_impls:
        grind[im.key], shares[im.key] = callgrind(im, inputs, sz, build)
    g_ref = grind["c_double"]
    for im in main_impls:
        v = grind[im.key]
        rows.append(Row(f"ir_{im.key}", "instructions per call", f"{im.label}, host (callgrind, incl. libm)", v, "instr",
                        ratio=(v / g_ref) if (v and g_ref) else None,
                        note=_grind_note(shares[im.key], im.entry) if v else "n/a (valgrind not available)"))  # fmt: skip
    log("PIL (validation.pil) ...")
    m4 = m4f_instructions(build)
    for prec, key, what in (("f32", "ir_m4f", "our C float32 on the Cortex-M4F (PIL, QEMU)"),
                            ("f64", "ir_m4f_double", "our C double on the Cortex-M4F (PIL; soft-float double)")):  # fmt: skip
        v, note = m4[prec]
        rows.append(Row(key, "instructions per call", what, v, "instr", ratio=(v / g_ref) if (v and g_ref) else None, note=note))

    cc = find_compiler()
    nm = shutil.which("nm") or "nm"
    sizes = {k: code_size(by[k], build, cc, BENCH_FLAGS, nm, "host") for k in ("c_double", "c_double_noguards", "sympy_peer")}
    s_ref = sizes["c_double"]
    for k in ("c_double", "c_double_noguards", "sympy_peer"):
        rows.append(Row(f"size_{k}", "code size", f"{by[k].label}: machine code of the step, host", sizes[k], "bytes",
                        ratio=(sizes[k] / s_ref) if (sizes[k] and s_ref) else None,
                        note=(f"{by[k].entry} (+ {by[k].body} if not inlined)" if by[k].body != by[k].entry else by[k].entry)
                        + "; libm not included"))  # fmt: skip
    arm_cc, arm_nm = shutil.which("arm-none-eabi-gcc"), shutil.which("arm-none-eabi-nm")
    m4_size = code_size(by["c_float32"], build, arm_cc, makefile_m4f_flags(), arm_nm, "m4f") if (arm_cc and arm_nm) else None
    m4_ops = m4f_static_ops(build / "size_m4f_c_float32.o", by["c_float32"].entry) if m4_size else {}
    m4_ops_note = ", ".join(f"{v} {k}" for k, v in m4_ops.items())
    rows.append(Row("size_m4f_float32", "code size", "our C float32, machine code of the step, Cortex-M4F (Thumb-2)", m4_size, "bytes",
                    ratio=(m4_size / s_ref) if (m4_size and s_ref) else None,
                    note=f"generated/Makefile M4F flags; {m4_ops_note}" if m4_size else "n/a (arm-none-eabi-gcc not available)"))  # fmt: skip

    log("closed loop ...")
    cl = closed_loop_rows(sz, loop)
    med, lo, hi = _stats(cl["single"])
    per_period = cl["horizon"] / med / cl["n_steps"] * 1e9
    rows.append(Row("loop_single", "closed loop (C)", f"circle {cl['horizon']:g} s, dt 0.01 s, C controller + RK4 plant, one run", med,
                    "sim s / wall s", lo, hi, per_period / ref_ns,
                    note=f"{per_period:.0f} ns per control period; ratio = period / step time"))  # fmt: skip
    per_period_b = cl["batch_wall"] / cl["batch_steps"] * 1e9
    rows.append(Row("loop_batch", "closed loop (C)", f"{sz.batch} circle runs (seeds) in a batch, end to end (run_c_batch)", cl["batch_rtf"],
                    "sim s / wall s", ratio=per_period_b / ref_ns,
                    note=f"{per_period_b:.0f} ns per period incl. noise draws and arrays; loop alone {cl['batch_loop_only_rtf']:.3g}"))  # fmt: skip

    log("timing prove and export ...")
    with tempfile.TemporaryDirectory(prefix="uuv_bench_cwd_") as cwd:
        if sz.prove:
            t_prove, n_prove = time_module(["symbolic.prove"], Path(cwd))
        else:
            t_prove, n_prove = None, "skipped (--no-prove / --quick)"
        t_exp, n_exp = time_module(["codegen.export", "--out", str(Path(cwd) / "export")], Path(cwd))
    for key, what, t, note in (("time_prove", "python -m symbolic.prove", t_prove, n_prove),
                               ("time_export", "python -m codegen.export --out <tmp>", t_exp, n_exp)):  # fmt: skip
        rows.append(Row(key, "tooling", what, t, "s", ratio=(t * 1e9 / ref_ns) if t else None,
                        note=(note + "; " if note else "") + "ratio = time in C double steps" if t else note))  # fmt: skip

    assert tuple(r.key for r in rows) == ROW_KEYS, [r.key for r in rows]
    val = {r.key: r.value for r in rows}
    targets = [
        ("C double step <= 0.8x the SymPy peer (guards off, like for like)", ours_ng / peer_ns, "<= 0.8", ours_ng / peer_ns <= 0.8),
        ("C double step (default) <= 0.8x the SymPy peer", ref_ns / peer_ns, "<= 0.8", ref_ns / peer_ns <= 0.8),
        ("C double step >= 300x faster than numpy per call", val["numpy_call"] / ref_ns, ">= 300", val["numpy_call"] / ref_ns >= 300),
        ("closed loop >= 1000x real time (600 s circle, dt 0.01)", val["loop_single"], ">= 1000", val["loop_single"] >= 1000),
        ("python -m symbolic.prove < 30 s", t_prove, "< 30 s", (t_prove < 30) if t_prove is not None and not n_prove else None),
        ("python -m codegen.export < 10 s", t_exp, "< 10 s", (t_exp < 10) if t_exp is not None and not n_exp else None),
    ]  # fmt: skip
    return {
        "rows": rows,
        "machine": machine(),
        "sizes": asdict(sz),
        "targets": [{"target": t, "value": v, "goal": g, "met": ok} for t, v, g, ok in targets],
        "details": {
            "agreement_max_rel_diff": agreement,
            "c_ns_per_round": c_ns,
            "casadi_op_histogram": hists,
            "sympy_peer_op_histogram": peer.op_histogram,
            "callgrind_instr_per_call_by_function": shares,
        },
    }


def _grind_note(shares: dict[str, float], entry: str) -> str:
    """'step body N, __sincos_fma M, ...': callgrind's exclusive instructions per call by function."""
    parts = sorted(((v, k) for k, v in shares.items() if k != "PROGRAM" and v >= 1.0), reverse=True)
    return ", ".join(f"{'step body' if k == entry else k} {v:.0f}" for v, k in parts)


def _fmt(x: float | None) -> str:
    if x is None:
        return "n/a"
    if not math.isfinite(x):
        return str(x)
    if x == 0:
        return "0"
    a = abs(x)
    if a >= 1e5 or a < 1e-2:
        return f"{x:.3g}"
    if a >= 100:
        return f"{x:.0f}"
    if a >= 10:
        return f"{x:.1f}"
    return f"{x:.2f}"


def markdown(result: dict, command: str) -> str:
    mc = result["machine"]
    out = [
        f"`{command}` on {mc['cpu']}, {mc['nproc']} cores ({mc['system']}; {mc['cc']}, `{mc['flags']}`; "
        f"Python {mc['python']}, numpy {mc['numpy']}, CasADi {mc['casadi']}).",
        "",
        "| group | what | value | min - max | unit | vs our C double step | note |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        spread = f"{_fmt(r.lo)} - {_fmt(r.hi)}" if r.lo is not None else ""
        ratio = f"{_fmt(r.ratio)}x" if r.ratio is not None else ""
        out.append(f"| {r.group} | {r.what} | {_fmt(r.value)} | {spread} | {r.unit} | {ratio} | {r.note} |")
    out += ["", "| target | value | goal | met |", "|---|---|---|---|"]
    for t in result["targets"]:
        met = {True: "yes", False: "**no**", None: "n/a"}[t["met"]]
        out.append(f"| {t['target']} | {_fmt(t['value'])} | {t['goal']} | {met} |")
    return "\n".join(out) + "\n"


def _jsonable(result: dict, command: str) -> dict:
    d = dict(result)
    d["rows"] = [asdict(r) for r in result["rows"]]
    d["command"] = command
    return d


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="folder for bench.md and bench.json (default: out/bench/)")
    ap.add_argument("--quick", action="store_true", help="small sizes, no prove (for the test; numbers are not meaningful)")
    ap.add_argument("--calls", type=int, default=None, help="calls per repeat of each C driver")
    ap.add_argument("--rounds", type=int, default=None, help="interleaved repeats of the C drivers")
    ap.add_argument("--no-prove", action="store_true", help="do not time python -m symbolic.prove")
    ap.add_argument("--build", type=Path, default=None, help="build folder (default: a temporary one)")
    args = ap.parse_args(argv)
    if importlib.util.find_spec("tests") is None or importlib.util.find_spec("tests.spec_numpy") is None:
        ap.error("run from a checkout of the repository: the numpy rows time tests/spec_numpy.py")
    sz = Sizes.quick() if args.quick else Sizes()
    for flag in ("calls", "rounds"):
        value = getattr(args, flag)
        if value is not None and value < 1:
            ap.error(f"--{flag} = {value}: must be >= 1")
        if value is not None:
            setattr(sz, flag, value)
    if args.no_prove:
        sz.prove = False
    command = "python -m validation.bench" + "".join(f" {a}" for a in (argv if argv is not None else sys.argv[1:]))
    try:
        if args.build is not None:
            result = run_bench(sz, args.build)
        else:
            with tempfile.TemporaryDirectory(prefix="uuv_bench_") as tmp:
                result = run_bench(sz, Path(tmp))
    except BuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    md = markdown(result, command)
    print()
    print(md)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench.md").write_text(md)
    (args.out / "bench.json").write_text(json.dumps(_jsonable(result, command), indent=2, default=str) + "\n")
    print(f"wrote {args.out / 'bench.md'}, {args.out / 'bench.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
