"""The compiled campaign loop a worker needs, built by the worker itself and cached by a hash of its C sources.

No shared filesystem is assumed: each worker process emits the plant, takes
the controller C from ``generated/`` (the default configuration, both
precisions) or exports its configuration with :func:`codegen.export.export`,
and compiles, into a cache folder on its own disk (``$UUV_DSMC_CACHE``, else
``~/.cache/uuv-dsmc/campaign``). Every folder is named by a SHA-256 of what
decides its content (the configuration's repr, or the C sources' text and the
compiler flags) and written under a temporary name then renamed, so worker
processes sharing a disk never see a half-written build. Within a process the
loaded library is kept per configuration.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from codegen.paths import SOURCE_ROOT
from symbolic.config import Config
from validation.host.build import HOST_FLAGS
from validation.host.sil import GENERATED
from validation.sim.cache import atomic_dir as _atomic_dir
from validation.sim.cache import cache_root
from validation.sim.cache import digest as _digest
from validation.sim.campaign_loop import CampaignLoop, build_campaign_loop, emit_campaign_plant, loop_sources

__all__ = ["cache_root", "controller_dir", "loop_for", "row_code_digest"]

_LOOPS: dict[tuple[str, Config], CampaignLoop] = {}


_PLANT_DIR: list[Path] = []


def _emitted_plant() -> Path:
    """The plant C the campaign loop steps, emitted once per cache: named by a hash of the installed CasADi, the
    model and the code that emits it, written whole or not at all (a worker stopped mid-emission leaves no
    temporary folder behind, as one in the system's temporary directory with an atexit clean-up did)."""
    if not _PLANT_DIR:
        sim = sorted((SOURCE_ROOT / "validation" / "sim").glob("*.py"))
        key = _digest(*_generator_sources(), *(f.read_bytes() for f in sim))
        _PLANT_DIR.append(_atomic_dir(cache_root() / f"plant-{key}", emit_campaign_plant))
    return _PLANT_DIR[0]


def controller_dir(cfg: Config, root: Path) -> Path:
    """Folder with the controller C of ``cfg``: ``generated/`` for the default, else an export in the cache."""
    if cfg == Config():
        return GENERATED
    from codegen.export import export  # only for non-default configurations

    return _atomic_dir(
        root / f"controller-{_digest(repr(cfg).encode(), *_generator_sources())}", lambda d: export(cfg, d)
    )


def _generator_sources() -> list[bytes]:
    """What an export depends on besides the configuration: the law, the generator and CasADi's version."""
    import casadi

    pkgs = [SOURCE_ROOT / name for name in ("symbolic", "codegen")]
    files = sorted(p for d in pkgs for p in d.rglob("*") if p.suffix in (".py", ".in"))
    return [casadi.__version__.encode(), *(p.read_bytes() for p in files)]


#: What computes a campaign row besides its RunSpec, relative to the source root: the committed controller C, the
#: loop's C, and the Python that draws, builds, steps and measures (the law and the generator for exported configs).
_ROW_CODE = (
    "symbolic",
    "codegen",
    "validation/host",
    "validation/sim",
    "validation/campaign/spec.py",
    "validation/campaign/engine.py",
    "validation/campaign/metrics.py",
    "validation/campaign/build_cache.py",
)


def row_code_digest() -> str:
    """A hash of the code that computes a row (:data:`_ROW_CODE` and generated/): two tables of the same spec and
    seed hold the same rows only if it is equal, so a resumed campaign checks it."""
    roots = [SOURCE_ROOT / p for p in _ROW_CODE]
    files = sorted(
        {
            f
            for r in roots
            for f in ([r] if r.is_file() else r.rglob("*"))
            if f.suffix in (".py", ".c", ".h", ".in") and "__pycache__" not in f.parts
        }
    )
    files += sorted(p for p in GENERATED.iterdir() if p.suffix in (".c", ".h"))
    return _digest(*(p.read_bytes() for p in files))


def loop_for(cfg: Config, cache_dir: Path | None = None) -> CampaignLoop:
    """The campaign loop for controller ``cfg`` in this process: loaded, built or taken from the disk cache."""
    root = cache_root(cache_dir)
    key = (str(root), cfg)
    if key in _LOOPS:
        return _LOOPS[key]
    ctl = controller_dir(cfg, root)
    plant_dir = _emitted_plant()
    plant_c = plant_dir / "uuv_campaign_plant.c"
    sources = loop_sources(ctl, plant_c)
    digest = _digest(
        " ".join(HOST_FLAGS).encode(),
        *(p.read_bytes() for p in sources),
        (plant_dir / "uuv_campaign_plant.h").read_bytes(),
    )

    def build(d: Path) -> None:
        for name in ("uuv_campaign_plant.c", "uuv_campaign_plant.h"):
            shutil.copy2(plant_dir / name, d / name)
        build_campaign_loop(ctl, d, d / "uuv_campaign_plant.c")

    lib_dir = _atomic_dir(root / f"loop-{digest}", build)
    _LOOPS[key] = loop = CampaignLoop(lib_dir / "libuuv_campaign_loop.so")
    return loop
