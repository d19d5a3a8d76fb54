"""Surviving mutants judged equivalent, each with the reason (the full run's survivors, docs/mutation/).

Keyed by the mutant's name as the runner prints it (``file: line N: operator #k``
or, for the template, ``file: line N: 'old' -> 'new'``); a survivor not listed
here is reported as not explained. A mutant is equivalent when no input, build
option or caller can tell it from the original: the reason says why.
"""

from __future__ import annotations

__all__ = ["EQUIVALENT"]

_T = "codegen/templates/api.c.in"
_AT_MOST_LIMIT = (
    "the saturated flag is computed at ctrl_next, after the actuator clamp: |tau| <= tau_max always "
    "(tau_u <= tau_u_max also in the asymmetric clamp of tau_u_min), so tau >= its limit and tau == its "
    "limit are the same test (NaN: both false)"
)

_TOWARD_BELOW = (
    "nextafter toward -1.0 instead of toward 0.0 in vp_sq_threshold: its argument is positive (vp_min > 0 is "
    "validated, and the walk never leaves the positive numbers), and from a positive number both directions "
    "step down to the same neighbour"
)
_ANNOTATION = (
    "the return annotation 'float | None' of vp_sq_threshold with another operator: symbolic/guards.py has "
    "'from __future__ import annotations', so annotations are strings that are never evaluated, and no code "
    "reads them (no typing.get_type_hints in the project)"
)

EQUIVALENT: dict[str, str] = {
    f"{_T}: line 10: '1' -> '2'": "a compile-time assertion whose true branch only sizes an unused typedef; "
    "any positive size compiles the same code",
    f"{_T}: line 94: '0' -> '1'": "the mem argument of the CasADi body (step_status_body(arg, res, iw, w, 1)): "
    "a function of SX expressions ignores it ((void)mem in the generated body)",
    "symbolic/law.py: line 57: core/ReplaceComparisonOperator_Eq_LtE #1": "switching <= 'sat' instead of == 'sat', "
    "reached only when switching != 'sign': of the two choices left (validated, SWITCHING), 'sat' <= 'sat' and "
    "not 'tanh' <= 'sat', as with ==",
    "symbolic/guards.py: line 182: core/ReplaceComparisonOperator_GtE_Eq #2": _AT_MOST_LIMIT,
    "symbolic/guards.py: line 183: core/ReplaceComparisonOperator_GtE_Eq #4": _AT_MOST_LIMIT,
    "symbolic/guards.py: line 182: core/ReplaceComparisonOperator_GtE_Eq #3": _AT_MOST_LIMIT,
    "symbolic/guards.py: line 136: core/ReplaceTrueWithFalse #0": "zip(..., strict=False): the three estimates "
    "and the three projection bounds always pair up, and strict only adds a check that raises on unequal lengths",
    "symbolic/guards.py: line 76: core/NumberReplacer #2": "copysign(|x| floored, 1.5) instead of 0.5 for x >= 0: "
    "copysign takes only the sign of its second operand, and 1.5 and 0.5 are both positive",
    "symbolic/guards.py: line 76: core/NumberReplacer #4": "copysign(|x| floored, -1.5) instead of -0.5 for x < 0: "
    "copysign takes only the sign of its second operand, and both are negative",
    "symbolic/law.py: line 130: core/ReplaceComparisonOperator_Eq_GtE #2": "variant >= 'paper' instead of == 'paper': "
    "of the two validated choices (VARIANTS), 'paper' >= 'paper' and not 'corrected' >= 'paper', as with ==",
    "symbolic/guards.py: line 146: core/ReplaceComparisonOperator_Gt_GtE #1": "F_hat >= bound -> bound instead of "
    "F_hat > bound: at F_hat == bound both give bound, which is F_hat (NaN: both keep it)",
    "symbolic/guards.py: line 146: core/ReplaceComparisonOperator_Lt_LtE #1": "F_hat <= -bound -> -bound instead of "
    "F_hat < -bound: at F_hat == -bound both give -bound, which is F_hat (NaN: both keep it)",
    "symbolic/law.py: line 179: core/ReplaceTrueWithFalse #0": "LawQuantities not frozen: no code assigns to a "
    "field of it or hashes it (it is built once per law build and only read)",
    "symbolic/guards.py: line 156: core/ReplaceTrueWithFalse #1": "zip(..., strict=False): ctrl and ctrl_dot "
    "always hold the five controller states (both built from the same 5-vector), and strict only adds a "
    "check that raises on unequal lengths",
    "symbolic/guards.py: line 203: core/ReplaceBinaryOperator_BitOr_Add #1": _ANNOTATION,
    "symbolic/guards.py: line 203: core/ReplaceBinaryOperator_BitOr_Sub #1": _ANNOTATION,
    "symbolic/guards.py: line 203: core/ReplaceBinaryOperator_BitOr_Mul #1": _ANNOTATION,
    "symbolic/guards.py: line 203: core/ReplaceBinaryOperator_BitOr_Div #1": _ANNOTATION,
    "symbolic/guards.py: line 203: core/ReplaceBinaryOperator_BitOr_FloorDiv #1": _ANNOTATION,
    "symbolic/guards.py: line 203: core/ReplaceBinaryOperator_BitOr_Mod #1": _ANNOTATION,
    "symbolic/guards.py: line 203: core/ReplaceBinaryOperator_BitOr_Pow #1": _ANNOTATION,
    "symbolic/guards.py: line 203: core/ReplaceBinaryOperator_BitOr_LShift #1": _ANNOTATION,
    "symbolic/guards.py: line 203: core/ReplaceBinaryOperator_BitOr_RShift #1": _ANNOTATION,
    "symbolic/guards.py: line 203: core/ReplaceBinaryOperator_BitOr_BitAnd #1": _ANNOTATION,
    "symbolic/guards.py: line 203: core/ReplaceBinaryOperator_BitOr_BitXor #1": _ANNOTATION,
    "symbolic/guards.py: line 214: core/NumberReplacer #33": _TOWARD_BELOW,
    "symbolic/guards.py: line 215: core/NumberReplacer #35": _TOWARD_BELOW,
    "symbolic/guards.py: line 219: core/NumberReplacer #37": _TOWARD_BELOW + " (a float32 t32 of 0 gives NaN, "
    "then None, as the original's 0 < fl32(vp_min) test does for every vp_min whose float32 square is 0)",
    "symbolic/guards.py: line 214: core/NumberReplacer #32": "vp_sq_threshold's first walk tests the next double "
    "toward 1.0 instead of toward 0: below 1 it stops two steps lower, and the second walk, which climbs to the "
    "least q with sqrt(q) >= vp_min from any start below it, ends at the same T; from 1 up both go down",
}
