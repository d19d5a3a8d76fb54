"""The campaign engine: results independent of workers and chunking, in-process and on Dask; replay = row."""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
import pandas as pd
import pytest
from distributed import LocalCluster

from symbolic.config import Config
from validation.campaign.cluster import open_client
from validation.campaign.engine import evaluate
from validation.campaign.metrics import METRICS
from validation.campaign.replay import replay_row

pytestmark = pytest.mark.campaign


@pytest.fixture(scope="module")
def reference_table(small_runs):
    """The small campaign in-process, one run per chunk: what every other way of running it must reproduce."""
    return evaluate(small_runs, None, chunk_size=1, progress=False)


def test_table_has_one_row_per_run_in_order_with_every_metric(reference_table, small_runs):
    assert list(reference_table["run_id"]) == [r.run_id for r in small_runs]
    for col in [*METRICS, "scenario", "variant", "precision", "dt", "f_m", "noise_psi", "controller_hash"]:
        assert col in reference_table.columns, col
    # the small spec draws both laws, both precisions and several periods: the table must show them
    for col in ("variant", "precision", "dt", "scenario"):
        assert reference_table[col].nunique() > 1, col


def _parquet_roundtrip(df: pd.DataFrame, path) -> pd.DataFrame:
    df.to_parquet(path, index=False)
    return pd.read_parquet(path)


def test_chunking_and_workers_give_identical_tables(reference_table, small_runs, tmp_path):
    """1 worker (an existing cluster, reached by --scheduler's path) with chunks of 5, and a fresh local
    cluster of 2 workers with chunks of 7: the Parquet tables equal the in-process one exactly."""
    ref = _parquet_roundtrip(reference_table, tmp_path / "ref.parquet")
    with LocalCluster(
        n_workers=1, threads_per_worker=1, dashboard_address=":0", silence_logs=logging.ERROR
    ) as existing:
        with open_client(None, existing.scheduler_address) as client:
            one = evaluate(small_runs, client, chunk_size=5, progress=False)
        assert existing.status.name == "running"  # open_client leaves an existing cluster alone
    with open_client(2, None) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        two = evaluate(small_runs, client, chunk_size=7, progress=False)
    for name, df in (("1 worker", one), ("2 workers", two)):
        got = _parquet_roundtrip(df, tmp_path / f"{name}.parquet")
        pd.testing.assert_frame_equal(got, ref, check_exact=True, obj=name)


def test_replay_reproduces_the_table_row(reference_table, small_runs):
    i = 5
    row, sim = replay_row(small_runs[i])
    expected = reference_table.iloc[i].to_dict()
    assert set(row) == set(expected)
    for k, v in row.items():
        if isinstance(v, float) and np.isnan(v):
            assert np.isnan(expected[k]), k
        else:
            assert v == expected[k], k
    assert sim.result.ctrl is not None and sim.result.ctrl.shape == (sim.result.completed + 1, 5)


def test_the_controller_field_is_what_runs(small_runs):
    """The tuner swaps the controller with dataclasses.replace: the row must follow the swapped config."""
    run = small_runs[0]
    other = Config().with_options(variant="corrected" if run.variant == "paper" else "paper")
    a = evaluate([run], progress=False).iloc[0]
    b = evaluate([dataclasses.replace(run, controller=other)], progress=False).iloc[0]
    assert b["controller_variant"] == other.options.variant and a["controller_hash"] != b["controller_hash"]
    assert a["e_rms_last_quarter"] != b["e_rms_last_quarter"]  # another law, another trajectory


_LOG_FROM_A_WORKER = """
import logging, sys
from validation.campaign.cluster import open_client

def planted():
    logging.getLogger("distributed.worker").error("planted worker error")
    return 7

with open_client(1, None, say=lambda line: None) as client:
    assert client.submit(planted, pure=False).result() == 7
"""


@pytest.mark.parametrize("user_level, shown", [(None, False), ("error", True)])
def test_a_local_worker_logs_at_error_level_only_when_the_user_asks(user_level, shown, tmp_path):
    """A LocalCluster worker's error-level Dask line (a heartbeat to a scheduler Ctrl-C closed first is one,
    printed as a traceback) stays off the command's stderr, unless the user's environment sets the level."""
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "DASK_DISTRIBUTED__LOGGING__DISTRIBUTED"}
    if user_level is not None:
        env["DASK_DISTRIBUTED__LOGGING__DISTRIBUTED"] = user_level
    run = subprocess.run(
        [sys.executable, "-c", _LOG_FROM_A_WORKER], env=env, capture_output=True, text=True, timeout=120, cwd=tmp_path
    )
    assert run.returncode == 0, run.stderr
    assert ("planted worker error" in run.stderr) == shown, run.stderr
