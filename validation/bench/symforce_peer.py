"""The second peer code generator: SymForce (``symforce.codegen.Codegen`` + ``CppConfig``) on our unchanged law.

What a robotics engineer would pick for symbolic-to-C work. The law is
:func:`symbolic.law.law_quantities` over :class:`SymforceBackend` (a backend
in the style of :mod:`symbolic.backend`, over ``symforce.symbolic`` and
symengine), the explicit-Euler step formed as ``uuv_dsmc_step`` does, and
SymForce emits a header-only C++ function template over Eigen matrices with
the same inputs (eta, nu, ctrl, ref, dt) and outputs (ctrl_next, tau) as the
SymPy peer. A thin ``extern "C"`` wrapper with CasADi's calling convention
lets the same timing driver (csrc/bench_driver.c) call it.

Guards off only, as for the SymPy peer: with guards on the law carries
Piecewise branches and SymForce's CSE falls apart on them (about 6,300 ops,
0.5 MB of C++, minutes to generate); like for like is against our C for
``cfg.with_options(guards=False)``.

SymForce is optional: :func:`symforce_missing` says why it cannot be used
(then the bench reports its rows as n/a); this module imports it only inside
:func:`symforce_peer_source`. The generated header is cached in the build
folder keyed by :func:`law_hash` (the law's sources, the configuration and
the SymForce version), so a bench run with ``--build DIR`` generates it once.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.util
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from codegen.paths import SOURCE_ROOT
from symbolic.backend import UnavailableRate
from symbolic.config import Config

__all__ = ["SymforcePeer", "SymforceBackend", "symforce_missing", "law_hash", "symforce_peer_source", "WRAPPER_NAME"]

#: The extern "C" entry point the driver calls.
WRAPPER_NAME = "symforce_step"

_SYMBOLIC = SOURCE_ROOT / "symbolic"


def symforce_missing() -> str:
    """Why the SymForce peer cannot be built here ('' when it can)."""
    if importlib.util.find_spec("symforce") is None:
        return "SymForce not installed (python -m pip install symforce)"
    if importlib.util.find_spec("symengine") is None:
        return "SymForce installed without symengine (its default symbolic API)"
    return ""


def law_hash(cfg: Config) -> str:
    """sha256 over the law's sources (symbolic/*.py), this module, the configuration and SymForce's version."""
    import symforce

    h = hashlib.sha256()
    for p in sorted(_SYMBOLIC.glob("*.py")) + [Path(__file__).resolve()]:
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    h.update(repr(cfg).encode())
    h.update(symforce.__version__.encode())
    return h.hexdigest()


class SymforceBackend:
    """The law's math namespace over ``symforce.symbolic`` (symengine), in the style of symbolic.backend.

    Logic and branches use symengine's own And/Or/Piecewise (its Booleans do
    not mix with ``sf.logical_and``); atan2 is symengine's plain one
    (``sf.atan2`` adds an epsilon term). Only the guards-off law is emitted,
    which has no branch at all.
    """

    name = "symforce"

    def __init__(self) -> None:
        import symengine as se
        import symforce.symbolic as sf

        self._se, self._sf = se, sf
        self.sin, self.cos, self.tanh, self.sqrt = sf.sin, sf.cos, sf.tanh, sf.sqrt
        self.atan2 = se.atan2
        self.abs, self.sign, self.fmin, self.fmax = sf.Abs, sf.sign, sf.Min, sf.Max
        self.logic_and, self.logic_or = se.And, se.Or

    def if_else(self, cond: Any, a: Any, b: Any) -> Any:
        return self._se.Piecewise((a, cond), (b, True))

    def partial(self, expr: Any, sig: Any) -> Any:
        return self._se.sympify(expr).diff(sig)

    def time_derivative(self, expr: Any, rates: Mapping[Any, Any]) -> Any:
        """Sum of d(expr)/ds * rate(s) over the signals s that occur in ``expr`` (as symbolic.backend)."""
        expr = self._se.sympify(expr)
        used = expr.free_symbols
        total = self._se.Integer(0)
        for sig, rate in rates.items():
            if sig not in used:
                continue
            if rate is None:
                raise UnavailableRate(f"expression depends on {sig}, whose rate is not available")
            total += expr.diff(sig) * rate
        return total


@dataclass(frozen=True)
class SymforcePeer:
    header: Path  # the generated C++ (symforce_step.h)
    wrapper: Path  # the extern "C" translation unit the driver links
    name: str  # its entry point
    total_ops: int  # SymForce's own "Total ops" count, from the generated header
    n_pow_source: int  # std::pow calls in the generated C++ (some with constant integer exponents)
    generate_seconds: float  # time of building the law and Codegen.generate_function (0 if cached)
    cached: bool
    law_hash: str


_WRAPPER = """\
// symforce_peer.cc: extern "C" wrapper of SymForce's generated sym::SymforceStep<double>
// with CasADi's calling convention, written by validation/bench/symforce_peer.py (benchmarks only).
#include <Eigen/Core>

#include "symforce_step.h"

extern "C" int {name}(const double **arg, double **res, int *iw, double *w, int mem);

extern "C" int {name}(const double **arg, double **res, int *iw, double *w, int mem)
{{
    (void)iw; (void)w; (void)mem;
    // The generated function takes Eigen matrices: copy the 18 inputs in, the 7 outputs out.
    const Eigen::Matrix<double, 3, 1> eta = Eigen::Map<const Eigen::Matrix<double, 3, 1>>(arg[0]);
    const Eigen::Matrix<double, 3, 1> nu = Eigen::Map<const Eigen::Matrix<double, 3, 1>>(arg[1]);
    const Eigen::Matrix<double, 5, 1> ctrl = Eigen::Map<const Eigen::Matrix<double, 5, 1>>(arg[2]);
    const Eigen::Matrix<double, 6, 1> ref = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(arg[3]);
    Eigen::Matrix<double, 5, 1> ctrl_next;
    Eigen::Matrix<double, 2, 1> tau;
    sym::SymforceStep<double>(eta, nu, ctrl, ref, arg[4][0], &ctrl_next, &tau);
    for (int k = 0; k < 5; ++k) res[0][k] = ctrl_next(k);
    res[1][0] = tau(0);
    res[1][1] = tau(1);
    return 0;
}}
"""


def _generate(cfg: Config, out: Path) -> None:
    """Build the law over SymforceBackend and let SymForce write ``out/symforce_step.h``."""
    import symforce

    symforce.set_symbolic_api("symengine")  # the default, and the faster one; before symforce.symbolic
    # Codegen warns that epsilon is 0: no function the law uses takes an epsilon (plain atan2,
    # no sf.atan2 / normalisations), and the peer is checked against our C before it is timed.
    symforce.set_log_level("error")
    import symforce.symbolic as sf
    from symforce import codegen
    from symforce.values import Values

    from symbolic.signals import CTRL_DOT
    from symbolic import guards
    from symbolic.law import law_quantities
    from symbolic.signals import CTRL, REF, Signals

    m = SymforceBackend()
    s = Signals(**{f.name: sf.Symbol(f.name) for f in dataclasses.fields(Signals)})
    q = law_quantities(m, cfg, s).as_dict()
    dt = sf.Symbol("dt")
    ctrl = [getattr(s, n) for n in CTRL]
    outs = list(guards.euler_step(m, cfg.options, ctrl, [q[n] for n in CTRL_DOT], dt))  # no clamp without guards
    inputs = Values(
        eta=sf.V3(s.x, s.y, s.psi),
        nu=sf.V3(s.u, s.v, s.r),
        ctrl=sf.Matrix([[c] for c in ctrl]),
        ref=sf.Matrix([[getattr(s, n)] for n in REF]),
        dt=dt,
    )
    outputs = Values(ctrl_next=sf.Matrix([[o] for o in outs]), tau=sf.V2(outs[0], outs[1]))
    cg = codegen.Codegen(inputs=inputs, outputs=outputs, config=codegen.CppConfig(), name="symforce_step")
    cg.generate_function(output_dir=str(out), skip_directory_nesting=True)


def symforce_peer_source(cfg: Config, build: Path) -> SymforcePeer:
    """The SymForce C++ for ``cfg`` (guards off) and its wrapper in ``build``; the header cached by law_hash."""
    if cfg.options.guards:
        raise ValueError("the SymForce peer is the law without guards: pass cfg.with_options(guards=False)")
    why = symforce_missing()
    if why:
        raise RuntimeError(why)
    key = law_hash(cfg)
    cache = build / "symforce_cache" / key[:16]
    header = cache / "symforce_step.h"
    cached = header.is_file()
    seconds = 0.0
    if not cached:
        t0 = time.perf_counter()
        _generate(cfg, cache)
        seconds = time.perf_counter() - t0
        if not header.is_file():
            raise RuntimeError(f"SymForce wrote no {header}")
    text = header.read_text()
    m = re.search(r"// Total ops: (\d+)", text)
    if not m:
        raise RuntimeError(f"{header} states no 'Total ops'")
    wrapper = cache / "symforce_peer.cc"
    wrapper.write_text(_WRAPPER.format(name=WRAPPER_NAME))
    return SymforcePeer(
        header, wrapper, WRAPPER_NAME, int(m.group(1)), len(re.findall(r"std::pow\(", text)), seconds, cached, key
    )
