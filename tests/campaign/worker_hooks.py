"""Test-only Dask worker preload: faults and delays on demand, set by environment variables of the worker process.

    dask worker ADDRESS --preload tests/campaign/worker_hooks.py
    (a LocalCluster's workers: DASK_DISTRIBUTED__WORKER__PRELOAD="['.../worker_hooks.py']")

* ``UUV_DSMC_TEST_CHUNK_SLEEP=S``: every chunk sleeps S seconds before it runs,
  so a test can kill a worker (or interrupt the command) while chunks are in
  flight without a campaign that burns CPU;
* ``UUV_DSMC_TEST_KILL_RUN=ID``: a chunk holding run ID ends its worker process
  (``os._exit``) every time it is tried, as a segfault in the C loop would.

It replaces :func:`validation.campaign.engine.evaluate_chunk` in the worker (a
task names its function by module and name, so the worker runs the
replacement). Nothing in the package imports or reads it.
"""

from __future__ import annotations

import os
import time


def dask_setup(worker) -> None:  # noqa: ANN001 - distributed's preload hook
    from validation.campaign import engine

    pause = float(os.environ.get("UUV_DSMC_TEST_CHUNK_SLEEP", "0"))
    fatal = os.environ.get("UUV_DSMC_TEST_KILL_RUN")
    real = engine.evaluate_chunk

    def evaluate_chunk(runs):
        if fatal is not None and any(r.run_id == int(fatal) for r in runs):
            os._exit(70)
        time.sleep(pause)
        return real(runs)

    engine.evaluate_chunk = evaluate_chunk
