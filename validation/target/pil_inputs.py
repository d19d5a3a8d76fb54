"""Input vectors for the PIL run: recorded from closed-loop runs, plus edge cases; written as C arrays.

Recorded vectors are the controller's inputs (eta, nu, ctrl, ref, dt) at
sampled steps of the compiled closed loop (:mod:`validation.sim.simulate`, the
paper's plant and disturbances): the dense start of the circle run (the
transient, large errors), the rest of it thinned, and the sinusoid from the
start turned away from the path, which crosses cos(psi_e) = 0 (singular
guard, reverse tracking). Edge cases are float32-exact rows that exercise
the guards, saturation, far-away and unwrapped values, denormals, and the
input checks (NaN, Inf, dt out of range).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symbolic.config import Config
from symbolic.signals import CTRL, controller_state, history_state_names, state_entries

from validation.sim.closed_loop import build_closed_loop
from validation.sim.references import get_reference
from validation.host.sampling import ControllerInputs
from validation.sim.simulate import InitialOffset, Setup, run_c

__all__ = [
    "WORDS",
    "COLUMN",
    "COMPARE",
    "ERROR",
    "RowLayout",
    "LabelledInputs",
    "recorded_inputs",
    "edge_inputs",
    "as_rows",
    "write_inputs_c",
]

#: Words per row in the harness for the paper's law: eta[3] nu[3] ctrl[5] ref[6] dt.
WORDS = 18


@dataclass(frozen=True)
class RowLayout:
    """A row of controller inputs: eta[3] nu[3] ctrl[n_ctrl] ref[6] dt, n_ctrl the configuration's state."""

    n_ctrl: int = len(CTRL)

    @classmethod
    def of(cls, cfg: Config | None) -> "RowLayout":
        return cls(len(controller_state(cfg or Config())))

    @property
    def words(self) -> int:
        return 12 + self.n_ctrl + 1

    @property
    def ctrl(self) -> slice:
        return slice(6, 6 + self.n_ctrl)

    @property
    def ref(self) -> slice:
        return slice(6 + self.n_ctrl, 12 + self.n_ctrl)

    @property
    def dt(self) -> int:
        return 12 + self.n_ctrl


@dataclass(frozen=True)
class LabelledInputs:
    """Controller inputs with a label per row (where it came from / what it tests)."""

    inputs: ControllerInputs
    labels: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.labels)

    def rows(self) -> np.ndarray:
        return as_rows(self.inputs)


def as_rows(x: ControllerInputs) -> np.ndarray:
    """(n, 12 + n_ctrl + 1) array, columns eta, nu, ctrl, ref, dt (the harness's row layout)."""
    return np.hstack([x.eta, x.nu, x.ctrl, x.ref, x.dt])


def _from_rows(rows: np.ndarray) -> ControllerInputs:
    rows = np.asarray(rows, dtype=float)
    lay = RowLayout(rows.shape[1] - 13)
    return ControllerInputs(
        rows[:, 0:3], rows[:, 3:6], rows[:, lay.ctrl], rows[:, lay.ref], rows[:, lay.dt : lay.dt + 1]
    )


def _run_rows(setup: Setup, loop, steps: np.ndarray) -> np.ndarray:
    tr = run_c(setup, loop)
    if not tr.finished:
        raise RuntimeError(f"closed-loop run {setup.reference.name} stopped at step {tr.completed}")
    k = steps[steps < tr.completed]
    return np.hstack([tr.X[k, :3], tr.X[k, 3:], tr.ctrl[k], tr.ref[k], np.full((len(k), 1), setup.dt)])


def recorded_inputs(cfg: Config | None = None, build_dir: Path | None = None, dt: float = 0.01) -> LabelledInputs:
    """1,500 input vectors from two closed-loop runs of ``cfg`` (default: the default configuration; its whole state).

    circle, start turned toward the path (the figures' start): steps 0-799
    (the first 8 s), then 400 steps evenly over the remaining 592 s;
    sinusoid, start turned away (+0.3 rad): 274 steps evenly over 800 s
    and every other step of 1675-1726, where the guards act and the
    tracking turns to reverse.
    """
    cfg = cfg or Config()
    circle = Setup.paper(get_reference("circle"), cfg, dt=dt, offset=InitialOffset(15.0, 10.0, -0.3))
    sinusoid = Setup.paper(get_reference("sinusoid"), cfg, dt=dt, offset=InitialOffset(15.0, 10.0, +0.3))
    loop = build_closed_loop(cfg, circle.plant, circle.substeps, build_dir)  # one plant for both runs
    circle_steps = np.concatenate([np.arange(800), np.linspace(800, 59_999, 400).astype(int)])
    sin_steps = np.unique(np.concatenate([np.linspace(0, 79_999, 274).astype(int), np.arange(1675, 1727, 2)]))
    a = _run_rows(circle, loop, circle_steps)
    b = _run_rows(sinusoid, loop, sin_steps)
    labels = tuple(f"circle-0.3 k={k}" for k in circle_steps[: len(a)]) + tuple(
        f"sinusoid+0.3 k={k}" for k in sin_steps[: len(b)]
    )
    return LabelledInputs(_from_rows(np.vstack([a, b])), labels)


# Column of each input in a row: eta 0-2, nu 3-5, ctrl 6-10, ref 11-16, dt 17.
COLUMN = {
    name: i
    for i, name in enumerate(
        (
            "x",
            "y",
            "psi",
            "u",
            "v",
            "r",
            "tau_u",
            "tau_r",
            "f1",
            "f2",
            "f3",
            "xd",
            "yd",
            "xd_dot",
            "yd_dot",
            "xd_ddot",
            "yd_ddot",
            "dt",
        )
    )
}

#: Kinds of edge rows: what the PIL check expects of them.
COMPARE = "compare"  # finite, in the law's float range: float32 matches double within the tolerance
ERROR = "error"  # an input is non-finite or dt out of range: ERR_INPUT, output = last valid, state untouched


def _base() -> np.ndarray:
    """A plain mid-run row: 2 m behind a reference moving at 1 m/s along +x, some state."""
    values = dict(
        x=-2.0,
        y=1.5,
        psi=0.1,
        u=0.9,
        v=0.05,
        r=-0.02,
        tau_u=120.0,
        tau_r=4.0,
        f1=60.0,
        f2=-1.5,
        f3=3.0,
        xd=0.0,
        yd=0.0,
        xd_dot=1.0,
        yd_dot=0.0,
        xd_ddot=0.0,
        yd_ddot=0.01,
        dt=0.01,
    )
    return _edit(np.zeros(WORDS), **values)


def _zero_row(**changes: float) -> np.ndarray:
    return _edit(np.zeros(WORDS), **changes)


def _edit(row: np.ndarray | None = None, **changes: float) -> np.ndarray:
    row = _base() if row is None else row.copy()
    for key, value in changes.items():
        row[COLUMN[key]] = value
    return row


def edge_inputs(cfg: Config | None = None) -> tuple[LabelledInputs, tuple[str, ...]]:
    """Edge rows (float32-exact values) and, per row, its kind (:data:`COMPARE` or :data:`ERROR`).

    For a configuration with more state than the law's five (options.forward, delay_steps) every row carries
    that state at its ctl_init values (approach, an empty history), and rows of its own follow: the paper's
    law tracking under the supervisor, and a full history (plain, and at its box's corner: the longest,
    strongest periods, where the prediction moves the state furthest)."""
    nan, inf = math.nan, math.inf
    cases: list[tuple[str, str, np.ndarray]] = [
        ("base", COMPARE, _edit()),
        ("vp = 0 (reference at rest): vp floor", COMPARE, _edit(xd_dot=0.0, yd_dot=0.0, yd_ddot=0.0)),
        ("vp = 0.01 < vp_min", COMPARE, _edit(xd_dot=0.01, yd_ddot=0.0)),
        ("psi_e = pi/2 - 0.01: rd floor, sign kept", COMPARE, _edit(psi=math.pi / 2 - 0.01)),
        ("psi_e = -(pi/2 - 0.01)", COMPARE, _edit(psi=-(math.pi / 2 - 0.01))),
        ("psi_e = pi: reverse", COMPARE, _edit(psi=math.pi)),
        # Estimates near the opposite bound, so the rates push the inputs past their limits and the
        # clamp (SATURATED) acts: at tau_u = 2000, F1_hat = -1900 leaves -c1 (F1_hat + tau_u) small.
        ("tau at +limits, pushed outward", COMPARE, _edit(tau_u=2000.0, tau_r=1000.0, f1=-1900.0, f3=-950.0, x=-30.0)),
        ("tau at -limits, pushed outward", COMPARE, _edit(tau_u=-2000.0, tau_r=-1000.0, f1=1900.0, f3=950.0, x=30.0)),
        ("1 km off", COMPARE, _edit(x=-1000.0, y=700.0)),
        # Far from the origin but near the reference: float32 resolution of absolute positions.
        ("1000 km from the origin", COMPARE, _edit(x=1.0e6 - 2.0, y=-1.0e6 + 1.5, xd=1.0e6, yd=-1.0e6)),
        ("1000 km off: position error outside the domain", ERROR, _edit(x=1.0e6, y=-1.0e6)),
        ("psi unwrapped +100 turns", COMPARE, _edit(psi=0.1 + 200 * math.pi)),
        ("psi unwrapped -1500 turns", COMPARE, _edit(psi=0.1 - 3e3 * math.pi)),
        ("psi unwrapped -10^4 turns: outside the domain", ERROR, _edit(psi=0.1 - 2e4 * math.pi)),
        ("fast: u = 20 m/s, r = 3 rad/s", COMPARE, _edit(u=20.0, v=-5.0, r=3.0)),
        ("fast reference 30 m/s", COMPARE, _edit(xd_dot=30.0, yd_dot=-10.0, xd_ddot=2.0, yd_ddot=3.0)),
        ("dt = dt_max", COMPARE, _edit(dt=1.0)),
        ("dt = 1e-6", COMPARE, _edit(dt=1e-6)),
        ("dt denormal in float", COMPARE, _edit(dt=1e-40)),
        ("denormal velocities and state", COMPARE, _edit(v=1e-40, r=-1e-41, f2=1e-39, tau_r=-2e-39)),
        ("all zero but reference speed and dt", COMPARE, _zero_row(xd_dot=1.0, dt=0.01)),
        ("x = NaN", ERROR, _edit(x=nan)),
        ("psi = +Inf", ERROR, _edit(psi=inf)),
        ("r = -Inf", ERROR, _edit(r=-inf)),
        ("yd_ddot = NaN", ERROR, _edit(yd_ddot=nan)),
        ("xd_dot = -Inf", ERROR, _edit(xd_dot=-inf)),
        ("dt = 0", ERROR, _edit(dt=0.0)),
        ("dt = -0.01", ERROR, _edit(dt=-0.01)),
        ("dt = 1.5 > dt_max", ERROR, _edit(dt=1.5)),
        ("dt = NaN", ERROR, _edit(dt=nan)),
        ("dt = +Inf", ERROR, _edit(dt=inf)),
    ]
    cfg = cfg or Config()
    entries = state_entries(cfg)[len(CTRL) :]
    if entries:
        init = np.array([e.init for e in entries])
        cases = [(label, kind, np.concatenate([row[:11], init, row[11:]])) for label, kind, row in cases]
        names = [e.name for e in entries]
        base = cases[0][2]

        def extra(**values: float) -> np.ndarray:
            row = base.copy()
            for key, v in values.items():
                row[11 + names.index(key)] = v
            return row

        if cfg.options.forward:
            cases.append(("forward: the paper's law tracking (tracking = 1)", COMPARE, extra(tracking=1.0)))
        hist = history_state_names(cfg)
        if hist:
            full = {n: (120.0 if n.endswith("tau_u") else 4.0 if n.endswith("tau_r") else 0.01) for n in hist}
            cases.append(("delay: a full history of plain periods", COMPARE, extra(**full)))
            o = cfg.options
            corner = {
                n: (o.tau_u_max if n.endswith("tau_u") else -o.tau_r_max if n.endswith("tau_r") else o.dt_max)
                for n in hist
            }
            cases.append(("delay: the history's box corner (tau at the limits, dt = dt_max)", COMPARE, extra(**corner)))
    rows = np.array([c[2] for c in cases]).astype(np.float32).astype(np.float64)  # float32-exact
    labels = tuple(c[0] for c in cases)
    kinds = tuple(c[1] for c in cases)
    return LabelledInputs(_from_rows(rows), labels), kinds


def write_inputs_c(
    rows: np.ndarray, n_recorded: int, build_dir: Path, real: str, n_flags: int = 4
) -> tuple[Path, Path]:
    """``pil_inputs.c``/``.h``: ``pil_in[PIL_N][PIL_WORDS]`` as bit patterns of ``real`` ('float' or 'double').

    The first ``n_recorded`` rows are the recorded ones (``PIL_N_RECORDED``):
    the harness averages its timings over them. The header also states the
    row layout (``PIL_N_CTRL`` state entries, ``PIL_CTRL``, ``PIL_REF``,
    ``PIL_DT`` offsets) and the step's ``PIL_N_FLAGS`` status flags.
    """
    if real == "float":
        bits, word, fmt = np.asarray(rows, dtype=np.float32).view(np.uint32), "uint32_t", "0x{:08x}u"
    elif real == "double":
        bits, word, fmt = np.asarray(rows, dtype=np.float64).view(np.uint64), "uint64_t", "0x{:016x}ull"
    else:
        raise ValueError(f"real = {real!r}: 'float' or 'double'")
    n, w = bits.shape
    if w < WORDS:
        raise ValueError(f"rows have {w} columns, the harness expects at least {WORDS}")
    lay = RowLayout(w - 13)
    if not 0 < n_recorded <= n:
        raise ValueError(f"n_recorded = {n_recorded}: need 1..{n}")
    build_dir = Path(build_dir)
    build_dir.mkdir(parents=True, exist_ok=True)
    h = build_dir / "pil_inputs.h"
    c = build_dir / "pil_inputs.c"
    h.write_text(
        "/* pil_inputs.h: written by validation/target/pil_inputs.py for one PIL build (not generated/). */\n"
        "#ifndef PIL_INPUTS_H\n#define PIL_INPUTS_H\n#include <stdint.h>\n"
        f"#define PIL_N {n}u\n#define PIL_N_RECORDED {n_recorded}u\n#define PIL_WORDS {w}\n"
        f"#define PIL_N_CTRL {lay.n_ctrl}\n#define PIL_CTRL 6\n#define PIL_REF {lay.ref.start}\n"
        f"#define PIL_DT {lay.dt}\n"
        f"#define PIL_N_FLAGS {n_flags}\n"
        f"/* Rows: eta[3] nu[3] ctrl[{lay.n_ctrl}] ref[6] dt, bit patterns of {real}. */\n"
        f"extern const {word} pil_in[PIL_N][PIL_WORDS];\n#endif\n"
    )
    body = ",\n".join("    {" + ", ".join(fmt.format(int(v)) for v in row) + "}" for row in bits)
    c.write_text(f'#include "pil_inputs.h"\nconst {word} pil_in[PIL_N][PIL_WORDS] = {{\n{body}\n}};\n')
    return c, h
