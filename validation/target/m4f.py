"""Cortex-M4F cross-compilation and QEMU (``mps2-an386``) for the processor-in-the-loop runs.

Tools are found on PATH (``arm-none-eabi-gcc``, ``-size``, ``-nm``,
``qemu-system-arm``) with newlib for the hard-float multilib; what is
missing raises :class:`ToolchainMissing` naming the Debian packages.
Compiler flags for the controller are read from ``generated/Makefile``
(``M4F_FLAGS``), so the PIL measures what a user of that Makefile builds.
"""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from validation.host.sil import GENERATED

__all__ = [
    "APT_PACKAGES",
    "ToolchainMissing",
    "M4fError",
    "Toolchain",
    "find_toolchain",
    "makefile_flags",
    "Sizes",
    "section_sizes",
    "map_contributions",
    "double_routines",
    "QemuRun",
]

#: Debian packages of the cross compiler, its C library and the emulator.
APT_PACKAGES = ("gcc-arm-none-eabi", "libnewlib-arm-none-eabi", "qemu-system-arm")

#: Floating-point unit and ABI of the target (also in M4F_FLAGS; used to ask gcc for the multilib).
TARGET_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16")


class ToolchainMissing(RuntimeError):
    """The cross compiler, newlib or QEMU is not installed."""


class M4fError(RuntimeError):
    """A cross build or a QEMU run failed."""


@dataclass(frozen=True)
class Toolchain:
    cc: str
    size: str
    nm: str
    qemu: str

    def compile(self, source: Path, obj: Path, flags: tuple[str, ...]) -> Path:
        obj.parent.mkdir(parents=True, exist_ok=True)
        _run([self.cc, *flags, "-c", str(source), "-o", str(obj)], "cross compile")
        return obj

    def link(self, objects: list[Path], elf: Path, flags: tuple[str, ...], libs: tuple[str, ...]) -> Path:
        _run([self.cc, *flags, *map(str, objects), "-o", str(elf), *libs], "link")
        return elf

    def qemu_command(self, elf: Path, timing: tuple[str, ...] = ("-icount", "shift=0")) -> list[str]:
        """QEMU running ``elf`` on the MPS2-AN386 board (a Cortex-M4F) with semihosting; ``timing`` are the
        options on how it executes. The default, -icount shift=0: one instruction per virtual ns, so SysTick
        (25 MHz core clock) advances one tick every 40 instructions."""
        board = ["-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "none", "-semihosting"]
        return [self.qemu, *board, *timing, "-kernel", str(elf)]


def _run(cmd: list[str], what: str) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise M4fError(f"{what} failed ({shlex.join(cmd)}):\n{(proc.stderr or proc.stdout).strip()}")
    return proc


def find_toolchain() -> Toolchain:
    """The tools on PATH, or ToolchainMissing naming what is absent and the apt packages to install."""
    names = {
        "cc": "arm-none-eabi-gcc",
        "size": "arm-none-eabi-size",
        "nm": "arm-none-eabi-nm",
        "qemu": "qemu-system-arm",
    }
    paths = {k: shutil.which(v) for k, v in names.items()}
    missing = [names[k] for k, p in paths.items() if p is None]
    if paths["cc"] is not None:
        libc = subprocess.run([paths["cc"], *TARGET_FLAGS, "-print-file-name=libc.a"], capture_output=True, text=True)
        if not Path(libc.stdout.strip()).is_file():
            missing.append("newlib for the hard-float Cortex-M4 multilib (libc.a)")
    if missing:
        raise ToolchainMissing(
            f"PIL needs {', '.join(missing)}: install with `apt-get install {' '.join(APT_PACKAGES)}`"
        )
    return Toolchain(**paths)


def makefile_flags(makefile: Path = GENERATED / "Makefile", var: str = "M4F_FLAGS") -> tuple[str, ...]:
    """A flags variable of the generated Makefile, ``$(VAR)`` references expanded."""
    text = Path(makefile).read_text().replace("\\\n", " ")
    defs = dict(re.findall(r"^(\w+)\s*\??=\s*(.*)$", text, flags=re.M))
    if var not in defs:
        raise M4fError(f"{makefile} defines no {var}; the PIL reads the target flags from there")

    def expand(value: str, depth: int = 0) -> str:
        if depth > 5:
            raise M4fError(f"{makefile}: {var} references nest too deep")
        return re.sub(r"\$\((\w+)\)", lambda m: expand(defs.get(m.group(1), ""), depth + 1), value)

    return tuple(expand(defs[var]).split())


@dataclass(frozen=True)
class Sizes:
    """Bytes of flash code and constants (text), initialised RAM (data), zeroed RAM (bss)."""

    text: int
    data: int
    bss: int

    def __str__(self) -> str:
        return f"text {self.text:6d}  data {self.data:5d}  bss {self.bss:5d}"


def section_sizes(tc: Toolchain, path: Path) -> Sizes:
    """``arm-none-eabi-size`` (Berkeley format) of an object or image."""
    out = _run([tc.size, str(path)], "size").stdout.splitlines()
    text, data, bss = (int(v) for v in out[1].split()[:3])
    return Sizes(text, data, bss)


# An input section in a GNU ld map: name, then (same or next line) address, size, file.
_MAP_ENTRY = re.compile(r"^ (\.[\w.]+|COMMON)\s*(?:\n\s+)?\s*0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S[^\n]*)$", re.M)


def map_contributions(map_file: Path) -> dict[str, Sizes]:
    """Bytes each input file (object, or ``archive(member)``) puts in the image, from a linker map."""
    text = Path(map_file).read_text()
    start = text.find("Linker script and memory map")
    out: dict[str, list[int]] = {}
    for name, _addr, size, origin in _MAP_ENTRY.findall(text[start:]):
        n = int(size, 16)
        if n == 0 or name.startswith((".comment", ".debug", ".ARM.attributes", ".stab")):
            continue  # not loaded on the target
        kind = 2 if name.startswith((".bss", "COMMON")) else 1 if name.startswith(".data") else 0
        acc = out.setdefault(origin.strip(), [0, 0, 0])
        acc[kind] += n
    return {k: Sizes(*v) for k, v in out.items()}


# Software double precision (libgcc) and double libm entry points: with
# -mfpu=fpv4-sp-d16 every double operation becomes one of these calls.
_DOUBLE_SYMBOL = re.compile(
    r"^(__aeabi_(d\w+|[filu]2d|[fu]l2d)|__\w+df[23]|__extendsfdf2|__truncdfsf2|"
    r"(sin|cos|tan|atan2?|sqrt|fmax|fmin|fabs|floor|scalbn|exp|log|pow)|__ieee754_\w*[^f]|__kernel_\w*[^f])$"
)


def double_routines(tc: Toolchain, elf: Path) -> list[str]:
    """Double-precision routines linked into ``elf`` (empty for a pure float32 image)."""
    syms = _run([tc.nm, "--defined-only", str(elf)], "nm").stdout.split("\n")
    names = [ln.split()[-1] for ln in syms if len(ln.split()) == 3]
    return sorted(n for n in names if _DOUBLE_SYMBOL.match(n))


@dataclass(frozen=True)
class QemuRun:
    """One emulated run: console output and exit status."""

    stdout: str
    returncode: int
    seconds: float

    @classmethod
    def of(cls, tc: Toolchain, elf: Path, timeout: float = 300.0) -> "QemuRun":
        cmd = tc.qemu_command(elf)
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired as exc:
            raise M4fError(f"QEMU did not finish within {timeout:g} s ({shlex.join(cmd)})") from exc
        return cls(proc.stdout, proc.returncode, time.perf_counter() - t0)
