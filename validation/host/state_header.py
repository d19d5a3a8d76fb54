"""``fuzz_state.h``: a configuration's controller state and status bits as C macros, for the hand-written fuzz targets.

The fuzz loop (``validation/target/csrc/fuzz/api_fuzz.c``) and the libFuzzer
target (``validation/formal/csrc/libfuzzer.c``) check the C API's promises for
any configuration's export; what they need to know of it comes from the one
state table (:func:`symbolic.signals.state_entries`) and the status table
(:mod:`codegen.status`), written into the build folder (never into generated/):

* ``FUZZ_N_STATE``: entries of ``st.ctrl``; ``FUZZ_STATE_LO(M)``, ``FUZZ_STATE_HI(M)``:
  their box as array initialisers over the API header's macros (``M(TAU_U_MAX)``,
  ``M`` the target's precision prefix); ``FUZZ_KEPT``: 1 where a step from a
  state in the box keeps the entry in it (symbolic.signals.kept_in_box);
* ``FUZZ_TAU_U_LO(M)``: the lower surge limit, ``-M(TAU_U_MAX)`` or ``M(TAU_U_MIN)`` (options.tau_u_min);
* ``FUZZ_ALL_BITS``: every status bit the configuration's ctl_step may set;
* ``FUZZ_HIST``, ``FUZZ_DELAY_STEPS``: where the delay compensation's history
  starts in ``st.ctrl`` and its periods (-1 and 0 without it);
  ``FUZZ_TRACKING``: the forward supervisor's mode entry (-1 without it).
"""

from __future__ import annotations

from pathlib import Path

from codegen import status
from symbolic.config import Config
from symbolic.signals import controller_state, history_state_names, kept_in_box, state_entries, surge_box

__all__ = ["STATE_HEADER", "state_header_text", "write_state_header"]

STATE_HEADER = "fuzz_state.h"


def _c(b: float | str) -> str:
    """A box bound as C over the target's prefix macro M: M(TAU_U_MAX), -M(DT_MAX) or a literal."""
    if isinstance(b, str):
        sign, name = ("-", b[1:]) if b.startswith("-") else ("", b)
        return f"{sign}M({name.upper()})"
    return repr(float(b))


def state_header_text(cfg: Config) -> str:
    """The text of ``fuzz_state.h`` for the export of ``cfg``."""
    entries = state_entries(cfg)
    names = controller_state(cfg)
    hist = history_state_names(cfg)
    lines = [
        f"/* {STATE_HEADER}: written by validation/host/state_header.py for one build (not generated/). */",
        "#ifndef FUZZ_STATE_H",
        "#define FUZZ_STATE_H",
        f"#define FUZZ_N_STATE {len(entries)} /* {', '.join(names)} */",
        "#define FUZZ_STATE_LO(M) {" + ", ".join(_c(e.box[0]) for e in entries) + "}",
        "#define FUZZ_STATE_HI(M) {" + ", ".join(_c(e.box[1]) for e in entries) + "}",
        f"#define FUZZ_TAU_U_LO(M) ({_c(surge_box(cfg)[0])})",
        "#define FUZZ_KEPT {" + ", ".join("1" if kept_in_box(cfg, e) else "0" for e in entries) + "}",
        f"#define FUZZ_ALL_BITS 0x{status.all_bits(cfg.options):X}u",
        f"#define FUZZ_HIST {names.index(hist[0]) if hist else -1}",
        f"#define FUZZ_DELAY_STEPS {cfg.options.delay_steps}",
        f"#define FUZZ_TRACKING {names.index('tracking') if 'tracking' in names else -1}",
        "#endif",
    ]
    return "\n".join(lines) + "\n"


def write_state_header(cfg: Config, folder: Path) -> Path:
    """``folder/fuzz_state.h`` for ``cfg`` (the folder created if needed)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / STATE_HEADER
    path.write_text(state_header_text(cfg))
    return path
