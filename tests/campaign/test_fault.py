"""A worker process killed in the middle of a campaign: Dask reruns its chunks, the table is the undisturbed one."""

from __future__ import annotations

import dataclasses
import os
import signal

import pandas as pd
import pytest

from validation.campaign.cluster import open_client
from validation.campaign.engine import evaluate

pytestmark = pytest.mark.campaign


def test_killed_worker_mid_campaign_gives_the_same_table(small_runs):
    # 200 s runs at dt 0.01 (~5-10 ms each): chunks of 3 last long enough that a worker is busy when killed
    runs = [dataclasses.replace(r, dt=0.01, duration=200.0) for r in small_runs]
    undisturbed = evaluate(runs, None, chunk_size=3, progress=False)
    killed: list[int] = []
    with open_client(2, None) as client:
        pids = client.run(os.getpid)  # worker address -> its process id

        def kill_a_busy_worker(i: int, frame: pd.DataFrame) -> None:
            if killed:
                return
            busy = [w for w, keys in client.processing().items() if keys]
            assert busy, "no worker was processing a chunk at the first completion: nothing to kill"
            killed.append(pids[busy[0]])
            os.kill(pids[busy[0]], signal.SIGKILL)

        table = evaluate(runs, client, chunk_size=3, progress=False, on_chunk=kill_a_busy_worker)
        assert killed
        # the nanny restarted the killed process: a new pid serves its place
        assert killed[0] not in client.run(os.getpid).values()
    pd.testing.assert_frame_equal(table, undisturbed, check_exact=True)
