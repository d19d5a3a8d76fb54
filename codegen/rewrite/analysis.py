"""Passes that add what an analyser reads and a compiler ignores."""

from __future__ import annotations

import re

from .base import named_pass

__all__ = ["eva_split_hints"]

#: ``  aN=copysign(aK,aM);`` (or copysignf): the signed floor of symbolic.guards.signed_floor, rd's divisor.
_SIGNED_FLOOR = re.compile(r"^(  (a\d+)=copysignf?\(a\d+,a\d+\);)$", re.M)


@named_pass
def eva_split_hints(c_text: str) -> str:
    """``/*@ split aN < 0; */`` after each copysign assignment ``  aN=copysign(aK,aM);``: compilers ignore
    it, and it tells Frama-C/Eva to keep the negative and the positive divisor apart for the rest of the
    body, where an interval joining the two would contain 0 and every later division by it would be an
    alarm. (A law without a signed floor has none: nothing to hint.)"""
    return _SIGNED_FLOOR.sub(r"\1 /*@ split \2 < 0; */", c_text)
