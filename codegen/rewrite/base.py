"""What every pass shares: the one error type, the decorator that names a pass in it, and exact-count substitution.

A pass finds CasADi's construct by its exact text and refuses anything else:
when the text it expects is missing, appears a different number of times, or
a body holds a line of a shape it does not know, it raises
:class:`RewriteError` naming itself and quoting the text it found, so a CasADi
release that changes its output fails the export loudly instead of leaving
stale text behind.
"""

from __future__ import annotations

import functools
import re
from typing import Callable, TypeVar

__all__ = ["RewriteError", "Mismatch", "named_pass", "excerpt", "sub_once", "sub_all", "sub_exactly"]

F = TypeVar("F", bound=Callable)

#: Characters of unexpected text an error quotes.
_EXCERPT = 300


class RewriteError(RuntimeError):
    """CasADi's output (or a text derived from it) does not have the shape a rewriting pass expects."""

    def __init__(self, pass_name: str, problem: str, text: str):
        self.pass_name, self.problem, self.text = pass_name, problem, text
        super().__init__(f"rewrite pass {pass_name}: {problem}; the text there: {text!r}")


class Mismatch(Exception):
    """Raised inside a pass (problem, unexpected text); :func:`named_pass` turns it into a RewriteError."""

    def __init__(self, problem: str, text: str):
        super().__init__(problem)
        self.problem, self.text = problem, text


def named_pass(fn: F) -> F:
    """Make ``fn`` a named pass: a :class:`Mismatch` inside it becomes a RewriteError carrying its name."""

    @functools.wraps(fn)
    def run(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except Mismatch as m:
            raise RewriteError(fn.__name__, m.problem, m.text) from None

    run.pass_name = fn.__name__  # type: ignore[attr-defined]
    return run  # type: ignore[return-value]


def excerpt(text: str, anchor: str | None = None) -> str:
    """The text from ``anchor`` on (or from its start), a few lines of it, for an error message."""
    at = text.find(anchor) if anchor else 0
    if anchor and at < 0:
        return f"(no {anchor!r} anywhere; the text starts) " + text[:_EXCERPT]
    return text[at : at + _EXCERPT]


def sub_exactly(pattern: re.Pattern[str], repl, text: str, count: int, what: str, anchor: str | None = None) -> str:
    """``pattern`` replaced where it matches, which must be exactly ``count`` times."""
    new, n = pattern.subn(repl, text)
    if n != count:
        raise Mismatch(f"expected {count} {what}, found {n}", excerpt(text, anchor))
    return new


def sub_once(pattern: re.Pattern[str], repl, text: str, what: str, anchor: str | None = None) -> str:
    """``pattern`` replaced where it matches, which must be exactly once."""
    return sub_exactly(pattern, repl, text, 1, what, anchor)


def sub_all(pattern: re.Pattern[str], repl, text: str, what: str, anchor: str | None = None) -> str:
    """``pattern`` replaced everywhere it matches, which must be at least once."""
    new, n = pattern.subn(repl, text)
    if n == 0:
        raise Mismatch(f"expected at least one {what}, found none", excerpt(text, anchor))
    return new
