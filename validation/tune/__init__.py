"""Robust gain tuning (issue 11): CMA-ES over the campaign engine, a held-out check, a tuned.toml for codegen.export.

Modules: ``variables`` (the one table of tuned gains and ranges), ``settings``
([tune] table: sizes, budget, weights), ``figures`` (per-run figures),
``objective`` (J), ``search`` (CMA-ES ask/tell, per-generation state,
resume), ``training`` (training and held-out sets on the campaign engine),
``holdout`` (paper vs tuned comparison), ``limits`` (the latency floor of
a delayed run, the held-out runs with one limit removed, the bound search),
``report`` (tune.md, tuned.toml, plots), ``job`` (TuneJob, the typed job
of ``run.run_tuning``), ``cli`` (``python -m validation.tune``), ``floor``
(``python -m validation.tune.floor``, the command over ``limits``).
"""
