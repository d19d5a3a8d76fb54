"""What distribution costs: runs per second of the robustness campaign (validation.campaign) next to its C loop alone.

The same runs of the default campaign spec (mixed scenarios, periods,
precisions; drawn from its seed) are evaluated four ways:

* the C loop alone: ``engine.simulate(run, traces=False)`` per run, timing
  only the C call (``Simulated.wall_time``; it draws the noise and accumulates
  the metrics itself): the floor of what a run costs;
* in-process: ``engine.evaluate(runs, client=None)``, the C loop + the run's
  setup and table row in Python, one core, no Dask;
* on a Dask ``LocalCluster`` of 1 and of 2 worker processes
  (``cluster.open_client``), after a warm-up task per worker (workers build
  their C once, :mod:`validation.campaign.build_cache`); the cluster's start
  is timed apart, in the note.

Dask and pandas are the campaign's optional extra: without them the rows are
n/a with the install command.
"""

from __future__ import annotations

import importlib.util
import time

from .report import Row
from .sizes import Sizes

#: Row keys in table order, with their worker counts (None: not on Dask; 0: the C loop alone).
CAMPAIGN_ROWS = (
    ("campaign_loop_only", 0),
    ("campaign_inprocess", None),
    ("campaign_dask_1", 1),
    ("campaign_dask_2", 2),
)
_WHAT = {
    "campaign_loop_only": "campaign runs, the C loop alone (engine.simulate, C call timed)",
    "campaign_inprocess": "campaign runs in-process (engine.evaluate, no Dask: C loop + setup and row)",
    "campaign_dask_1": "campaign runs on a Dask LocalCluster, 1 worker",
    "campaign_dask_2": "campaign runs on a Dask LocalCluster, 2 workers",
}
GROUP = "campaign (Dask)"


def campaign_missing() -> str:
    """Why the campaign rows cannot be measured here ('' when they can)."""
    if importlib.util.find_spec("validation.campaign") is None:
        return "campaign not available (validation.campaign is not in this checkout)"
    for mod in ("distributed", "pandas", "pyarrow", "tqdm"):
        if importlib.util.find_spec(mod) is None:
            return f"campaign not available: {mod} missing (python -m pip install 'uuv-dsmc[campaign]')"
    return ""


def time_campaign(sz: Sizes) -> dict:
    """{key: (runs per second, note)} for CAMPAIGN_ROWS over ``sz.campaign_runs`` runs of the default spec."""
    from validation.campaign.cluster import open_client
    from validation.campaign.engine import evaluate, simulate
    from validation.campaign.spec import load_spec

    spec = load_spec(None)
    runs = [spec.draw(i, spec.seed) for i in range(sz.campaign_runs)]
    simulated = sum(r.duration for r in runs)
    chunk = max(1, len(runs) // 8)  # 8 chunks: both workers stay busy to the end
    out: dict[str, tuple[float, str]] = {}

    simulate(runs[0])  # warm-up: builds the loop's C in this process
    loop_s = sum(simulate(r, traces=False).wall_time for r in runs)
    out["campaign_loop_only"] = (
        len(runs) / loop_s,
        f"{simulated / loop_s:.0f}x real time over {simulated:.0f} simulated s",
    )

    t0 = time.perf_counter()
    evaluate(runs, None, chunk, progress=False)
    wall = time.perf_counter() - t0
    out["campaign_inprocess"] = (len(runs) / wall, f"{simulated / wall:.0f}x real time")

    for key, workers in CAMPAIGN_ROWS[2:]:
        t0 = time.perf_counter()
        with open_client(workers, None) as client:
            started = time.perf_counter() - t0
            evaluate(runs[:workers], client, 1, progress=False)  # warm-up: every worker builds its C
            t1 = time.perf_counter()
            evaluate(runs, client, chunk, progress=False)
            wall = time.perf_counter() - t1
        out[key] = (
            len(runs) / wall,
            f"{simulated / wall:.0f}x real time; chunks of {chunk}; cluster start {started:.1f} s "
            f"and the workers' C build not included",
        )
    head = f"{len(runs)} runs of the default spec (seed {spec.seed}); "
    return {k: (v, head + note) for k, (v, note) in out.items()}


def campaign_rows(sz: Sizes) -> list[Row]:
    """The 'campaign (Dask)' rows: runs/s; ratio = runs/s of the C loop alone over this row's (the cost of the rest)."""
    why = campaign_missing()
    if not why:
        try:
            got = time_campaign(sz)
        except Exception as exc:  # another module's engine: report it, do not fail the bench
            why = f"campaign failed: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
    if why:
        return [Row(k, GROUP, _WHAT[k], None, "runs/s", note=f"n/a ({why})") for k, _ in CAMPAIGN_ROWS]
    floor = got["campaign_loop_only"][0]
    return [
        Row(
            k,
            GROUP,
            _WHAT[k],
            got[k][0],
            "runs/s",
            note=got[k][1]
            + ("" if k == "campaign_loop_only" else f"; {floor / got[k][0]:.2f}x the C loop alone's time per run"),
        )
        for k, _ in CAMPAIGN_ROWS
    ]
