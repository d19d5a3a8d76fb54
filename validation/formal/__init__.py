"""Formal and coverage-guided checks of the generated C API: Frama-C/Eva proofs and libFuzzer (issue 12)."""
