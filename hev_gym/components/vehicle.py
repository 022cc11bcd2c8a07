"""The whole vehicle: every design parameter (VehicleDesign), TOML files, the data
conditioner (Part II §3.3) and the mass budget.

A :class:`VehicleDesign` is a tree of frozen component designs, one per thesis
subsystem. Dotted names (``"etm.outer_stator_radius_m"``) address any leaf; they are
the TOML keys (``[etm] outer_stator_radius_m = 0.16``), the ``--set`` names of the CLI
and the keyword names of :func:`load_vehicle`.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.resources
import math
import tomllib
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hev_gym.components.aero import AeroDesign
from hev_gym.components.battery import BatteryDesign
from hev_gym.components.brakes import BrakesDesign
from hev_gym.components.differential import DifferentialDesign
from hev_gym.components.driver import DriverDesign
from hev_gym.components.etm import ETM, ETMDesign
from hev_gym.components.fuel_tank import FuelTankDesign
from hev_gym.components.gearbox import GearboxDesign
from hev_gym.components.ice import ICE, ICEDesign
from hev_gym.components.power_electronics import PowerElectronicsDesign
from hev_gym.components.psd import PsdDesign
from hev_gym.components.tire import TireDesign
from hev_gym.core.checks import require_range, unknown_name_error
from hev_gym.core.constants import RPM_TO_RAD_S
from hev_gym.core.deprecation import warn_renamed

REFERENCE_CHASSIS_MASS_KG = 1200.0
"""mref of (17): the chassis mass for which the reference suspension stiffnesses hold."""


@dataclass(frozen=True)
class ChassisDesign:
    """The rolling chassis without powertrain (§5, Part III §3.1).

    Body dimensions are those of a BMW 6-series E63 (the body the thesis animated):
    wheelbase 2.780 m, tracks 1.558 / 1.582 m (manufacturer data). The CG height and the
    50/50 static weight split are typical for a front-engined GT of that size (the
    thesis is silent).

    Attributes:
        mass_kg: chassis mass [kg] without the powertrain components (thesis: 1200 kg).
        wheelbase_m: L [m].
        track_front_m, track_rear_m: wv [m].
        cg_height_m: h [m], height of the centre of mass above the road.
        front_weight_fraction: c/L [-], static share of the weight on the front axle.
        yaw_radius_of_gyration_m: k_z [m]; Iz = m·k_z² (≈ 0.5·sqrt(L·length) rule of thumb).
        suspension_stiffness_front_N_m, suspension_stiffness_rear_N_m: Kref,i [N/m] per corner
            at mref = 1200 kg, scaled by (17) with the actual mass.
        suspension_damping_front_Ns_m, suspension_damping_rear_Ns_m: per corner [N·s/m].
        antiroll_front_Nm_rad, antiroll_rear_Nm_rad: anti-roll bar stiffness [N·m/rad] at mref.
        rack_limit_m: |Δrp| limit [m] (Part II §3.5: 7.5 cm).
        steering_ratio_rad_per_m: road-wheel angle per rack travel [rad/m]
            (0.075 m of rack ↔ about 35° of road wheel).
    """

    mass_kg: float = REFERENCE_CHASSIS_MASS_KG
    wheelbase_m: float = 2.780
    track_front_m: float = 1.558
    track_rear_m: float = 1.582
    cg_height_m: float = 0.52
    front_weight_fraction: float = 0.50
    yaw_radius_of_gyration_m: float = 1.30
    suspension_stiffness_front_N_m: float = 30000.0
    suspension_stiffness_rear_N_m: float = 32000.0
    suspension_damping_front_Ns_m: float = 3000.0
    suspension_damping_rear_Ns_m: float = 3200.0
    antiroll_front_Nm_rad: float = 40000.0
    antiroll_rear_Nm_rad: float = 25000.0
    rack_limit_m: float = 0.075
    steering_ratio_rad_per_m: float = 8.1

    def __post_init__(self) -> None:
        require_range("chassis.mass_kg", self.mass_kg, 300.0, 5000.0, unit="kg")
        require_range("chassis.wheelbase_m", self.wheelbase_m, 1.5, 5.0, unit="m")
        require_range("chassis.track_front_m", self.track_front_m, 0.8, 2.5, unit="m")
        require_range("chassis.track_rear_m", self.track_rear_m, 0.8, 2.5, unit="m")
        require_range("chassis.cg_height_m", self.cg_height_m, 0.1, 1.5, unit="m")
        require_range("chassis.front_weight_fraction", self.front_weight_fraction, 0.2, 0.8)
        require_range("chassis.yaw_radius_of_gyration_m", self.yaw_radius_of_gyration_m, 0.3, 3.0)
        for name in (
            "suspension_stiffness_front_N_m",
            "suspension_stiffness_rear_N_m",
            "suspension_damping_front_Ns_m",
            "suspension_damping_rear_Ns_m",
            "antiroll_front_Nm_rad",
            "antiroll_rear_Nm_rad",
        ):
            require_range(f"chassis.{name}", getattr(self, name), 0.0, 1e7, low_open=True)
        require_range("chassis.rack_limit_m", self.rack_limit_m, 0.01, 0.2, unit="m")
        require_range("chassis.steering_ratio_rad_per_m", self.steering_ratio_rad_per_m, 1.0, 50.0)


@dataclass(frozen=True)
class VehicleDesign:
    """Every design parameter of the thesis vehicle, grouped by component.

    Each group is the frozen design dataclass of one component module; its fields are
    the dotted names ``group.field`` (SPEC §2.12).
    """

    name: str = "custom"
    chassis: ChassisDesign = field(default_factory=ChassisDesign)
    driver: DriverDesign = field(default_factory=DriverDesign)
    psd: PsdDesign = field(default_factory=PsdDesign)
    ice: ICEDesign = field(default_factory=ICEDesign)
    etm: ETMDesign = field(default_factory=ETMDesign)
    battery: BatteryDesign = field(default_factory=BatteryDesign)
    power_electronics: PowerElectronicsDesign = field(default_factory=PowerElectronicsDesign)
    gearbox: GearboxDesign = field(default_factory=GearboxDesign)
    differential: DifferentialDesign = field(default_factory=DifferentialDesign)
    brakes: BrakesDesign = field(default_factory=BrakesDesign)
    aero: AeroDesign = field(default_factory=AeroDesign)
    tire: TireDesign = field(default_factory=TireDesign)
    fuel_tank: FuelTankDesign = field(default_factory=FuelTankDesign)

    def __post_init__(self) -> None:
        # cross-component constraint: the DC/DC duty ratio (70) must stay in [0.2, 0.7]
        self.power_electronics.validate_battery_voltage(self.battery.open_circuit_voltage_V)

    # -- dotted names -------------------------------------------------------------
    @classmethod
    def parameter_names(cls) -> list[str]:
        """Return every dotted parameter name, e.g. ``"etm.pole_pairs"``."""
        return sorted(_leaf_names(cls))

    def get(self, dotted: str) -> Any:
        """Return the value of one dotted parameter."""
        dotted = _current_name(dotted)
        _check_name(dotted)
        obj: Any = self
        for part in dotted.split("."):
            obj = getattr(obj, part)
        return obj

    def replace(self, **dotted: Any) -> VehicleDesign:
        """Return a copy with dotted parameters replaced (``etm__pole_pairs`` works too)."""
        flat = {_current_name(k.replace("__", ".")): v for k, v in dotted.items()}
        for k in flat:
            _check_name(k)
        return _replace_nested(self, flat, prefix="")

    def to_dict(self) -> dict[str, Any]:
        """Return the design as nested plain dicts (the TOML layout)."""
        return _to_plain(self)

    def to_toml(self) -> str:
        """Return the design as TOML text that :func:`load_vehicle` reads back exactly."""
        return dump_toml(self.to_dict())

    def save(self, path: str | Path) -> Path:
        """Write the design to a TOML file and return its path."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(self.to_toml())
        return p

    def conditioned(self) -> VehicleDesign:
        """Return the buildable design of the data conditioner (Part II §3.3).

        Continuous values become buildable ones: the pole-pair count is rounded; the
        battery's summed cell capacity Qbat,0 is snapped to the whole number of cells
        (ncell = n_series·n_parallel, §9.5); the gearbox's idle and over-speed guards are
        copied from the engine; gear ratios are kept as given. The cylinder
        count (T10) and the turns per coil ((133)) are derived properties of their
        components and need no rounding here.
        """
        bat = self.battery
        snapped_Ah = bat.n_cells * bat.cell.capacity_Ah
        return self.replace(
            **{
                "etm.pole_pairs": int(round(self.etm.pole_pairs)),
                "battery.total_cell_capacity_Ah": snapped_Ah,
                # the shift schedule's speed guards are the engine's own limits
                "gearbox.idle_rpm": self.ice.idle_rpm,
                "gearbox.max_ice_rpm": self.ice.max_rpm,
            }
        )

    def build(self) -> Vehicle:
        """Return the runtime vehicle (components built, maps computed; cached)."""
        return _build_vehicle(self.conditioned())


@dataclass(frozen=True)
class MassBudget:
    """Vehicle mass by subsystem [kg] (Fig. 84/91/98), fuel at the tank's initial fill."""

    chassis: float
    ice: float
    gearbox: float
    differential: float
    etm: float
    battery: float
    fuel: float
    brakes: float

    @property
    def total(self) -> float:
        """Return the total vehicle mass [kg]."""
        return (
            self.chassis + self.ice + self.gearbox + self.differential + self.etm
            + self.battery + self.fuel + self.brakes
        )

    def as_dict(self) -> dict[str, float]:
        """Return the budget with its total, keyed as in SPEC §6 ``info --json``."""
        d = dataclasses.asdict(self)
        return {"total": self.total, **d}


class Vehicle:
    """A built vehicle: every component's runtime object plus the mass budget."""

    def __init__(self, design: VehicleDesign) -> None:
        self.design = design
        self.ice = design.ice.build()
        self.gearbox = design.gearbox.build()
        # (50): the motor's top speed is the engine's top speed through the 6th gear
        max_shaft_speed = design.ice.max_rpm * RPM_TO_RAD_S / min(design.gearbox.ratios)
        self.power_electronics = design.power_electronics.build()
        self.etm = design.etm.build(
            max_shaft_speed_rad_s=max_shaft_speed,
            bus_voltage_V=design.power_electronics.bus_voltage_V,
        )
        self.battery = design.battery.build()
        self.differential = design.differential.build()
        self.brakes = design.brakes.build()
        self.aero = design.aero.build()
        self.tire = design.tire.build()
        self.fuel_tank = design.fuel_tank.build()
        self.mass_budget = MassBudget(
            chassis=design.chassis.mass_kg,
            ice=self.ice.mass_kg,
            gearbox=self.gearbox.mass_kg(float(self.ice.summary()["max_torque_Nm"])),
            differential=design.differential.mass_kg,
            etm=self.etm.mass_kg,
            battery=design.battery.mass_kg,
            fuel=self.fuel_tank.initial_mass_kg,
            brakes=design.brakes.total_mass_kg,
        )

    @property
    def name(self) -> str:
        """Return the vehicle's name."""
        return self.design.name

    @property
    def mass_kg(self) -> float:
        """Return the total mass with the initial fuel load [kg]."""
        return self.mass_budget.total

    @property
    def mass_without_fuel_kg(self) -> float:
        """Return the total mass with an empty tank [kg]."""
        return self.mass_budget.total - self.mass_budget.fuel

    @property
    def wheel_radius_m(self) -> float:
        """Return the wheel radius used for the powertrain kinematics [m]."""
        return self.design.tire.radius_m

    def suspension_scale(self) -> float:
        """Return m/mref of (17), the factor applied to the reference stiffnesses."""
        return self.mass_kg / REFERENCE_CHASSIS_MASS_KG

    @property
    def engine(self) -> ICE:
        """Deprecated spelling of :attr:`ice`."""
        warn_renamed("Vehicle.engine", "Vehicle.ice")
        return self.ice

    @property
    def motor(self) -> ETM:
        """Deprecated spelling of :attr:`etm`."""
        warn_renamed("Vehicle.motor", "Vehicle.etm")
        return self.etm

    def info(self) -> dict[str, Any]:
        """Return the ``hev-gym info --json`` object (keys fixed by SPEC §6)."""
        ice = self.ice.summary()
        etm = self.etm.summary()
        bat = self.design.battery
        return {
            "vehicle": self.name,
            "ice": {
                k: ice[k]
                for k in (
                    "displacement_cc", "n_cyl", "max_torque_Nm", "max_torque_rpm",
                    "max_power_kW", "max_power_rpm", "max_pmi_bar", "max_pme_bar",
                    "max_indicated_efficiency", "mass_kg",
                )
            } | {"full_load": self.ice.full_load_curve()},
            "etm": {
                k: etm[k]
                for k in (
                    "max_torque_Nm", "base_speed_rpm", "max_power_kW",
                    "turns_per_coil", "n_coils", "mass_kg",
                )
            },
            "battery": {
                "n_series": bat.n_series,
                "n_parallel": bat.n_parallel,
                "n_cells": bat.n_cells,
                "voltage_V": bat.nominal_voltage_V,
                "energy_kWh": bat.energy_J / 3.6e6,
                "mass_kg": bat.mass_kg,
            },
            "mass_kg": self.mass_budget.as_dict(),
        }


@functools.lru_cache(maxsize=64)
def _build_vehicle(design: VehicleDesign) -> Vehicle:
    return Vehicle(design)


# -- loading ------------------------------------------------------------------------

BUNDLED_VEHICLES = ("thesis_example", "table12", "thesis_eco", "thesis_neutral", "thesis_sport")


def bundled_vehicle_path(name: str) -> Path:
    """Return the path of a bundled vehicle TOML file."""
    if name not in BUNDLED_VEHICLES:
        raise unknown_name_error("vehicle", name, BUNDLED_VEHICLES)
    return Path(str(importlib.resources.files("hev_gym") / "vehicles" / f"{name}.toml"))


def load_vehicle(vehicle: str | Path | VehicleDesign = "thesis_neutral", **overrides: Any) -> VehicleDesign:
    """Return a VehicleDesign from a bundled name, a TOML path or a design, with overrides.

    Overrides use dotted names: ``load_vehicle("thesis_eco", **{"etm.pole_pairs": 5})``
    or the keyword-friendly ``etm__pole_pairs=5``.
    """
    if isinstance(vehicle, VehicleDesign):
        design = vehicle
    else:
        s = str(vehicle)
        if s in BUNDLED_VEHICLES:
            design = design_from_toml(bundled_vehicle_path(s), name=s)
        elif s.endswith(".toml") or Path(s).exists():
            design = design_from_toml(Path(s))
        else:
            raise unknown_name_error("vehicle", s, BUNDLED_VEHICLES)
    return design.replace(**overrides) if overrides else design


def design_from_toml(path: str | Path, name: str | None = None) -> VehicleDesign:
    """Return the VehicleDesign of a TOML file; errors name the file (and line)."""
    p = Path(path)
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise ValueError(f"{p}: vehicle file not found") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{p}: invalid TOML: {e}") from None
    data.setdefault("name", name or p.stem)
    try:
        return design_from_dict(data)
    except ValueError as e:
        raise ValueError(f"{p}: {e}") from None


def design_from_dict(data: dict[str, Any]) -> VehicleDesign:
    """Return a VehicleDesign from nested dicts (TOML layout); unknown keys are errors."""
    return _from_plain(VehicleDesign, _renamed_in_layout(data), prefix="")


# -- helpers ------------------------------------------------------------------------


def _is_dataclass_type(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


@functools.cache
def _field_types(cls: type) -> dict[str, Any]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


@functools.cache
def _leaf_names(cls: type, prefix: str = "") -> frozenset[str]:
    names = set()
    for fname, tp in _field_types(cls).items():
        if not prefix and fname == "name":
            continue
        dotted = f"{prefix}{fname}"
        if _is_dataclass_type(tp):
            names |= _leaf_names(tp, dotted + ".")
        else:
            names.add(dotted)
    return frozenset(names)


RENAMED_PARAMETERS = {
    "chassis.suspension_damping_front_N_s_m": "chassis.suspension_damping_front_Ns_m",  # old spelling
    "chassis.suspension_damping_rear_N_s_m": "chassis.suspension_damping_rear_Ns_m",  # old spelling
    "tire.radial_damping_N_s_m": "tire.radial_damping_Ns_m",  # old spelling
    "tire.rim_tire_inertia_kg_m2": "tire.rim_tire_inertia_kgm2",  # old spelling
    "gearbox.max_engine_rpm": "gearbox.max_ice_rpm",  # old spelling
}
"""Dotted parameter names renamed to the unit-suffix convention and the part names
(``docs/architecture.md``): {old: new}. The old spelling still works, in overrides and TOML files, with a
``DeprecationWarning``, for one release."""


def _current_name(dotted: str) -> str:
    new = RENAMED_PARAMETERS.get(dotted)
    if new is None:
        return dotted
    warn_renamed(f"vehicle parameter {dotted!r}", repr(new), stacklevel=4)
    return new


def _renamed_in_layout(data: dict[str, Any]) -> dict[str, Any]:
    """Return the TOML layout with the old spellings of :data:`RENAMED_PARAMETERS` renamed."""
    out = dict(data)
    for old in RENAMED_PARAMETERS:
        group, key = old.split(".")
        section = out.get(group)
        if isinstance(section, dict) and key in section:
            section = dict(section)
            section[_current_name(old).split(".")[1]] = section.pop(key)
            out[group] = section
    return out


def _check_name(dotted: str) -> None:
    if dotted == "name":
        return
    if dotted not in _leaf_names(VehicleDesign):
        raise unknown_name_error("vehicle parameter", dotted, _leaf_names(VehicleDesign))


def _coerce(value: Any, tp: Any, dotted: str) -> Any:
    origin = typing.get_origin(tp)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{dotted}={value!r} must be a number")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not float(value).is_integer():
            raise ValueError(f"{dotted}={value!r} must be a whole number")
        return int(value)
    if tp is str:
        if not isinstance(value, str):
            raise ValueError(f"{dotted}={value!r} must be a string")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{dotted}={value!r} must be true or false")
        return value
    if origin is tuple:
        if isinstance(value, str):
            value = [v for v in value.replace("(", "").replace(")", "").split(",") if v.strip()]
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{dotted}={value!r} must be a list")
        try:
            return tuple(float(v) for v in value)
        except (TypeError, ValueError):
            raise ValueError(f"{dotted}={value!r} must be a list of numbers") from None
    return value


def _from_plain(cls: type, data: dict[str, Any], prefix: str) -> Any:
    if not isinstance(data, dict):
        raise ValueError(f"{prefix.rstrip('.')} must be a table")
    types = _field_types(cls)
    kwargs = {}
    for key, value in data.items():
        dotted = f"{prefix}{key}"
        if key not in types:
            raise unknown_name_error("vehicle parameter", dotted, _leaf_names(VehicleDesign) | {"name"})
        tp = types[key]
        if _is_dataclass_type(tp):
            kwargs[key] = _from_plain(tp, value, dotted + ".")
        else:
            kwargs[key] = _coerce(value, tp, dotted)
    return cls(**kwargs)


def _replace_nested(obj: Any, flat: dict[str, Any], prefix: str) -> Any:
    types = _field_types(type(obj))
    changes: dict[str, Any] = {}
    groups: dict[str, dict[str, Any]] = {}
    for dotted, value in flat.items():
        head, _, rest = dotted.partition(".")
        if rest:
            groups.setdefault(head, {})[rest] = value
        else:
            changes[head] = _coerce(value, types[head], prefix + head)
    for head, sub in groups.items():
        changes[head] = _replace_nested(getattr(obj, head), sub, prefix + head + ".")
    return dataclasses.replace(obj, **changes)


def _to_plain(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj):
        return {f.name: _to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple):
        return [_to_plain(v) for v in obj]
    return obj


def dump_toml(data: dict[str, Any]) -> str:
    """Return minimal TOML for nested dicts of scalars and lists (no dependency)."""
    lines: list[str] = []

    def fmt(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, float):
            return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        return str(v)

    def emit(table: dict[str, Any], path: str) -> None:
        scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
        subs = {k: v for k, v in table.items() if isinstance(v, dict)}
        if path:
            lines.append(f"\n[{path}]")
        for k, v in scalars.items():
            lines.append(f"{k} = {fmt(v)}")
        for k, v in subs.items():
            emit(v, f"{path}.{k}" if path else k)

    emit(data, "")
    return "\n".join(lines).lstrip() + "\n"
