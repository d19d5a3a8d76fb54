"""A pass over CasADi's emitted C: its conditions as int, its if_else as one select, so GCC emits no branches.

CasADi's SX has no select node: ``if_else(c, a, b)`` is
``if_else_zero(c, a) + if_else_zero(!c, b)``, emitted as

    aX=(aC?aA:0);  aY=(!aC);  aY=(aY?aB:0);  aX=(aX+aY);

and every comparison, ``!``, ``&&`` and ``||`` result is stored as a
``casadi_real`` 1 or 0, tested against 0 again where it is used. GCC compiles
the guards' ~50 such tests a step on the Cortex-M4F as about 30 taken branches
(VCMP, VMRS, B: about 110 cycles; docs/benchmarks-symforce-cycles.md). This
pass rewrites the body of each ``casadi_fN``:

* every condition (the result of ``<``, ``<=``, ``==``, ``!=``, ``!``, ``&&``,
  ``||``) becomes a ``const int bK`` declared where it is computed, one name per
  value, so no later statement overwrites it. ``&&`` and ``||`` of two such
  0/1 values become ``&`` and ``|`` (the same value, with no short circuit to
  branch on); a condition read as a number is cast, ``(casadi_real)bK``;
* ``aX=(aX+aY)`` of the pattern above becomes ``aX=(bC?aA:aB)+0``, where
  both operands still hold their values at the addition, the two halves are
  read nowhere else, and ``aY``'s condition is ``!bC``. The ``+0`` keeps the
  value bit for bit: ``a + 0`` and ``0 + b`` turn -0 into +0 and quiet a
  signalling NaN, and so does ``(bC?aA:aB)+0``; without it a -0 would stay -0;
* conditions nothing reads any more are removed (``-Wunused-variable``).

The statements keep CasADi's order and its ``casadi_real`` slots, so the C
computes the same IEEE operations on the same values as the CasADi Function's
own evaluation: the SIL comparison stays bit for bit. A line of any other
shape inside a body raises :class:`codegen.emit.EmitError`-style errors via
``SelectError``, rather than being passed through unexamined.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

__all__ = ["SelectError", "SelectStats", "typed_selects"]


class SelectError(RuntimeError):
    """A generated body has a line this pass does not know."""


_BODY = re.compile(
    r"(static int casadi_f\d+\(const casadi_real\*\* arg, casadi_real\*\* res, casadi_int\* iw, casadi_real\* w, int mem\) \{\n)"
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
    """What the pass did, summed over the bodies: conditions typed int, if_else folded, conditions removed."""

    conditions: int = 0
    folded: int = 0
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
            raise SelectError(f"unexpected line in a generated body: {line!r}")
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


def typed_selects(c_text: str, real: str = "casadi_real") -> tuple[str, SelectStats]:
    """The C text with every ``casadi_fN`` body rewritten (see the module docstring) and what was done."""
    stats = SelectStats()

    def one(m: re.Match[str]) -> str:
        return m.group(1) + _rewrite(m.group(2), stats, real) + m.group(3)

    new, n = _BODY.subn(one, c_text)
    if n == 0:
        raise SelectError("no casadi_fN body found in CasADi's output")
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
            stmts[j].deleted or j in allowed or stmts[j].dest != slot
            for j in range(start + 1, at)
        )

    # Fold if_else_zero(c, A) + if_else_zero(!c, B) into one select.
    folds: dict[int, tuple[int, str, str]] = {}  # add index -> (condition stmt, A token, B token)
    halves: dict[int, tuple[int, int]] = {}  # add index -> its two if_else_zero statements
    for l, s in enumerate(stmts):
        if s.kind != "add":
            continue
        i, k = value_def(l, 0), value_def(l, 1)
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
            if _is_slot(tok) and not holds_at(stmts[stmt_idx].reads[pos], l, {i, k}):
                ok = False
        if not ok:
            continue
        stmts[i].deleted = stmts[k].deleted = True
        folds[l] = (ci, stmts[i].reads[1] if _is_slot(a_tok) else a_tok, stmts[k].reads[1] if _is_slot(b_tok) else b_tok)
        halves[l] = (i, k)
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

    plus0 = {l: not (nonzero_constant(a) and nonzero_constant(b)) for l, (_, a, b) in folds.items()}
    operand_of = {}  # (slot, version) read as an operand of the select folded at l -> l
    for l, (i, k) in halves.items():
        for st in (stmts[i], stmts[k]):
            if len(st.reads) == 2:
                operand_of[st.reads[1]] = l
    for l in folds:
        ref = (stmts[l].dest, stmts[l].version)
        outer = operand_of.get(ref)
        if outer is not None and plus0[outer] and len(readers.get(ref, ())) == 1:
            plus0[l] = False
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
    # Condition names, numbered in order once the unread ones are gone.
    names = {i: f"b{n}" for n, i in enumerate(i for i in sorted(boolean) if not stmts[i].deleted)}
    stats.conditions += len(names)

    def read(ref_or_tok, as_real: bool) -> str:
        if isinstance(ref_or_tok, str):
            return ref_or_tok
        d = defs.get(ref_or_tok)
        if d in names:
            return f"(({real}){names[d]})" if as_real else names[d]
        return ref_or_tok[0]

    def cond(ref: tuple[str, int]) -> str:
        d = defs.get(ref)
        return names[d] if d in names else f"({ref[0]}!=0)"

    # The casadi_real slots still written or read (a slot that only held conditions goes).
    slots = {s.dest for j, s in enumerate(stmts) if not s.deleted and s.dest is not None and j not in names}
    slots |= {r[0] for j, s in enumerate(stmts) if not s.deleted and j not in folds and j not in names for r in s.reads
              if defs.get(r) not in names}
    for ci, a, b in folds.values():
        slots |= {ref[0] for ref in (a, b) if not isinstance(ref, str) and defs.get(ref) not in names}
    order = sorted(slots, key=lambda t: int(t[1:]))
    decls = [f"  casadi_real {', '.join(order[n:n + 12])};" for n in range(0, len(order), 12)]

    out = []
    for j, s in enumerate(stmts):
        if s.deleted:
            continue
        if s.kind == "pass":
            if s.line.startswith("  casadi_real "):
                out += decls
                decls = []
            else:
                out.append(s.line)
            continue
        if j in folds:
            ci, a, b = folds[j]
            out.append(f"  {s.dest}=({names[ci]}?{read(a, True)}:{read(b, True)}){'+0' if plus0[j] else ''};")
            continue
        if s.kind == "output":
            out.append(f"  {s.line[2:s.line.rindex('=') + 1]}{read(s.reads[0], True)};")
            continue
        if j in names:
            if s.kind == "cmp":
                toks = iter(s.reads)
                lhs, op, rhs = s.parts
                lhs = read(next(toks), True) if _is_slot(lhs) else lhs
                rhs = read(next(toks), True) if _is_slot(rhs) else rhs
                expr = f"({lhs}{op}{rhs})"
            elif s.kind == "not":
                expr = f"(!{cond(s.reads[0])})"
            else:
                expr = f"({cond(s.reads[0])}{'&' if s.parts[1] == '&&' else '|'}{cond(s.reads[1])})"
            out.append(f"  const int {names[j]}={expr};")
            continue
        if s.kind == "sel0":
            rest = s.parts[1]
            val = read(s.reads[1], True) if _is_slot(rest) else rest
            out.append(f"  {s.dest}=({cond(s.reads[0])}?{val}:0);")
            continue
        toks = iter(s.reads)
        expr = _SLOT.sub(lambda mo: read(next(toks), True), _ASSIGN.match(s.line).group(2))
        out.append(f"  {s.dest}={expr};")
    return "\n".join(out)
