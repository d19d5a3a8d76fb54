"""A campaign's rows on disk: the finished table, the parts of an unfinished one, and what a rerun may reuse.

Layout of ``--out``:

* ``runs.parquet``: the finished table of the last completed campaign; its Parquet
  metadata (key ``uuv_dsmc.campaign``) says which campaign it holds (identity,
  runs, controllers), so the file describes itself whatever happens to its folder;
* ``parts/campaign.json``: the identity of every row under ``parts/``;
* ``parts/<controller key>/controller.json``: that controller's label, source and digest;
* ``parts/<controller key>/runs-<first>-<stop>.parquet``: its rows ``first <= run_id < stop``,
  each written under a temporary name and renamed (whole or absent, even under Ctrl-C or a kill).

A campaign's *identity* is what decides a row besides the run id and the
controller: the spec's draws, noise levels, threshold and duration, the seed,
the plant (``--plant``: the built-in one, a Python plant's module:factory and
source hash, or a plant FMU's SHA-256), and the code that computes a row
(:func:`~validation.campaign.build_cache.row_code_digest`).
Every run is drawn from (seed, run id) alone, so rows of the same identity
and controller are the same whatever the run count, chunking or workers
were: a rerun reuses them (a prefix or an extension of the runs, more or
fewer controllers). A rerun of another identity is refused
(:class:`CampaignMismatch`, naming the difference) unless it discards them
(``--fresh``). Rows the new table does not hold (runs beyond its count,
controllers it does not run) are never dropped: the merge keeps them in
``parts/`` and says so.
"""

from __future__ import annotations

import json
import re
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

import pandas as pd

from .spec import SENSORS, CampaignSpec

__all__ = ["TABLE", "PARTS", "CampaignMismatch", "campaign_identity", "Store", "ranges_of", "todo_ranges"]

TABLE = "runs.parquet"
PARTS = "parts"
_META = "campaign.json"
_CONTROLLER = "controller.json"
_TABLE_KEY = b"uuv_dsmc.campaign"
_FORMAT = 2  # of parts/campaign.json and the table's metadata; the first format (a hash "key") cannot be compared
_PART = re.compile(r"^runs-(\d+)-(\d+)\.parquet$")


class CampaignMismatch(Exception):
    """``--out`` holds rows of another campaign (the message names the difference and the way out)."""


def campaign_identity(spec: CampaignSpec, code: str) -> dict[str, str]:
    """What decides a row besides run id and controller, as readable strings (a difference is named by its key)."""
    ident = {"seed": str(spec.seed), "converged_e_rms": repr(spec.converged_e_rms), "duration": repr(spec.duration)}
    ident.update({f"draw.{k}": f"{d.kind} {list(d.values)}" for k, d in spec.draws.items()})
    ident.update({f"noise.{s}": repr(v) for s, v in zip(SENSORS, spec.noise)})
    ident["plant"] = spec.plant.identity
    ident["code"] = code
    return ident


def _difference(there: dict[str, str], here: dict[str, str]) -> str:
    keys = [k for k in dict.fromkeys([*here, *there]) if there.get(k) != here.get(k)]
    named = []
    for k in keys[:3]:
        if k == "code":
            named.append(
                f"the code that computes a run changed (generated C, the loop, the law or the metrics: "
                f"{there.get(k)} there, {here.get(k)} here)"
            )
        else:
            named.append(f"{k} = {there.get(k, '(absent)')} there, {here.get(k, '(absent)')} here")
    more = f"; and {len(keys) - 3} more" if len(keys) > 3 else ""
    return "; ".join(named) + more


def ranges_of(ids: Iterable[int]) -> list[tuple[int, int]]:
    """Sorted run ids as maximal [first, stop) ranges."""
    out: list[list[int]] = []
    for i in sorted(set(int(x) for x in ids)):
        if out and out[-1][1] == i:
            out[-1][1] = i + 1
        else:
            out.append([i, i + 1])
    return [(a, b) for a, b in out]


def _union(ranges: Iterable[tuple[int, int]]) -> list[tuple[int, int]]:
    out: list[list[int]] = []
    for a, b in sorted(ranges):
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


def todo_ranges(done: Sequence[tuple[int, int]], runs: int, chunk: int) -> list[tuple[int, int]]:
    """The [first, stop) chunks of runs 0..runs-1 not in ``done``, cut at multiples of ``chunk``."""
    out, at = [], 0
    for a, b in [*_union(done), (runs, runs)]:
        gap_end = min(a, runs)
        while at < gap_end:
            stop = min(gap_end, (at // chunk + 1) * chunk)
            out.append((at, stop))
            at = stop
        at = max(at, b)
        if at >= runs:
            break
    return out


def _count(ranges: Iterable[tuple[int, int]]) -> int:
    return sum(b - a for a, b in ranges)


def _say_ranges(ranges: Sequence[tuple[int, int]]) -> str:
    shown = ", ".join(f"{a}-{b - 1}" if b - a > 1 else f"{a}" for a, b in ranges[:4])
    return shown + (f", ... ({len(ranges)} ranges)" if len(ranges) > 4 else "")


def _write_atomic(path: Path, write: Any) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    write(tmp)
    tmp.replace(path)


@dataclass(frozen=True)
class _Part:
    key: str
    first: int
    stop: int
    path: Path


class Store:
    """The rows of one ``--out`` folder (see the module docstring)."""

    def __init__(self, out: Path):
        self.out = Path(out)
        self.parts = self.out / PARTS
        self.table = self.out / TABLE

    # -- reading ---------------------------------------------------------------------------------------------

    def _part_files(self) -> list[_Part]:
        if not self.parts.is_dir():
            return []
        found = []
        for d in sorted(p for p in self.parts.iterdir() if p.is_dir()):
            for f in sorted(d.iterdir()):
                m = _PART.match(f.name)
                if m:
                    found.append(_Part(d.name, int(m.group(1)), int(m.group(2)), f))
        return found

    def _legacy_parts(self) -> bool:
        """Chunks of the first format (parts/chunk-*.parquet, indices of one chunk size)."""
        return self.parts.is_dir() and any(self.parts.glob("chunk-*.parquet"))

    def _parts_meta(self) -> dict[str, Any] | None:
        try:
            return json.loads((self.parts / _META).read_text())
        except (FileNotFoundError, ValueError):
            return None

    def table_meta(self) -> dict[str, Any] | None:
        """The finished table's description (None: no table, or one an earlier version wrote without it)."""
        if not self.table.is_file():
            return None
        import pyarrow.parquet as pq

        try:
            raw = (pq.read_schema(self.table).metadata or {}).get(_TABLE_KEY)
        except (OSError, ValueError):  # not a Parquet file (pyarrow raises ArrowInvalid, a ValueError)
            return None
        return json.loads(raw) if raw else None

    def _table_ids(self) -> dict[str, list[tuple[int, int]]]:
        """Run-id ranges per controller key in the finished table."""
        meta = self.table_meta()
        if meta is None:
            return {}
        cols = pd.read_parquet(self.table, columns=["controller", "run_id"])
        keys = {c["label"]: c["key"] for c in meta["controllers"]}
        groups = cols.groupby("controller", sort=False)
        return {keys[label]: ranges_of(g["run_id"]) for label, g in groups if label in keys}

    def rows_held(self) -> int:
        """Finished rows in the folder: the table's and the parts' (an overlap counted once)."""
        import pyarrow.parquet as pq

        per: dict[str, list[tuple[int, int]]] = {}
        for p in self._part_files():
            per.setdefault(p.key, []).append((p.first, p.stop))
        for k, r in self._table_ids().items():
            per.setdefault(k, []).extend(r)
        n = sum(_count(_union(r)) for r in per.values())
        # files an earlier version wrote, which do not describe themselves: their rows by their Parquet footer
        legacy = sorted(self.parts.glob("chunk-*.parquet")) if self.parts.is_dir() else []
        if self.table.is_file() and self.table_meta() is None:
            legacy.append(self.table)
        for f in legacy:
            try:
                n += pq.read_metadata(f).num_rows
            except (OSError, ValueError):
                pass
        return n

    def check(self, identity: dict[str, str]) -> None:
        """:class:`CampaignMismatch` if the folder holds rows of another campaign than ``identity``'s."""
        way_out = "rerun with --fresh to discard them, or choose another --out"
        undescribed = self.parts.is_dir() and any(self.parts.iterdir()) and self._parts_meta() is None
        if self._legacy_parts() or undescribed:
            raise CampaignMismatch(
                f"--out {self.out}: {self.parts} holds chunks of an unfinished campaign that an "
                f"earlier version of this command wrote (their campaign cannot be compared); "
                f"{way_out}"
            )
        meta = self._parts_meta()
        if meta is not None and meta.get("identity") != identity:
            n = _count(_union((p.first, p.stop) for p in self._part_files()))
            raise CampaignMismatch(
                f"--out {self.out}: {self.parts} holds {n:,} finished runs of another campaign "
                f"({_difference(meta.get('identity', {}), identity)}); {way_out}"
            )
        if self.table.is_file():
            tmeta = self.table_meta()
            if tmeta is None:
                raise CampaignMismatch(
                    f"--out {self.out}: {self.table} does not say which campaign it holds (an "
                    f"earlier version wrote it); {way_out}"
                )
            if tmeta.get("identity") != identity:
                diff = _difference(tmeta.get("identity", {}), identity)
                rows = tmeta.get("rows", 0)
                raise CampaignMismatch(
                    f"--out {self.out}: {self.table} holds {rows:,} finished runs of another "
                    f"campaign ({diff}); {way_out}"
                )

    def done(self, key: str) -> list[tuple[int, int]]:
        """Run-id ranges of controller ``key`` already on disk (parts and finished table)."""
        ranges = [(p.first, p.stop) for p in self._part_files() if p.key == key]
        ranges += self._table_ids().get(key, [])
        return _union(ranges)

    # -- writing ---------------------------------------------------------------------------------------------

    def discard(self) -> int:
        """Remove every finished row (``--fresh``); returns how many there were."""
        n = self.rows_held()
        shutil.rmtree(self.parts, ignore_errors=True)
        self.table.unlink(missing_ok=True)
        return n

    def begin(self, identity: dict[str, str], controllers: Sequence[Any]) -> None:
        """``parts/`` ready for this campaign's chunks: its identity and each controller's description."""
        self.parts.mkdir(parents=True, exist_ok=True)
        for stale in self.parts.rglob(".*.tmp"):  # a write a kill interrupted: never renamed, so never read
            stale.unlink(missing_ok=True)
        self._write_identity(identity)
        for c in controllers:
            self._describe(c.key, {"label": c.label, "source": c.source, "digest": c.digest()})

    def _write_identity(self, identity: dict[str, str]) -> None:
        text = json.dumps({"format": _FORMAT, "identity": identity}, indent=1)
        _write_atomic(self.parts / _META, lambda p: p.write_text(text))

    def _describe(self, key: str, desc: dict[str, str]) -> None:
        d = self.parts / key
        d.mkdir(parents=True, exist_ok=True)
        _write_atomic(d / _CONTROLLER, lambda p: p.write_text(json.dumps(desc, indent=1)))

    def write(self, key: str, first: int, stop: int, frame: pd.DataFrame) -> None:
        """The rows ``first <= run_id < stop`` of controller ``key`` (whole or absent)."""
        path = self.parts / key / f"runs-{first:07d}-{stop:07d}.parquet"
        _write_atomic(path, lambda p: frame.to_parquet(p, index=False))

    def _write_kept(self, key: str, desc: dict[str, str], rows: pd.DataFrame) -> None:
        self._describe(key, desc)
        for a, b in ranges_of(rows["run_id"]):
            self.write(key, a, b, rows[(rows["run_id"] >= a) & (rows["run_id"] < b)])

    def merge(self, identity: dict[str, str], controllers: Sequence[Any], runs: int) -> tuple[pd.DataFrame, list[str]]:
        """The table of this campaign (runs 0..runs-1 of every controller, in their order) written to
        ``runs.parquet``; the parts it took are removed, the rows it does not hold are kept in ``parts/``.
        Returns the table and one line per kept block of rows."""
        parts = self._part_files()
        old_meta = self.table_meta()
        old = pd.read_parquet(self.table) if old_meta is not None else None
        old_keys = {c["label"]: c for c in old_meta["controllers"]} if old_meta else {}
        keys = {c.key for c in controllers}
        frames = []
        for c in controllers:
            pieces = [pd.read_parquet(p.path) for p in parts if p.key == c.key and p.first < runs]
            if old is not None:
                labels = [label for label, d in old_keys.items() if d["key"] == c.key]
                pieces.append(old[old["controller"].isin(labels)])
            df = pd.concat(pieces, ignore_index=True) if pieces else pd.DataFrame({"run_id": []})
            df = df[df["run_id"] < runs].drop_duplicates("run_id").sort_values("run_id", kind="stable")
            if len(df) != runs:  # every chunk finished before a merge: a shortfall is a bug, never a silent gap
                raise RuntimeError(f"merge: controller {c.label} has {len(df)} of {runs} runs on disk")
            frames.append(df.assign(controller=c.label))
        table = pd.concat(frames, ignore_index=True)
        if old is not None:  # rows of the finished table that this one does not hold: into parts/
            for label, d in old_keys.items():
                rows = old[old["controller"] == label]
                if d["key"] in keys:
                    rows = rows[rows["run_id"] >= runs]
                if len(rows):
                    self.parts.mkdir(parents=True, exist_ok=True)
                    if not (self.parts / _META).is_file():
                        self._write_identity(identity)
                    self._write_kept(d["key"], {k: d[k] for k in ("label", "source", "digest")}, rows)
        merged = []
        for p in parts:
            if p.key in keys and p.first < runs:
                if p.stop > runs:  # straddles the end: its tail stays a part
                    tail = pd.read_parquet(p.path)
                    self.write(p.key, runs, p.stop, tail[tail["run_id"] >= runs])
                merged.append(p.path)
        meta = {
            "format": _FORMAT,
            "identity": identity,
            "rows": len(table),
            "runs": runs,
            "controllers": [
                {"label": c.label, "key": c.key, "source": c.source, "digest": c.digest()} for c in controllers
            ],
        }
        _write_atomic(self.table, lambda p: _write_table(table, p, meta))
        for path in merged:
            path.unlink(missing_ok=True)
        lines = []
        for p_key, p_ranges in self._left_in_parts().items():
            label = self._label_of(p_key)
            lines.append(
                f"{_count(p_ranges):,} finished runs outside this campaign kept in {self.parts / p_key} "
                f"(runs {_say_ranges(p_ranges)} of `{label}`): a rerun that includes them reuses "
                "them"
            )
        if not lines:
            shutil.rmtree(self.parts, ignore_errors=True)
        return table, lines

    def _left_in_parts(self) -> dict[str, list[tuple[int, int]]]:
        out: dict[str, list[tuple[int, int]]] = {}
        for p in self._part_files():
            out.setdefault(p.key, []).append((p.first, p.stop))
        return {k: _union(v) for k, v in out.items()}

    def _label_of(self, key: str) -> str:
        try:
            return json.loads((self.parts / key / _CONTROLLER).read_text())["label"]
        except (FileNotFoundError, ValueError, KeyError):
            return key


def _write_table(table: pd.DataFrame, path: Path, meta: dict[str, Any]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = pa.Table.from_pandas(table, preserve_index=False)
    t = t.replace_schema_metadata({**(t.schema.metadata or {}), _TABLE_KEY: json.dumps(meta).encode()})
    pq.write_table(t, path)
