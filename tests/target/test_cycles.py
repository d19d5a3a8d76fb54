"""The Cortex-M4 cycle model on sequences whose cycles the TRM states, and the QEMU trace it is fed with.

Expected counts are written from the Cortex-M4 Technical Reference Manual
(ARM DDI 0439B): Table 3-1 (section 3.3.1, instruction set summary, with P the
pipeline refill), section 3.3.2 (load/store timings, its worked examples) and
Table 7-1 (section 7.2.3, FPU instruction set). The model's own choices where
the manual gives a range (P, SDIV/UDIV) are tested as the documented choices.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from validation.target.cycles import ASSUMPTIONS, P_NOMINAL, Insn, insn_cost, parse_objdump, stream_cost

P = P_NOMINAL


def seq(*lines: str, start: int = 0x100) -> list[Insn]:
    """Insns at consecutive addresses from 'mnemonic operands' lines; '.w' mnemonics are 4 bytes, the rest 2."""
    out, addr = [], start
    for ln in lines:
        mn, _, ops = ln.partition(" ")
        size = (
            4 if (mn.endswith(".w") or mn.startswith("v") or mn in ("bl", "mla", "mls", "smull", "sdiv", "udiv")) else 2
        )
        out.append(Insn(addr, size, mn.lower(), ops.strip().lower()))
        addr += size
    return out


def cycles(stream: list[Insn], next_addr: int | None = None, p: int = P) -> int:
    """Cycles of a straight-line sequence (falls through to the next address unless told otherwise)."""
    nxt = next_addr if next_addr is not None else stream[-1].addr + stream[-1].size
    return stream_cost(stream, nxt).at(p)


# --- TRM 3.3.2, load/store timings: its worked examples -------------------------------------------


def test_two_independent_loads_take_three_cycles():
    # "LDR R0,[R1]; LDR R1,[R2] - normally three cycles total."
    assert cycles(seq("ldr r0, [r1]", "ldr r1, [r2]")) == 3


def test_load_then_store_of_the_loaded_value_takes_three_cycles():
    # "LDR R0,[R1,R2]; STR R0,[R3,#20] - normally three cycles total."
    assert cycles(seq("ldr r0, [r1, r2]", "str r0, [r3, #20]")) == 3
    # "LDR R0,[R1,R2]; STR R1,[R3,R2] - normally three cycles total."
    assert cycles(seq("ldr r0, [r1, r2]", "str r1, [r3, r2]")) == 3


def test_three_chained_loads_take_four_cycles():
    # "LDR R0,[R1,R5]; LDR R1,[R2]; LDR R2,[R3,#4] - normally four cycles total."
    assert cycles(seq("ldr r0, [r1, r5]", "ldr r1, [r2]", "ldr r2, [r3, #4]")) == 4


def test_a_load_whose_address_is_the_previous_load_is_not_pipelined():
    # 3.3.2: pipelined only "if the destination of the first LDR is not used to compute the address
    # for the next instruction": then each costs its Table 3-1 two cycles.
    assert cycles(seq("ldr r0, [r1]", "ldr r2, [r0]")) == 4
    assert cycles(seq("ldr.w r0, [r1, #8]", "str r2, [r0, #4]")) == 4


def test_nothing_is_pipelined_after_a_store():
    # 3.3.2: "STR can only be pipelined when it follows an LDR, but nothing can be pipelined after the store."
    assert cycles(seq("str r0, [r1]", "ldr r2, [r3]")) == 4
    assert cycles(seq("str r0, [r1]", "str r2, [r3]")) == 4


# --- Table 3-1: multiple loads/stores, branches, multiplies -------------------------------------


def test_load_and_store_multiple_take_one_plus_n():
    # Table 3-1: LDM/STM/PUSH/POP 1+N; a list that loads PC 1+N+P.
    assert cycles(seq("ldmia r0!, {r1, r2, r3}")) == 1 + 3
    assert cycles(seq("push {r4, r5, r6, r7, lr}")) == 1 + 5
    assert cycles(seq("stmia.w r0, {r2-r5}")) == 1 + 4
    pop = seq("pop {r4, r5, pc}")
    assert cycles(pop, next_addr=0x2000) == 1 + 3 + P
    assert cycles(pop, next_addr=0x2000, p=3) == 1 + 3 + 3


def test_branches_pay_the_refill_only_when_taken():
    # Table 3-1: B, BL, BX 1+P; conditional branch and CBZ 1 not taken, 1+P taken.
    b = seq("bne.n 0x120")
    assert cycles(b, next_addr=b[0].addr + 2) == 1
    assert cycles(b, next_addr=0x120) == 1 + P
    cbz = seq("cbz r3, 0x140")
    assert cycles(cbz, next_addr=cbz[0].addr + 2) == 1
    assert cycles(cbz, next_addr=0x140) == 1 + P
    assert cycles(seq("bl 0x400"), next_addr=0x400) == 1 + P
    assert cycles(seq("bx lr"), next_addr=0x900) == 1 + P
    assert cycles(seq("b.n 0x180"), next_addr=0x180, p=1) == 2
    # LDR to PC 2+P; a data-processing write to PC 1+P.
    assert cycles(seq("ldr.w pc, [sp], #4"), next_addr=0x900) == 2 + P
    assert cycles(seq("mov pc, lr"), next_addr=0x900) == 1 + P


def test_multiplies_and_divides():
    # Table 3-1: MUL 1, MLA/MLS 2, SMULL/UMULL 1; SDIV/UDIV 2-12, the model takes 12 (its stated choice).
    assert cycles(seq("mul r0, r1, r2")) == 1
    assert cycles(seq("mla r0, r1, r2, r3", "mls r0, r1, r2, r3")) == 4
    assert cycles(seq("smull r0, r1, r2, r3")) == 1
    assert cycles(seq("sdiv r0, r1, r2")) == 12
    assert any("SDIV/UDIV" in a and "12" in a for a in ASSUMPTIONS)


def test_data_processing_and_conditional_execution_take_one():
    # Table 3-1: ADD, MOV, CMP ... 1. IT 1 and its instructions as executed (the model's stated choice).
    assert cycles(seq("adds r0, r1", "cmp r0, #0", "it ne", "movne r0, #1", "add.w r0, r0, r1, lsl #2")) == 5


# --- Table 7-1: FPU ---------------------------------------------------------------------------------


def test_fpu_timings():
    assert cycles(seq("vdiv.f32 s0, s1, s2")) == 14
    assert cycles(seq("vsqrt.f32 s0, s1")) == 14
    assert cycles(seq("vadd.f32 s0, s1, s2", "vmul.f32 s3, s0, s0", "vsub.f32 s4, s3, s1", "vneg.f32 s5, s4")) == 4
    assert cycles(seq("vmla.f32 s0, s1, s2")) == 3
    assert cycles(seq("vfma.f32 s0, s1, s2", "vfnms.f32 s0, s1, s2")) == 6
    assert cycles(seq("vcmpe.f32 s0, #0.0", "vmrs apsr_nzcv, fpscr", "vcvt.s32.f32 s0, s0")) == 3
    # VMOV: one core register 1, two core registers 2.
    assert cycles(seq("vmov r0, s1", "vmov.f32 s2, #1.0", "vmov r0, r1, d0")) == 1 + 1 + 2
    # VLDR/VSTR 2 (not pipelined: the model's conservative choice); VLDM/VSTM/VPUSH/VPOP 1+N single registers.
    assert cycles(seq("vldr s0, [r1]", "vldr s1, [r1, #4]", "vstr s1, [sp, #8]")) == 6
    assert cycles(seq("vpush {s16-s19}")) == 1 + 4
    assert cycles(seq("vldmia r0, {d8-d9}")) == 1 + 4
    assert cycles(seq("vldmdb r0!, {s0}")) == 1 + 1


def test_the_optimistic_variant_pipelines_fp_loads_as_ldr():
    s = seq("vldr s0, [r1]", "vldr s1, [r1, #4]", "vldr s2, [r1, #8]", "vstr s1, [sp, #8]")
    c = stream_cost(s, s[-1].addr + 4)
    assert c.at() == 8 and c.at(fp_pipelined=True) == 8 - 3


def test_literal_pool_loads_are_counted_for_the_contention_bound():
    # TRM 3.3.2: "LDR Rx,[PC,#imm] might add a cycle because of contention with the fetch unit":
    # not charged, counted (the bound the report states).
    s = seq("ldr r3, [pc, #12]", "vldr s14, [pc, #488]", "vldr s0, [r1]", "ldr.w r2, [sp, #4]")
    c = stream_cost(s, s[-1].addr + 4)
    # Table 3-1 / 7-1: 2 each; VLDR is not pipelined (the model's choice), nor an LDR after a VLDR.
    assert c.literal_loads == 2 and c.at() == 2 + 2 + 2 + 2


def test_an_fpu_instruction_without_a_timing_is_refused():
    with pytest.raises(ValueError, match="no TRM timing"):
        insn_cost(Insn(0x100, 4, "vrintz.f32", "s0, s1"), None, 0x104)


# --- decoding objdump output --------------------------------------------------------------------------


OBJDUMP = """
00000920 <uuv_dsmc_f32_ctl_step>:
     920:\tb5f0      \tpush\t{r4, r5, r6, r7, lr}
     922:\tb0a7      \tsub\tsp, #156\t@ 0x9c
     924:\ted8d 0a03 \tvstr\ts0, [sp, #12]
     92c:\tf000 810e \tbeq.w\tb4c <uuv_dsmc_f32_ctl_step+0x22c>
     930:\tbf48      \tit\tmi
     932:\teeb1 7a47 \tvmovmi.f32\ts14, s14
     936:\td962      \tbls.n\t9fe <x>
     938:\tf7ff fffe \tbl\t0 <sinf>
"""


def test_objdump_lines_decode_to_size_mnemonic_and_base():
    d = parse_objdump(OBJDUMP)
    assert sorted(d) == [0x920, 0x922, 0x924, 0x92C, 0x930, 0x932, 0x936, 0x938]
    assert (d[0x920].size, d[0x924].size, d[0x92C].size) == (2, 4, 4)
    assert d[0x922].operands == "sp, #156"  # the @ comment dropped
    assert [d[a].base for a in (0x92C, 0x930, 0x932, 0x936, 0x938)] == ["b", "it", "vmov", "b", "bl"]
    assert d[0x92C].conditional_branch and d[0x936].conditional_branch and not d[0x938].conditional_branch


# --- the trace: QEMU's executed addresses, one call at a time ------------------------------------------


@pytest.fixture(scope="module")
def traced(tmp_path_factory):
    from tests.target.test_pil import require_pil_toolchain
    from validation.target import trace as tr
    from validation.target.pil_inputs import edge_inputs, recorded_inputs

    tc = require_pil_toolchain()
    build = tmp_path_factory.mktemp("trace")
    rows = recorded_inputs(None, build / "closed_loop").rows()[::50]  # 30 rows spread over both runs
    rows = np.vstack([rows, edge_inputs()[0].rows()])
    img = tr.build_trace_image(tc, rows, build / "trace")
    streams: list[tuple[list[Insn], int]] = []
    calls = tr.trace_calls(tc, img, len(rows), on_call=lambda s, ret: streams.append((list(s), ret)))
    return img, rows, calls, streams


_DIRECT = re.compile(r"^(?:b|bl|cbn?z)$")


@pytest.mark.pil
def test_every_call_is_traced_from_entry_to_return(traced):
    img, rows, calls, streams = traced
    assert len(calls) == len(streams) == len(rows)
    for s, ret in streams:
        assert s[0].addr == img.entry and s[0].base == "push" and ret == img.ret
        assert s[-1].base in ("pop", "bx", "ldr", "b")  # the return, or a tail call's return


@pytest.mark.pil
def test_the_traced_stream_is_a_control_flow_path_of_the_disassembly(traced):
    # Each next address is the fall-through, or for a direct branch its target as objdump decodes it;
    # anything else may follow only an indirect branch (bx, pop/ldr pc, blx reg) or a write to pc.
    img, _, _, streams = traced
    for s, ret in streams:
        for a, b in zip(s, s[1:] + [Insn(ret, 2, "", "")]):
            if b.addr == a.addr + a.size:
                continue
            if _DIRECT.match(a.base):
                target = int(re.search(r"([0-9a-f]+)(?: <|$)", a.operands).group(1), 16)
                assert b.addr == target, (hex(a.addr), a.mnemonic, a.operands, hex(b.addr))
            else:
                assert a.base in ("bx", "blx", "pop", "ldr", "ldm", "ldmia", "tbb", "tbh") or a.operands.startswith(
                    "pc"
                ), (hex(a.addr), a.mnemonic, a.operands, hex(b.addr))


@pytest.mark.pil
def test_cycles_per_call_exceed_instructions_by_the_fpu_and_memory_costs(traced):
    # Not a timing assertion: the model's breakdown must hold the VDIV/VSQRT of the law, 14 cycles
    # each: the step is straight-line code, so every division, reciprocal and square root of the
    # CasADi Function (after codegen.reciprocals: 3 reciprocals, 3 square roots) runs once a call.
    import casadi as ca

    from codegen.functions import step_status_function
    from symbolic.config import load_config

    f = step_status_function(load_config(None), "uuv_dsmc_f32_step_status")
    n = sum(f.instruction_id(k) in (ca.OP_DIV, ca.OP_INV, ca.OP_SQRT) for k in range(f.n_instructions()))
    _, _, calls, _ = traced
    for c in calls[:30]:
        assert c.by_kind["fp div/sqrt"] == 14 * n
        assert c.at() > c.instructions


# --- the command ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv, says",
    [
        (["--rows", "0"], "--rows = 0: must be >= 1"),
        (["--rows", "-5"], "--rows = -5: must be >= 1"),
        (["--plot", "cycles.svg"], "--plot cycles.svg: must name a .png file"),
    ],
)
def test_the_trace_command_refuses_bad_arguments_before_any_build(monkeypatch, capsys, argv, says):
    from tests.cli import forbid, refused
    from validation.target import trace as tr

    forbid(monkeypatch, tr, "cycle_report", "build_trace_image", "trace_calls")
    err = refused(tr.main, argv, capsys)
    assert says in err and "Traceback" not in err
