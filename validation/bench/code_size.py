"""Code size of the step: machine code on the host, and on the Cortex-M4F with generated/Makefile's flags."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

from validation.host.build import find_compiler
from validation.host.sil import GENERATED
from .impls import Impl, cxx_flags
from .report import Row, optional_ratio
from .toolchain import BENCH_FLAGS, find_cxx_compiler

#: The implementations whose host code size the table shows (c_double first: the reference).
HOST_SIZE_KEYS = ("c_double", "c_double_noguards", "sympy_peer", "symforce_peer")


def makefile_m4f_flags(makefile: Path = GENERATED / "Makefile") -> tuple[str, ...]:
    """M4F_FLAGS of generated/Makefile with $(WARN) expanded, minus -Werror (a size probe, not a lint)."""
    text = (makefile).read_text().replace("\\\n", " ")
    var = {m.group(1): m.group(2).split() for m in re.finditer(r"^(\w+)\s*\??=\s*(.*)$", text, re.M)}
    flags: list[str] = []
    for f in var["M4F_FLAGS"]:
        flags += var.get(f[2:-1], []) if f.startswith("$(") else [f]
    return tuple(f for f in flags if f != "-Werror")


def _symbol_sizes(nm: str, obj: Path) -> dict[str, int]:
    """Sizes of the code symbols: local/global text ('t'/'T') and weak ones ('W': C++ template instantiations)."""
    out = subprocess.run([nm, "-S", str(obj)], capture_output=True, text=True).stdout
    sizes = {}
    for ln in out.splitlines():
        parts = ln.split()
        if len(parts) == 4 and parts[2] in ("t", "T", "W"):
            sizes[parts[3]] = int(parts[1], 16)
    return sizes


def code_size(im: Impl, build: Path, cc: str, flags: tuple[str, ...], nm: str, tag: str) -> int | None:
    """Bytes of machine code of the step: its entry point plus its body if that was not inlined into it.

    For the C++ peer (``im.cxx``, compiled here with its own flags) every text symbol of its translation
    unit counts: the wrapper and whatever of the template instantiation g++ kept out of line.
    """
    if not im.available:
        return None
    obj = build / f"size_{tag}_{im.key}.o"
    cmd = [find_cxx_compiler(), *cxx_flags(im)] if im.cxx else [cc, *flags]
    proc = subprocess.run([*cmd, "-c", str(im.source), "-o", str(obj)], capture_output=True, text=True)
    if proc.returncode != 0:
        return None
    sizes = _symbol_sizes(nm, obj)
    if im.entry not in sizes:
        return None
    if im.cxx:
        return sum(sizes.values())
    return sizes[im.entry] + (sizes.get(im.body, 0) if im.body != im.entry else 0)


def libm_calls(obj: Path, name: str) -> int | None:
    """Call sites of libm's ``name`` in a host object (its relocations in ``objdump -dr``), or None without objdump."""
    objdump = shutil.which("objdump")
    if objdump is None or not obj.is_file():
        return None
    text = subprocess.run([objdump, "-dr", str(obj)], capture_output=True, text=True).stdout
    return len(re.findall(rf"R_\w+\s+{name}(?:@\w+)?(?:[-+]0x[0-9a-f]+)?$", text, re.M))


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
    if not im.available:
        return Row(
            f"size_{im.key}",
            "code size",
            f"{im.label}: machine code of the step, host",
            None,
            "bytes",
            note=f"n/a ({im.unavailable})",
        )
    body = f"{im.entry} (+ {im.body} if not inlined)" if im.body != im.entry else im.entry
    if im.cxx:
        body = "every text symbol of its translation unit (wrapper + template instantiation)"
    return Row(
        f"size_{im.key}",
        "code size",
        f"{im.label}: machine code of the step, host",
        size,
        "bytes",
        ratio=optional_ratio(size, s_ref),
        note=body + "; libm not included",
    )


def _m4f_size_row(im: Impl, build: Path, s_ref: int | None) -> Row:
    """Our C float32 compiled for the M4F (when arm-none-eabi-gcc is there), with its costly instructions."""
    arm_cc, arm_nm = shutil.which("arm-none-eabi-gcc"), shutil.which("arm-none-eabi-nm")
    m4_size = code_size(im, build, arm_cc, makefile_m4f_flags(), arm_nm, "m4f") if (arm_cc and arm_nm) else None
    m4_ops = m4f_static_ops(build / "size_m4f_c_float32.o", im.entry) if m4_size else {}
    m4_ops_note = ", ".join(f"{v} {k}" for k, v in m4_ops.items())
    return Row(
        "size_m4f_float32",
        "code size",
        "our C float32, machine code of the step, Cortex-M4F (Thumb-2)",
        m4_size,
        "bytes",
        ratio=optional_ratio(m4_size, s_ref),
        note=f"generated/Makefile M4F flags; {m4_ops_note}" if m4_size else "n/a (arm-none-eabi-gcc not available)",
    )


def _pow_row(by: dict[str, Impl], build: Path) -> Row:
    """libm pow call sites in the SymForce peer's compiled step, with ours and the SymPy peer's in the note."""
    im = by["symforce_peer"]
    what = "SymForce peer: libm pow calls in its compiled step, host"
    if not im.available:
        return Row("pow_symforce_peer", "code size", what, None, "calls", note=f"n/a ({im.unavailable})")
    n = {k: libm_calls(build / f"size_host_{k}.o", "pow") for k in ("symforce_peer", "c_double_noguards", "sympy_peer")}
    if n["symforce_peer"] is None:
        return Row("pow_symforce_peer", "code size", what, None, "calls", note="n/a (objdump not available)")
    n_src = len(re.findall(r"std::pow\(", (im.source.parent / "symforce_step.h").read_text()))
    return Row(
        "pow_symforce_peer",
        "code size",
        what,
        n["symforce_peer"],
        "calls",
        note=f"{n_src} std::pow in its C++ (g++ turns those with exponent 2 into products; x^(-1/2), x^(-3/2) "
        f"stay libm calls); ours guards off: {n['c_double_noguards']}, SymPy peer: {n['sympy_peer']}",
    )


def code_size_rows(by: dict[str, Impl], build: Path) -> list[Row]:
    """'code size': the host rows of HOST_SIZE_KEYS, the peer's pow calls, our C float32 on the M4F
    (ratios to our C double)."""
    cc = find_compiler()
    nm = shutil.which("nm") or "nm"
    sizes = {k: code_size(by[k], build, cc, BENCH_FLAGS, nm, "host") for k in HOST_SIZE_KEYS}
    s_ref = sizes["c_double"]
    return [
        *(_host_size_row(by[k], sizes[k], s_ref) for k in HOST_SIZE_KEYS),
        _pow_row(by, build),
        _m4f_size_row(by["c_float32"], build, s_ref),
    ]
