"""Phase-1 evidence of issue 23 (measurement-delay compensation), until the C API and the campaign loop hold it.

The predictor and its composition with the law live in :mod:`symbolic.predictor`;
the compiled campaign loop cannot hold the controller's new state yet, so this
package runs its own closed loop (:mod:`.loop`: the CasADi-emitted controller
step with the predictor, the campaign's emitted plant steps and delay/lag/noise
timing, one C call a run), measures what docs/delay.md reports
(:mod:`.study`, ``python -m validation.delay``) and estimates the predictor's
cost on the Cortex-M4F (:mod:`.cycles`). Once the campaign holds the history,
this package is superseded by the campaign's compensation factor.
"""
