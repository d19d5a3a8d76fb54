"""Stage 3 of the export: the friendly C API, the shared status header, the Makefile and the example.

Rendered from the templates in ``codegen/templates/`` once per precision, so
the double and the float32 API are one text. Sizes (work arrays, the state
struct, a stack bound) are fixed here, at generation time.
"""

from __future__ import annotations

import math
import re
import textwrap
from pathlib import Path
from string import Template

import casadi as ca

from symbolic import guards
from symbolic.config import Config

from .domain import domain_bounds, estimate_box, float32_ulp
from .one_unit import step_body_copy

__all__ = [
    "Precision", "PRECISIONS", "LIBM_STACK_ALLOWANCE", "stack_bound", "render_api", "render_eva_driver", "render_support_files",
]  # fmt: skip

TEMPLATES = Path(__file__).resolve().parent / "templates"


class Precision:
    """One emitted precision: function prefix, C type, its size and its literal suffix."""

    def __init__(self, prefix: str, real: str, size: int, suffix: str, fabs: str, real_max: str):
        self.prefix, self.real, self.size, self.suffix = prefix, real, size, suffix
        self.fabs, self.real_max = fabs, real_max

    def literal(self, x: float) -> str:
        return f"{x!r}{self.suffix}"


PRECISIONS = (
    Precision("uuv_dsmc", "double", 8, "", "fabs", "DBL_MAX"),
    Precision("uuv_dsmc_f32", "float", 4, "f", "fabsf", "FLT_MAX"),
)

# Frame allowances on top of the counted locals, in bytes: saved registers,
# return address and alignment per frame (a Cortex-M4F pushes at most r4-r11,
# lr and s16-s31: 100 bytes), and newlib/glibc's sinf/cosf/sqrtf, whose
# frames -fstack-usage cannot see: measured in QEMU, newlib's large-argument
# reduction (|psi| above about 200 rad) takes about 444 bytes more than the
# normal path, so the allowance is 512.
_FRAME_ALLOWANCE = 112
LIBM_STACK_ALLOWANCE = 512


def _locals_per_function(c_text: str) -> dict[str, int]:
    """Number of locals declared in each generated casadi_fN: its casadi_real slots and its named conditions."""
    counts = {}
    for fn, body in re.findall(r"static int (casadi_f\d+)\(.*?\) \{\n(.*?)\n\}\n", c_text, flags=re.S):
        decls = re.findall(r"^  casadi_real ([^;]*);", body, flags=re.M)
        conditions = re.findall(r"^  const int b\d+=", body, flags=re.M)  # codegen.selects; counted at the real's size
        counts[fn] = sum(len(d.split(",")) for d in decls) + len(conditions)
    return counts


def _wrapper_locals_bytes(p: Precision, sz: dict[str, int]) -> int:
    reals = 12 + 5 + 2 + 4 + sz["w"] + 2  # in, ctrl_next, tau, flags, w, dt, sum
    return reals * p.size + 8 * (sz["arg"] + sz["res"]) + 4 * sz["iw"] + 16


def stack_bound(p: Precision, c_text: str, sz: dict[str, int]) -> int:
    """Upper bound of ctl_step's stack, callees included: the wrapper, the larger generated body, libm."""
    body = max(_locals_per_function(c_text).values()) * p.size + _FRAME_ALLOWANCE
    total = _wrapper_locals_bytes(p, sz) + _FRAME_ALLOWANCE + body + LIBM_STACK_ALLOWANCE
    return int(math.ceil(total / 16) * 16)


def _work_sizes(functions: list[ca.Function], h_text: str) -> dict[str, int]:
    """Largest arg/res/iw/w array the C of ``functions`` needs, from the emitted header's NAME_SZ_*.

    The header, not Function.sz_w(): CasADi's C keeps work values in locals and
    needs no w array even where its virtual machine has registers.
    """
    def size(f: ca.Function, what: str) -> int:
        m = re.search(rf"#define {f.name()}_SZ_{what} (\d+)", h_text)
        if not m:
            raise ValueError(f"{f.name()}_SZ_{what} not in the emitted header")
        return int(m.group(1))

    # Zero-length arrays are not C99: at least one element each.
    return {k.lower(): max(1, max(size(f, k) for f in functions)) for k in ("ARG", "RES", "IW", "W")}


def render_api(p: Precision, cfg: Config, functions: list[ca.Function], c_text: str, h_text: str) -> dict[str, str]:
    """{'PREFIX_api.h': ..., 'PREFIX_api.c': ...} for one precision."""
    sz = _work_sizes([f for f in functions if f.name().endswith("_step_status")], h_text)
    o = cfg.options
    values = {
        "prefix": p.prefix,
        "PREFIX": p.prefix.upper(),
        "guard": f"{p.prefix.upper()}_API_H",
        "real": p.real,
        "fabs": p.fabs,
        "real_max": p.real_max,
        "zero": p.literal(0.0),
        "dt_max": p.literal(o.dt_max),
        "tau_u_max": p.literal(o.tau_u_max),
        "tau_r_max": p.literal(o.tau_r_max),
        "F1_hat_max": p.literal(o.F1_hat_max),
        "F2_hat_max": p.literal(o.F2_hat_max),
        "F3_hat_max": p.literal(o.F3_hat_max),
        "state_boxed": "1" if guards.projects(o) else "0",
        "vp_min": repr(o.vp_min),
        "state_bytes": str(7 * p.size + 8),
        "stack_bound": str(stack_bound(p, c_text, sz)),
        "domain_doc": _domain_doc(p),
        "domain_defines": "\n".join(
            f"#define {p.prefix.upper()}_{b.name} {p.literal(b.limit)} /* {b.unit}: |{b.applies_to}| bound */"
            for b in domain_bounds()
        ),
        "precision_note": _precision_note(p),
        "sz_arg": str(sz["arg"]),
        "sz_res": str(sz["res"]),
        "sz_iw": str(sz["iw"]),
        "sz_w": str(sz["w"]),
        "step_body": step_body_copy(c_text, f"{p.prefix}_step_status"),
    }
    out = {}
    for ext in ("h", "c"):
        name = f"{p.prefix}_api.{ext}"
        text = Template((TEMPLATES / f"api.{ext}.in").read_text()).substitute(values)
        out[name] = _banner_line(name) + text
    return out


#: The float32 step's sincos helper (codegen/sincos.py) calls fmaf, which Frama-C 25's libc declares without
#: a specification: the driver gives Eva a body that contains the correctly rounded result.
_FMAF_STUB = """\
/* fmaf: no specification in Frama-C 25's libc. This body contains it: x * y + z in double (x * y is exact,
 * two 24-bit significands; the sum is within 2^-53 of the exact value), rounded to float (f), then widened
 * by d >= one ulp of f each way: the correctly rounded fmaf is f or a float next to it, f + t for a t in
 * [-d, d] (the interval's bounds are constants, so its precondition lo <= hi holds as written). */
float fmaf(float x, float y, float z) {
    double e = (double)x * (double)y + (double)z;
    float f = (float)e;
    float d = fabsf(f) * 0x1p-23f + 0x1p-149f;
    return f + d * Frama_C_float_interval(-1.0f, 1.0f);
}

"""


def render_eva_driver(p: Precision, cfg: Config) -> dict[str, str]:
    """{'PREFIX_eva.c': ...}: the Frama-C/Eva driver of one precision's API (validation.formal runs it)."""
    box, projected = estimate_box(cfg.options)
    double = p.real == "double"
    P = p.prefix.upper()
    if projected:
        box_assertion = (
            "        /*@ assert state_estimates_in_box: "
            f"-{P}_EVA_F1_HAT_MAX <= st.ctrl[2] <= {P}_EVA_F1_HAT_MAX\n"
            f"                 && -{P}_EVA_F2_HAT_MAX <= st.ctrl[3] <= {P}_EVA_F2_HAT_MAX\n"
            f"                 && -{P}_EVA_F3_HAT_MAX <= st.ctrl[4] <= {P}_EVA_F3_HAT_MAX; */"
        )
    else:
        box_assertion = "        /* no projection in this law: the estimates may leave the box (state_finite above holds) */"
    values = {
        "prefix": p.prefix,
        "PREFIX": P,
        "real": p.real,
        "fabs": p.fabs,
        "copysign": "copysign" if double else "copysignf",
        "uint": "uint64_t" if double else "uint32_t",
        "sign_shift": "63" if double else "31",
        "interval": "Frama_C_double_interval" if double else "Frama_C_float_interval",
        "zero": p.literal(0.0),
        "f1_hat_max": p.literal(box[0]),
        "f2_hat_max": p.literal(box[1]),
        "f3_hat_max": p.literal(box[2]),
        "box_assertion": box_assertion,
        "fma_stub": "" if double else _FMAF_STUB,
    }
    name = f"{p.prefix}_eva.c"
    return {name: _banner_line(name) + Template((TEMPLATES / "eva.c.in").read_text()).substitute(values)}


def _domain_doc(p: Precision) -> str:
    lines = []
    for b in domain_bounds():
        lines.append(f" *   |{b.applies_to}| <= {p.prefix.upper()}_{b.name} = {b.limit:g} {b.unit}:")
        lines += [" *       " + ln for ln in textwrap.wrap(b.why, 88)]
    return "\n".join(lines)


def _precision_note(p: Precision) -> str:
    """What float32 does to large absolute positions (none for double)."""
    if p.real != "float":
        return " *\n * double resolves positions to 2 nm even at POS_MAX."
    pos_max = domain_bounds()[0].limit
    return (
        " *\n"
        f" * float32 and large positions: x is stored to {float32_ulp(1e6):g} m near 1e6 m and to\n"
        f" * {float32_ulp(pos_max):g} m near POS_MAX, and the error x - xd is only as good. Give positions in a local\n"
        f" * origin near the mission (within 10 km, x to {float32_ulp(1e4) * 1000:.2g} mm) and move it as the vehicle travels."
    )


def render_support_files() -> dict[str, str]:
    """The status header, the Makefile and the example main, precision-independent."""
    files = {}
    for name, template in (("uuv_dsmc_status.h", "status.h.in"), ("example_main.c", "example_main.c.in")):
        files[name] = _banner_line(name) + (TEMPLATES / template).read_text()
    files["Makefile"] = Template((TEMPLATES / "Makefile.in").read_text()).substitute({})
    return files


def _banner_line(name: str) -> str:
    return f"/* {name}: GENERATED by `python -m codegen.export`. Do not edit by hand. */\n"
