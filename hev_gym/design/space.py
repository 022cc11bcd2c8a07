"""The design space of the optimisation loop (Part II §3.2–§3.3): named parameters with
ranges, the normalisation (114) to [0, 1] and the data conditioner that turns a point of
[0, 1]^d into a buildable :class:`~hev_gym.components.vehicle.VehicleDesign`.

Parameters are addressed by the canonical dotted names of SPEC §2.12
(``"etm.outer_stator_radius_m"``). The gear ratios are the one exception: the thesis
optimises them as the first ratio plus (negative) gear ranges Δig,j (§13.5), so the space
offers ``gearbox.ratio_1`` (ig,1) and ``gearbox.ratio_step_2`` … ``gearbox.ratio_step_6``
(−Δig,j > 0); the group name ``gearbox.ratios`` selects all six.

Ranges: Part III gives no explicit table of ranges. Where it gives a bound (the 500 cc
single-cylinder lower limit of the engine, §4.1) we use it; everywhere else each range
brackets the three optimised vehicles of T16/T20/T24 and the common values of T14 with
physically sound limits, each documented in the parameter's ``note``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hev_gym.components.vehicle import VehicleDesign, load_vehicle
from hev_gym.core.checks import require_int, require_range, unknown_name_error

N_GEARS = 6
RATIO_FIRST = "gearbox.ratio_1"
RATIO_STEPS = tuple(f"gearbox.ratio_step_{j}" for j in range(2, N_GEARS + 1))
RATIO_NAMES = (RATIO_FIRST, *RATIO_STEPS)
"""Design-space names of the gearbox ratios: ig,1 and the gear ranges −Δig,j of §13.5."""
RATIO_GROUP = "gearbox.ratios"

MIN_TOP_GEAR_RATIO = 0.5
"""Smallest 6th-gear ratio ig,6 [-] the conditioner lets the steps reach. Production
six-speed boxes end at 0.6–0.85 (overdrive); 0.5 keeps every candidate above the gearbox's
validity floor (0.3) with margin while leaving the optimiser room below the thesis's 0.8."""


# --------------------------------------------------------------------------- parameter


@dataclass(frozen=True)
class DesignParameter:
    """One optimisation parameter p_optim,i with its range [p_min,i, p_max,i] of (114).

    Attributes:
        name: canonical dotted name (SPEC §2.12), or one of the gearbox ratio names
            (``gearbox.ratio_1``, ``gearbox.ratio_step_2`` … ``_6``).
        low: p_optim,min,i, the lower end of the range, in the unit of ``unit``.
        high: p_optim,max,i, the upper end of the range (> low).
        unit: unit of the value (SI except the thesis's cc, rpm, mm² and deg parameters,
            which carry their unit in their name).
        integer: the data conditioner rounds the value to a whole number (§3.3).
        thesis_symbol: the thesis's symbol, e.g. ``"Vcc,tot"``.
        note: where the range comes from.
    """

    name: str
    low: float
    high: float
    unit: str = ""
    integer: bool = False
    thesis_symbol: str = ""
    note: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"DesignParameter.name={self.name!r} must be a non-empty dotted name")
        if self.name not in _known_names():
            raise unknown_name_error("design parameter name", self.name, _known_names())
        for field in ("unit", "thesis_symbol", "note"):
            if not isinstance(getattr(self, field), str):
                raise ValueError(f"{self.name}: DesignParameter.{field}={getattr(self, field)!r} must be a string")
        if not isinstance(self.integer, (bool, np.bool_)):
            raise ValueError(f"{self.name}: DesignParameter.integer={self.integer!r} must be True or False")
        low = require_range(f"{self.name}: DesignParameter.low", self.low)
        high = require_range(f"{self.name}: DesignParameter.high", self.high, low, None, low_open=True,
                             unit=f"(must exceed low={low:g})")
        if self.integer:
            low = require_int(f"{self.name}: DesignParameter.low", low)
            high = require_int(f"{self.name}: DesignParameter.high", high)
        object.__setattr__(self, "low", float(low))
        object.__setattr__(self, "high", float(high))
        object.__setattr__(self, "integer", bool(self.integer))

    @property
    def span(self) -> float:
        """Return p_max − p_min, the denominator of (114)."""
        return self.high - self.low

    def with_range(self, low: float, high: float) -> DesignParameter:
        """Return a copy with another range (validated)."""
        return dataclasses.replace(self, low=low, high=high, note=f"user range [{low:g}, {high:g}]")


@functools.cache
def _known_names() -> frozenset[str]:
    return frozenset(VehicleDesign.parameter_names()) | frozenset(RATIO_NAMES)


# --------------------------------------------------------------------------- the thesis's parameters

_T = "T16/T20/T24"
PARAMETERS: dict[str, DesignParameter] = {
    p.name: p
    for p in (
        # Driver (§4.3)
        DesignParameter("driver.ka_per_s", 0.25, 6.0, "1/s", thesis_symbol="ka",
                        note=f"{_T}: 0.5 / 2.0 / 5.0 1/s"),
        DesignParameter("driver.kmax", 0.5, 1.0, "", thesis_symbol="kmax",
                        note=f"{_T}: 0.7 / 1.0 / 1.0; kmax ≤ 1 by (14)"),
        DesignParameter("driver.ksecu", 0.1, 1.5, "", thesis_symbol="ksecu",
                        note=f"{_T}: 1.0 / 0.59 / 0.18"),
        DesignParameter("driver.kturn_m", 3.0, 20.0, "m", thesis_symbol="kturn",
                        note=f"{_T}: 15 / 8 / 5 m"),
        DesignParameter("driver.kv_per_s", 0.5, 2.0, "1/s", thesis_symbol="kv",
                        note=f"{_T}: 0.75 / 1.0 / 1.3 1/s"),
        # ETM (§8, App. A)
        DesignParameter("etm.pole_pairs", 2, 8, "", integer=True, thesis_symbol="p",
                        note="T14 fixes p = 4; Part III §3.1 (2): too few poles give huge slots and "
                             "many turns, too many give thin slots; 2-8 covers traction PMSMs"),
        DesignParameter("etm.rotor_length_m", 0.15, 0.5, "m", thesis_symbol="lr",
                        note="T14: 400 mm; Part III §3.1 (3): too short lacks torque, too long "
                             "hampers cooling and shaft stiffness"),
        DesignParameter("etm.inner_rotor_radius_m", 0.032, 0.09, "m", thesis_symbol="Rir",
                        note=f"{_T}: 73 / 60 / 34 mm; above the 30 mm shaft with 2 mm of rotor iron"),
        DesignParameter("etm.magnet_thickness_m", 0.005, 0.04, "m", thesis_symbol="ePM",
                        note="T14: 30 mm; 5 mm is the thinnest sintered NdFeB arc in traction rotors"),
        DesignParameter("etm.outer_stator_radius_m", 0.12, 0.22, "m", thesis_symbol="Ros",
                        note=f"{_T}: 183 / 160 / 151 mm"),
        DesignParameter("etm.wire_section_mm2", 2.0, 25.0, "mm2", thesis_symbol="SCu",
                        note=f"{_T}: 7.45 / 12.0 / 16.7 mm²"),
        # Battery (§9)
        DesignParameter("battery.open_circuit_voltage_V", 200.0, 470.0, "V", thesis_symbol="Ubat,0",
                        note=f"{_T}: 390 / 380 / 240 V; the DC/DC duty window [0.2, 0.7] of (70) "
                             "at the 600 V bus allows [180, 480] V"),
        DesignParameter("battery.total_cell_capacity_Ah", 4000.0, 20000.0, "Ah", thesis_symbol="Qbat,0",
                        note=f"{_T}: 15.120 / 12.753 / 8.694 kAh (summed over all cells)"),
        DesignParameter("battery.soc_init", 0.3, 0.9, "", thesis_symbol="SOC(t0)",
                        note="inside the SOC window [0.2, 0.9] of the battery"),
        # Chassis (§5)
        DesignParameter("chassis.mass_kg", 1000.0, 1400.0, "kg", thesis_symbol="m (1200 kg)",
                        note="Part III §3.1 keeps 1200 kg; ±200 kg spans light to heavy GT bodies"),
        # ICE (§11, App. B)
        DesignParameter("ice.displacement_cc", 500.0, 5000.0, "cc", thesis_symbol="Vcc,tot",
                        note="500 cc: the lower limit the eco optimum reached (Part III §4.1); T24: "
                             "2862 cc; 5 l covers passenger-car HEV engines (T10 allows 8.2 l)"),
        DesignParameter("ice.ignition_deg", -30.0, 0.0, "deg", thesis_symbol="θs",
                        note=f"{_T}: −15 / −11 / −15°; 0-30° of spark advance"),
        DesignParameter("ice.intake_open_deg", 330.0, 390.0, "deg", thesis_symbol="θi,o",
                        note="T14: 360° ± 30° around the gas-exchange TDC"),
        DesignParameter("ice.intake_close_deg", 500.0, 600.0, "deg", thesis_symbol="θi,c",
                        note="T14: 540° (BDC), −40° … +60° (early to late closing)"),
        DesignParameter("ice.exhaust_open_deg", 110.0, 180.0, "deg", thesis_symbol="θe,o",
                        note="T14: 140°, 70° … 0° before BDC"),
        DesignParameter("ice.exhaust_close_deg", 330.0, 390.0, "deg", thesis_symbol="θe,c",
                        note="T14: 360° ± 30° around the gas-exchange TDC"),
        # Gearbox (§13)
        DesignParameter("gearbox.min_shift_rpm", 1200.0, 2900.0, "rpm", thesis_symbol="ωt,min",
                        note=f"{_T}: 1812 / 2289 / 2145 rpm; below the range of ωt,max so that every "
                             "candidate has ωt,min < ωt,max"),
        DesignParameter("gearbox.max_shift_rpm", 3000.0, 5500.0, "rpm", thesis_symbol="ωt,max",
                        note=f"{_T}: 3005 / 3704 / 4185 rpm; below the 6000 rpm engine limit"),
        DesignParameter(RATIO_FIRST, 2.8, 4.5, "", thesis_symbol="ig,1",
                        note=f"{_T}: 3.5; first gears of six-speed boxes are 3.3-4.7"),
        DesignParameter("gearbox.ratio_step_2", 0.6, 1.6, "", thesis_symbol="−Δig,2",
                        note=f"{_T}: 3.5 → 2.2 (1.3)"),
        DesignParameter("gearbox.ratio_step_3", 0.2, 0.9, "", thesis_symbol="−Δig,3",
                        note=f"{_T}: 2.2 → 1.7 (0.5)"),
        DesignParameter("gearbox.ratio_step_4", 0.15, 0.6, "", thesis_symbol="−Δig,4",
                        note=f"{_T}: 1.7 → 1.3 (0.4)"),
        DesignParameter("gearbox.ratio_step_5", 0.1, 0.5, "", thesis_symbol="−Δig,5",
                        note=f"{_T}: 1.3 → 1.05 / 1.0 (0.25 / 0.3)"),
        DesignParameter("gearbox.ratio_step_6", 0.05, 0.4, "", thesis_symbol="−Δig,6",
                        note=f"{_T}: 1.05 → 0.95 / 1.0 → 0.8 (0.1 / 0.2)"),
        # Differential (§14)
        DesignParameter("differential.ratio", 2.5, 5.5, "", thesis_symbol="idiff",
                        note=f"{_T}: 3.2 / 4.5 / 4.5"),
        DesignParameter("differential.lsd_transfer", 0.0, 0.4, "", thesis_symbol="tdiff",
                        note=f"{_T}: 29 / 6 / 10 %"),
        DesignParameter("differential.vectoring_gain_per_mm", 0.0, 3.0, "%/mm", thesis_symbol="kvec",
                        note="T14: 1.07 %/mm; 3 %/mm reaches the 40 % cap at 13 mm of rack travel"),
        # Brakes (§7)
        DesignParameter("brakes.front_disc_radius_m", 0.12, 0.25, "m", thesis_symbol="Rb,f",
                        note="T14: 200 mm; discs of 240-500 mm diameter"),
        DesignParameter("brakes.rear_to_front_radius", 0.3, 1.0, "", thesis_symbol="Rb,r/Rb,f",
                        note="T14: 1/2; rear discs are never larger than the front ones"),
        # Aerodynamics (§15)
        DesignParameter("aero.addon_lift_coefficient", -3.0, 0.0, "", thesis_symbol="Cz,add",
                        note="T14: −2.0; 0 (no wing effect) to −3 (high-downforce wing)"),
        DesignParameter("aero.lift_point_m", -1.0, 1.0, "m", thesis_symbol="xL",
                        note="T14: −0.05 m; within the 2.78 m wheelbase (axles at ±1.39 m)"),
        # PSD (§6.4)
        DesignParameter("psd.soc_ref", 0.4, 0.8, "", thesis_symbol="SOCref",
                        note="thesis: 0.6; inside the SOC window with a 0.1-0.2 margin"),
        DesignParameter("psd.kp", 0.0, 100.0, "", thesis_symbol="kP,psd",
                        note="module default 20; 0 (no SOC feedback) to 100"),
        DesignParameter("psd.adapt_period_s", 0.5, 10.0, "s", thesis_symbol="Δt",
                        note="module default 2 s; 10 s of the thesis's source [2] on long cycles"),
        # Fuel tank (§12)
        DesignParameter("fuel_tank.capacity_L", 20.0, 80.0, "L", thesis_symbol="Vφ,0",
                        note="bundled vehicles: 43.1 L; 20-80 L of passenger cars"),
    )
}
"""The thesis's optimisation parameters (SPEC §2.12) with their default ranges."""

THESIS125 = (
    "ice.displacement_cc",
    "gearbox.min_shift_rpm",
    "gearbox.max_shift_rpm",
    "etm.outer_stator_radius_m",
    "etm.inner_rotor_radius_m",
    "etm.wire_section_mm2",
)
"""The six parameters of (125)."""

PRESETS: dict[str, tuple[str, ...]] = {
    "thesis125": THESIS125,
    # (125) plus the battery (§9) and the driver (§4.3): the thesis's eco, neutral and sport
    # optima (T16/T20/T24) differ in Ubat,0, Qbat,0, ka, kmax, ksecu, kturn and kv, which (125)
    # does not list; their bounds are those of PARAMETERS (each note cites T16/T20/T24)
    "thesis125_battery_driver": (
        *THESIS125,
        "battery.open_circuit_voltage_V",
        "battery.total_cell_capacity_Ah",
        "driver.ka_per_s",
        "driver.kmax",
        "driver.ksecu",
        "driver.kturn_m",
        "driver.kv_per_s",
    ),
    "all": tuple(PARAMETERS),
}
"""Named parameter sets: ``thesis125`` is p_optim of (125); ``thesis125_battery_driver`` adds
the battery and driver parameters in which the thesis's optima differ; ``all`` every parameter
above."""

GROUPS: dict[str, tuple[str, ...]] = {RATIO_GROUP: RATIO_NAMES}
"""Names that stand for several parameters (the gear ratios)."""


# --------------------------------------------------------------------------- the space


class DesignSpace:
    """An ordered set of design parameters and the maps between [0, 1]^d and vehicles.

    Args:
        names: parameter names, presets (``thesis125``, ``all``) or groups
            (``gearbox.ratios``), as a sequence or one comma-separated string. An item
            ``NAME=LOW:HIGH`` sets the range (also for any numeric VehicleDesign field
            without a default range); a :class:`DesignParameter` is used as given.

    Raises:
        ValueError: an unknown name (the message names the nearest valid one), a name
            listed twice, an empty list, or a bad range.
    """

    def __init__(self, names: str | Sequence[str | DesignParameter]) -> None:
        items: list[str | DesignParameter]
        if isinstance(names, str):
            items = [s.strip() for s in names.split(",") if s.strip()]
        else:
            items = list(names)
        params: list[DesignParameter] = []
        for item in items:
            params.extend(_resolve(item))
        if not params:
            raise ValueError("the design space needs at least one parameter, e.g. 'thesis125'")
        seen: set[str] = set()
        for p in params:
            if p.name in seen:
                raise ValueError(f"design parameter {p.name!r} is listed twice")
            seen.add(p.name)
        self.parameters: tuple[DesignParameter, ...] = tuple(params)
        self.names: tuple[str, ...] = tuple(p.name for p in params)
        self.low = np.array([p.low for p in params])
        self.high = np.array([p.high for p in params])

    # -- basics ------------------------------------------------------------------------
    @property
    def dimension(self) -> int:
        """Return d, the number of parameters."""
        return len(self.parameters)

    def __len__(self) -> int:
        return self.dimension

    def __repr__(self) -> str:
        return f"DesignSpace({list(self.names)!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, DesignSpace) and self.parameters == other.parameters

    def __hash__(self) -> int:
        return hash(self.parameters)

    def describe(self) -> list[dict[str, Any]]:
        """Return one plain dict per parameter (name, low, high, unit, integer, symbol, note)."""
        return [dataclasses.asdict(p) for p in self.parameters]

    # -- (114) -------------------------------------------------------------------------
    def normalise(self, values: Mapping[str, float] | Sequence[float] | np.ndarray) -> np.ndarray:
        """Return p̃ = (p − p_min)/(p_max − p_min) of (114), clipped to [0, 1].

        ``values`` is a mapping by name or an array whose last axis has length d.
        """
        if isinstance(values, Mapping):
            missing = [n for n in self.names if n not in values]
            if missing:
                raise ValueError(f"normalise: missing values for {missing}")
            p = np.array([float(values[n]) for n in self.names])
        else:
            p = self._as_points("values", values)
        return np.clip((p - self.low) / (self.high - self.low), 0.0, 1.0)

    def denormalise(self, x01: Sequence[float] | np.ndarray) -> np.ndarray:
        """Return p = p_min + p̃·(p_max − p_min), the inverse of (114), for p̃ clipped to [0, 1].

        Continuous values: integers are rounded by :meth:`condition`.
        """
        x = np.clip(self._as_points("x01", x01), 0.0, 1.0)
        return self.low + x * (self.high - self.low)

    def condition(self, values: Sequence[float] | np.ndarray) -> np.ndarray:
        """Return values clipped to their ranges with integer parameters rounded (half up)."""
        p = np.clip(self._as_points("values", values), self.low, self.high)
        ints = np.array([q.integer for q in self.parameters])
        return np.where(ints, np.floor(p + 0.5), p)

    def _as_points(self, what: str, a: Sequence[float] | np.ndarray) -> np.ndarray:
        arr = np.asarray(a, dtype=float)
        if arr.ndim == 0 or arr.shape[-1] != self.dimension:
            raise ValueError(
                f"{what} has shape {arr.shape}; the design space {list(self.names)} needs a last "
                f"axis of length {self.dimension}"
            )
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{what}={arr.tolist()!r} contains NaN or inf")
        return arr

    # -- vehicles ----------------------------------------------------------------------
    def values_of(self, design: VehicleDesign) -> np.ndarray:
        """Return the design's value of every parameter (the ratio names from its gears)."""
        ratios = tuple(design.gearbox.ratios)
        out = []
        for n in self.names:
            if n == RATIO_FIRST:
                out.append(float(ratios[0]))
            elif n in RATIO_STEPS:
                j = RATIO_STEPS.index(n) + 1
                out.append(float(ratios[j - 1] - ratios[j]))
            else:
                out.append(float(design.get(n)))
        return np.array(out)

    def overrides(self, x01: Sequence[float] | np.ndarray, base: VehicleDesign) -> dict[str, Any]:
        """Return the dotted overrides of the point ``x01`` (plain, picklable values).

        The data conditioner (§3.3): p̃ is clipped to [0, 1] and denormalised by (114),
        integers are rounded, and the gear ratios are rebuilt from ig,1 and the gear
        ranges (§13.5) so that they always decrease; if the ranges would take ig,6 below
        :data:`MIN_TOP_GEAR_RATIO` they are all scaled down by the same factor. Ratio
        parameters outside the space keep the base design's values.
        """
        x = self._as_points("x01", x01)
        if x.ndim != 1:
            raise ValueError(f"x01 must be one point of shape ({self.dimension},), got {x.shape}")
        values = self.condition(self.denormalise(x))
        out: dict[str, Any] = {}
        ratio_parts: dict[str, float] = {}
        for p, v in zip(self.parameters, values, strict=True):
            if p.name in RATIO_NAMES:
                ratio_parts[p.name] = float(v)
            else:
                out[p.name] = _plain_value(p.name, v)
        if ratio_parts:
            out["gearbox.ratios"] = compose_ratios(base.gearbox.ratios, ratio_parts)
        return out

    def to_design(self, base: VehicleDesign, x01: Sequence[float] | np.ndarray) -> VehicleDesign:
        """Return the conditioned VehicleDesign of the point ``x01`` on ``base``.

        Raises:
            ValueError: the candidate cannot be built (e.g. Rir + ePM + eag ≥ Ros); the
                optimiser scores such a candidate as a failure.
        """
        return load_vehicle(base, **self.overrides(x01, base)).conditioned()

    def check_ranges(self, base: VehicleDesign) -> None:
        """Raise ValueError if an end of a range cannot be built on ``base`` by itself.

        Each end is applied alone (every other parameter at its base value); a range
        whose end leaves the parameter's validity domain for this vehicle is a bad range.
        Combinations of ends may still be unbuildable; those are scored failures.
        """
        for p in self.parameters:
            alone = DesignSpace([p])
            for end, label in ((0.0, "low"), (1.0, "high")):
                try:
                    alone.to_design(base, [end])
                except ValueError as e:
                    value = p.low if end == 0.0 else p.high
                    raise ValueError(
                        f"design parameter {p.name}: the {label} end of its range [{p.low:g}, "
                        f"{p.high:g}] ({value:g}) cannot be built on vehicle {base.name!r}: {e}"
                    ) from None


def compose_ratios(base_ratios: Iterable[float], parts: Mapping[str, float]) -> tuple[float, ...]:
    """Return the six gear ratios from ig,1 and the gear ranges −Δig,j (§13.5).

    ``parts`` holds any of :data:`RATIO_NAMES`; the others come from ``base_ratios``. The
    ranges are positive, so the ratios strictly decrease; if ig,6 would fall below
    :data:`MIN_TOP_GEAR_RATIO` every range is scaled by (ig,1 − ig,6,min)/ΣΔ.
    """
    r = [float(v) for v in base_ratios]
    if len(r) != N_GEARS:
        raise ValueError(f"gearbox.ratios needs {N_GEARS} ratios, got {len(r)}")
    first = float(parts.get(RATIO_FIRST, r[0]))
    steps = [float(parts.get(n, r[j] - r[j + 1])) for j, n in enumerate(RATIO_STEPS)]
    if any(s <= 0 for s in steps):
        raise ValueError(f"gear ranges must be > 0 so that the ratios decrease, got {steps}")
    total = sum(steps)
    room = first - MIN_TOP_GEAR_RATIO
    if total > room:
        if room <= 0:
            raise ValueError(f"{RATIO_FIRST}={first:g} must exceed {MIN_TOP_GEAR_RATIO:g}")
        steps = [s * room / total for s in steps]
    out = [first]
    for s in steps:
        out.append(out[-1] - s)
    return tuple(out)


def parameter_table() -> str:
    """Return the default parameters, their ranges and sources as an aligned text table."""
    lines = [f"{'name':<36}{'symbol':<12}{'low':>10}{'high':>10}  {'unit':<6} source of the range"]
    for p in PARAMETERS.values():
        lines.append(
            f"{p.name:<36}{p.thesis_symbol:<12}{p.low:>10g}{p.high:>10g}  {p.unit:<6} {p.note}"
        )
    lines.append("")
    for k, v in PRESETS.items():
        lines.append(f"preset {k}: {', '.join(v) if k != 'all' else 'every parameter above'}")
    lines.append(f"group {RATIO_GROUP}: {', '.join(RATIO_NAMES)}")
    return "\n".join(lines)


# --------------------------------------------------------------------------- helpers


def _resolve(item: str | DesignParameter) -> list[DesignParameter]:
    if isinstance(item, DesignParameter):
        return [item]
    if not isinstance(item, str):
        raise ValueError(f"design parameter {item!r} must be a name or a DesignParameter")
    name, sep, rng = item.partition("=")
    name = name.strip()
    if not sep:
        if name in PRESETS:
            return [PARAMETERS[n] for n in PRESETS[name]]
        if name in GROUPS:
            return [PARAMETERS[n] for n in GROUPS[name]]
        if name in PARAMETERS:
            return [PARAMETERS[name]]
        if name in _known_names() and _numeric_field(name):
            raise ValueError(
                f"design parameter {name!r} has no default range; give one as {name}=LOW:HIGH"
            )
        raise unknown_name_error(
            "design parameter", name, set(PARAMETERS) | set(PRESETS) | set(GROUPS)
        )
    low, high = _parse_range(name, rng)
    if name in PARAMETERS:
        return [PARAMETERS[name].with_range(low, high)]
    if name not in _known_names():
        raise unknown_name_error("design parameter", name, _known_names())
    tp = _numeric_field(name)
    if tp is None:
        raise ValueError(f"design parameter {name!r} is not a number and cannot be optimised")
    return [DesignParameter(name, low, high, integer=tp is int, note=f"user range [{low:g}, {high:g}]")]


def _parse_range(name: str, text: str) -> tuple[float, float]:
    lo, sep, hi = text.partition(":")
    try:
        if not sep:
            raise ValueError
        low, high = float(lo), float(hi)
    except ValueError:
        raise ValueError(f"design parameter {name}={text!r}: expected a range LOW:HIGH, e.g. {name}=1:2") from None
    if not (math.isfinite(low) and math.isfinite(high)) or not low < high:
        raise ValueError(f"design parameter {name}={text!r}: the range needs finite LOW < HIGH")
    return low, high


def _numeric_field(dotted: str) -> type | None:
    """Return float or int for a numeric parameter (by the default design's value), else None."""
    if dotted in RATIO_NAMES:
        return float
    value = _default_design().get(dotted)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return int if isinstance(value, int) else float


@functools.cache
def _default_design() -> VehicleDesign:
    return VehicleDesign()


def _plain_value(name: str, v: float) -> float | int:
    return int(v) if _numeric_field(name) is int else float(v)
