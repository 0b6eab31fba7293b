"""Sweep definitions: a base scenario plus axes, read from TOML and checked before any run.

A sweep file (see docs/SWEEPS.md and miclic/scenarios/sweep_default.toml):

    name = "default"
    base = "paper_2019"                 # a shipped scenario name or a TOML path (relative to this file)

    [set]                               # optional fixed overrides of the base, dotted keys
    "integration.t_max" = 15.0

    [design]
    kind = "grid"                       # "grid" (full factorial), "lhs" (Latin hypercube), or the
    samples = 200                       # sensitivity designs "sobol" and "morris" (docs/SENSITIVITY.md)
    seed = 1                            # lhs, sobol, morris

    [[axes]]
    key = "thrust"                      # paper cases by name or number, and .eng files
    values = ["neutral", "dual thrust", "progressive", "regressive"]

    [[axes]]
    key = "launch.elevation_deg"
    range = [20, 60, 1]                 # start, stop, step; stop included (with a 1e-9 tolerance)

    [[axes]]
    key = "line.sections[0].linear_mass"
    linspace = [5, 9, 17]               # start, stop, number of points

    [run]
    batch_size = 500
    arch = "cpu"

    [envelope]                          # limits and objective (sweeps.definition.EnvelopeSpec)
    objective = "laydown_far_m"
    max_peak_tension_powered_N = 15000.0
    max_peak_arrest_force_N = 100000.0
    max_abs_aoa_deg = 10.0
    min_laydown_straightness = 0.9

    [lane]                              # optional, lhs only: a lane-probability study
    max_offset_m = 1.75                 # (sweeps.lane_probability.spec, docs/SWEEPS.md)
    min_far_m = 120.0
    source = "where the two come from"

Everything is checked here, before any simulation runs: unknown keys, empty axes, wrong types,
and every axis value against the base scenario (through `miclic.loader.set_value`). Errors are
`miclic.ScenarioError` naming the field, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import miclic
from miclic import ScenarioError, Scenario
from miclic.loader import (apply_overrides, parse_key, resolve_base, resolve_toml, set_value, shipped,
                           thrust_from_spec)
from miclic.outputs import NUMERIC_SUMMARY_KEYS
from miclic.thrust import ThrustCurve
from .fields import (expect as _expect, is_int as _is_int, is_num as _is_num, reject_unknown as _reject_unknown,
                     source_dir as _source_dir)
from .lane_probability.spec import LaneSpec, lane_from_spec

TOP_KEYS = ("name", "description", "base", "set", "design", "axes", "run", "envelope", "lane")
AXIS_KEYS = ("key", "values", "linspace", "range", "bounds", "distribution", "mean", "std")
AXIS_SPECS = ("values", "linspace", "range", "bounds")
DISTRIBUTIONS = ("uniform", "log-uniform", "normal")
DESIGN_KEYS = ("kind", "samples", "seed", "second_order", "levels", "outputs", "resamples", "confidence", "nan_as")
DESIGNS = ("grid", "lhs", "sobol", "morris")
SENSITIVITY_DESIGNS = ("sobol", "morris")
RUN_KEYS = ("batch_size", "arch")
ARCHS = ("cpu", "cuda")  # what tmm_taichi.init accepts
THRUST_AXIS_KEYS = ("thrust", "thrust.case", "thrust.eng")
THRUST_SCALE = "thrust.scale"  # a factor on the thrust (1: the table as given), not a profile axis
RANGE_TOL = 1e-9  # relative to the step: range = [20, 60, 1] includes 60
DEFAULT_BATCH_SIZE = 500
#: What SweepDefinition.fingerprint covers (resume and --from-sweep refuse results of another).
FINGERPRINT_FIELDS = ("the resolved base scenario (based_on chain, [set], --set, thrust points)",
                      "the axes and their values", "the points of every thrust-axis curve (.eng contents)",
                      "the design (kind, seed, samples except for a Sobol design, second_order, levels)",
                      "run.batch_size and run.arch", "the miclic version")
MAX_RUNS = 50_000_000


#: The shipped envelope limits and where each comes from (docs/SWEEPS.md repeats this table).
LIMIT_SOURCES = {
    "max_peak_tension_powered_N": "the paper's worst powered-phase load: case 2's tension jumps to about 15 kN, "
                                  "which the paper warns 'may cause wire fracture'; no rating of the bridle is given",
    "max_peak_arrest_force_N": "the order of the breaking load of the 20 mm arresting rope (makers' tables give "
                               "about 80-100 kN for nylon of that size), no safety factor; set your rope's rating",
    "max_abs_aoa_deg": "a placeholder for a stable (untumbling) powered flight; the paper shows the angle of "
                       "attack (its Fig. 5) but gives no limit",
    "min_laydown_straightness": "the project's placeholder: the charge's end points at least 90 % of its length "
                                "apart, so the cleared lane is not much shorter than the charge",
    "max_laydown_offset_abs_m": "no lane constraint unless the sweep file sets one with its lane_source "
                                "(sweep_crosswind.toml: sweeps.lane)",
}
#: Keys of the version-2 envelope and what replaced them (a one-line error names the new ones).
REPLACED_ENVELOPE_KEYS = {
    "max_peak_tension_N": "max_peak_tension_powered_N (the bridle's load while the motor burns) and "
                          "max_peak_arrest_force_N (the arresting rope's load)",
}


@dataclass(frozen=True)
class EnvelopeSpec:
    """What the envelope tables and figures are made of (x, y, by are sweep columns).

    `x` is the axis the optimum is searched on (elevation), `y` the other heatmap axis
    (explosive linear mass), `by` the axis that makes one panel per value (thrust profile).
    A design is feasible when its run landed (status 'ok') and every constraint holds:
    the line fully deployed (`require_full_deployment`), the arresting rope intact
    (`require_rope_intact`), the powered-phase peak tension <= `max_peak_tension_powered_N`,
    the peak arrest force <= `max_peak_arrest_force_N` (no arrest: no force), the powered
    |angle of attack| <= `max_abs_aoa_deg`, the lay-down straightness >=
    `min_laydown_straightness` and, where a lane limit is set (finite), the charge's largest
    sideways offset `laydown_offset_max_abs_m` <= `max_laydown_offset_abs_m` (m). The optimum maximises (`sense = "max"`) or minimises
    `objective` over the feasible runs. LIMIT_SOURCES says where the defaults come from.
    """

    x: str = "launch.elevation_deg"
    y: str = "line.sections[0].linear_mass"
    by: str = "thrust"
    objective: str = "laydown_far_m"  # how far downrange the cleared lane reaches, m
    sense: str = "max"
    require_full_deployment: bool = True
    require_rope_intact: bool = True
    max_peak_tension_powered_N: float = 15_000.0
    max_peak_arrest_force_N: float = 100_000.0
    max_abs_aoa_deg: float = 10.0
    min_laydown_straightness: float = 0.9
    max_laydown_offset_abs_m: float = math.inf  # m: the lane limit (sweeps.lane); inf: no lane constraint
    lane_source: str = ""  # where max_laydown_offset_abs_m comes from (the sweep file states it)
    quantities: tuple[str, ...] = ("range_m", "flight_time_s", "peak_tension_N", "peak_tension_powered_N",
                                   "peak_arrest_force_N", "laydown_near_m", "laydown_far_m", "laydown_straightness",
                                   "full_deployment_time_s")

    def __post_init__(self):
        for name in ("max_peak_tension_powered_N", "max_peak_arrest_force_N", "max_abs_aoa_deg",
                     "max_laydown_offset_abs_m"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 or math.isnan(value):
                raise ScenarioError(f"envelope.{name} = {value!r} is invalid: must be a number > 0 (inf for no limit)")
            object.__setattr__(self, name, float(value))
        s = self.min_laydown_straightness
        if isinstance(s, bool) or not isinstance(s, (int, float)) or not 0.0 <= s <= 1.0:
            raise ScenarioError(f"envelope.min_laydown_straightness = {s!r} is invalid: must be a number between 0 "
                                "and 1 (0: no limit; 1: laid perfectly straight)")
        object.__setattr__(self, "min_laydown_straightness", float(s))
        for name in ("require_full_deployment", "require_rope_intact"):
            if not isinstance(getattr(self, name), bool):
                raise ScenarioError(f"envelope.{name} = {getattr(self, name)!r} is invalid: must be true or false")
        if self.sense not in ("max", "min"):
            raise ScenarioError(f"envelope.sense = {self.sense!r} is invalid: must be 'max' or 'min' (of the objective)")
        if not isinstance(self.lane_source, str):
            raise ScenarioError(f"envelope.lane_source = {self.lane_source!r} is invalid: must be a string (where "
                                "max_laydown_offset_abs_m comes from)")
        for name in ("x", "y", "by", "objective"):
            value = getattr(self, name)
            if not isinstance(value, str) or not value:
                raise ScenarioError(f"envelope.{name} = {value!r} is invalid: must be a column name (a dotted axis key)")
        q = self.quantities
        if isinstance(q, str) or not isinstance(q, (list, tuple)) or not q or not all(isinstance(s, str) for s in q):
            raise ScenarioError(f"envelope.quantities = {q!r} is invalid: must be a non-empty list of summary keys")
        numeric = NUMERIC_SUMMARY_KEYS
        for name, keys in (("objective", [self.objective]), ("quantities", list(q))):
            bad = [k for k in keys if k not in numeric]
            if bad:
                raise ScenarioError(f"envelope.{name} = {bad[0]!r} is invalid: must be a numeric summary key, "
                                    f"one of {', '.join(numeric)}")
        object.__setattr__(self, "quantities", tuple(q))


ENVELOPE_KEYS = tuple(f.name for f in dataclasses.fields(EnvelopeSpec))


@dataclass(frozen=True)
class DesignOptions:
    """The [design] settings of the sensitivity designs (sobol, morris; docs/SENSITIVITY.md).

    `second_order` and `levels` decide the rows (they are in the fingerprint); `outputs`,
    `resamples`, `confidence` and `nan_as` only the analysis after the flights.
    """

    second_order: bool = False  # sobol: also the pairwise indices S2 (N (2D + 2) runs instead of N (D + 2))
    levels: int = 4  # morris: levels p of the grid the trajectories walk on
    outputs: tuple[str, ...] = ("range_m", "peak_tension_N")  # summary keys analysed
    resamples: int = 1000  # bootstrap resamples of the confidence intervals
    confidence: float = 0.95  # confidence level of the intervals
    # (output, value): the value a NaN of that output stands for in a run that flew (a quantity
    # the model leaves undefined, e.g. the arrest force of a line that never fully deployed: 0 N)
    nan_as: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class Axis:
    """One swept input: a dotted scenario key and its levels.

    `values` are what the results table shows (numbers, or thrust profile names). For a thrust
    axis `curves` holds the matching ThrustCurve of each value. `interval` is the continuous
    range a sampled design (lhs, sobol, morris) draws from (axes given by `linspace`, `range` or
    `bounds` of a real-valued field); for other axes it picks among the levels. `distribution`
    says how it draws: uniform or log-uniform over `interval`, or normal with `mean` and `std`
    (truncated to `interval` when one is given). An axis given only by `bounds` or a distribution
    has no levels (`values` is empty) and cannot be part of a grid.
    """

    key: str
    values: tuple[Any, ...]
    spec: str
    interval: tuple[float, float] | None = None
    curves: tuple[ThrustCurve, ...] | None = None
    unit: str = ""
    distribution: str = "uniform"
    mean: float | None = None
    std: float | None = None

    @property
    def is_thrust(self) -> bool:
        return self.curves is not None

    @property
    def is_continuous(self) -> bool:
        """Drawn from a continuous distribution (else: one of `values`)."""
        return self.interval is not None or self.distribution == "normal"

    def apply(self, scenario: Scenario, value: Any, base_dir: Path | None = None) -> Scenario:
        """The scenario with this axis set to `value` (a display value of this axis)."""
        if self.curves is not None:
            curve = self.curves[self.values.index(value)]
            if scenario.thrust.scale != curve.scale:  # a thrust.scale set before (axis or [set]) stays
                curve = curve.scaled(scenario.thrust.scale)
            return dataclasses.replace(scenario, thrust=curve)
        return set_value(scenario, self.key, value, base_dir)


@dataclass(frozen=True)
class SweepDefinition:
    """A validated sweep: base scenario, fixed overrides, axes, design, run and envelope settings."""

    name: str
    base: str
    base_path: str
    base_sha256: str
    fixed: tuple[tuple[str, Any], ...]
    axes: tuple[Axis, ...]
    design: str = "grid"
    samples: int | None = None
    seed: int = 0
    options: DesignOptions = DesignOptions()
    batch_size: int = DEFAULT_BATCH_SIZE
    arch: str = "cpu"
    envelope: EnvelopeSpec = EnvelopeSpec()
    lane: LaneSpec | None = None  # [lane]: a lane-probability study (sweeps.lane_probability)
    description: str = ""
    source_path: str = ""
    source_text: str = field(default="", repr=False)

    @property
    def base_dir(self) -> Path:
        """Directory that relative paths in the sweep file (base, .eng files) are resolved against."""
        return _source_dir(self.source_path)

    @property
    def n_runs(self) -> int:
        return design_runs(self.design, self.samples, self.options, self.axes)

    @property
    def columns(self) -> tuple[str, ...]:
        return tuple(a.key for a in self.axes)

    def base_scenario(self) -> Scenario:
        return apply_overrides(miclic.load_scenario(self.base_path), dict(self.fixed), self.base_dir)

    def laydown_state(self) -> str:
        """Which state the sweep's lay-down outputs describe, for titles: the charge at rest (end = landed,
        docs/MODEL.md 15.3), after the rest phase (end = rest) or at the rocket's impact."""
        end = self.base_scenario().integration.end
        return {"landed": "at rest on the ground", "rest": "after the rest phase"}.get(end, "at the impact")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (stored in every Parquet file's metadata)."""
        return {
            "name": self.name, "description": self.description, "base": self.base, "base_sha256": self.base_sha256,
            "set": {k: _jsonable(v) for k, v in self.fixed},
            "design": self._design_dict(),
            "axes": [{"key": a.key, "spec": a.spec, "values": [_jsonable(v) for v in a.values],
                      "interval": a.interval, "unit": a.unit,
                      **({} if a.distribution == "uniform" else
                         {"distribution": a.distribution, "mean": a.mean, "std": a.std})} for a in self.axes],
            "run": {"batch_size": self.batch_size, "arch": self.arch},
            "envelope": dataclasses.asdict(self.envelope),
            **({"lane": dataclasses.asdict(self.lane)} if self.lane is not None else {}),
            "n_runs": self.n_runs, "source_path": self.source_path, "source_text": self.source_text,
            **({"analysis": {k: _jsonable(getattr(self.options, k)) for k in ("outputs", "resamples", "confidence")},
                                 "nan_as": dict(self.options.nan_as)}
               if self.design in SENSITIVITY_DESIGNS else {}),
        }

    def _design_dict(self) -> dict[str, Any]:
        """The row-deciding design settings (grid and lhs: as before the sensitivity designs)."""
        d = {"kind": self.design, "samples": self.samples, "seed": self.seed}
        if self.design == "sobol":
            d["second_order"] = self.options.second_order
        elif self.design == "morris":
            d["levels"] = self.options.levels
        return d

    @functools.cached_property
    def fingerprint(self) -> str:
        """Hash of everything that decides the rows of each batch (resume refuses a different one):
        the FINGERPRINT_FIELDS. The base is hashed as the resolved scenario (its based_on chain,
        [set] and --set applied, the thrust curve as points), and a thrust axis as its curves'
        points, so an edited .eng file or base scenario changes the fingerprint."""
        from miclic.scenario_toml import scenario_to_toml

        d = self.to_dict()
        design = dict(d["design"])
        if self.design == "sobol":
            # Saltelli's rows for N are the first rows for 2N (the scrambled Sobol' points extend
            # the sequence): raising samples and --resume runs only the new batches
            design.pop("samples", None)
        payload = {
            "base_scenario": scenario_to_toml(self.base_scenario()),
            "axes": d["axes"],
            "thrust_curves": {a.key: [[c.name, c.times_s, c.thrust_N] for c in a.curves] for a in self.axes
                              if a.curves is not None},
            "design": design, "run": d["run"], "version": miclic.__version__,
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()[:16]

    def replace(self, **changes) -> SweepDefinition:
        return dataclasses.replace(self, **changes)


def _jsonable(v):
    if isinstance(v, tuple):
        return [_jsonable(x) for x in v]
    return v


def design_runs(kind: str, samples: int | None, options: DesignOptions, axes) -> int:
    """Runs of a design: Saltelli's N (D + 2) (N (2D + 2) with S2), Morris's N (D + 1) for D axes."""
    d = len(axes)
    if kind == "lhs":
        return int(samples)
    if kind == "sobol":
        return int(samples) * ((2 * d if options.second_order else d) + 2)
    if kind == "morris":
        return int(samples) * (d + 1)
    return math.prod(len(a.values) for a in axes)


# -- loading ----------------------------------------------------------------------------------

def shipped_sweeps() -> list[str]:
    return shipped("sweep_")


def resolve_sweep_path(name_or_path: str | Path) -> Path:
    """A shipped sweep ('sweep_default' or 'default') or a path to a sweep TOML file."""
    return resolve_toml(name_or_path, "sweep", "sweep_")


def load_sweep(name_or_path: str | Path, overrides: Mapping[str, Any] | None = None) -> SweepDefinition:
    """Read and validate a sweep file. `overrides` are extra fixed dotted-key values (CLI --set)."""
    path = resolve_sweep_path(name_or_path)
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"sweep file '{path}' is not valid TOML: {exc}") from None
    except OSError as exc:
        raise ScenarioError(f"sweep file '{path}' cannot be read: {exc.strerror}") from None
    return sweep_from_dict(data, source_path=path.resolve(), source_text=text, overrides=overrides)


def sweep_from_dict(data: Mapping[str, Any], *, source_path: Path | None = None, source_text: str = "",
                    overrides: Mapping[str, Any] | None = None) -> SweepDefinition:
    """Validate the parsed TOML tables of a sweep file."""
    base_dir = _source_dir(source_path)
    _reject_unknown(data, TOP_KEYS, "")
    name = data.get("name", Path(source_path).stem if source_path else "sweep")
    _expect(isinstance(name, str) and name, "name", name, "a non-empty string")
    description = data.get("description", "")
    _expect(isinstance(description, str), "description", description, "a string")

    # base scenario, resolved relative to the sweep file
    _expect("base" in data, "base", None, "a shipped scenario name (e.g. 'paper_2019') or a scenario TOML path")
    base = data["base"]
    _expect(isinstance(base, str) and base, "base", base, "a shipped scenario name or a scenario TOML path")
    base_path = resolve_base(base, base_dir)
    base_sha = hashlib.sha256(base_path.read_bytes()).hexdigest()
    scenario = miclic.load_scenario(base_path)

    # fixed overrides: [set] then the caller's
    fixed_spec = data.get("set", {})
    _expect(isinstance(fixed_spec, Mapping), "set", fixed_spec, "a table of dotted keys and values")
    fixed = list({**dict(fixed_spec), **dict(overrides or {})}.items())
    scenario = apply_overrides(scenario, dict(fixed), base_dir)

    # axes
    axes_spec = data.get("axes")
    _expect(isinstance(axes_spec, list) and len(axes_spec) > 0, "axes", axes_spec,
            "a non-empty array of tables ([[axes]] with key and one of values, linspace, range)")
    axes: list[Axis] = []
    for k, spec in enumerate(axes_spec):
        axes.append(_axis_from_spec(spec, f"axes[{k}]", scenario, base_dir))
    keys = [a.key for a in axes]
    for k, key in enumerate(keys):
        _expect(key not in keys[:k], f"axes[{k}].key", key, "a key that no other axis uses")
        if key in THRUST_AXIS_KEYS:
            _expect(not any(other in THRUST_AXIS_KEYS for other in keys[:k]), f"axes[{k}].key", key,
                    "the only thrust axis (one of thrust, thrust.case, thrust.eng)")
        fixed_keys = [fk for fk, _ in fixed]
        _expect(key not in fixed_keys, f"axes[{k}].key", key, "a key not also fixed in [set]")

    kind, samples, seed, options = _design_from_spec(data.get("design", {}), axes)

    # run settings
    run_spec = data.get("run", {})
    _expect(isinstance(run_spec, Mapping), "run", run_spec, "a table with batch_size, arch")
    _reject_unknown(run_spec, RUN_KEYS, "run")
    batch_size = run_spec.get("batch_size", DEFAULT_BATCH_SIZE)
    _expect(_is_int(batch_size) and 1 <= batch_size <= 1_000_000, "run.batch_size", batch_size,
            "an integer between 1 and 1000000 (simulations per kernel launch)")
    arch = run_spec.get("arch", "cpu")
    _expect(arch in ARCHS, "run.arch", arch, ", ".join(repr(a) for a in ARCHS))

    # envelope settings
    env_spec = data.get("envelope", {})
    _expect(isinstance(env_spec, Mapping), "envelope", env_spec, f"a table with {', '.join(ENVELOPE_KEYS)}")
    for old, new in REPLACED_ENVELOPE_KEYS.items():
        _expect(old not in env_spec, f"envelope.{old}", env_spec.get(old), f"left out: model version 3 replaced it by {new}")
    _reject_unknown(env_spec, ENVELOPE_KEYS, "envelope")
    envelope = EnvelopeSpec(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in env_spec.items()})
    for name_, col in (("x", envelope.x), ("y", envelope.y), ("by", envelope.by)):
        if name_ in env_spec:
            _expect(col in keys, f"envelope.{name_}", col, f"one of the axis keys {', '.join(keys)}")
    lane = lane_from_spec(data["lane"], kind) if "lane" in data else None

    return SweepDefinition(
        name=name, description=description, base=base, base_path=str(base_path), base_sha256=base_sha,
        fixed=tuple((k, _freeze(v)) for k, v in fixed), axes=tuple(axes), design=kind,
        samples=samples, seed=seed, options=options, batch_size=batch_size, arch=arch,
        envelope=envelope, lane=lane, source_path=str(source_path or ""), source_text=source_text)


def _design_from_spec(spec: Any, axes: list[Axis]) -> tuple[str, int | None, int, DesignOptions]:
    """design.kind, samples, seed and the sensitivity options, checked against the axes."""
    _expect(isinstance(spec, Mapping), "design", spec, "a table with kind, samples, seed")
    _reject_unknown(spec, DESIGN_KEYS, "design")
    kind = spec.get("kind", "grid")
    _expect(kind in DESIGNS, "design.kind", kind, "'grid', 'lhs', 'sobol' or 'morris'")
    samples = spec.get("samples")
    seed = spec.get("seed", 0)
    _expect(_is_int(seed) and seed >= 0, "design.seed", seed, "an integer >= 0")
    if kind == "grid":
        _expect(samples is None, "design.samples", samples, "absent for kind = 'grid' (the grid has every combination)")
        for k, a in enumerate(axes):
            _expect(a.values and a.distribution == "uniform", f"axes[{k}]", a.key,
                    "an axis with levels (values, linspace or range, no distribution) for kind = 'grid'; "
                    "bounds and distributions are for the sampled designs lhs, sobol, morris")
    elif kind == "lhs":
        _expect(_is_int(samples) and 1 <= samples <= MAX_RUNS, "design.samples", samples,
                f"an integer between 1 and {MAX_RUNS} (number of Latin hypercube points)")
    elif kind == "sobol":
        _expect(_is_int(samples) and samples >= 2 and samples & (samples - 1) == 0, "design.samples", samples,
                "a power of 2 >= 2 (Saltelli's base sample N on Sobol' points; the design has N (D + 2) runs), "
                "e.g. 1024")
    else:
        _expect(_is_int(samples) and samples >= 2, "design.samples", samples,
                "an integer >= 2 (number of Morris trajectories; the design has samples x (axes + 1) runs)")
        for k, a in enumerate(axes):
            _expect(a.distribution != "normal" or a.interval is not None, f"axes[{k}].distribution", a.distribution,
                    "bounded for kind = 'morris' (its levels include the 0 and 1 quantiles): give bounds = [low, high] "
                    "to truncate the normal, or use kind = 'sobol'")
    options = {}
    for key in ("second_order", "levels", "outputs", "resamples", "confidence", "nan_as"):
        if key not in spec:
            continue
        value = spec[key]
        only = "sobol" if key == "second_order" else "morris" if key == "levels" else None
        allowed_kinds = (only,) if only else SENSITIVITY_DESIGNS
        _expect(kind in allowed_kinds, f"design.{key}", value,
                f"absent for kind = {kind!r} (it is a setting of {' and '.join(allowed_kinds)})")
        options[key] = value
    if "second_order" in options:
        _expect(isinstance(options["second_order"], bool), "design.second_order", options["second_order"],
                "true or false")
    if "levels" in options:
        p = options["levels"]
        _expect(_is_int(p) and 2 <= p <= 100 and p % 2 == 0, "design.levels", p,
                "an even integer between 2 and 100 (Morris's grid levels; even gives equally likely steps)")
    if "outputs" in options:
        out = options["outputs"]
        _expect(isinstance(out, list) and out and all(isinstance(s, str) for s in out), "design.outputs", out,
                "a non-empty array of summary keys, e.g. ['range_m', 'peak_tension_N']")
        numeric = NUMERIC_SUMMARY_KEYS
        for s in out:
            _expect(s in numeric, "design.outputs", s, f"a numeric summary key, one of {', '.join(numeric)}")
        _expect(len(set(out)) == len(out), "design.outputs", out, "an array that names each output once")
        options["outputs"] = tuple(out)
    if "resamples" in options:
        r = options["resamples"]
        _expect(_is_int(r) and 10 <= r <= 100_000, "design.resamples", r,
                "an integer between 10 and 100000 (bootstrap resamples of the confidence intervals)")
    if "confidence" in options:
        c = options["confidence"]
        _expect(_is_num(c) and 0.5 <= c < 1, "design.confidence", c, "a number >= 0.5 and < 1, e.g. 0.95")
        options["confidence"] = float(c)
    if "nan_as" in options:
        options["nan_as"] = _nan_as(options["nan_as"], options.get("outputs", DesignOptions.outputs))
    opts = DesignOptions(**options)
    n = design_runs(kind, samples, opts, axes)
    _expect(n <= MAX_RUNS, "design", f"{n} runs", f"at most {MAX_RUNS} runs")
    return kind, samples, seed, opts


def _nan_as(spec: Any, outputs: tuple[str, ...]) -> tuple[tuple[str, float], ...]:
    """design.nan_as = { output = value }: checked against the analysed outputs."""
    _expect(isinstance(spec, Mapping) and spec, "design.nan_as", spec,
            "a table of output = number, e.g. { peak_arrest_force_N = 0.0 } (the value a NaN stands for)")
    for out, value in spec.items():
        _expect(out in outputs, "design.nan_as", out, f"one of design.outputs ({', '.join(outputs)})")
        _expect(_is_num(value), f"design.nan_as.{out}", value, "a finite number")
    return tuple((out, float(value)) for out, value in spec.items())


def _axis_from_spec(spec: Any, where: str, scenario: Scenario, base_dir: Path) -> Axis:
    _expect(isinstance(spec, Mapping), where, spec, "a table with key and one of values, linspace, range")
    _reject_unknown(spec, AXIS_KEYS, where)
    key = spec.get("key")
    _expect(isinstance(key, str) and key, f"{where}.key", key, "a dotted scenario key, e.g. launch.elevation_deg")
    given = [s for s in AXIS_SPECS if s in spec]
    dist = spec.get("distribution", "uniform")
    _expect(dist in DISTRIBUTIONS, f"{where}.distribution", dist, "'uniform', 'log-uniform' or 'normal'")
    if dist == "normal":
        for name in ("mean", "std"):
            _expect(name in spec, f"{where}.{name}", None, "a number: distribution = 'normal' needs mean and std")
        _expect(_is_num(spec["mean"]), f"{where}.mean", spec["mean"], "a finite number")
        _expect(_is_num(spec["std"]) and spec["std"] > 0, f"{where}.std", spec["std"], "a finite number > 0")
        _expect(given in ([], ["bounds"]), where, {k: spec[k] for k in given},
                "at most bounds = [low, high] (a truncation) next to distribution = 'normal', mean and std")
        if not given:
            given = ["distribution"]
    else:
        for name in ("mean", "std"):
            _expect(name not in spec, f"{where}.{name}", spec.get(name), "absent unless distribution = 'normal'")
    _expect(len(given) == 1, where, {k: spec[k] for k in given} or dict(spec),
            "exactly one of values, linspace = [start, stop, n], range = [start, stop, step], bounds = [low, high] "
            "(or distribution = 'normal' with mean and std)")
    kind = given[0]
    raw = spec.get(kind)
    interval = None
    if kind in ("bounds", "distribution"):
        if kind == "bounds":
            _expect(isinstance(raw, list) and len(raw) == 2 and all(_is_num(x) for x in raw) and raw[0] < raw[1],
                    f"{where}.bounds", raw, "[low, high] with numbers low < high")
            interval = (float(raw[0]), float(raw[1]))
        values = []  # no levels: only a sampled design draws this axis
        checks = [*(interval or ()), *([float(spec["mean"])] if dist == "normal" else [])]
    elif kind == "values":
        _expect(isinstance(raw, list) and len(raw) > 0, f"{where}.values", raw, "a non-empty array")
        values = list(raw)
    elif kind == "linspace":
        _expect(isinstance(raw, list) and len(raw) == 3 and all(_is_num(x) for x in raw[:2]) and _is_int(raw[2]),
                f"{where}.linspace", raw, "[start, stop, n] with numbers start, stop and an integer n")
        a, b, n = raw
        _expect(n >= 1, f"{where}.linspace", raw, "n >= 1 (an axis with no value would make an empty sweep)")
        _expect(n > 1 or a == b, f"{where}.linspace", raw, "n >= 2 when start != stop")
        values = [a + (b - a) * k / (n - 1) for k in range(n)] if n > 1 else [a]
        values = [_clean(v) for v in values]
        interval = (float(min(a, b)), float(max(a, b)))
    else:
        _expect(isinstance(raw, list) and len(raw) == 3 and all(_is_num(x) for x in raw), f"{where}.range", raw,
                "[start, stop, step] with numbers")
        a, b, step = raw
        _expect(step != 0, f"{where}.range", raw, "a non-zero step")
        count = math.floor((b - a) / step + RANGE_TOL) + 1
        _expect(count >= 1, f"{where}.range", raw,
                "a range with at least one value (stop on the side of start that step goes to)")
        _expect(count <= MAX_RUNS, f"{where}.range", raw, f"at most {MAX_RUNS} values")
        values = [_clean(a + k * step) for k in range(count)]
        interval = (float(min(values)), float(max(values)))
    if key in THRUST_AXIS_KEYS or (key.startswith("thrust") and key != THRUST_SCALE):
        _expect(dist == "uniform" and kind not in ("bounds", "distribution"), where, key,
                "values = [...] for a thrust-profile axis (no bounds or distribution)")
        return _thrust_axis(key, values, kind, where, base_dir)

    tokens = parse_key(key)
    # thrust.scale is a number like any other field, recorded on the curve (which has no field metadata)
    meta = {"unit": "1"} if key == THRUST_SCALE else _field_meta(scenario, tokens)
    unit = meta.get("unit", "")
    continuous_only = kind in ("bounds", "distribution")
    if meta.get("integer") or "unit" not in meta:
        _expect(not continuous_only and dist == "uniform", f"{where}.{'distribution' if dist != 'uniform' else kind}",
                dist if dist != "uniform" else raw, f"levels (values, linspace or range) for {key}: "
                "bounds and distributions need a real-valued scenario field")
        interval = None  # integer or non-numeric field: a sampled design picks among the levels
    if dist == "log-uniform":
        _expect(interval is not None and interval[0] > 0, f"{where}.distribution", dist,
                "used with an interval of positive numbers (bounds, linspace or range with low > 0)")
    if "unit" in meta and all(_is_num(v) for v in values):
        values = [int(v) if meta.get("integer") and float(v).is_integer() else float(v) for v in values]
    if continuous_only:
        for v in checks:
            try:
                set_value(scenario, key, v, base_dir)
            except ScenarioError as exc:
                if str(exc).startswith(f"{key} = ") or "unknown key" in str(exc) or "index" in str(exc):
                    raise ScenarioError(f"{where} ({key}): {exc}") from None
    for k, v in enumerate(values):
        _expect(isinstance(v, (int, float, str, bool, list)), f"{where}.{kind}[{k}]", v,
                "a number, string, boolean or array as the key's TOML value would be")
        try:
            set_value(scenario, key, v, base_dir)
        except ScenarioError as exc:
            # an error about this key itself (type, bounds, unknown key) is final; one about another
            # field (rocket.propellant_mass < rocket.mass) may hold with the other axes' values, and
            # is left to the check of every point (sweeps.design.validate_points) before any run
            if str(exc).startswith(f"{key} = ") or "unknown key" in str(exc) or "index" in str(exc):
                raise ScenarioError(f"{where} ({key}): {exc}") from None
    if len({json.dumps(v, sort_keys=True) for v in values}) != len(values):
        raise ScenarioError(f"{where}.{kind} = {raw!r} is invalid: must not repeat a value")
    return Axis(key=key, values=tuple(_freeze(v) for v in values), spec=kind, interval=interval, unit=unit,
                distribution=dist, mean=float(spec["mean"]) if dist == "normal" else None,
                std=float(spec["std"]) if dist == "normal" else None)


def _thrust_axis(key: str, values: list, kind: str, where: str, base_dir: Path) -> Axis:
    _expect(key in THRUST_AXIS_KEYS, f"{where}.key", key, "thrust, thrust.case or thrust.eng for a thrust-profile axis")
    _expect(kind == "values", f"{where}.{kind}", values, "values = [...] for a thrust axis (paper case names or "
                                                          "numbers 1-4, or .eng file paths)")
    curves = []
    for k, v in enumerate(values):
        field_ = f"{where}.values[{k}]"
        is_file = isinstance(v, str) and v.lower().endswith(".eng")
        if key == "thrust.case" or (key == "thrust" and not is_file):
            _expect(_is_int(v) or isinstance(v, str), field_, v,
                    "a paper case: 1, 2, 3, 4, 'neutral', 'dual thrust', 'progressive', 'regressive' (or a .eng path)")
            try:
                curves.append(thrust_from_spec({"case": v}))
            except ScenarioError as exc:
                raise ScenarioError(f"{field_}: {exc}") from None
        else:
            _expect(isinstance(v, str) and v, field_, v, "a path to a RASP .eng file (relative to the sweep file)")
            path = Path(v) if Path(v).is_absolute() else base_dir / v
            if not path.is_file():
                raise ScenarioError(f"{field_} = {v!r} is invalid: must be an existing .eng file (looked for {path})")
            curves.append(thrust_from_spec({"eng": str(path)}))
    names = [c.name for c in curves]
    for k, n in enumerate(names):
        if n in names[:k]:
            # two .eng files with the same motor name, or one case given twice
            raise ScenarioError(f"{where}.values[{k}] = {values[k]!r} is invalid: gives the thrust profile {n!r} "
                                "a second time (each profile must appear once; rename the motor in its .eng header)")
    return Axis(key=key, values=tuple(names), spec=kind, curves=tuple(curves), unit="")


def _field_meta(scenario: Scenario, tokens: list) -> Mapping[str, Any]:
    """The dataclass field metadata (unit, bounds, integer) of a dotted key, {} if it has none."""
    obj: Any = scenario
    for tok in tokens[:-1]:
        if isinstance(tok, int):
            obj = obj[tok] if isinstance(obj, tuple) and tok < len(obj) else None
        else:
            obj = getattr(obj, tok, None)
    last = tokens[-1]
    if dataclasses.is_dataclass(obj) and isinstance(last, str):
        for f in dataclasses.fields(obj):
            if f.name == last:
                return f.metadata
    return {}


def _freeze(v):
    return tuple(_freeze(x) for x in v) if isinstance(v, list) else v


def _clean(v: float) -> float:
    """20 + 3 * 0.1 -> 20.3, not 20.300000000000004 (columns read as the numbers the user wrote)."""
    return float(f"{v:.12g}")
