"""Stage 3 of the export: the friendly C API, the shared status header, the Makefile and the example.

Rendered from the templates in ``codegen/templates/`` once per precision, so
the double and the float32 API are one text. Sizes (work arrays, the state
struct, a stack bound) are fixed here, at generation time, and so is the
layout of the step's inputs and outputs: taken from the step Function's
inputs and outputs and symbolic.signals' lists (ETA, NU, CTRL, REF), the
flag-to-bit map from the status table (codegen/status.py), never written
into a template as a number.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass
from pathlib import Path
from string import Template

import casadi as ca

from symbolic import guards
from symbolic.config import Config
from symbolic.signals import CTRL, ETA, NU, REF, StateEntry, controller_state, forward_state, history_state_names
from symbolic.signals import kept_in_box, state_entries, surge_box

from . import status
from .domain import domain_bounds, estimate_box, float32_ulp
from .one_unit import step_body_copy
from .precision import PRECISIONS, STATUS_HEADER, Precision
from .rewrite.read import locals_per_function, work_size

__all__ = [
    "LIBM_STACK_ALLOWANCE",
    "StepLayout",
    "step_layout",
    "stack_bound",
    "render_api",
    "render_eva_driver",
    "render_support_files",
]

TEMPLATES = Path(__file__).resolve().parent / "templates"


# Frame allowances on top of the counted locals, in bytes: saved registers,
# return address and alignment per frame (a Cortex-M4F pushes at most r4-r11,
# lr and s16-s31: 100 bytes), and newlib/glibc's sinf/cosf/sqrtf, whose
# frames -fstack-usage cannot see: measured in QEMU, newlib's large-argument
# reduction (|psi| above about 200 rad) takes about 444 bytes more than the
# normal path, so the allowance is 512.
_FRAME_ALLOWANCE = 112
LIBM_STACK_ALLOWANCE = 512

#: The step's inputs that ctl_step gathers into one array ``in``, from which struct, in this order.
_GATHERED = {"eta": ("meas", ETA), "nu": ("meas", NU), "ref": ("ref", REF)}
#: What ctl_step passes for an input signal instead of the struct field: the reference point is the origin
#: (the law reads positions only as x - xd, y - yd; see api.c.in).
_SHIFTED = {"x": "ex", "y": "ey", "xd": None, "yd": None}  # None: the precision's zero


@dataclass(frozen=True)
class StepLayout:
    """How ctl_step calls the step Function: its inputs gathered from the structs and its outputs' sizes."""

    gathered: tuple[tuple[str, str, str], ...]  # (signal, struct, input) in the order of the array ``in``
    args: tuple[str, ...]  # the C of arg[i]: ``in + k``, ``st->ctrl`` or ``&dt``
    outputs: tuple[tuple[str, int], ...]  # (name, size) of each output, res[i]
    n_ctrl: int  # the controller state st->ctrl

    @property
    def n_in(self) -> int:
        return len(self.gathered)

    def reals(self) -> int:
        """casadi_real locals of ctl_step besides the work array: in[], the outputs, dt and the sum."""
        return self.n_in + sum(n for _, n in self.outputs) + 2


def step_layout(f: ca.Function, cfg: Config | None = None) -> StepLayout:
    """The layout of ``f`` = step_status(eta, nu, ctrl, ref, dt) -> (ctrl_next, tau, flags) of ``cfg`` for ctl_step.

    ctrl is the whole controller state (symbolic.signals.controller_state(cfg)), flags the configuration's
    (symbolic.guards.status_flag_names(cfg.options)); a Function that disagrees is refused.
    """
    cfg = cfg or Config()
    n_ctrl = len(controller_state(cfg))
    n_flags = len(guards.status_flag_names(cfg.options))
    gathered, args = [], []
    for i in range(f.n_in()):
        name, n = f.name_in(i), f.nnz_in(i)
        if name in _GATHERED:
            struct, signals = _GATHERED[name]
            if n != len(signals):
                raise ValueError(f"{f.name()}: input {name} has {n} elements, symbolic.signals lists {len(signals)}")
            args.append(f"in + {len(gathered)}" if gathered else "in")
            gathered += [(s, struct, name) for s in signals]
        elif name == "ctrl":
            if n != n_ctrl:
                raise ValueError(
                    f"{f.name()}: input ctrl has {n} elements, symbolic.signals.controller_state lists {n_ctrl}"
                )
            args.append("st->ctrl")
        elif name == "dt" and n == 1:
            args.append("&dt")
        else:
            raise ValueError(f"{f.name()}: input {name}[{n}] is not one ctl_step knows how to pass")
    outputs = tuple((f.name_out(i), f.nnz_out(i)) for i in range(f.n_out()))
    if dict(outputs).get("ctrl_next") != n_ctrl or dict(outputs).get("flags") != n_flags:
        expected = f"ctrl_next[{n_ctrl}] and flags[{n_flags}]"
        raise ValueError(f"{f.name()}: outputs {outputs}, expected {expected}")
    return StepLayout(tuple(gathered), tuple(args), outputs, n_ctrl)


def _wrapper_locals_bytes(p: Precision, layout: StepLayout, sz: dict[str, int]) -> int:
    reals = layout.reals() + sz["w"]
    return reals * p.size + 8 * (sz["arg"] + sz["res"]) + 4 * sz["iw"] + 16


def stack_bound(p: Precision, c_text: str, sz: dict[str, int], layout: StepLayout) -> int:
    """Upper bound of ctl_step's stack, callees included: the wrapper, the larger generated body, libm."""
    body = max(locals_per_function(c_text).values()) * p.size + _FRAME_ALLOWANCE
    total = _wrapper_locals_bytes(p, layout, sz) + _FRAME_ALLOWANCE + body + LIBM_STACK_ALLOWANCE
    return int(math.ceil(total / 16) * 16)


def _work_sizes(functions: list[ca.Function], h_text: str) -> dict[str, int]:
    """Largest arg/res/iw/w array the C of ``functions`` needs, from the emitted header's NAME_SZ_*.

    The header, not Function.sz_w(): CasADi's C keeps work values in locals and
    needs no w array even where its virtual machine has registers.
    """
    # Zero-length arrays are not C99: at least one element each.
    sizes = {}
    for k in ("ARG", "RES", "IW", "W"):
        sizes[k.lower()] = max(1, *(work_size(h_text, f.name(), k) for f in functions))
    return sizes


def _joined(items: list[str], sep: str, per_line: int, indent: str) -> str:
    """``items`` joined by ``sep``, ``per_line`` a line, continuation lines starting with ``indent``."""
    lines = [sep.join(items[k : k + per_line]) for k in range(0, len(items), per_line)]
    return f"\n{indent}".join(lines)


def bound_macro(p: Precision, b: float | str, eva: bool = False) -> str:
    """A state box bound (symbolic.signals.StateEntry.box) in C: a literal, or the header's macro of the option.

    ``eva``: the Frama-C driver's name for the estimates' bounds (``PREFIX_EVA_F<i>_HAT_MAX``, which the
    analysis may set apart from the configuration's while it has no projection).
    """
    if not isinstance(b, str):
        return p.literal(float(b))
    sign, name = ("-", b[1:]) if b.startswith("-") else ("", b)
    macro = name.upper()
    if eva and macro.endswith("_HAT_MAX"):
        macro = "EVA_" + macro
    return f"{sign}{p.PREFIX}_{macro}"


def _box_doc(p: Precision, e: StateEntry) -> str:
    lo, hi = (bound_macro(p, b) for b in e.box)
    if lo == f"-{hi}":
        return f"|.| <= {hi}"
    return f"{lo} <= . <= {hi}"


def _state_doc(p: Precision, cfg: Config) -> str:
    """The header's table of the controller state beyond ctrl's first five (empty for the paper's law)."""
    entries = state_entries(cfg)[len(CTRL) :]
    if not entries:
        return ""
    n = cfg.options.delay_steps
    lines = [
        "",
        " *",
        f" * Controller state st->ctrl[{len(CTRL)}..{len(CTRL) + len(entries) - 1}] beyond the law's five "
        "(unit, meaning, box; every entry 0 at ctl_init):",
    ]
    hist = set(history_state_names(cfg))
    for i, e in enumerate(entries, len(CTRL)):
        if e.name in hist and not e.name.startswith(("hist0_", f"hist{n - 1}_")):
            continue  # the middle periods are laid out as the first and the last
        lines += textwrap.wrap(
            f"[{i}] {e.name} [{e.unit}]: {e.meaning}; {_box_doc(p, e)}",
            100,
            initial_indent=" *   ",
            subsequent_indent=" *       ",
        )
    if n > 2:
        lines.append(f" *   [...] hist1_* .. hist{n - 2}_*, the periods between, in the same layout")
    if n:
        lines += [
            " * The history is a ring in time order, oldest first: each step (ERR_INPUT and ERR_NUMERIC",
            " * ones too, when st and dt are valid) drops period 0 and appends (tau_u, tau_r, dt) as the",
            f" * newest; the law runs on the measurement predicted over these {n} periods with model (1).",
        ]
    return "\n".join(lines)


def _state_defines(p: Precision, cfg: Config) -> str:
    """Index macros of the state beyond ctrl's first five and the history's size (empty for the paper's law)."""
    names = controller_state(cfg)
    out = [f"#define {p.PREFIX}_STATE_{n.upper()} {names.index(n)} /* index in st->ctrl */" for n in forward_state(cfg)]
    hist = history_state_names(cfg)
    if hist:
        out.append(f"#define {p.PREFIX}_DELAY_STEPS {cfg.options.delay_steps} /* periods of the history */")
        out.append(f"#define {p.PREFIX}_STATE_HIST {names.index(hist[0])} /* index of hist0_tau_u in st->ctrl */")
    return "".join("\n" + line for line in out)


def _history_values(p: Precision, cfg: Config) -> dict[str, str]:
    """The error path's recording of the period (options.delay_steps > 0; empty otherwise): see api.h.in."""
    hist = history_state_names(cfg)
    if not hist:
        return {
            "fail_state": "const ",
            "fail_dt": "",
            "fail_dt_arg": "",
            "fail_record": "",
            "record_period": "",
            "error_note": "",
        }
    first, n = controller_state(cfg).index(hist[0]), len(hist)
    P = p.PREFIX
    record = f"""/* The period about to be applied, (tau_last, dt), into the history: the ring drops its oldest period. The
 * accepted step's ctrl_next holds the same shift, computed by the step itself. */
static void record_period({p.prefix}_state *st, {p.prefix}_real dt) {{
    int j;
    for (j = {first}; j < {first + n - 3}; ++j) st->ctrl[j] = st->ctrl[j + 3];
    st->ctrl[{first + n - 3}] = st->tau_last[0];
    st->ctrl[{first + n - 2}] = st->tau_last[1];
    st->ctrl[{first + n - 1}] = dt;
}}

"""  # noqa: E501 - C text (generated as written): one line of it is longer than 120
    return {
        "fail_state": "",
        "fail_dt": f"{p.prefix}_real dt, ",
        "fail_dt_arg": "dt, ",
        "fail_record": (
            "    /* an error step still lasts dt, with tau_last applied: the history records it */\n"
            f"    if (st != NULL && dt == dt && dt > {p.literal(0.0)} && dt <= {P}_DT_MAX) record_period(st, dt);\n"
        ),
        "record_period": record,
        "error_note": (
            "\n * With the delay compensation (DELAY_STEPS > 0) the history is the exception: an error step with\n"
            " * st valid and dt in (0, DT_MAX] lasts dt too, with tau_last applied, so the history records\n"
            " * (tau_last, dt) as the newest period (the prediction stays aligned with the sensor's delay);\n"
            " * everything else in st is unchanged."
        ),
    }


def _layout_values(p: Precision, layout: StepLayout, cfg: Config) -> dict[str, str]:
    """The template values of the step's layout: array sizes, the gathering of ``in``, the flag bits."""
    zero = p.literal(0.0)
    fill = []
    for k, (signal, struct, _) in enumerate(layout.gathered):
        value = _SHIFTED.get(signal, f"{struct}->{signal}")
        fill.append(f"in[{k}] = {zero if value is None else value};")
    sizes = dict(layout.outputs)
    flag_lines = []
    for i, flag in enumerate(guards.status_flag_names(cfg.options)):
        flag_lines.append(f"    if (flags[{i}] != {zero}) status |= {status.bit_of_flag(flag).macro};")
    offsets: dict[str, int] = {}
    for k, (_, _, vec) in enumerate(layout.gathered):
        offsets.setdefault(vec, k)
    finite = [f"FINITE(ctrl_next[{i}])" for i in range(sizes["ctrl_next"])]
    entries = state_entries(cfg)
    ctrl_doc = ", ".join(f"{e.name} [{e.unit}]" for e in entries[: len(CTRL)])
    if len(entries) > len(CTRL):
        ctrl_doc += f", then [{len(CTRL)}..{len(entries) - 1}] as listed above"
    init = [f"    st->ctrl[{i}] = {p.literal(e.init)};" for i, e in enumerate(entries) if e.init != 0.0]
    return {
        "n_ctrl": str(layout.n_ctrl),
        "ctrl_doc": ctrl_doc,
        "init_values": "".join("\n" + line for line in init),
        "in_decls": ", ".join([f"in[{layout.n_in}]"] + [f"{n}[{sz}]" for n, sz in layout.outputs]),
        "in_doc": ", ".join(f"{vec}[{sum(1 for g in layout.gathered if g[2] == vec)}]" for vec in offsets),
        "in_fill": _joined(fill, " ", 3, "    "),
        "args": " ".join(f"arg[{i}] = {a};" for i, a in enumerate(layout.args)),
        "results": " ".join(f"res[{i}] = {n};" for i, (n, _) in enumerate(layout.outputs)),
        "next_finite": _joined(finite, " && ", 4, " " * 13 + "&& "),
        "flag_bits": "\n".join(flag_lines),
        "i_tau_u": str(CTRL.index("tau_u")),
        "i_tau_r": str(CTRL.index("tau_r")),
        "state_doc": _state_doc(p, cfg),
        "state_defines": _state_defines(p, cfg),
        **_history_values(p, cfg),
    }


def render_api(p: Precision, cfg: Config, functions: list[ca.Function], c_text: str, h_text: str) -> dict[str, str]:
    """{'PREFIX_api.h': ..., 'PREFIX_api.c': ...} for one precision."""
    step = next(f for f in functions if f.name() == p.symbol("step_status"))
    sz = _work_sizes([step], h_text)
    layout = step_layout(step, cfg)
    o = cfg.options
    values = {
        "prefix": p.prefix,
        "PREFIX": p.PREFIX,
        "guard": f"{p.PREFIX}_API_H",
        "status_header": STATUS_HEADER,
        "real": p.real,
        "fabs": p.fabs,
        "real_max": p.real_max,
        "zero": p.literal(0.0),
        "dt_max": p.literal(o.dt_max),
        "tau_u_max": p.literal(o.tau_u_max),
        **_surge_limit_values(p, cfg),
        "tau_r_max": p.literal(o.tau_r_max),
        "F1_hat_max": p.literal(o.F1_hat_max),
        "F2_hat_max": p.literal(o.F2_hat_max),
        "F3_hat_max": p.literal(o.F3_hat_max),
        "state_boxed": "1" if guards.projects(o) else "0",
        "vp_min": repr(o.vp_min),
        # ctrl[] and tau_last[2] in the real type, then steps and status (uint32_t each).
        "state_bytes": str((layout.n_ctrl + 2) * p.size + 2 * 4),
        "stack_bound": str(stack_bound(p, c_text, sz, layout)),
        "domain_doc": _domain_doc(p),
        "domain_defines": "\n".join(
            f"#define {p.PREFIX}_{b.name} {p.literal(b.limit)} /* {b.unit}: |{b.applies_to}| bound */"
            for b in domain_bounds()
        ),
        "precision_note": _precision_note(p),
        "sz_arg": str(sz["arg"]),
        "sz_res": str(sz["res"]),
        "sz_iw": str(sz["iw"]),
        "sz_w": str(sz["w"]),
        "step_body": step_body_copy(c_text, step.name()),
        **_layout_values(p, layout, cfg),
    }
    out = {}
    for ext, name in (("h", p.api_header), ("c", p.api_source)):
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


def _eva_state_values(p: Precision, cfg: Config) -> dict[str, str]:
    """The driver's state box (EVA_STATE 1) and the assertions on the state after a step, from the state table."""
    P = p.PREFIX
    entries = state_entries(cfg)
    o = cfg.options
    between = [
        f"    st.ctrl[{i}] = between({bound_macro(p, e.box[0], True)}, {bound_macro(p, e.box[1], True)});"
        for i, e in enumerate(entries)
    ]
    finite = [f"\\is_finite(st.ctrl[{i}])" for i in range(len(entries))]
    finite_lines = [" && ".join(finite[k : k + 3]) for k in range(0, len(finite), 3)]
    box, projected = estimate_box(o)
    if projected:
        est = (
            "        /*@ assert state_estimates_in_box: "
            f"-{P}_EVA_F1_HAT_MAX <= st.ctrl[2] <= {P}_EVA_F1_HAT_MAX\n"
            f"                 && -{P}_EVA_F2_HAT_MAX <= st.ctrl[3] <= {P}_EVA_F2_HAT_MAX\n"
            f"                 && -{P}_EVA_F3_HAT_MAX <= st.ctrl[4] <= {P}_EVA_F3_HAT_MAX; */"
        )
    else:
        est = "        /* no projection in this law: the estimates may leave the box (state_finite above holds) */"
    kept = [(i, e) for i, e in enumerate(entries) if i >= len(CTRL) and kept_in_box(cfg, e)]
    extra = ""
    if kept:
        terms = [
            f"{bound_macro(p, e.box[0], True)} <= st.ctrl[{i}] <= {bound_macro(p, e.box[1], True)}" for i, e in kept
        ]
        extra = "\n        /*@ assert state_extra_in_box: " + "\n                 && ".join(terms) + "; */"
    after_error = ""
    if history_state_names(cfg):
        hist = [i for i, e in enumerate(entries) if e.name in set(history_state_names(cfg)) and kept_in_box(cfg, e)]
        terms = [
            f"{bound_macro(p, entries[i].box[0], True)} <= st.ctrl[{i}] <= {bound_macro(p, entries[i].box[1], True)}"
            for i in hist
        ]
        after_error = (
            "\n    if ((ret & UUV_DSMC_ERROR_MASK) != 0u) {\n"
            "        /* an error step records the period in the history (the API header): still in its box */\n"
            "        /*@ assert history_in_box_after_error: " + "\n                 && ".join(terms) + "; */\n    }"
        )
    return {
        "state_box": "\n".join(between),
        "state_finite": "\n                 && ".join(finite_lines),
        "box_assertion": est + extra,
        "after_error": after_error,
        "f1_hat_max": p.literal(box[0]),
        "f2_hat_max": p.literal(box[1]),
        "f3_hat_max": p.literal(box[2]),
    }


def _surge_limit_values(p: Precision, cfg: Config) -> dict[str, str]:
    """The lower surge limit in the header and the driver: -TAU_U_MAX, or the TAU_U_MIN define of options.tau_u_min.

    Left out (symmetric limits), the header has no TAU_U_MIN and reads as it always did.
    """
    lo, hi = (bound_macro(p, b) for b in surge_box(cfg))
    define = (
        ""
        if cfg.options.tau_u_symmetric
        else (
            f"\n#define {p.PREFIX}_TAU_U_MIN ({p.literal(cfg.options.tau_u_min)}) "
            "/* N: astern surge force limit, <= 0 */"
        )
    )
    doc = "|tau_u| <= TAU_U_MAX" if cfg.options.tau_u_symmetric else "TAU_U_MIN <= tau_u <= TAU_U_MAX"
    out_doc = f"|tau_u| <= {hi}" if cfg.options.tau_u_symmetric else f"{lo} <= tau_u <= {hi}"
    return {"tau_u_lo": lo, "tau_u_min_define": define, "tau_u_box_doc": doc, "tau_u_out_doc": out_doc}


def render_eva_driver(p: Precision, cfg: Config) -> dict[str, str]:
    """{'analysis/PREFIX_eva.c': ...}: the Frama-C/Eva driver of one precision's API (validation.formal runs it)."""
    double = p.real == "double"
    P = p.PREFIX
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
        "fma_stub": "" if double else _FMAF_STUB,
        # The status masks the assertions test, from the status table (codegen/status.py).
        "all_bits": f"0x{status.all_bits(cfg.options):X}u",
        "error_mask": f"0x{status.ERROR_MASK:X}u",
        "err_input": f"0x{status.bit('ERR_INPUT').value:X}u",
        "err_numeric": f"0x{status.bit('ERR_NUMERIC').value:X}u",
        **_eva_state_values(p, cfg),
        **_surge_limit_values(p, cfg),
    }
    # The driver's banner line names the file alone (it is analysed from generated/, not built).
    name = p.eva_driver.rpartition("/")[2]
    return {p.eva_driver: _banner_line(name) + Template((TEMPLATES / "eva.c.in").read_text()).substitute(values)}


def _domain_doc(p: Precision) -> str:
    lines = []
    for b in domain_bounds():
        lines.append(f" *   |{b.applies_to}| <= {p.PREFIX}_{b.name} = {b.limit:g} {b.unit}:")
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
        f" * origin near the mission (within 10 km, x to {float32_ulp(1e4) * 1000:.2g} mm) "
        "and move it as the vehicle travels."
    )


def render_support_files(cfg: Config | None = None) -> dict[str, str]:
    """The status header (``cfg``'s bits), the Makefile and the example main, precision-independent."""
    files = {
        STATUS_HEADER: _banner_line(STATUS_HEADER) + status.status_header((cfg or Config()).options),
        "example_main.c": _banner_line("example_main.c") + (TEMPLATES / "example_main.c.in").read_text(),
    }
    makefile = {
        "sources": " ".join(name for p in PRECISIONS for name in p.sources),
        "headers": " ".join([name for p in PRECISIONS for name in (p.header, p.api_header)] + [STATUS_HEADER]),
        "shared_libs": " ".join(f"$(BUILD)/shared/{p.shared_library}" for p in PRECISIONS),
        "shared_list": ", ".join(f"build/shared/{p.shared_library}" for p in PRECISIONS),
    }
    files["Makefile"] = Template((TEMPLATES / "Makefile.in").read_text()).substitute(makefile)
    return files


def _banner_line(name: str) -> str:
    return f"/* {name}: GENERATED by `python -m codegen.export`. Do not edit by hand. */\n"
