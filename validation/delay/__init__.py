"""Issue 23's phase-1 study of the delay predictor (docs/delay.md, "Measurements of phase 1").

The predictor and its composition with the law live in :mod:`symbolic.predictor`
and :func:`symbolic.law.controller_step`; the exported C runs them, and the
campaign's ``compensation`` factor measures the shipped C (docs/delay.md, "The
shipped C in the campaign"). This package keeps the study that chose the
predictor, including candidates the C does not run (the F_hat disturbance
model): its own closed loop (:mod:`.loop`: CasADi's emission of the same step,
the campaign's emitted plant and timing, one C call a run), ``python -m
validation.delay`` (:mod:`.study`, :mod:`.cli`) and the phase-1 cycle estimate
(:mod:`.cycles`; the exported C's is ``python -m validation.target.trace --config``).
"""
