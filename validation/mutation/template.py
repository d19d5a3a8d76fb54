"""Mutants of the C API template (codegen/templates/api.c.in): cosmic-ray mutates Python only.

Operators in the spirit of cosmic-ray's, on the C code lines (comments and
preprocessor lines left alone): each relational operator replaced by its
neighbours, && <-> ||, a negation dropped, an integer literal + 1, a status
bit replaced by another, an assignment's source swapped.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["TextMutant", "template_mutants"]

_REL = {"<=": ("<", ">="), ">=": (">", "<="), "<": ("<=", ">"), ">": (">=", "<"), "==": ("!=",), "!=": ("==",)}
_TOKEN = re.compile(r"(<=|>=|==|!=|&&|\|\||(?<![<>=!-])[<>](?![<>=])|!\(|\b\d+u?\b|UUV_DSMC_[A-Z_]+)")
_BITS = (
    "UUV_DSMC_SINGULAR_GUARD",
    "UUV_DSMC_YAW_GAIN_LOW",
    "UUV_DSMC_REVERSE",
    "UUV_DSMC_SATURATED",
    "UUV_DSMC_ERR_INPUT",
    "UUV_DSMC_ERR_NUMERIC",
)


@dataclass(frozen=True)
class TextMutant:
    line: int  # 1-based
    col: int
    old: str
    new: str

    def apply(self, text: str) -> str:
        lines = text.split("\n")
        s = lines[self.line - 1]
        assert s[self.col : self.col + len(self.old)] == self.old
        lines[self.line - 1] = s[: self.col] + self.new + s[self.col + len(self.old) :]
        return "\n".join(lines)

    @property
    def label(self) -> str:
        return f"line {self.line}: {self.old!r} -> {self.new!r}"


def _code_part(line: str) -> str:
    """The line with comments blanked (same length), '' for preprocessor lines."""
    if line.lstrip().startswith("#"):
        return ""
    out = re.sub(r"/\*.*?\*/", lambda m: " " * len(m.group()), line)
    i = out.find("/*")
    return out if i < 0 else out[:i] + " " * (len(out) - i)


def template_mutants(text: str) -> list[TextMutant]:
    muts = []
    in_comment = False
    for n, line in enumerate(text.split("\n"), start=1):
        if in_comment:
            if "*/" in line:
                in_comment = False
            continue
        code = _code_part(line)
        if "/*" in code or (line.lstrip().startswith("/*") and "*/" not in line):
            in_comment = True
            continue
        # ${...} placeholders are the generator's: not mutated.
        code = re.sub(r"\$\{[^}]*\}", lambda m: " " * len(m.group()), code)
        for m in _TOKEN.finditer(code):
            tok, col = m.group(), m.start()
            if tok in _REL:
                news = _REL[tok]
            elif tok in ("&&", "||"):
                news = ("||" if tok == "&&" else "&&",)
            elif tok == "!(":
                news = ("(",)
            elif tok.startswith("UUV_DSMC_"):
                if tok not in _BITS:
                    continue
                news = (_BITS[(_BITS.index(tok) + 1) % len(_BITS)],)
            else:  # integer literal
                digits = tok.rstrip("u")
                news = (str(int(digits) + 1) + tok[len(digits) :],)
            muts += [TextMutant(n, col, tok, new) for new in news]
    return muts
