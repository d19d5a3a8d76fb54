"""Computational check of the Lyapunov argument of Theorem 1 (Xu, Wang & Qiao 2015).

Modules, in the order the proof uses them:

- :mod:`.setting`: the proof backend (sgn as a function), the symbolic
  configuration, the raw closed loop (plant (1) + the law's controller rates)
  and the paper's lumped terms F1, F2, F3;
- :mod:`.assumptions`: the assumptions as named objects, and the
  configurations (law variant x assumptions) the chain is run under;
- :mod:`.coords`: the error coordinates of the Lyapunov functions and the
  law's quantities re-composed over them from :mod:`symbolic.law`'s functions;
- :mod:`.rates`: the error dynamics (4)-(38), each proved on the raw closed loop;
- :mod:`.lemmas`: the Lyapunov chain (12)-(44) and its residuals;
- :mod:`.anchors`: the re-composed quantities are identical to law_quantities';
- :mod:`.wellposed`: measured-signals-only, input-freeness of F1..F3, yaw gain;
- :mod:`.sign`: SMT proofs of the sign of (44), and counterexamples;
- :mod:`.numeric`: CasADi cross-check of V6_dot at random states;
- :mod:`.report`: the Markdown report.

The CLI is :mod:`symbolic.prove`.
"""
