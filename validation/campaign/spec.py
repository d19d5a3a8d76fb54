"""Campaign specs: a TOML file naming the distribution of every factor -> validated dataclasses; drawing runs.

Public interface (the tuner, ``validation.tune``, relies on it):

* ``load_spec(path: Path | None) -> CampaignSpec``; ``None`` is the default spec
  shipped as ``validation/campaign/default.toml`` (:data:`DEFAULT_SPEC`);
  :data:`BASIN_SPEC` is the "basin" family (a grid of starts, all else nominal).
* ``CampaignSpec.draw(run_id: int, seed: int) -> RunSpec``: the run's every
  drawn parameter, from a seed derived from (campaign seed, run id) alone
  (``numpy.random.SeedSequence([seed, run_id])``), so any worker and any
  chunking draws the same run. ``RunSpec.controller`` is the controller's
  :class:`symbolic.config.Config` (the drawn variant is in it); replace it with
  ``dataclasses.replace(run, controller=cfg)`` to evaluate another controller
  on the very same draw.

A spec file has three tables, plus the tuner's (every key optional; the default spec's value
where absent):

``[campaign]``: ``runs`` (>= 1), ``seed`` (>= 0), ``converged_e_rms`` [m] (> 0),
``duration`` [s] (> 0; default: each scenario's own).

``[draw]``: one distribution per factor (:data:`FACTORS`), written
``{value = x}``, ``{uniform = [lo, hi]}`` (lo < hi), ``{choice = [a, b, ...]}``,
``{grid = [a, b, ...]}`` or ``{linspace = [lo, hi, n]}``. Grid factors form a
Cartesian product indexed by the run id (mixed radix, first factor slowest),
so ``runs`` defaults to the grid's size; the others are drawn. ``[draw.plant]``
holds the factor on each nominal plant coefficient (:data:`PLANT_FACTORS`;
``all`` sets every one, a named coefficient overrides it). The ocean current
(:data:`ENVIRONMENT`: ``current_speed`` [m/s], ``current_direction`` [rad]) is
drawn last, after the plant factors, so a spec that draws it leaves every
other factor's number as it was (the default spec draws no current).

``[noise]``: Gaussian measurement noise standard deviation per sensor at
``noise_scale = 1`` (``x``, ``y`` [m], ``psi`` [rad], ``u``, ``v`` [m/s], ``r`` [rad/s], >= 0).

``[tune]``: settings of the gain tuner ``python -m validation.tune`` (training-set
size, budget, objective weights), read and checked by
:mod:`validation.tune.settings`; the campaign itself ignores it.

Every factor draws exactly one uniform number, in :data:`FACTORS` order (then the plant's,
then :data:`LATE_FACTORS`), fixed or not: changing one factor's distribution leaves the
others' draws alone (common random numbers, e.g. paper vs corrected law on the same starts).

``compensation`` (a late factor, drawn after the plant's so that adding it moved no
earlier draw) sets each run's ``[options] delay_steps``: ``"config"`` (the default)
keeps the controller's own, ``"matched"`` is the run's drawn ``delay``, an integer N
(``"off"`` = 0) fixes it. A controller whose configuration file sets ``delay_steps``
pins it, as one that sets ``variant`` pins the law (:mod:`.controllers`).
"""

from __future__ import annotations

import hashlib
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field, fields, make_dataclass, replace
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from symbolic.config import DELAY_STEPS_MAX, VARIANTS, Config, VehicleParams
from symbolic.signals import ETA, NU
from validation.sim.campaign_loop import MAX_DELAY, PRECISIONS
from validation.sim.plants.ref import BUILTIN, PlantRef, applied_draws
from validation.sim.references import REFERENCES

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "SpecError",
    "Distribution",
    "CampaignSpec",
    "RunSpec",
    "DrawnRuns",
    "FACTORS",
    "ENVIRONMENT",
    "LATE_FACTORS",
    "COMPENSATION_RULES",
    "compensation_steps",
    "PLANT_FACTORS",
    "SENSORS",
    "SENSOR_UNITS",
    "DEFAULT_SPEC",
    "BASIN_SPEC",
    "CURRENT_SPEC",
    "MATCHED_SPEC",
    "DT_MIN",
    "load_spec",
]

DEFAULT_SPEC = "default.toml"
BASIN_SPEC = "basin.toml"
#: The default campaign in a current of 0-0.5 m/s (docs/campaign.md, "Ocean current").
CURRENT_SPEC = "current.toml"
MATCHED_SPEC = "matched.toml"  # the default campaign, each run compensating its drawn delay
#: Shortest control period a spec may draw [s] (a 800 s run then has 800,000 periods).
DT_MIN = 1e-3
#: The plant coefficients a run scales, VehicleParams order.
PLANT_FACTORS = tuple(f.name for f in fields(VehicleParams))
#: Sensors of the measurement noise, in the controller's measurement order (eta, then nu).
SENSORS = ETA + NU
#: Unit of each sensor's noise standard deviation.
SENSOR_UNITS = {"x": "m", "y": "m", "psi": "rad", "u": "m/s", "v": "m/s", "r": "rad/s"}
_DT_MAX = Config().options.dt_max


class SpecError(ValueError):
    """A campaign spec is malformed: the message names the key and the allowed values."""


@dataclass(frozen=True)
class _Factor:
    """What a factor may take: discrete ``options`` or a numeric interval [lo, hi], integer or real."""

    unit: str
    doc: str
    options: tuple[Any, ...] | None = None
    lo: float = -math.inf
    hi: float = math.inf
    integer: bool = False

    def allowed(self) -> str:
        if self.options is not None:
            return "one of " + ", ".join(map(repr, self.options))
        kind = "integers" if self.integer else "numbers"
        return f"{kind} in [{self.lo:g}, {self.hi:g}]" + (f" {self.unit}" if self.unit else "")

    def admits(self, v: Any) -> bool:
        if self.options is not None:
            return v in self.options and not isinstance(v, bool)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return False
        if self.integer and not float(v).is_integer():
            return False
        return math.isfinite(v) and self.lo <= v <= self.hi


#: Every drawn factor, in draw order, with its allowed values.
FACTORS: dict[str, _Factor] = {
    "scenario": _Factor("", "reference trajectory (section 4)", options=tuple(REFERENCES)),
    "variant": _Factor("", "F2 adaptive law of the controller", options=VARIANTS),
    "precision": _Factor("", "compiled controller: double or float32 C from generated/", options=tuple(PRECISIONS)),
    "dt": _Factor("s", "control period", lo=DT_MIN, hi=_DT_MAX),
    "disturbance_scale": _Factor("x (45)", "factor on the paper's disturbance (45), bias and noise", lo=0.0, hi=100.0),
    "noise_scale": _Factor("x [noise]", "factor on the [noise] standard deviations", lo=0.0, hi=100.0),
    "delay": _Factor("periods", "measurement delay", lo=0, hi=MAX_DELAY, integer=True),
    "lag": _Factor("s", "actuator first-order lag time constant (0: none)", lo=0.0, hi=10.0),
    "along": _Factor("m", "start along the reference's tangent at t = 0 (+ ahead)", lo=-1000.0, hi=1000.0),
    "cross": _Factor("m", "start across the tangent (+ left)", lo=-1000.0, hi=1000.0),
    "heading": _Factor("rad", "start heading psi(0) - psi_d(0)", lo=-2 * math.pi, hi=2 * math.pi),
}
_PLANT_FACTOR = _Factor("x nominal", "factor on a nominal plant coefficient", lo=0.01, hi=100.0)
#: The environment's factors, drawn after the plant's (appended to the draw order: adding them changed no other
#: factor's number). The current is constant and uniform over a run (validation/sim/plant.py).
ENVIRONMENT: dict[str, _Factor] = {
    "current_speed": _Factor("m/s", "ocean current speed, earth frame (0: still water)", lo=0.0, hi=5.0),
    "current_direction": _Factor(
        "rad", "direction the current flows toward, from +x toward +y as psi", lo=-2 * math.pi, hi=2 * math.pi
    ),
}


#: The compensation factor's words: the controller's own delay_steps, the run's drawn delay, none.
COMPENSATION_RULES = ("config", "matched", "off")
#: Factors drawn after the plant's, in draw order (a factor added later goes last: no earlier draw moves).
LATE_FACTORS: dict[str, _Factor] = {
    "compensation": _Factor(
        "periods",
        "controller's delay compensation, options.delay_steps: 'config' (its own), 'matched' (= delay) "
        f"or an integer 0..{DELAY_STEPS_MAX} ('off' = 0)",
        options=(*COMPENSATION_RULES, *range(DELAY_STEPS_MAX + 1)),
    ),
}


def _compensation_word(v: Any) -> str:
    """A compensation value as the run's column holds it: 'config', 'matched' or the integer N as text."""
    if v == "off":
        return "0"
    return v if isinstance(v, str) else str(int(v))


def compensation_steps(compensation: str, delay: int) -> int | None:
    """The delay_steps a run's ``compensation`` asks for: None ('config': the controller's own), ``delay``
    ('matched'), or the integer it names."""
    if compensation == "config":
        return None
    if compensation == "matched":
        return int(delay)
    return int(compensation)


_KINDS = ("value", "uniform", "choice", "grid", "linspace")


@dataclass(frozen=True)
class Distribution:
    """One factor's law: ``kind`` in value, uniform, choice, grid (``values`` = what it takes or [lo, hi])."""

    kind: str
    values: tuple[Any, ...]

    @property
    def is_grid(self) -> bool:
        return self.kind == "grid"

    def pick(self, u: float, grid_index: int | None = None) -> Any:
        """The value for uniform number ``u`` in [0, 1) (or grid point ``grid_index``)."""
        if self.kind == "value":
            return self.values[0]
        if self.kind == "uniform":
            lo, hi = self.values
            return lo + (hi - lo) * u
        if self.kind == "choice":
            return self.values[min(int(u * len(self.values)), len(self.values) - 1)]
        return self.values[grid_index]


def _parse_distribution(key: str, raw: Any, factor: _Factor) -> Distribution:
    if not isinstance(raw, Mapping) or len(raw) != 1 or next(iter(raw)) not in _KINDS:
        raise SpecError(
            f"{key} = {raw!r}: must be a table with exactly one of {', '.join(_KINDS)} (e.g. {{value = ...}})"
        )
    kind, v = next(iter(raw.items()))
    discrete = factor.options is not None
    if kind == "value":
        values: tuple[Any, ...] = (v,)
    elif kind in ("choice", "grid"):
        if not isinstance(v, list) or not v:
            raise SpecError(f"{key}.{kind} = {v!r}: must be a non-empty list of {factor.allowed()}")
        values = tuple(v)
    elif discrete:
        raise SpecError(f"{key}.{kind}: {key} is discrete; use value, choice or grid with {factor.allowed()}")
    elif kind == "uniform":
        if not (isinstance(v, list) and len(v) == 2):
            raise SpecError(f"{key}.uniform = {v!r}: must be [lo, hi] with lo < hi, {factor.allowed()}")
        if factor.integer:
            raise SpecError(f"{key}.uniform: {key} takes integers; use choice or grid with {factor.allowed()}")
        values = tuple(v)
    else:  # linspace
        if not (
            isinstance(v, list) and len(v) == 3 and isinstance(v[2], int) and not isinstance(v[2], bool) and v[2] >= 1
        ):
            raise SpecError(
                f"{key}.linspace = {v!r}: must be [lo, hi, n] with n an integer >= 1, lo <= hi, {factor.allowed()}"
            )
        lo, hi, n = v
        for x in (lo, hi):
            if not factor.admits(x):
                raise SpecError(f"{key}.linspace = {v!r}: {x!r} is outside the allowed values, {factor.allowed()}")
        if lo > hi or (n > 1 and lo == hi) or (n == 1 and lo != hi):
            raise SpecError(f"{key}.linspace = {v!r}: empty range; need lo < hi with n >= 2 (or lo == hi with n = 1)")
        return Distribution("grid", tuple(float(x) for x in np.linspace(lo, hi, n)))
    for x in values:
        if not factor.admits(x):
            raise SpecError(f"{key}.{kind}: {x!r} is not allowed; {key} takes {factor.allowed()}")
    if kind == "uniform" and not values[0] < values[1]:
        raise SpecError(f"{key}.uniform = {list(values)}: empty range; need lo < hi ({factor.allowed()})")
    if not discrete:
        values = tuple(int(x) if factor.integer else float(x) for x in values)
    return Distribution(kind, values)


class _RunSpecMethods:
    """The behaviour of :data:`RunSpec` (its fields are derived, see :func:`_run_fields`)."""

    __slots__ = ()

    def plant_params(self, nominal: VehicleParams) -> VehicleParams:
        """The drawn plant: each coefficient of ``nominal`` times its factor."""
        return VehicleParams(**{n: getattr(nominal, n) * getattr(self, f"f_{n}") for n in PLANT_FACTORS})

    @property
    def noise_std(self) -> tuple[float, ...]:
        return tuple(getattr(self, f"noise_{s}") for s in SENSORS)

    def compensated(self, cfg: Config) -> Config:
        """``cfg`` with the delay_steps this run's compensation asks for (``cfg`` itself for 'config')."""
        n = compensation_steps(self.compensation, self.delay)  # type: ignore[attr-defined]
        return cfg if n is None or n == cfg.options.delay_steps else _with_delay_steps(cfg, n)

    def columns(self) -> dict[str, Any]:
        """The run as table columns: every field but the controller and the plant, plus the controller's variant and
        hash, the plant's label and which of the run's plant draws act on it (``plant_applied``)."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("controller", "plant")}  # type: ignore[arg-type]
        out["controller_variant"] = self.controller.options.variant  # type: ignore[attr-defined]
        out["controller_delay_steps"] = self.controller.options.delay_steps  # type: ignore[attr-defined]
        out["controller_hash"] = config_hash(self.controller)  # type: ignore[attr-defined]
        out["plant"] = self.plant.label  # type: ignore[attr-defined]
        out["plant_applied"] = applied_draws(self.plant)  # type: ignore[attr-defined]
        return out


def _run_fields() -> list[tuple[Any, ...]]:
    """RunSpec's fields: the drawn factors, one ``f_<coefficient>`` per VehicleParams field, one
    ``noise_<sensor>`` per sensor, the seeds and the controller (a new vehicle field or sensor is drawn as is)."""
    return [
        ("run_id", int),
        ("seed", int),  # campaign seed
        ("scenario", str),
        ("variant", str),
        ("precision", str),
        ("dt", float),
        ("duration", float),  # [s]
        ("disturbance_scale", float),
        ("noise_scale", float),  # x (45), x [noise]
        ("delay", int),
        ("lag", float),  # [control periods], [s]
        ("compensation", str),  # 'config', 'matched' or N: the controller's delay_steps (compensation_steps)
        ("along", float),
        ("cross", float),
        ("heading", float),  # [m], [m], [rad]
        *((f"f_{n}", float) for n in PLANT_FACTORS),
        *((f"noise_{s}", float) for s in SENSORS),  # [SENSOR_UNITS]
        ("disturbance_seed", int),  # key of the disturbance noise of (45) in the C loop's generator
        ("noise_seed", int),  # key of the sensor noise
        ("converged_e_rms", float),  # [m] threshold of the metric 'converged'
        # the ocean current, earth frame: speed [m/s] and the direction it flows toward [rad] (ENVIRONMENT)
        ("current_speed", float, field(default=0.0)),
        ("current_direction", float, field(default=0.0)),
        ("controller", Config, field(default_factory=Config)),
        # True: (45)'s noise is validation.reproduce's NumPy draw from disturbance_seed (the paper's runs of the
        # tuner, seed 2015), passed to the loop as an array; False (every drawn run): drawn in the C loop.
        ("reproduce_disturbance", bool, field(default=False)),
        # the plant simulated: the built-in model (1), or an external one (--plant: validation.sim.plants)
        ("plant", PlantRef, field(default=BUILTIN)),
    ]


#: One closed-loop run: every drawn parameter, the seeds of its random sequences, the controller.
RunSpec = make_dataclass(
    "RunSpec", _run_fields(), bases=(_RunSpecMethods,), frozen=True, namespace={"__module__": __name__}
)
RunSpec.__doc__ = """One closed-loop run: every drawn parameter, the seeds of its random sequences, the controller.

Initial pose relative to the reference at t = 0 (its tangent frame):
``along`` ahead, ``cross`` left, heading psi_d(0) + ``heading``; zero
velocities and controller state. Plant coefficients are ``f_<name>`` x
nominal (one per :class:`VehicleParams` field), the controller keeps the
nominal model. Measurement noise standard deviations ``noise_<sensor>`` (one
per :data:`SENSORS`) already include ``noise_scale``. ``plant`` is the
simulated plant (:data:`~validation.sim.plants.ref.BUILTIN` unless the command
was given ``--plant``); replace it as the controller, ``dataclasses.replace(run, plant=ref)``.
"""


def _key(ss: np.random.SeedSequence) -> int:
    """A 63-bit generator key from ``ss`` (63: an int64 column; 2^63 keys make a collision among millions of runs
    ~1e-7 likely, where 32-bit seeds would give hundreds)."""
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


def config_hash(cfg: Config) -> str:
    """Short stable hash of a controller configuration (its repr holds every field)."""
    return hashlib.sha256(repr(cfg).encode()).hexdigest()[:12]


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign: size, seed, thresholds, one :class:`Distribution` per factor, noise levels."""

    runs: int
    seed: int
    converged_e_rms: float
    duration: float | None
    draws: dict[str, Distribution]  # FACTORS, plant.<coefficient>, ENVIRONMENT, in draw order
    noise: tuple[float, ...]  # std per sensor at noise_scale 1, SENSORS order
    source: str = "default.toml"
    base: Config = field(default_factory=Config)
    plant: PlantRef = BUILTIN  # what every run simulates (the commands' --plant)

    @property
    def grid_factors(self) -> list[str]:
        return [k for k, d in self.draws.items() if d.is_grid]

    @property
    def grid_size(self) -> int:
        return math.prod(len(self.draws[k].values) for k in self.grid_factors)

    def _grid_indices(self, run_id: int) -> dict[str, int]:
        idx, rest = {}, run_id % self.grid_size
        for k in reversed(self.grid_factors):
            n = len(self.draws[k].values)
            idx[k], rest = rest % n, rest // n
        return idx

    def draw(self, run_id: int, seed: int) -> RunSpec:
        """Run ``run_id`` of the campaign with seed ``seed``: from SeedSequence([seed, run_id]) alone."""
        if isinstance(run_id, bool) or not isinstance(run_id, (int, np.integer)) or run_id < 0:
            raise ValueError(f"run_id {run_id!r}: must be an integer >= 0")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed {seed!r}: must be an integer >= 0")
        factors_ss, dist_ss, noise_ss = np.random.SeedSequence([int(seed), int(run_id)]).spawn(3)
        u = np.random.default_rng(factors_ss).random(len(self.draws))
        grid = self._grid_indices(int(run_id))
        v = {k: d.pick(float(u[i]), grid.get(k)) for i, (k, d) in enumerate(self.draws.items())}
        duration = self.duration if self.duration is not None else _scenario_duration(v["scenario"])
        comp = _compensation_word(v["compensation"])
        base = _with_variant(self.base, v["variant"])
        n = compensation_steps(comp, int(v["delay"]))
        return RunSpec(
            run_id=int(run_id),
            seed=int(seed),
            scenario=v["scenario"],
            variant=v["variant"],
            precision=v["precision"],
            dt=float(v["dt"]),
            duration=float(duration),
            disturbance_scale=float(v["disturbance_scale"]),
            noise_scale=float(v["noise_scale"]),
            delay=int(v["delay"]),
            lag=float(v["lag"]),
            compensation=comp,
            along=float(v["along"]),
            cross=float(v["cross"]),
            heading=float(v["heading"]),
            **{f"f_{n}": float(v[f"plant.{n}"]) for n in PLANT_FACTORS},
            **{f"noise_{s}": float(v["noise_scale"]) * sd for s, sd in zip(SENSORS, self.noise)},
            disturbance_seed=_key(dist_ss),
            noise_seed=_key(noise_ss),
            converged_e_rms=self.converged_e_rms,
            current_speed=float(v["current_speed"]),
            current_direction=float(v["current_direction"]),
            controller=base if n is None else _with_delay_steps(base, n),
            plant=self.plant,
        )

    def with_(self, **changes: Any) -> "CampaignSpec":
        return replace(self, **changes)

    def all_runs(self) -> "DrawnRuns":
        """Runs 0..runs-1 of this campaign as a lazy sequence (drawn when indexed, so millions fit)."""
        return DrawnRuns(self)


class DrawnRuns(Sequence[RunSpec]):
    """The runs of a campaign, drawn on indexing: ``spec.draw(i, spec.seed)`` for i in 0..spec.runs-1."""

    def __init__(self, spec: CampaignSpec):
        self.spec = spec

    def __len__(self) -> int:
        return self.spec.runs

    def __getitem__(self, i: Any) -> Any:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        if i < 0:
            i += len(self)
        if not 0 <= i < len(self):
            raise IndexError(f"run {i} outside 0..{len(self) - 1}")
        return self.spec.draw(i, self.spec.seed)


@lru_cache(maxsize=None)
def _scenario_duration(name: str) -> float:
    return REFERENCES[name]().duration


@lru_cache(maxsize=64)
def _with_variant(base: Config, variant: str) -> Config:
    return base.with_options(variant=variant)  # one frozen Config per (base, variant): drawing stays cheap


@lru_cache(maxsize=64)
def _with_delay_steps(base: Config, n: int) -> Config:
    return base if base.options.delay_steps == n else base.with_options(delay_steps=n)


def _check_keys(where: str, data: Mapping[str, Any], allowed: tuple[str, ...]) -> None:
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        raise SpecError(f"{where} has unknown key(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")


def _number(key: str, v: Any, ok: Any, statement: str, integer: bool = False) -> Any:
    if isinstance(v, bool) or not isinstance(v, int if integer else (int, float)) or not math.isfinite(v) or not ok(v):
        raise SpecError(f"{key} = {v!r}: must be {'an integer' if integer else 'a number'} {statement}")
    return int(v) if integer else float(v)


def parse_spec(
    data: Mapping[str, Any], defaults: Mapping[str, Any] | None = None, source: str = "<spec>"
) -> CampaignSpec:
    """A :class:`CampaignSpec` from TOML data; keys absent fall back to ``defaults`` (the default spec's data)."""
    # [tune] holds the gain tuner's settings (validation.tune.settings checks it); the campaign ignores it
    _check_keys("spec", data, ("campaign", "draw", "noise", "tune"))
    d = defaults or {}
    for name in ("campaign", "draw", "noise"):
        if not isinstance(data.get(name, {}), Mapping):
            raise SpecError(f"[{name}] must be a table")
    camp = {**d.get("campaign", {}), **data.get("campaign", {})}
    _check_keys("[campaign]", data.get("campaign", {}), ("runs", "seed", "converged_e_rms", "duration"))
    draw_in = data.get("draw", {})
    _check_keys("[draw]", draw_in, (*FACTORS, *ENVIRONMENT, *LATE_FACTORS, "plant"))
    plant_in = draw_in.get("plant", {})
    if not isinstance(plant_in, Mapping):
        raise SpecError("[draw.plant] must be a table")
    _check_keys("[draw.plant]", plant_in, ("all", *PLANT_FACTORS))
    noise_in = data.get("noise", {})
    _check_keys("[noise]", noise_in, SENSORS)

    draw = {**d.get("draw", {}), **{k: v for k, v in draw_in.items() if k != "plant"}}
    plant = {**d.get("draw", {}).get("plant", {}), **plant_in}
    if "all" in plant_in:  # a file's 'all' replaces the defaults' per-coefficient entries too
        plant = {"all": plant_in["all"], **{k: v for k, v in plant_in.items() if k != "all"}}
    draws: dict[str, Distribution] = {}
    for k, factor in FACTORS.items():
        if k not in draw:
            raise SpecError(f"[draw] {k} is missing; it takes {factor.allowed()}")
        draws[k] = _parse_distribution(f"draw.{k}", draw[k], factor)
    for n in PLANT_FACTORS:
        raw = plant.get(n, plant.get("all"))
        if raw is None:
            raise SpecError(f"[draw.plant] {n} is missing (and no 'all'); it takes {_PLANT_FACTOR.allowed()}")
        draws[f"plant.{n}"] = _parse_distribution(f"draw.plant.{n}", raw, _PLANT_FACTOR)
    for k, factor in {**ENVIRONMENT, **LATE_FACTORS}.items():  # after the plant's: every earlier factor's draw is kept
        if k not in draw:
            raise SpecError(f"[draw] {k} is missing; it takes {factor.allowed()}")
        draws[k] = _parse_distribution(f"draw.{k}", draw[k], factor)
    noise = {**d.get("noise", {}), **noise_in}
    stds = []
    for s in SENSORS:
        unit = SENSOR_UNITS[s]
        if s not in noise:
            raise SpecError(f"[noise] {s} is missing; a standard deviation >= 0 {unit}")
        stds.append(_number(f"noise.{s}", noise[s], lambda x: x >= 0, f">= 0 {unit} (a standard deviation)"))

    spec = CampaignSpec(
        runs=1, seed=0, converged_e_rms=1.0, duration=None, draws=draws, noise=tuple(stds), source=source
    )
    if "runs" in data.get("campaign", {}):
        runs = data["campaign"]["runs"]
    elif spec.grid_factors:  # a grid's runs default to its size
        runs = spec.grid_size
    else:
        runs = camp.get("runs", 1)
    runs = _number("campaign.runs", runs, lambda x: x >= 1, ">= 1", integer=True)
    seed = _number("campaign.seed", camp.get("seed", 0), lambda x: x >= 0, ">= 0", integer=True)
    conv = _number("campaign.converged_e_rms", camp.get("converged_e_rms", 0.5), lambda x: x > 0, "> 0 m")
    duration = camp.get("duration")
    if duration is not None:
        duration = _number("campaign.duration", duration, lambda x: 0 < x <= 1e5, "in (0, 100000] s")
    return spec.with_(runs=runs, seed=seed, converged_e_rms=conv, duration=duration)


def _read_toml(text: str, where: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{where} is not valid TOML: {exc}") from None


def packaged_spec_text(name: str) -> str:
    """Text of a spec shipped with the package (:data:`DEFAULT_SPEC`, :data:`BASIN_SPEC`)."""
    return resources.files("validation.campaign").joinpath(name).read_text()


def load_spec(path: Path | None) -> CampaignSpec:
    """The campaign spec at ``path`` (None: the default spec), keys absent taken from the default spec."""
    defaults = _read_toml(packaged_spec_text(DEFAULT_SPEC), DEFAULT_SPEC)
    if path is None:
        return parse_spec(defaults, None, DEFAULT_SPEC)
    p = Path(path)
    if p.name == p.as_posix() and not p.exists() and p.name in (DEFAULT_SPEC, BASIN_SPEC, CURRENT_SPEC, MATCHED_SPEC):
        text = packaged_spec_text(p.name)  # the shipped families by name: --spec basin.toml
    else:
        try:
            text = p.read_text()
        except FileNotFoundError:
            raise SpecError(f"campaign spec {p} does not exist") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise SpecError(f"campaign spec {p} cannot be read: {getattr(exc, 'strerror', None) or exc}") from None
    return parse_spec(_read_toml(text, str(p)), defaults, str(p))
