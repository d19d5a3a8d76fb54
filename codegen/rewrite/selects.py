"""A pass over CasADi's emitted C: each if_else as one select, and conditions written where they are used.

CasADi's SX has no select node: ``if_else(c, a, b)`` is
``if_else_zero(c, a) + if_else_zero(!c, b)``, emitted as

    aX=(aC?aA:0);  aY=(!aC);  aY=(aY?aB:0);  aX=(aX+aY);

and every comparison, ``!``, ``&&`` and ``||`` result is stored as a
``casadi_real`` 1 or 0 and tested against 0 again where it is used. On the
Cortex-M4F, GCC turns those 0/1 values into VCMP, VMRS and IT blocks per
operand, and the guards' tests into about 30 taken branches a step
(docs/benchmarks-symforce-cycles.md). This pass rewrites the body of each
``casadi_fN``:

* ``aX=(aX+aY)`` of the pattern above becomes ``aX=(C?aA:aB)+0``, where both
  operands still hold their values at the addition, the two halves are read
  nowhere else, and ``aY``'s condition is ``!C``. The ``+0`` keeps the value
  bit for bit: ``a + 0`` and ``0 + b`` turn -0 into +0 (and quiet a
  signalling NaN), and so does ``(C?aA:aB)+0``. It is left out where it
  changes nothing: both operands nonzero constants, or the select is the only
  reader of an operand of another select that has its own ``+0``;
* a condition is written into the statement that uses it, as the C
  expression it stands for (``(a0<=a1)``, ``&&``, ``||``, ``!``), and a select
  on ``p && q``, ``p || q`` or ``!p`` becomes nested selects on the
  comparisons (``p ? (q ? x : y) : y``, ``p ? x : (q ? x : y)``, ``p ? y :
  x``): the same value, with each comparison compiled once as a compare and a
  branch or an IT block. Where a slot the condition reads has been
  overwritten before the use, the condition is kept as a ``const int bK``
  computed where CasADi computed it; read as a number it is cast,
  ``(casadi_real)``;
* conditions nothing reads any more are removed, and so are the slots that
  only held conditions (``-Wunused-variable``).

The other statements keep CasADi's order and its ``casadi_real`` slots, so the
C computes the same IEEE operations on the same values as the CasADi
Function's own evaluation: the SIL comparison stays bit for bit
(tests/codegen/test_selects.py checks special values against CasADi). A line of
any other shape inside a body raises :class:`~codegen.rewrite.base.RewriteError`
instead of being passed through unexamined.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from .base import Mismatch, excerpt, named_pass

__all__ = ["SelectStats", "typed_selects"]

_BODY = re.compile(
    r"(static int casadi_f\d+\(const casadi_real\*\* arg, casadi_real\*\* res, "
    r"casadi_int\* iw, casadi_real\* w, int mem\) \{\n)"
    r"(.*?)(\n  return 0;\n\}\n)",
    re.S,
)
_ASSIGN = re.compile(r"^  (a\d+)=(.*);$")
_OUTPUT = re.compile(r"^  if \(res\[\d+\]!=0\) res\[\d+\]\[\d+\]=(a\d+);$")
_PASSTHROUGH = re.compile(r"^  (casadi_real a\d+(?:, a\d+)*;|\(void\)iw; \(void\)w; \(void\)mem;)$")
_SLOT = re.compile(r"\ba\d+\b")
_OPERAND = r"(a\d+|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?f?)"
_CMP = re.compile(rf"^\({_OPERAND}(<=|<|==|!=){_OPERAND}\)$")
_NOT = re.compile(r"^\(!(a\d+)\)$")
_LOGIC = re.compile(r"^\((a\d+)(&&|\|\|)(a\d+)\)$")
_SELECT_ZERO = re.compile(rf"^\((a\d+)\?{_OPERAND}:0\)$")
_ADD = re.compile(r"^\((a\d+)\+(a\d+)\)$")
_LITERAL = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?[fF]?")


@dataclass
class _Stmt:
    """One statement: ``dest`` (slot) and its new version, what it reads (slot, version), its kind and parts."""

    line: str
    dest: str | None = None
    version: int = 0
    kind: str = "other"  # cmp, not, logic, sel0, add, other, output, pass
    parts: tuple = ()
    reads: list[tuple[str, int]] = field(default_factory=list)
    deleted: bool = False


@dataclass
class SelectStats:
    """What the pass did, summed over the bodies: conditions kept as named ints or written into their uses,
    if_else folded into one select (and how many without their +0), conditions nothing read any more."""

    conditions: int = 0
    folded: int = 0
    inlined: int = 0  # conditions written into their uses
    bare: int = 0  # folded selects without their +0 (see _rewrite)
    removed: int = 0


def _parse(body: str) -> list[_Stmt]:
    version: dict[str, int] = {}
    out: list[_Stmt] = []

    def cur(tok: str) -> tuple[str, int]:
        return tok, version.get(tok, 0)

    for line in body.split("\n"):
        if _PASSTHROUGH.match(line):
            out.append(_Stmt(line, kind="pass"))
            continue
        m = _OUTPUT.match(line)
        if m:
            out.append(_Stmt(line, kind="output", parts=(m.group(1),), reads=[cur(m.group(1))]))
            continue
        m = _ASSIGN.match(line)
        if not m:
            raise Mismatch("unexpected line in a generated body", line)
        dest, expr = m.groups()
        reads = [cur(t) for t in _SLOT.findall(expr)]
        kind, parts = "other", (expr,)
        for k, rx in (("cmp", _CMP), ("not", _NOT), ("logic", _LOGIC), ("sel0", _SELECT_ZERO), ("add", _ADD)):
            mm = rx.match(expr)
            if mm:
                kind, parts = k, mm.groups()
                break
        version[dest] = version.get(dest, 0) + 1
        out.append(_Stmt(line, dest, version[dest], kind, parts, reads))
    return out


def _is_slot(tok: str) -> bool:
    return _SLOT.fullmatch(tok) is not None


@named_pass
def typed_selects(c_text: str, real: str = "casadi_real") -> tuple[str, SelectStats]:
    """The C text with every ``casadi_fN`` body rewritten (see the module docstring) and what was done."""
    stats = SelectStats()

    def one(m: re.Match[str]) -> str:
        return m.group(1) + _rewrite(m.group(2), stats, real) + m.group(3)

    new, n = _BODY.subn(one, c_text)
    if n == 0:
        raise Mismatch("expected at least one casadi_fN body", excerpt(c_text, "static int casadi_f"))
    return new, stats


def _rewrite(body: str, stats: SelectStats, real: str) -> str:
    stmts = _parse(body)
    defs: dict[tuple[str, int], int] = {}  # (slot, version) -> index of its statement
    readers: dict[tuple[str, int], list[int]] = {}
    for i, s in enumerate(stmts):
        if s.dest is not None:
            defs[(s.dest, s.version)] = i
        for r in s.reads:
            readers.setdefault(r, []).append(i)
    boolean = {i for i, s in enumerate(stmts) if s.kind in ("cmp", "not", "logic")}

    def value_def(i: int, pos: int) -> int | None:
        """Index of the statement that defined the pos-th read of statement i (None: an input slot never set)."""
        return defs.get(stmts[i].reads[pos])

    def holds_at(ref: tuple[str, int], at: int, allowed: set[int]) -> bool:
        """Whether slot version ``ref`` is still in its slot at statement ``at`` once ``allowed`` are deleted."""
        slot, ver = ref
        start = defs.get(ref, -1)
        return all(
            stmts[j].deleted or j in allowed or j in boolean or stmts[j].dest != slot  # conditions write no slot
            for j in range(start + 1, at)
        )

    # Fold if_else_zero(c, A) + if_else_zero(!c, B) into one select.
    folds: dict[int, tuple[int, str, str]] = {}  # add index -> (condition stmt, A token, B token)
    halves: dict[int, tuple[int, int]] = {}  # add index -> its two if_else_zero statements
    for add, s in enumerate(stmts):
        if s.kind != "add":
            continue
        i, k = value_def(add, 0), value_def(add, 1)
        if i is None or k is None or stmts[i].kind != "sel0" or stmts[k].kind != "sel0":
            continue
        if len(readers[s.reads[0]]) != 1 or len(readers[s.reads[1]]) != 1 or s.reads[0] == s.reads[1]:
            continue
        ci, ck = value_def(i, 0), value_def(k, 0)
        if ci is None or ck is None or ci not in boolean or stmts[ck].kind != "not" or value_def(ck, 0) != ci:
            continue
        a_tok, b_tok = stmts[i].parts[1], stmts[k].parts[1]
        ok = True
        for stmt_idx, tok, pos in ((i, a_tok, 1), (k, b_tok, 1)):
            if _is_slot(tok) and not holds_at(stmts[stmt_idx].reads[pos], add, {i, k}):
                ok = False
        if not ok:
            continue
        stmts[i].deleted = stmts[k].deleted = True
        folds[add] = (
            ci,
            stmts[i].reads[1] if _is_slot(a_tok) else a_tok,
            stmts[k].reads[1] if _is_slot(b_tok) else b_tok,
        )
        halves[add] = (i, k)
        stats.folded += 1

    # Where the +0 can go: it only maps -0 to +0 (and quiets a signalling NaN), so it is not needed when
    # neither operand can be -0 or NaN (nonzero constants), nor on a select whose only reader is one
    # operand of another folded select that keeps its own +0 ((v + 0) + 0 is v + 0).
    def nonzero_constant(ref_or_tok) -> bool:
        if isinstance(ref_or_tok, str):
            tok = ref_or_tok
        else:
            d = defs.get(ref_or_tok)
            if d is None or stmts[d].kind != "other" or not _LITERAL.fullmatch(stmts[d].parts[0]):
                return False
            tok = stmts[d].parts[0]
        return float(tok.rstrip("fF")) != 0.0

    plus0 = {add: not (nonzero_constant(a) and nonzero_constant(b)) for add, (_, a, b) in folds.items()}
    operand_of = {}  # (slot, version) read as an operand of the select folded at add -> add
    for add, (i, k) in halves.items():
        for st in (stmts[i], stmts[k]):
            if len(st.reads) == 2:
                operand_of[st.reads[1]] = add
    for add in folds:
        ref = (stmts[add].dest, stmts[add].version)
        outer = operand_of.get(ref)
        if outer is not None and plus0[outer] and len(readers.get(ref, ())) == 1:
            plus0[add] = False
            stats.bare += 1

    uses: dict[int, int] = {i: 0 for i in boolean}

    def count_uses() -> None:
        for i in uses:
            uses[i] = 0
        for j, st in enumerate(stmts):
            if st.deleted:
                continue
            if j in folds:
                ci, a, b = folds[j]
                uses[ci] += 1
                for ref in (a, b):
                    if not isinstance(ref, str) and defs.get(ref) in uses:
                        uses[defs[ref]] += 1
                continue
            for r in st.reads:
                d = defs.get(r)
                if d in uses:
                    uses[d] += 1

    count_uses()
    while True:  # drop conditions nobody reads (their operands may then become unread too)
        dead = [i for i in boolean if not stmts[i].deleted and uses[i] == 0]
        if not dead:
            break
        for i in dead:
            stmts[i].deleted = True
            stats.removed += 1
        count_uses()
    # Conditions are written into the statements that use them, as C expressions (a < b, &&, ||, !):
    # GCC then compiles each test as a compare and a branch or an IT block, where a condition kept as a
    # 0/1 value costs an IT block and a register move per operand. A condition is kept as a named
    # ``const int`` only where a real slot it reads no longer holds its value at the use.
    tree_slots: dict[int, list[tuple[str, int]]] = {}

    def slots_of(d: int) -> list[tuple[str, int]]:
        if d not in tree_slots:
            acc = []
            for r in stmts[d].reads:
                rd = defs.get(r)
                acc += slots_of(rd) if rd in boolean else [r]
            tree_slots[d] = acc
        return tree_slots[d]

    need: set[int] = set()

    def placeholder(d: int) -> str:
        return f"\x00{d}\x00"

    def cond_text(ref: tuple[str, int], at: int) -> str:
        """``ref`` as an int-valued condition at statement ``at``."""
        d = defs.get(ref)
        if d not in boolean:
            return f"({ref[0]}!=0)"
        if all(holds_at(r, at, set()) for r in slots_of(d)):
            return bool_expr(d, at)
        need.add(d)
        return placeholder(d)

    def bool_expr(d: int, at: int) -> str:
        st = stmts[d]
        if st.kind == "cmp":
            toks = iter(st.reads)
            lhs, op, rhs = st.parts
            lhs = real_text(next(toks), at) if _is_slot(lhs) else lhs
            rhs = real_text(next(toks), at) if _is_slot(rhs) else rhs
            return f"({lhs}{op}{rhs})"
        if st.kind == "not":
            return f"(!{cond_text(st.reads[0], at)})"
        return f"({cond_text(st.reads[0], at)}{st.parts[1]}{cond_text(st.reads[1], at)})"

    def select_text(ref: tuple[str, int], a: str, b: str, at: int) -> str:
        """``ref ? a : b`` with ``&&``, ``||`` and ``!`` of ``ref`` pushed into nested selects of the values."""
        d = defs.get(ref)
        st = stmts[d] if d in boolean else None
        if st is None or st.kind == "cmp" or not all(holds_at(r, at, set()) for r in slots_of(d)):
            return f"({cond_text(ref, at)}?{a}:{b})"
        if st.kind == "not":
            return select_text(st.reads[0], b, a, at)
        x, y = st.reads
        if st.parts[1] == "&&":
            return select_text(x, select_text(y, a, b, at), b, at)
        return select_text(x, a, select_text(y, a, b, at), at)

    def real_text(ref, at: int) -> str:
        """``ref`` (or a literal token) read as a casadi_real at statement ``at``."""
        if isinstance(ref, str):
            return ref
        if defs.get(ref) in boolean:
            return f"(({real}){cond_text(ref, at)})"
        return ref[0]

    # Every statement's text first (this decides which conditions need a name), then the named ones.
    text: dict[int, str] = {}
    for j, s in enumerate(stmts):
        if s.deleted or j in boolean:
            continue
        if s.kind == "pass":
            text[j] = s.line
        elif j in folds:
            ci, a, b = folds[j]
            sel = select_text((stmts[ci].dest, stmts[ci].version), real_text(a, j), real_text(b, j), j)
            text[j] = f"  {s.dest}={sel}{'+0' if plus0[j] else ''};"
        elif s.kind == "output":
            text[j] = f"  {s.line[2 : s.line.rindex('=') + 1]}{real_text(s.reads[0], j)};"
        elif s.kind == "sel0":
            rest = s.parts[1]
            val = real_text(s.reads[1], j) if _is_slot(rest) else rest
            text[j] = f"  {s.dest}={select_text(s.reads[0], val, '0', j)};"
        else:
            toks = iter(s.reads)
            text[j] = (
                f"  {s.dest}=" + _SLOT.sub(lambda mo: real_text(next(toks), j), _ASSIGN.match(s.line).group(2)) + ";"
            )
    done: set[int] = set()
    while need - done:
        for d in sorted(need - done):
            text[d] = f"  const int {placeholder(d)}={bool_expr(d, d)};"
            done.add(d)
    names = {d: f"b{n}" for n, d in enumerate(sorted(need))}
    stats.conditions += len(names)
    stats.inlined += sum(1 for i in boolean if not stmts[i].deleted and i not in need)

    # The casadi_real slots still written or read (a slot that only held conditions goes).
    slots = {s.dest for j, s in enumerate(stmts) if not s.deleted and s.dest is not None and j not in boolean}
    slots |= {
        r[0]
        for j, s in enumerate(stmts)
        if not s.deleted and j not in folds and j not in boolean
        for r in s.reads
        if defs.get(r) not in boolean
    }
    for ci, a, b in folds.values():
        slots |= {ref[0] for ref in (a, b) if not isinstance(ref, str) and defs.get(ref) not in boolean}
    order = sorted(slots, key=lambda t: int(t[1:]))
    decls = [f"  casadi_real {', '.join(order[n : n + 12])};" for n in range(0, len(order), 12)]

    out = []
    for j in sorted(text):
        line = text[j]
        if stmts[j].kind == "pass" and line.startswith("  casadi_real "):
            out += decls
            decls = []
            continue
        out.append(re.sub("\x00(\\d+)\x00", lambda mo: names[int(mo.group(1))], line))
    return "\n".join(out)
