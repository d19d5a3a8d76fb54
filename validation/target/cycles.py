"""A cycle estimate for the Cortex-M4F from an executed instruction stream: the TRM's timings as a model.

QEMU executes instructions, it does not time them. This module turns the
stream of executed Thumb-2 instructions of one call (addresses from
:mod:`validation.target.trace`, decoded by ``arm-none-eabi-objdump``) into
cycles with the per-instruction timings of the Cortex-M4 Technical
Reference Manual (ARM DDI 0439B, r0p1):

* Table 3-1 (section 3.3.1, "Cortex-M4 instruction set summary"): data
  processing 1; MUL 1, MLA/MLS 2, long multiplies (SMULL, UMULL, SMLAL,
  UMLAL) 1; SDIV/UDIV 2-12 (taken as 12, see ASSUMPTIONS); LDR/STR (any
  size) 2; LDRD/STRD and LDM/STM/PUSH/POP 1+N for N registers, +P when the
  list loads PC; LDR to PC 2+P; B, BL, BX, BLX 1+P; a conditional branch or
  CBZ/CBNZ 1 not taken, 1+P taken; TBB/TBH 2+P; a data-processing write to
  PC 1+P. P, the pipeline refill, is 1 to 3 cycles (target alignment and
  width, speculation); the estimate reports P = 2 and the bounds at 1 and 3.
* Section 3.3.2 ("Load/store timings"): an LDR followed by an LDR or STR
  whose address does not use the first load's destination takes one cycle
  less ("LDR R0,[R1]; LDR R1,[R2] - normally three cycles total"), and loads
  chain ("LDR R0,[R1,R5]; LDR R1,[R2]; LDR R2,[R3,#4] - normally four
  cycles"); nothing is pipelined after a store.
* Table 7-1 (section 7.2.3, "FPU instruction set"): VADD, VSUB, VMUL,
  VNMUL, VABS, VNEG, VCMP(E), VCVT, VMOV (register, immediate, one core
  register) 1; VMOV of two core registers 2; VMLA, VMLS, VNMLA, VNMLS and
  the fused VFMA, VFMS, VFNMA, VFNMS 3; VDIV and VSQRT 14; VLDR/VSTR 2;
  VLDM/VSTM/VPUSH/VPOP 1+N (N single-precision registers); VMRS/VMSR 1.

Zero-wait-state memory throughout (code and data), as a part running from
0-wait-state SRAM/TCM or from flash behind an accelerator that always hits.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = [
    "ASSUMPTIONS",
    "P_NOMINAL",
    "P_RANGE",
    "Insn",
    "Cost",
    "parse_objdump",
    "insn_cost",
    "stream_cost",
    "CallCycles",
]

#: Pipeline refill of a taken branch (TRM Table 3-1 note: 1 to 3 cycles); the estimate and its bounds.
P_NOMINAL = 2
P_RANGE = (1, 3)

#: The model's simplifications, each making the estimate higher (conservative) unless marked.
ASSUMPTIONS = (
    "zero-wait-state code and data memory (no flash wait states, no bus contention, no cache misses)",
    "pipeline refill P = 2 cycles per taken branch (TRM: 1-3); bounds reported at P = 1 and P = 3",
    "LDR/STR pipelining per TRM 3.3.2: an LDR or STR right after an LDR whose destination it does not "
    "use as an address costs 1; nothing pipelines after a store; VLDR/VSTR are not pipelined (conservative)",
    "VDIV/VSQRT block for all 14 cycles (conservative: the TRM lets later integer instructions proceed)",
    "SDIV/UDIV at their 12-cycle maximum (conservative: early termination gives 2-12)",
    "instructions in an IT block are charged as executed even when their condition fails (conservative: "
    "a failed one costs 1); IT itself costs 1 (conservative: it can fold onto a preceding 16-bit instruction)",
    "no FPU register-dependency stalls beyond the TRM's stated cycles, no interrupts during the call, "
    "LDR Rx,[PC,#imm] without the possible extra cycle of fetch contention (optimistic, at most 1 a literal load)",
)

_COND = ("eq", "ne", "cs", "hs", "cc", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le", "al")
_LOADS = ("ldr", "ldrb", "ldrh", "ldrsb", "ldrsh", "ldrex", "ldrt", "ldrbt", "ldrht", "ldrsbt", "ldrsht")
_STORES = ("str", "strb", "strh", "strex", "strt", "strbt", "strht")
_MULTI = ("ldm", "ldmia", "ldmfd", "ldmdb", "ldmea", "stm", "stmia", "stmea", "stmdb", "stmfd", "push", "pop")
_FP_MULTI = ("vldmia", "vldmdb", "vldm", "vstmia", "vstmdb", "vstm", "vpush", "vpop")
_FP_MAC = ("vmla", "vmls", "vnmla", "vnmls", "vfma", "vfms", "vfnma", "vfnms")
_FP_ONE = (
    "vadd",
    "vsub",
    "vmul",
    "vnmul",
    "vabs",
    "vneg",
    "vcmp",
    "vcmpe",
    "vcvt",
    "vcvtr",
    "vcvtb",
    "vcvtt",
    "vmrs",
    "vmsr",
    "vmov",
)
_BASES = frozenset(
    _LOADS
    + _STORES
    + _MULTI
    + _FP_MULTI
    + _FP_MAC
    + _FP_ONE
    + (
        "ldrd",
        "strd",
        "vldr",
        "vstr",
        "vdiv",
        "vsqrt",
        "b",
        "bl",
        "blx",
        "bx",
        "cbz",
        "cbnz",
        "tbb",
        "tbh",
        "mul",
        "muls",
        "mla",
        "mls",
        "smull",
        "umull",
        "smlal",
        "umlal",
        "sdiv",
        "udiv",
    )
)
_CORE_REG = re.compile(r"\b(r\d{1,2}|sp|lr|pc|ip|fp|sl|sb)\b")


@dataclass(frozen=True)
class Insn:
    """One decoded instruction: address, size in bytes, mnemonic (lower case, '.w'/'.f32' kept) and operands."""

    addr: int
    size: int
    mnemonic: str
    operands: str

    @property
    def base(self) -> str:
        """The operation without width/type suffix and condition code: 'ldr.w' -> 'ldr', 'vmovgt.f32' -> 'vmov'."""
        m = self.mnemonic.split(".")[0]
        if m in _BASES:
            return m
        if m[-2:] in _COND and m[:-2] in _BASES:
            return m[:-2]
        if m.startswith("it"):
            return "it"
        return m

    @property
    def conditional_branch(self) -> bool:
        m = self.mnemonic.split(".")[0]
        return self.base in ("cbz", "cbnz") or (self.base == "b" and m != "b")


def parse_objdump(text: str) -> dict[int, Insn]:
    """address -> Insn from ``objdump -d`` output (with raw bytes: they give the instruction size)."""
    out: dict[int, Insn] = {}
    line = re.compile(r"^\s*([0-9a-f]+):\t((?:[0-9a-f]{4} ?)+)\s*\t(\S+)\s*([^@;\n]*)")
    for m in map(line.match, text.splitlines()):
        if m is None:
            continue
        size = 2 * len(m.group(2).split())
        out[int(m.group(1), 16)] = Insn(int(m.group(1), 16), size, m.group(3).lower(), m.group(4).strip().lower())
    return out


def _address_regs(ops: str) -> set[str]:
    m = re.search(r"\[([^\]]*)\]", ops)
    return set(_CORE_REG.findall(m.group(1))) if m else set()


def _dest(ops: str) -> str:
    return ops.split(",")[0].strip()


def _reglist_count(ops: str) -> tuple[int, bool]:
    """Registers in a {list} (ranges expanded; a D register counts as two S registers) and whether pc is among them."""
    m = re.search(r"\{([^}]*)\}", ops)
    if not m:
        return 0, False
    n, pc = 0, False
    for part in (p.strip() for p in m.group(1).split(",") if p.strip()):
        lo_hi = part.split("-")
        width = 2 if part.startswith("d") else 1
        if len(lo_hi) == 2:
            a, b = (int(re.sub(r"\D", "", x)) for x in lo_hi)
            n += (b - a + 1) * width
        else:
            n += width
            pc |= part == "pc"
    return n, pc


@dataclass(frozen=True)
class Cost:
    """Cycles of one instruction: fixed cycles, plus ``refills`` pipeline refills of P cycles each."""

    cycles: int
    refills: int = 0
    kind: str = "alu"
    fp_pipelinable: int = 0  # 1 for a VLDR/VSTR that LDR's pipelining rule would shorten (the optimistic variant)


def insn_cost(ins: Insn, prev: Insn | None, next_addr: int | None) -> Cost:
    """Cycles of ``ins`` (TRM Tables 3-1, 7-1 and section 3.3.2) given the previous instruction and the next address.

    ``next_addr`` is the address executed after ``ins`` (tells a taken branch from a fall-through);
    None means unknown, and a conditional branch is then counted as taken.
    """
    b, ops = ins.base, ins.operands
    taken = next_addr is None or next_addr != ins.addr + ins.size
    writes_pc = _dest(ops) == "pc"
    if b in ("b", "cbz", "cbnz"):
        if ins.conditional_branch and not taken:
            return Cost(1, 0, "branch")
        return Cost(1, 1, "branch")
    if b in ("bl", "blx", "bx"):
        return Cost(1, 1, "branch")
    if b in ("tbb", "tbh"):
        return Cost(2, 1, "branch")
    if b in _MULTI:
        n, pc = _reglist_count(ops)
        return Cost(1 + n, 1 if pc else 0, "load/store multiple")
    if b in ("ldrd", "strd"):
        return Cost(3, 0, "load/store")
    if b in _LOADS or b in _STORES:
        if b in _LOADS and writes_pc:
            return Cost(2, 1, "branch")
        prev_load = prev is not None and prev.base in _LOADS and _dest(prev.operands) != "pc"
        if prev_load and _dest(prev.operands) not in _address_regs(ops):
            return Cost(1, 0, "load/store")  # TRM 3.3.2: pipelined after the preceding LDR
        return Cost(2, 0, "load/store")
    if b in ("vldr", "vstr"):
        prev_load = prev is not None and (prev.base in _LOADS or prev.base == "vldr") and _dest(prev.operands) != "pc"
        return Cost(2, 0, "fp load/store", int(prev_load and _dest(prev.operands) not in _address_regs(ops)))
    if b in _FP_MULTI:
        n, _ = _reglist_count(ops)
        return Cost(1 + n, 0, "fp load/store")
    if b in ("vdiv", "vsqrt"):
        return Cost(14, 0, "fp div/sqrt")
    if b in _FP_MAC:
        return Cost(3, 0, "fp multiply-accumulate")
    if b == "vmov":
        return Cost(2 if len(_CORE_REG.findall(ops)) >= 2 else 1, 0, "fp 1-cycle ops and vmov")
    if b in _FP_ONE:
        return Cost(1, 0, "fp 1-cycle ops and vmov")
    if b.startswith("v"):
        raise ValueError(f"no TRM timing in the model for FPU instruction {ins.mnemonic} {ops} at {ins.addr:#x}")
    if b in ("mla", "mls"):
        return Cost(2, 0, "multiply")
    if b in ("mul", "muls", "smull", "umull", "smlal", "umlal"):
        return Cost(1, 0, "multiply")
    if b in ("sdiv", "udiv"):
        return Cost(12, 0, "divide")
    if writes_pc:
        return Cost(1, 1, "branch")
    return Cost(1, 0, "it" if b == "it" else "alu")


@dataclass(frozen=True)
class CallCycles:
    """Cycles of one call: fixed part, number of pipeline refills, instructions; cycles at a given P."""

    fixed: int
    refills: int
    instructions: int
    by_kind: dict[str, int]  # fixed cycles by instruction class (refills under 'branch refills')
    fp_pipelinable: int = 0  # cycles fewer if VLDR/VSTR pipelined as LDR/STR do (not assumed by at())
    literal_loads: int = 0  # LDR/VLDR from [pc, #imm]: each may cost 1 more (fetch contention, TRM 3.3.2; not assumed)

    def at(self, p: int = P_NOMINAL, fp_pipelined: bool = False) -> int:
        return self.fixed + p * self.refills - (self.fp_pipelinable if fp_pipelined else 0)


def stream_cost(stream: list[Insn], next_addr: int | None) -> CallCycles:
    """Cycles of the executed instructions ``stream`` (in order), ``next_addr`` the address after the last one."""
    fixed = refills = saved = literals = 0
    kinds: dict[str, int] = {}
    for i, ins in enumerate(stream):
        nxt = stream[i + 1].addr if i + 1 < len(stream) else next_addr
        c = insn_cost(ins, stream[i - 1] if i else None, nxt)
        fixed += c.cycles
        refills += c.refills
        saved += c.fp_pipelinable
        literals += ins.base in ("ldr", "vldr") and ins.operands.split(",", 1)[-1].strip().startswith("[pc")
        kinds[c.kind] = kinds.get(c.kind, 0) + c.cycles
    kinds["branch refills"] = refills
    return CallCycles(fixed, refills, len(stream), kinds, saved, literals)
