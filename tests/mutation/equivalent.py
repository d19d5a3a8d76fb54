"""Surviving mutants judged equivalent, each with the reason (the full run's survivors, docs/mutation/).

Keyed by the mutant's name as the runner prints it (``file: line N: operator #k``
or, for the template, ``file: line N: 'old' -> 'new'``); a survivor not listed
here is reported as not explained. A mutant is equivalent when no input, build
option or caller can tell it from the original: the reason says why.
"""

from __future__ import annotations

__all__ = ["EQUIVALENT"]

EQUIVALENT: dict[str, str] = {}
