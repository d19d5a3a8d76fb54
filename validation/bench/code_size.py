"""Code size of the step: machine code on the host, and on the Cortex-M4F with generated/Makefile's flags."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

from validation.host.build import find_compiler
from validation.host.sil import GENERATED
from .impls import Impl
from .report import Row, optional_ratio
from .toolchain import BENCH_FLAGS

#: The implementations whose host code size the table shows (c_double first: the reference).
HOST_SIZE_KEYS = ("c_double", "c_double_noguards", "sympy_peer")


def makefile_m4f_flags(makefile: Path = GENERATED / "Makefile") -> tuple[str, ...]:
    """M4F_FLAGS of generated/Makefile with $(WARN) expanded, minus -Werror (a size probe, not a lint)."""
    text = (makefile).read_text().replace("\\\n", " ")
    var = {m.group(1): m.group(2).split() for m in re.finditer(r"^(\w+)\s*\??=\s*(.*)$", text, re.M)}
    flags: list[str] = []
    for f in var["M4F_FLAGS"]:
        flags += var.get(f[2:-1], []) if f.startswith("$(") else [f]
    return tuple(f for f in flags if f != "-Werror")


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


def _host_size_row(im: Impl, size: int | None, s_ref: int | None) -> Row:
    body = f"{im.entry} (+ {im.body} if not inlined)" if im.body != im.entry else im.entry
    return Row(f"size_{im.key}", "code size", f"{im.label}: machine code of the step, host", size, "bytes",
               ratio=optional_ratio(size, s_ref), note=body + "; libm not included")  # fmt: skip


def _m4f_size_row(im: Impl, build: Path, s_ref: int | None) -> Row:
    """Our C float32 compiled for the M4F (when arm-none-eabi-gcc is there), with its costly instructions."""
    arm_cc, arm_nm = shutil.which("arm-none-eabi-gcc"), shutil.which("arm-none-eabi-nm")
    m4_size = code_size(im, build, arm_cc, makefile_m4f_flags(), arm_nm, "m4f") if (arm_cc and arm_nm) else None
    m4_ops = m4f_static_ops(build / "size_m4f_c_float32.o", im.entry) if m4_size else {}
    m4_ops_note = ", ".join(f"{v} {k}" for k, v in m4_ops.items())
    return Row("size_m4f_float32", "code size", "our C float32, machine code of the step, Cortex-M4F (Thumb-2)", m4_size, "bytes",
               ratio=optional_ratio(m4_size, s_ref),
               note=f"generated/Makefile M4F flags; {m4_ops_note}" if m4_size else "n/a (arm-none-eabi-gcc not available)")  # fmt: skip


def code_size_rows(by: dict[str, Impl], build: Path) -> list[Row]:
    """'code size': the host rows of HOST_SIZE_KEYS, then our C float32 on the M4F, as ratios to our C double."""
    cc = find_compiler()
    nm = shutil.which("nm") or "nm"
    sizes = {k: code_size(by[k], build, cc, BENCH_FLAGS, nm, "host") for k in HOST_SIZE_KEYS}
    s_ref = sizes["c_double"]
    return [*(_host_size_row(by[k], sizes[k], s_ref) for k in HOST_SIZE_KEYS), _m4f_size_row(by["c_float32"], build, s_ref)]
