"""The MICLIC problem as data: one frozen dataclass per noun of docs/MODEL.md, gathered in `Scenario`.

Every numeric field carries its unit and its allowed range in the field metadata; `__post_init__`
coerces TOML integers to floats and rejects impossible values with a message naming the dotted
field, the value and the range (`ScenarioError`). Variants come from `dataclasses.replace` or
from dotted-key overrides (`miclic.overrides`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import ClassVar

from .errors import ScenarioError, check
from .thrust import ThrustCurve


def num(default, unit: str, *, gt=None, ge=None, le=None, lt=None, integer=False, doc=""):
    """A numeric dataclass field with its unit and bounds recorded in the metadata."""
    return field(default=default, metadata=dict(unit=unit, gt=gt, ge=ge, le=le, lt=lt, integer=integer, doc=doc))


def _bounds_text(meta) -> str:
    parts = []
    for key, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
        if meta.get(key) is not None:
            parts.append(f"{sym} {meta[key]:g}")
    kind = "an integer" if meta.get("integer") else "a finite number"
    unit = f" {meta['unit']}" if meta.get("unit") not in (None, "", "1") else ""
    return kind + (" " + " and ".join(parts) if parts else "") + unit


class _Validated:
    """Mixin: coerce and range-check every field declared with `num(...)`."""

    prefix: ClassVar[str] = ""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            meta = f.metadata
            if "unit" not in meta:
                continue
            name = f"{self.prefix}.{f.name}" if self.prefix else f.name
            value = getattr(self, f.name)
            allowed = _bounds_text(meta)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ScenarioError(f"{name} = {value!r} is invalid: must be {allowed}")
            if meta["integer"]:
                check(float(value).is_integer(), name, value, allowed)
                value = int(value)
            else:
                value = float(value)
            check(math.isfinite(value), name, value, allowed)
            for key, ok in (("gt", lambda v, b: v > b), ("ge", lambda v, b: v >= b),
                            ("lt", lambda v, b: v < b), ("le", lambda v, b: v <= b)):
                if meta[key] is not None:
                    check(ok(value, meta[key]), name, value, allowed)
            object.__setattr__(self, f.name, value)
        self.validate()

    def validate(self) -> None:
        """Checks that involve several fields; override where needed."""


@dataclass(frozen=True)
class Environment(_Validated):
    """Gravity, air and wind. `atmosphere = "isa"` takes the density from the ISA troposphere.

    The wind (docs/MODEL.md section 1) is the horizontal vector (wind, 0, crosswind) at the
    reference height, scaled with height y as (max(y, 1 m) / wind_reference_height)^p,
    p = wind_profile_exponent (0: uniform)."""

    prefix: ClassVar[str] = "environment"
    gravity: float = num(9.81, "m/s^2", ge=0.0, le=100.0, doc="gravitational acceleration along -y")
    air_density: float = num(1.225, "kg/m^3", ge=0.0, le=10.0, doc="air density (atmosphere = 'constant')")
    wind: float = num(0.0, "m/s", ge=-100.0, le=100.0, doc="steady horizontal wind w_x, + is a tailwind (+x)")
    crosswind: float = num(0.0, "m/s", ge=-100.0, le=100.0,
                           doc="steady cross-wind w_z, + blows towards +z (to the right looking downrange)")
    wind_reference_height: float = num(10.0, "m", gt=0.0, le=1000.0, doc="height h_ref at which the wind is given")
    wind_profile_exponent: float = num(0.0, "1", ge=0.0, le=1.0,
                                       doc="power-law exponent p of the wind profile (0 uniform, about 1/7 over open ground)")
    atmosphere: str = "constant"
    launch_altitude: float = num(0.0, "m", ge=-500.0, le=11000.0, doc="launch altitude for the ISA density")
    temperature_offset: float = num(0.0, "K", ge=-80.0, le=80.0, doc="ISA temperature offset")

    def validate(self):
        check(self.atmosphere in ("constant", "isa"), "environment.atmosphere", self.atmosphere, "'constant' or 'isa'")

    @property
    def density(self) -> float:
        """Air density used by the solvers, kg/m^3."""
        if self.atmosphere == "constant":
            return self.air_density
        t = 288.15 - 0.0065 * self.launch_altitude  # ISA temperature, K
        p = 101325.0 * (t / 288.15) ** 5.25588  # ISA pressure, Pa
        return p / (287.05287 * (t + self.temperature_offset))

    def wind_factor(self, y: float) -> float:
        """(max(y, 1 m) / h_ref)^p: the wind at height y m over the wind at the reference height, 1."""
        if self.wind_profile_exponent == 0.0:
            return 1.0
        return (max(y, 1.0) / self.wind_reference_height) ** self.wind_profile_exponent


@dataclass(frozen=True)
class Rocket(_Validated):
    """The towing rocket (body 0). Inertias are about the centre of mass; x_cg is from the base."""

    prefix: ClassVar[str] = "rocket"
    mass: float = num(60.0, "kg", gt=0.0, doc="launch mass including propellant")
    propellant_mass: float = num(15.0, "kg", gt=0.0, doc="propellant mass, spent exactly at burnout")
    diameter: float = num(0.13, "m", gt=0.0, le=5.0, doc="reference diameter")
    inertia: float = num(12.8, "kg m^2", gt=0.0, doc="pitch inertia at launch")
    inertia_burnout: float = num(9.6, "kg m^2", gt=0.0, doc="pitch inertia at burnout")
    x_cg: float = num(0.80, "m", ge=0.0, le=50.0, doc="base-to-centre-of-mass distance")
    length: float = num(2.0, "m", gt=0.0, le=100.0, doc="base-to-nose length L_R (the nose is a ground-contact point)")

    def validate(self):
        check(self.propellant_mass < self.mass, "rocket.propellant_mass", self.propellant_mass,
              f"< rocket.mass = {self.mass:g} kg")
        check(self.x_cg <= self.length, "rocket.x_cg", self.x_cg, f"<= rocket.length = {self.length:g} m (the centre of mass lies on the body)")


@dataclass(frozen=True)
class RocketAero(_Validated):
    """Rocket aerodynamic coefficients (per radian)."""

    prefix: ClassVar[str] = "rocket_aero"
    cd0: float = num(0.5, "1", ge=0.0, le=10.0, doc="zero-lift drag coefficient")
    cd2: float = num(2.0, "1/rad^2", ge=0.0, le=100.0, doc="induced drag coefficient")
    cla: float = num(2.0, "1/rad", ge=-100.0, le=100.0, doc="lift-curve slope")
    cma: float = num(7.7, "1/rad", ge=-100.0, le=100.0, doc="pitching moment slope (+ is unstable)")
    cmq: float = num(-50.0, "1", ge=-1000.0, le=1000.0, doc="pitch damping coefficient")


@dataclass(frozen=True)
class LineSection(_Validated):
    """One section of the line: length m, linear mass kg/m, diameter m, and whether it is the
    explosive section whose lay-down is reported (MODEL.md section 3). Checked by `Line`."""

    prefix: ClassVar[str] = "line.sections[]"
    length: float = num(100.0, "m", gt=0.0, le=10000.0)
    linear_mass: float = num(7.0, "kg/m", gt=0.0, le=1000.0)
    diameter: float = num(0.06, "m", ge=0.0, le=2.0)
    name: str = ""
    explosive: bool = False

    def validate(self):
        check(isinstance(self.explosive, bool), "line.sections[].explosive", self.explosive, "true or false")


PAYOUTS = ("continuous", "discrete")


@dataclass(frozen=True)
class Line(_Validated):
    """The line charge: sections in order from the rocket, cut into rigid segments."""

    prefix: ClassVar[str] = "line"
    sections: tuple[LineSection, ...] = (LineSection(100.0, 7.0, 0.06, "explosive", True), LineSection(50.0, 0.5, 0.02, "rope"))
    segment_length: float = num(1.0, "m", gt=0.0, le=100.0)
    cn: float = num(1.2, "1", ge=0.0, le=10.0, doc="cross-flow (normal) drag coefficient")
    ct: float = num(0.02, "1", ge=0.0, le=10.0, doc="skin-friction (tangential) coefficient")
    # how the line leaves the box (docs/MODEL.md 4): "continuous" (version 5, the paying-out piece)
    # or "discrete" (version 4: one whole segment at a time, with the pull-out force on the tail)
    payout: str = "continuous"

    MAX_SEGMENTS: ClassVar[int] = 5000

    def validate(self):
        check(self.payout in PAYOUTS, "line.payout", self.payout, " or ".join(repr(p) for p in PAYOUTS))
        sections = tuple(self.sections)
        object.__setattr__(self, "sections", sections)
        check(len(sections) >= 1, "line.sections", list(sections), "at least one section")
        total = 0
        for k, sec in enumerate(sections):
            if not isinstance(sec, LineSection):
                raise ScenarioError(f"line.sections[{k}] = {sec!r} is invalid: must be a table with length, linear_mass, diameter")
            ratio = sec.length / self.segment_length
            check(abs(ratio - round(ratio)) <= 1e-9 * max(1.0, ratio) and round(ratio) >= 1,
                  f"line.sections[{k}].length", sec.length,
                  f"a whole number (>= 1) of segments of line.segment_length = {self.segment_length:g} m")
            total += round(ratio)
        check(total <= self.MAX_SEGMENTS, "line.sections", f"{total} segments", f"at most {self.MAX_SEGMENTS} segments in all")
        marked = [k for k, sec in enumerate(sections) if sec.explosive]
        check(len(marked) <= 1, "line.sections", f"explosive = true on sections {marked}", "at most one explosive section")

    @property
    def explosive_index(self) -> int:
        """Index of the explosive section: the one marked `explosive`, else the first (MODEL.md 3)."""
        return next((k for k, sec in enumerate(self.sections) if sec.explosive), 0)

    @property
    def explosive_segments(self) -> tuple[int, int]:
        """(first, last) 1-based segment numbers of the explosive section."""
        first = 1
        for k, sec in enumerate(self.sections):
            n = round(sec.length / self.segment_length)
            if k == self.explosive_index:
                return first, first + n - 1
            first += n
        raise AssertionError("unreachable: explosive_index is a valid section")

    @property
    def n_segments(self) -> int:
        return sum(round(s.length / self.segment_length) for s in self.sections)

    def segment_properties(self):
        """Per segment, from the rocket: (linear mass kg/m, diameter m) lists."""
        lam, dia = [], []
        for sec in self.sections:
            n = round(sec.length / self.segment_length)
            lam += [sec.linear_mass] * n
            dia += [sec.diameter] * n
        return lam, dia

    @property
    def total_length(self) -> float:
        """m"""
        return self.n_segments * self.segment_length

    @property
    def total_mass(self) -> float:
        """kg"""
        return sum(s.length * s.linear_mass for s in self.sections)


GROUND_MODELS = ("linear", "hunt_crossley")


@dataclass(frozen=True)
class Ground(_Validated):
    """Penalty ground contact at every segment output point and at the rocket's base and nose
    (MODEL.md 3). Stiffness and damping are per metre of line at a segment point (k_g l_s, c_g l_s
    there) and per point at the rocket's. `model`: "linear" (k delta + c delta_dot, version 5's
    law, the default) or "hunt_crossley" (k delta (1 + 3/2 alpha delta_dot): a landing point
    hardly bounces; docs/MODEL.md 15.1)."""

    prefix: ClassVar[str] = "ground"
    enabled: bool = True
    model: str = "linear"
    stiffness: float = num(1e4, "N/m", ge=0.0, doc="k_g: per metre of line at a segment point (N/m per m), per point at the rocket")
    damping: float = num(50.0, "N s/m", ge=0.0, doc="c_g of the linear law (per metre of line at a segment point)")
    hunt_crossley_alpha: float = num(2.0, "s/m", gt=0.0, le=100.0,
                                     doc="alpha of the Hunt-Crossley law: restitution about 1 - alpha v at small v")
    friction: float = num(0.4, "1", ge=0.0, le=10.0, doc="Coulomb friction coefficient")
    friction_velocity: float = num(0.1, "m/s", gt=0.0, doc="tanh regularisation velocity")

    def validate(self):
        check(isinstance(self.enabled, bool), "ground.enabled", self.enabled, "true or false")
        check(self.model in GROUND_MODELS, "ground.model", self.model, " or ".join(repr(m) for m in GROUND_MODELS))

    @property
    def hunt_crossley(self) -> bool:
        return self.model == "hunt_crossley"


@dataclass(frozen=True)
class PullOut(_Validated):
    """Pull-out resistance F = -(T_0 tanh(|v|/v_f)/|v| + beta lambda_next |v|) v on the tail
    (MODEL.md section 4). beta < 1/2 creates energy (the ledger shows how much)."""

    prefix: ClassVar[str] = "pullout"
    beta: float = num(0.5, "1", ge=0.0, le=10.0, doc="pick-up factor (1/2 loss-free, 1 plastic; < 1/2 creates energy)")
    static_force: float = num(0.0, "N", ge=0.0, le=1e6, doc="static pull-out force T_0 (tie-downs, friction)")


ARREST_MODELS = ("rope", "brake", "none")


@dataclass(frozen=True)
class Arrest(_Validated):
    """The arrest from the tail to the box, active once the line is fully out (MODEL.md section 4):
    "rope", the tension-only hysteretic rope (loading T = k_a s, unloading with k_a / e_a);
    "brake", an energy absorber (elastic k_a up to brake_force, then paying out at that force over
    brake_length, giving back only its elastic part); "none"."""

    prefix: ClassVar[str] = "arrest"
    model: str = "rope"
    stiffness: float = num(5e3, "N/m", ge=0.0, le=1e9, doc="loading stiffness k_a")
    energy_return: float = num(0.5, "1", gt=0.0, le=1.0, doc="e_a: fraction of the stored energy given back on unloading (1: elastic)")
    slack_length: float = num(0.0, "m", ge=0.0, le=10000.0, doc="L_slack: tail distance from P at which the rope goes taut")
    break_load: float = num(0.0, "N", ge=0.0, doc="the rope breaks when its tension exceeds this; 0: never")
    brake_force: float = num(20e3, "N", ge=0.0, le=1e7, doc="model 'brake': the tension at which it pays out")
    brake_length: float = num(10.0, "m", ge=0.0, le=1000.0, doc="model 'brake': the length it can pay out")

    def validate(self):
        if self.model == "elastic":
            raise ScenarioError("arrest.model = 'elastic' is invalid: model version 3 replaced the elastic link with "
                                "the hysteretic rope: use 'rope' (energy_return = 1 makes it elastic) or 'none'")
        check(self.model in ARREST_MODELS, "arrest.model", self.model, " or ".join(repr(m) for m in ARREST_MODELS))
        if self.model == "brake":
            check(self.brake_force > 0.0, "arrest.brake_force", self.brake_force, "a finite number > 0 N with model 'brake'")
            check(self.stiffness > 0.0, "arrest.stiffness", self.stiffness, "a finite number > 0 N/m with model 'brake'")


@dataclass(frozen=True)
class Launch(_Validated):
    """Launch at the box exit: base at P, the axis at the elevation above the horizontal and the
    azimuth from the lane (+x, positive towards +z: to the right), speed along the axis."""

    prefix: ClassVar[str] = "launch"
    elevation_deg: float = num(35.0, "deg", gt=0.0, lt=90.0)
    speed: float = num(5.0, "m/s", ge=0.0, le=1000.0)
    azimuth_deg: float = num(0.0, "deg", ge=-180.0, le=180.0, doc="launcher azimuth psi from +x, + towards +z (right)")


@dataclass(frozen=True)
class Chain(_Validated):
    """The start of the pinned validation chain (kind = "pinned_chain", docs/MODEL.md 10 and 13):
    every rod along one axis in the x-y plane, at initial_angle_deg from the downward vertical
    (90: along +x, the paper's chain), the whole straight line turning about the vertical
    through the pin at turn_rate (rad/s, + anticlockwise seen from above, i.e. about +y)."""

    prefix: ClassVar[str] = "chain"
    initial_angle_deg: float = num(90.0, "deg", ge=0.0, le=180.0, doc="rod angle from the downward vertical (90: along +x)")
    turn_rate: float = num(0.0, "rad/s", ge=-100.0, le=100.0, doc="initial rate of turn about +y of the straight chain")


END_MODES = ("impact", "rest", "landed")


@dataclass(frozen=True)
class Integration(_Validated):
    """Fixed-step RK4 settings."""

    prefix: ClassVar[str] = "integration"
    dt: float = num(1e-3, "s", ge=1e-6, le=1e-2, doc="fixed step")
    t_max: float = num(30.0, "s", gt=0.0, le=1000.0, doc="end time if the run has not ended before")
    impact_after: float = num(0.2, "s", ge=0.0, doc="ground impact counts only after this time")
    end: str = "impact"
    rest_energy: float = num(1.0, "J", gt=0.0, le=1e9, doc="end = 'rest': total kinetic energy below which the line lies still")
    landed_height: float = num(1.0, "m", gt=0.0, le=10.0,
                               doc="end = 'landed': every point of the explosive section at most this high (default: "
                                   "one default segment, the tallest 'tent' two rigid 1 m segments can stand; "
                                   "docs/MODEL.md 15.3)")
    landed_speed: float = num(0.05, "m/s", gt=0.0, le=100.0,
                              doc="end = 'landed': ... and slower than this")
    landed_hold: float = num(0.5, "s", gt=0.0, le=100.0,
                             doc="end = 'landed': ... at every grid point for this long (a turnaround is no landing)")
    detonation_delay: float = num(0.0, "s", ge=0.0, le=100.0,
                                  doc="end = 'landed': the run goes on this long after the hold")
    contact_substeps: int = num(1, "1", ge=1, le=64, integer=True,
                                doc="TMM: a step dt split into up to this many equal substeps (a power of 2) while a "
                                    "ground contact is fast (1: off; docs/TMM.md, 'Contact substeps')")
    contact_rate: float = num(0.2, "1", gt=0.0, le=2.0,
                              doc="TMM contact substeps: the largest |lambda| h of a ground contact a substep takes")

    def validate(self):
        check(self.end in END_MODES, "integration.end", self.end, " or ".join(repr(m) for m in END_MODES))
        n = self.contact_substeps
        check(n & (n - 1) == 0, "integration.contact_substeps", n, "a power of 2 from 1 to 64")


@dataclass(frozen=True)
class Outputs(_Validated):
    """What the solvers record besides the summary."""

    prefix: ClassVar[str] = "outputs"
    history_every: int = num(10, "steps", ge=1, le=100000, integer=True)
    phi_segments: tuple[int, ...] = ()

    def validate(self):
        segs = tuple(self.phi_segments)
        for k, s in enumerate(segs):
            check(isinstance(s, int) and not isinstance(s, bool) and s >= 1, f"outputs.phi_segments[{k}]", s,
                  "a segment number >= 1")
        object.__setattr__(self, "phi_segments", segs)


KINDS = ("miclic", "pinned_chain")


@dataclass(frozen=True)
class Scenario:
    """A whole simulation case.

    kind = "miclic": the rocket tows the line out of the box (docs/MODEL.md sections 2-5).
    kind = "pinned_chain": the validation chain of docs/MODEL.md section 10: every segment deployed
    along +x at rest, the first end pinned at P; rocket, thrust, pull-out and arrest are unused.
    """

    name: str = "scenario"
    kind: str = "miclic"
    environment: Environment = Environment()
    rocket: Rocket = Rocket()
    rocket_aero: RocketAero = RocketAero()
    thrust: ThrustCurve = field(default_factory=lambda: ThrustCurve.paper_case(1))
    line: Line = Line()
    ground: Ground = Ground()
    pullout: PullOut = PullOut()
    arrest: Arrest = Arrest()
    launch: Launch = Launch()
    chain: Chain = Chain()
    integration: Integration = Integration()
    outputs: Outputs = Outputs()

    def __post_init__(self):
        check(self.kind in KINDS, "kind", self.kind, " or ".join(repr(k) for k in KINDS))
        n = self.line.n_segments
        for k, s in enumerate(self.outputs.phi_segments):
            check(s <= n, f"outputs.phi_segments[{k}]", s, f"a segment number between 1 and {n}")
        check(self.integration.t_max >= self.integration.dt, "integration.t_max", self.integration.t_max,
              f">= integration.dt = {self.integration.dt:g} s")
        samples = self.integration.t_max / self.integration.dt / self.outputs.history_every
        check(samples <= 2_000_000, "outputs.history_every", self.outputs.history_every,
              f"large enough for at most 2e6 history samples (t_max/dt = {self.integration.t_max / self.integration.dt:.0f} steps)")

    @property
    def cross_range(self) -> bool:
        """True when something takes the flight out of the vertical plane (docs/MODEL.md, version 4):
        a cross-wind or a launch azimuth (kind miclic), a turning start (the pinned chain). Without
        it every z-quantity is 0 and a solver may take its planar path."""
        if self.kind == "pinned_chain":
            return self.chain.turn_rate != 0.0
        return self.environment.crosswind != 0.0 or self.launch.azimuth_deg != 0.0

    @property
    def effective_exhaust_velocity(self) -> float:
        """c_eff = total impulse / propellant mass, m/s (docs/MODEL.md section 2)."""
        return self.thrust.total_impulse_Ns / self.rocket.propellant_mass
