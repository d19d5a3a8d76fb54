"""Robustness campaigns (issue 9): thousands of closed-loop runs of the compiled controller on Dask.

``python -m validation.campaign``. Modules: :mod:`.spec` (TOML spec ->
validated dataclasses, drawing a run from (seed, run id)), :mod:`.controllers`
(--config: a configuration with its variant rule, hash and digest),
:mod:`.engine` (runs through the C loop, chunked on Dask), :mod:`.build_cache`
(the C a worker builds for itself), :mod:`.cluster` (LocalCluster or
--scheduler, and the faults a batch watches for), :mod:`.store` (finished rows
on disk: what a rerun reuses, keeps or refuses), :mod:`.metrics`,
:mod:`.stats` (the intervals), :mod:`.starts` (start classes), :mod:`.paired`
(paired comparison of controllers), :mod:`.report` (campaign.md and PNGs),
:mod:`.replay`, :mod:`.bench` (throughput figures), :mod:`.cli`.

May import :mod:`symbolic`, :mod:`codegen`, :mod:`validation.host` and
:mod:`validation.sim`. Dask, pandas, pyarrow and tqdm are the optional
``campaign`` extra; this package imports them only where they are used.
"""
