"""A process's disk cache of built C and unpacked FMUs: its root and the folders written whole or not at all.

Campaign workers have no shared filesystem: each builds what it needs into a
cache on its own disk (``$UUV_DSMC_CACHE``, else ``~/.cache/uuv-dsmc/campaign``),
every folder named by a hash of what decides its content, written under a
temporary name and renamed, so processes sharing a disk never see a half-written
folder (:mod:`validation.campaign.build_cache` for the campaign loop,
:mod:`validation.sim.plants.fmu` for plant FMUs and their driver).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable

__all__ = ["cache_root", "atomic_dir", "digest"]


def cache_root(cache_dir: Path | None = None) -> Path:
    """``cache_dir``, else ``$UUV_DSMC_CACHE``, else ``~/.cache/uuv-dsmc/campaign``."""
    if cache_dir is not None:
        return Path(cache_dir)
    env = os.environ.get("UUV_DSMC_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "uuv-dsmc" / "campaign"


def atomic_dir(final: Path, fill: Callable[[Path], None]) -> Path:
    """``final`` filled by ``fill(tmp_dir)`` once: built under a temporary name, then renamed."""
    if final.is_dir():
        return final
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=final.parent))
    try:
        fill(tmp)
        try:
            os.rename(tmp, final)
        except OSError:  # another process finished first: its copy is as good
            if not final.is_dir():
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return final


def digest(*parts: bytes) -> str:
    """16 hex digits of a SHA-256 over the SHA-256 of each part (a folder's name in the cache)."""
    h = hashlib.sha256()
    for p in parts:
        h.update(hashlib.sha256(p).digest())
    return h.hexdigest()[:16]
