"""Physical parameters of the rotor-bearing system, in SI, with validation.

The names are the ones users type (``--set mass=2``, ``-p mass:=2``), so this
module is the one place that knows each parameter's unit and allowed range.
Only ``speed`` is not in SI base units: it is in Hz, as in the paper's Table 1;
:attr:`RotorParams.omega` gives rad/s.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from .errors import ParameterError


class BearingModel(str, enum.Enum):
    """Short-bearing fluid-film model (paper Section 2.2)."""

    UNCAVITATED = "uncavitated"  # full 2-pi film, Eqs. (4)-(5)
    CAVITATED = "cavitated"  # pi-film with supply pressure, Eqs. (6)-(7)

    @classmethod
    def parse(cls, value: str | "BearingModel") -> "BearingModel":
        """Return the model named ``value`` or raise :class:`ParameterError`."""
        if isinstance(value, BearingModel):
            return value
        try:
            return cls(str(value).strip().lower())
        except ValueError:
            allowed = ", ".join(m.value for m in cls)
            raise ParameterError("bearing", f"unknown bearing model {value!r}; allowed: {allowed}") from None


@dataclass(frozen=True)
class ParamSpec:
    """Unit, meaning and allowed range of one parameter."""

    unit: str
    description: str
    check: Callable[[float], bool]
    allowed: str


def _positive(v: float) -> bool:
    return v > 0.0


def _non_negative(v: float) -> bool:
    return v >= 0.0


def _any(v: float) -> bool:
    return True


def _wall(v: float) -> bool:
    return 0.0 < v <= 1.0


#: Every physical parameter a user can set, with its unit and range.
PARAMETERS: dict[str, ParamSpec] = {
    "mass": ParamSpec("kg", "disc mass per bearing (the Table's m; the disc is 2m)", _positive, "> 0"),
    "stiffness": ParamSpec("N/m", "shaft flexural stiffness k", _positive, "> 0"),
    "unbalance": ParamSpec("m", "disc static unbalance u (eccentricity of the mass centre)", _non_negative, ">= 0"),
    "journal_radius": ParamSpec("m", "journal radius R", _positive, "> 0"),
    "bearing_length": ParamSpec("m", "bearing length L", _positive, "> 0"),
    "viscosity": ParamSpec("Pa s", "lubricant dynamic viscosity mu", _positive, "> 0"),
    "speed": ParamSpec("Hz", "shaft speed (omega / 2 pi)", _non_negative, ">= 0"),
    "clearance": ParamSpec("m", "radial bearing clearance c", _positive, "> 0"),
    "supply_pressure": ParamSpec("Pa", "oil supply pressure p0 (cavitated model only)", _non_negative, ">= 0"),
    "gravity": ParamSpec("m/s^2", "gravitational acceleration g (W = mass * gravity)", _any, "any finite value"),
    "wall_eccentricity": ParamSpec(
        "1", "eccentricity ratio at which the journal counts as touching the wall", _wall, "in (0, 1]"
    ),
    "initial.xc": ParamSpec("m", "initial disc centre x", _any, "any finite value"),
    "initial.vxc": ParamSpec("m/s", "initial disc centre x velocity", _any, "any finite value"),
    "initial.yc": ParamSpec("m", "initial disc centre y", _any, "any finite value"),
    "initial.vyc": ParamSpec("m/s", "initial disc centre y velocity", _any, "any finite value"),
    "initial.xj": ParamSpec("m", "initial journal centre x", _any, "any finite value"),
    "initial.yj": ParamSpec("m", "initial journal centre y", _any, "|(xj, yj)| < clearance"),
}

#: Parameters of a run that are not physical (integration settings).
RUN_SETTINGS: dict[str, ParamSpec] = {
    "dt": ParamSpec("s", "fixed RK4 step", _positive, "> 0"),
    "duration": ParamSpec("s", "simulated time", _positive, "> 0"),
}


#: Settings the simulator changes at run time that are not physical parameters.
RUNTIME_SETTINGS: dict[str, ParamSpec] = {
    "speed_ramp_rate": ParamSpec("Hz/s", "rate of runtime speed changes", _non_negative, ">= 0"),
}


def check_value(name: str, value: Any, specs: Mapping[str, ParamSpec] | None = None) -> float:
    """Convert ``value`` to float and check it against the range of ``name``.

    Raises
    ------
    ParameterError
        If the name is unknown, the value is not a finite number, or it is out
        of the allowed range.
    """
    specs = PARAMETERS if specs is None else specs
    spec = specs.get(name)
    if spec is None:
        raise ParameterError(name, f"unknown parameter; known: {', '.join(sorted(specs))}")
    if isinstance(value, bool):
        raise ParameterError(name, f"expected a number in {spec.unit}, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, f"expected a number in {spec.unit}, got {value!r}") from None
    if not math.isfinite(number):
        raise ParameterError(name, f"must be finite ({spec.allowed}), got {value!r}")
    if not spec.check(number):
        raise ParameterError(name, f"{number:g} {spec.unit} is out of range: must be {spec.allowed}")
    return number


@dataclass(frozen=True)
class InitialState:
    """Initial conditions (the Table's last six rows), SI.

    Parameters
    ----------
    xc, yc : float
        Disc centre position, m.
    vxc, vyc : float
        Disc centre velocity, m/s.
    xj, yj : float
        Journal centre position, m (the journal is massless: no velocity).
    """

    xc: float = 0.0
    vxc: float = 0.0
    yc: float = 0.0
    vyc: float = 0.0
    xj: float = 0.0
    yj: float = 0.0


@dataclass(frozen=True)
class RotorParams:
    """Jeffcott rotor on two short journal bearings (paper Section 2), SI.

    Parameters
    ----------
    mass : float
        Disc mass per bearing m, kg.
    stiffness : float
        Shaft stiffness k, N/m.
    unbalance : float
        Static unbalance u, m.
    journal_radius : float
        Journal radius R, m.
    bearing_length : float
        Bearing length L, m.
    viscosity : float
        Lubricant viscosity mu, Pa s.
    speed : float
        Shaft speed, Hz (omega = 2 pi speed).
    clearance : float
        Radial clearance c, m.
    supply_pressure : float
        Supply pressure p0, Pa (enters the cavitated model, Eq. (7)).
    gravity : float
        g, m/s^2; static load per bearing W = mass * gravity.
    initial : InitialState
        Initial conditions.
    wall_eccentricity : float
        Eccentricity ratio treated as wall contact; 1.0 (the wall itself) by
        default.  The paper has no such limit; a lower value is an option.
    """

    mass: float
    stiffness: float
    unbalance: float
    journal_radius: float
    bearing_length: float
    viscosity: float
    speed: float
    clearance: float
    supply_pressure: float = 0.0
    gravity: float = 9.81
    initial: InitialState = InitialState()
    wall_eccentricity: float = 1.0

    # -- derived quantities -------------------------------------------------
    @property
    def omega(self) -> float:
        """Shaft angular speed, rad/s."""
        return 2.0 * math.pi * self.speed

    @property
    def static_load(self) -> float:
        """Static load per bearing W = m g, N."""
        return self.mass * self.gravity

    @property
    def natural_frequency(self) -> float:
        """Natural frequency of the disc on rigid bearings sqrt(k/m)/(2 pi), Hz."""
        return math.sqrt(self.stiffness / self.mass) / (2.0 * math.pi)

    @property
    def bearing_coefficient(self) -> float:
        """mu R L (L/c)^2, the factor in front of Eqs. (4)-(7), N s."""
        return self.viscosity * self.journal_radius * self.bearing_length * (self.bearing_length / self.clearance) ** 2

    @property
    def supply_force(self) -> float:
        """The supply-pressure term 2 R L p0 of Eq. (7), N."""
        return 2.0 * self.journal_radius * self.bearing_length * self.supply_pressure

    # -- conversion ---------------------------------------------------------
    def to_flat(self) -> dict[str, float]:
        """All parameters as ``{name: value}`` with dotted names for ``initial``."""
        flat: dict[str, float] = {}
        for f in dataclasses.fields(self):
            if f.name == "initial":
                for g in dataclasses.fields(InitialState):
                    flat[f"initial.{g.name}"] = float(getattr(self.initial, g.name))
            else:
                flat[f.name] = float(getattr(self, f.name))
        return flat

    @classmethod
    def from_flat(cls, flat: Mapping[str, Any]) -> "RotorParams":
        """Build and validate from ``{name: value}`` (dotted ``initial.*``)."""
        values = {name: check_value(name, value) for name, value in flat.items()}
        missing = [n for n in PARAMETERS if n not in values and n not in _OPTIONAL]
        if missing:
            raise ParameterError(missing[0], "missing (no value from the case or the overrides)")
        init = InitialState(**{k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("initial.")})
        kwargs = {k: v for k, v in values.items() if not k.startswith("initial.")}
        params = cls(initial=init, **kwargs)
        params.validate()
        return params

    def replace(self, **changes: Any) -> "RotorParams":
        """Return a validated copy with ``changes`` (dotted names allowed via ``with_overrides``)."""
        return self.with_overrides(changes)

    def with_overrides(self, overrides: Mapping[str, Any]) -> "RotorParams":
        """Return a validated copy with ``overrides`` applied (dotted names allowed)."""
        flat = self.to_flat()
        for name, value in overrides.items():
            flat[name] = check_value(name, value)
        return RotorParams.from_flat(flat)

    def validate(self) -> None:
        """Check every field and the cross-field constraints.

        Raises
        ------
        ParameterError
            Naming the first offending field.
        """
        for name, value in self.to_flat().items():
            check_value(name, value)
        e0 = math.hypot(self.initial.xj, self.initial.yj)
        if e0 >= self.wall_eccentricity * self.clearance:
            raise ParameterError(
                "initial.yj",
                f"initial journal eccentricity |(xj, yj)| = {e0:g} m must be < clearance = {self.clearance:g} m"
                + ("" if self.wall_eccentricity == 1.0 else f" x wall_eccentricity = {self.wall_eccentricity:g}"),
            )


_OPTIONAL = {"supply_pressure", "gravity", "wall_eccentricity"} | {n for n in PARAMETERS if n.startswith("initial.")}


def parse_assignment(text: str) -> tuple[str, float]:
    """Parse ``NAME=VALUE`` (as given to ``--set``) into a checked pair.

    Raises
    ------
    ParameterError
        If the text has no ``=``, an empty name, an unknown name or a bad value.
    """
    if "=" not in text:
        raise ParameterError("--set", f"expected NAME=VALUE, got {text!r}")
    name, _, value = text.partition("=")
    name, value = name.strip(), value.strip()
    if not name or not value:
        raise ParameterError("--set", f"expected NAME=VALUE, got {text!r}")
    return name, check_value(name, value)


def flatten_mapping(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Flatten ``{"initial": {"xj": 1}}`` into ``{"initial.xj": 1}``."""
    flat: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten_mapping(value, prefix=f"{name}."))
        else:
            flat[name] = value
    return flat
