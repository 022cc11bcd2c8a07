"""The chassis interface shared by the MuJoCo and the point chassis (SPEC §2.9, §3.1).

A chassis turns per-wheel torques and a steering-rack position into the motion of the
car on a flat road (thesis §3.1, §4.1: slope α = 0). Its inputs are a
:class:`WheelCommand` per step, its output a :class:`ChassisState`; both chassis kinds
are built by :func:`make_chassis` from a built ``Vehicle``.

Conventions (ISO 8855, z up, as the components):

* world frame: x, y on the road, z up; the yaw ψ is counted counter-clockwise from +x;
* body frame: x forward, y left; ``vx_m_s``/``vy_m_s`` are the CG velocity in it;
* yaw rates and road-wheel steer angles are > 0 for a LEFT turn;
* the rack ``rack_m`` (Δrp) is > 0 for a RIGHT turn (thesis §14.2), so a positive rack
  gives negative steer angles and a negative yaw rate;
* wheel order FL, FR, RL, RR on every (4,) array (``WHEEL_ORDER``).

The physical parameters both chassis share (masses, inertias, geometry, stiffnesses
scaled by (17), the reflected driveline inertia of (90)) are gathered once in
:class:`ChassisSetup`; the numerical options (step, low-speed regularisation, ...) in
:class:`ChassisOptions`.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hev_gym.core.checks import require_range, unknown_name_error
from hev_gym.core.constants import GRAVITY_M_S2
from hev_gym.core.deprecation import warn_renamed
from hev_gym.kernels.chassis import ackermann_angles_rad as _ackermann

WHEEL_ORDER = ("front_left", "front_right", "rear_left", "rear_right")
"""Order of every per-wheel (4,) array."""

CHASSIS_KINDS = ("mujoco", "point")
"""The chassis kinds :func:`make_chassis` builds."""

DRIVELINE_REFERENCE_GEAR = 3
"""Gear whose ratio sets the default reflected driveline inertia from (90)."""


# --------------------------------------------------------------------------- options


@dataclass(frozen=True)
class ChassisOptions:
    """Numerical and modelling options of a chassis (not thesis parameters).

    Attributes:
        physics_dt_s: internal integration step [s]; ``None`` picks the kind's default
            (MuJoCo 2 ms, point 5 ms). ``step(dt_s)`` needs dt_s to be a multiple of it.
        driveline_inertia_kgm2: reflected motor/driveline inertia added to EACH driven
            rear wheel [kg·m²]; ``None`` takes it from (90) in the 3rd gear (see
            :meth:`ChassisSetup.from_vehicle`).
        slip_speed_floor_m_s: v_reg [m/s], the low-speed regularisation of the slip ratio
            and slip angle: κ = (ω·Re − vx)/max(|vx|, v_reg), α = −atan(vy/max(|vx|, v_reg)).
            Below v_reg the tyre acts as a stiff viscous damper instead of dividing by a
            vanishing speed; 1 m/s keeps the slip stiffness per unit speed, ΣCκ/(m·v_reg),
            inside the explicit stability limit of a 5 ms step and is far below any speed
            the thesis driver runs at (Part II §3.5 stops below 10 km/h).
        hub_mass_kg: MuJoCo only — upright, hub, bearing and half the links per corner
            [kg], unsprung with the tyre and brake (10-15 kg is typical of a 1.5-2 t car's
            forged or cast upright and hub; Reimpell et al., "The Automotive Chassis");
            it is part of the chassis mass.
        suspension_travel_m: MuJoCo only — bump/rebound stop at ± this wheel travel [m]
            from the static position (joint limit; a typical 0.08-0.10 m).
        steer_stiffness_Nm_rad, steer_damping_Nms_rad: MuJoCo only — gains of the
            position servos that hold the front wheels at their Ackermann angles. The
            aligning torque is taken by the body (a rigid rack), so the servos only move
            the knuckle's inertia; the gains give a ~25 Hz servo at ζ ≈ 0.9.
        roll_gyration_fraction: MuJoCo only — sprung-body roll radius of gyration as a
            fraction of the mean track (NHTSA inertia data for saloons and coupés,
            Heydinger et al., SAE 1999-01-1336: Ixx ≈ m·(0.38·track)²).
        pitch_to_yaw_inertia: MuJoCo only — Iyy/Izz of the sprung body (same source:
            0.90-0.98 for passenger cars).
    """

    physics_dt_s: float | None = None
    driveline_inertia_kgm2: float | None = None
    slip_speed_floor_m_s: float = 1.0
    hub_mass_kg: float = 12.0
    suspension_travel_m: float = 0.10
    steer_stiffness_Nm_rad: float = 20000.0
    steer_damping_Nms_rad: float = 200.0
    roll_gyration_fraction: float = 0.38
    pitch_to_yaw_inertia: float = 0.95

    def __post_init__(self) -> None:
        if self.physics_dt_s is not None:
            require_range("chassis_options.physics_dt_s", self.physics_dt_s, 1e-4, 5e-3,
                          unit="s")
        if self.driveline_inertia_kgm2 is not None:
            require_range("chassis_options.driveline_inertia_kgm2",
                          self.driveline_inertia_kgm2, 0.0, 100.0, unit="kg·m²")
        require_range("chassis_options.slip_speed_floor_m_s", self.slip_speed_floor_m_s,
                      0.05, 5.0, unit="m/s")
        require_range("chassis_options.hub_mass_kg", self.hub_mass_kg, 0.0, 100.0, unit="kg")
        require_range("chassis_options.suspension_travel_m", self.suspension_travel_m,
                      0.02, 0.3, unit="m")
        require_range("chassis_options.steer_stiffness_Nm_rad", self.steer_stiffness_Nm_rad,
                      0.0, 1e6, low_open=True, unit="N·m/rad")
        require_range("chassis_options.steer_damping_Nms_rad", self.steer_damping_Nms_rad,
                      0.0, 1e5, unit="N·m·s/rad")
        require_range("chassis_options.roll_gyration_fraction", self.roll_gyration_fraction,
                      0.1, 1.0)
        require_range("chassis_options.pitch_to_yaw_inertia", self.pitch_to_yaw_inertia,
                      0.3, 1.5)


# --------------------------------------------------------------------------- setup


def _tire_value(tire: Any, runtime_name: str, design_name: str) -> float:
    """Return a tyre quantity from the runtime ``Tire`` or, failing that, its design."""
    if hasattr(tire, runtime_name):
        return float(getattr(tire, runtime_name))
    return float(getattr(tire.design, design_name))


def driveline_inertia_from_90(total_mass_kg: float, diff_ratio: float, gear_ratio: float,
                              wheel_radius_m: float) -> float:
    """Return the reflected driveline inertia per driven rear wheel [kg·m²] from (90).

    (90) me = (1.04 + 0.0025·(idiff·ig)²)·m is the effective mass of the car. Its 0.04
    is the wheels' own rotating inertia, which the chassis models on each wheel; the
    driveline part 0.0025·(idiff·ig)²·m, seen at the rolling radius, is an inertia
    0.0025·(idiff·ig)²·m·Re² at the driven axle, split over its two wheels.
    """
    overall = diff_ratio * gear_ratio
    return 0.5 * 0.0025 * overall**2 * total_mass_kg * wheel_radius_m**2  # (90)


@dataclass(frozen=True)
class ChassisSetup:
    """The physical parameters both chassis use, derived once from a vehicle.

    Attributes:
        total_mass_kg: m [kg], vehicle mass with fuel (mass budget, SPEC §2.12).
        wheelbase_m: L [m].
        cg_to_front_m: b [m], CG to front axle (thesis (3)-(5)).
        cg_to_rear_m: c [m], CG to rear axle; c/L is the static front share.
        track_front_m, track_rear_m: wv [m].
        cg_height_m: h [m].
        yaw_inertia_kgm2: Iz = m·kz² [kg·m²] of the whole car.
        wheel_radius_m: Rw [m], unloaded tyre radius.
        radial_stiffness_N_m, radial_damping_Ns_m: Kw,rad, ϱw,rad of (18).
        rolling_resistance: ϕ of (9).
        wheel_inertia_kgm2: (4,) spin inertia per wheel [kg·m²]: rim + tyre, brake (31),
            and on the rear wheels the reflected driveline inertia.
        rim_tire_inertia_kgm2: the rim + tyre part of it [kg·m²].
        tire_mass_kg, brake_mass_kg: (4,) unsprung masses per corner [kg] ((30) for brakes).
        suspension_stiffness_N_m, suspension_damping_Ns_m: (4,) per corner, stiffness
            scaled by (17) K = Kref·m/mref, damping by sqrt(m/mref) (constant damping ratio).
        antiroll_front_Nm_rad, antiroll_rear_Nm_rad: anti-roll bar rates scaled by (17).
        rack_limit_m: |Δrp| limit [m].
        steering_ratio_rad_per_m: mean road-wheel angle per rack travel [rad/m].
        suspension_scale: m/mref of (17).
        tire: the runtime ``Tire``; aero: the runtime ``Aero``.
    """

    total_mass_kg: float
    wheelbase_m: float
    cg_to_front_m: float
    cg_to_rear_m: float
    track_front_m: float
    track_rear_m: float
    cg_height_m: float
    yaw_inertia_kgm2: float
    wheel_radius_m: float
    radial_stiffness_N_m: float
    radial_damping_Ns_m: float
    rolling_resistance: float
    wheel_inertia_kgm2: tuple[float, float, float, float]
    rim_tire_inertia_kgm2: float
    tire_mass_kg: float
    brake_mass_kg: tuple[float, float, float, float]
    suspension_stiffness_N_m: tuple[float, float, float, float]
    suspension_damping_Ns_m: tuple[float, float, float, float]
    antiroll_front_Nm_rad: float
    antiroll_rear_Nm_rad: float
    rack_limit_m: float
    steering_ratio_rad_per_m: float
    suspension_scale: float
    tire: Any = field(compare=False, repr=False)
    aero: Any = field(compare=False, repr=False)

    @classmethod
    def from_vehicle(cls, vehicle: Any, options: ChassisOptions | None = None) -> ChassisSetup:
        """Return the setup of a built ``Vehicle`` (uses its design, tyre, aero and mass).

        The default reflected driveline inertia per rear wheel is (90) in the 3rd gear
        (``DRIVELINE_REFERENCE_GEAR``), a mid-range gear for the lap speeds of the thesis
        track; ``options.driveline_inertia_kgm2`` overrides it.
        """
        options = options or ChassisOptions()
        design = vehicle.design
        tire = vehicle.tire
        radius = _tire_value(tire, "radius_m", "radius_m")
        mass = float(vehicle.mass_kg)
        if options.driveline_inertia_kgm2 is None:
            gear_ratio = float(design.gearbox.ratios[DRIVELINE_REFERENCE_GEAR - 1])
            driveline = driveline_inertia_from_90(mass, float(design.differential.ratio),
                                                  gear_ratio, radius)
        else:
            driveline = float(options.driveline_inertia_kgm2)
        return cls.from_parts(
            chassis=design.chassis,
            tire=tire,
            aero=vehicle.aero,
            brakes=design.brakes,
            total_mass_kg=mass,
            suspension_scale=float(vehicle.suspension_scale()),
            driveline_inertia_kgm2=driveline,
        )

    @classmethod
    def from_parts(cls, *, chassis: Any, tire: Any, aero: Any, brakes: Any,
                   total_mass_kg: float, suspension_scale: float,
                   driveline_inertia_kgm2: float) -> ChassisSetup:
        """Return the setup from a ``ChassisDesign``, runtime tyre and aero, brake design.

        Args:
            chassis: the ``ChassisDesign`` (geometry, Kref of (17), rack).
            tire: runtime ``Tire``; aero: runtime ``Aero``; brakes: ``BrakesDesign``.
            total_mass_kg: m [kg]; suspension_scale: m/mref of (17).
            driveline_inertia_kgm2: reflected inertia per rear wheel [kg·m²].
        """
        require_range("chassis.total_mass_kg", total_mass_kg, 100.0, 10000.0, unit="kg")
        require_range("chassis.suspension_scale", suspension_scale, 0.05, 20.0)
        require_range("chassis.driveline_inertia_kgm2", driveline_inertia_kgm2, 0.0, 100.0)
        s = float(suspension_scale)
        wheelbase = float(chassis.wheelbase_m)
        cg_to_rear = float(chassis.front_weight_fraction) * wheelbase  # c/L = front share
        radius = _tire_value(tire, "radius_m", "radius_m")
        rim_tire = _tire_value(tire, "inertia_kgm2", "rim_tire_inertia_kgm2")
        j_front = rim_tire + float(brakes.inertia_front_kgm2)  # (31)
        j_rear = rim_tire + float(brakes.inertia_rear_kgm2) + driveline_inertia_kgm2
        k_f = float(chassis.suspension_stiffness_front_N_m) * s  # (17)
        k_r = float(chassis.suspension_stiffness_rear_N_m) * s  # (17)
        # damping: not in (17); scaled by sqrt(m/mref) to keep the damping ratio
        c_f = float(chassis.suspension_damping_front_Ns_m) * math.sqrt(s)
        c_r = float(chassis.suspension_damping_rear_Ns_m) * math.sqrt(s)
        return cls(
            total_mass_kg=float(total_mass_kg),
            wheelbase_m=wheelbase,
            cg_to_front_m=wheelbase - cg_to_rear,
            cg_to_rear_m=cg_to_rear,
            track_front_m=float(chassis.track_front_m),
            track_rear_m=float(chassis.track_rear_m),
            cg_height_m=float(chassis.cg_height_m),
            yaw_inertia_kgm2=float(total_mass_kg) * float(chassis.yaw_radius_of_gyration_m) ** 2,
            wheel_radius_m=radius,
            radial_stiffness_N_m=float(tire.design.radial_stiffness_N_m),
            radial_damping_Ns_m=float(tire.design.radial_damping_Ns_m),
            rolling_resistance=float(tire.design.rolling_resistance),
            wheel_inertia_kgm2=(j_front, j_front, j_rear, j_rear),
            rim_tire_inertia_kgm2=rim_tire,
            tire_mass_kg=_tire_value(tire, "mass_kg", "mass_kg"),
            brake_mass_kg=(float(brakes.mass_front_kg),) * 2 + (float(brakes.mass_rear_kg),) * 2,
            suspension_stiffness_N_m=(k_f, k_f, k_r, k_r),
            suspension_damping_Ns_m=(c_f, c_f, c_r, c_r),
            antiroll_front_Nm_rad=float(chassis.antiroll_front_Nm_rad) * s,  # (17)
            antiroll_rear_Nm_rad=float(chassis.antiroll_rear_Nm_rad) * s,  # (17)
            rack_limit_m=float(chassis.rack_limit_m),
            steering_ratio_rad_per_m=float(chassis.steering_ratio_rad_per_m),
            suspension_scale=s,
            tire=tire,
            aero=aero,
        )

    @property
    def static_axle_loads_N(self) -> tuple[float, float]:
        """Return the static (Wf, Wr) [N] of (4)(5) at rest: m·g·c/L and m·g·b/L."""
        w = self.total_mass_kg * GRAVITY_M_S2
        return w * self.cg_to_rear_m / self.wheelbase_m, w * self.cg_to_front_m / self.wheelbase_m

    @property
    def wheel_positions_m(self) -> np.ndarray:
        """Return the (4, 2) wheel-centre positions (x forward, y left) from the CG [m]."""
        b, c = self.cg_to_front_m, self.cg_to_rear_m
        hf, hr = 0.5 * self.track_front_m, 0.5 * self.track_rear_m
        return np.array([[b, hf], [b, -hf], [-c, hr], [-c, -hr]])


# --------------------------------------------------------------------------- steering


def ackermann_angles_rad(rack_m: float, steering_ratio_rad_per_m: float, wheelbase_m: float,
                         track_m: float) -> tuple[float, float]:
    """Return the (left, right) front road-wheel angles [rad] (> 0 left) for a rack travel
    (:func:`hev_gym.kernels.chassis.ackermann_angles_rad`, Ackermann geometry)."""
    return _ackermann(float(rack_m), float(steering_ratio_rad_per_m), float(wheelbase_m),
                      float(track_m))


# --------------------------------------------------------------------------- command / state


def _as_wheel_array(name: str, value: Any) -> tuple[np.ndarray, list[float]]:
    """Return a read-only float (4,) copy of ``value`` and its list, or raise ValueError."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} is not an array of numbers") from None
    if arr.shape != (4,):
        raise ValueError(f"{name}={value!r} must have shape (4,) in the order {WHEEL_ORDER}")
    values = arr.tolist()
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{name}={value!r} must be finite")
    arr.setflags(write=False)
    return arr, values


@dataclass(frozen=True, eq=False)
class WheelCommand:
    """What the powertrain and the driver ask of the chassis for one step.

    Attributes:
        drive_torque_Nm: (4,) FL, FR, RL, RR [N·m], > 0 drives forward (the env puts the
            differential's left/right split on RL/RR); includes regenerative braking as a
            negative torque.
        brake_torque_Nm: (4,) friction-brake torque magnitudes >= 0 [N·m]; they oppose the
            wheel's rotation and never reverse it (a braked wheel at rest stays at rest).
        rack_m: steering-rack travel Δrp [m], > 0 right turn (§14.2); the chassis clips it
            to ±rack_limit and reports the used value in ``ChassisState.rack_m``.
    """

    drive_torque_Nm: np.ndarray
    brake_torque_Nm: np.ndarray
    rack_m: float = 0.0

    def __post_init__(self) -> None:
        drive, drive_list = _as_wheel_array("drive_torque_Nm", self.drive_torque_Nm)
        brake, brake_list = _as_wheel_array("brake_torque_Nm", self.brake_torque_Nm)
        if min(brake_list) < 0.0:
            raise ValueError(f"brake_torque_Nm={brake_list!r} must be >= 0 (magnitudes)")
        try:
            rack = float(self.rack_m)
        except (TypeError, ValueError):
            raise ValueError(f"rack_m={self.rack_m!r} is not a number") from None
        if not math.isfinite(rack):
            raise ValueError(f"rack_m={self.rack_m!r} must be finite")
        object.__setattr__(self, "drive_torque_Nm", drive)
        object.__setattr__(self, "brake_torque_Nm", brake)
        object.__setattr__(self, "rack_m", rack)
        # plain-float copies for the step loops (not dataclass fields)
        object.__setattr__(self, "_drive", drive_list)
        object.__setattr__(self, "_brake", brake_list)

    @classmethod
    def coast(cls, rack_m: float = 0.0) -> WheelCommand:
        """Return the command with no drive and no brake torque."""
        return cls(np.zeros(4), np.zeros(4), rack_m)


@dataclass(frozen=True, eq=False)
class ChassisState:
    """The chassis state after a step (ISO axes, see the module docstring).

    Attributes:
        x_m, y_m: CG position on the road [m]; yaw_rad: heading ψ [rad] (unwrapped).
        vx_m_s, vy_m_s: CG velocity in the body frame [m/s].
        yaw_rate_rad_s: ψ̇ [rad/s], > 0 left.
        ax_m_s2: longitudinal acceleration of the CG along the body x axis [m/s²],
            averaged over the last step.
        speed_m_s: planar CG speed sqrt(vx² + vy²) [m/s].
        wheel_speed_rad_s: (4,) spin speeds [rad/s], > 0 rolling forward.
        wheel_load_N: (4,) vertical tyre forces (18) [N].
        slip_ratio: (4,) κ [-]; slip_angle_rad: (4,) α [rad] (force-producing sign).
        steer_angle_rad: (2,) front left/right road-wheel angles [rad], > 0 left.
        rack_m: the rack travel used (clipped) [m]; time_s: simulated time [s].
    """

    x_m: float
    y_m: float
    yaw_rad: float
    vx_m_s: float
    vy_m_s: float
    yaw_rate_rad_s: float
    ax_m_s2: float
    speed_m_s: float
    wheel_speed_rad_s: np.ndarray
    wheel_load_N: np.ndarray
    slip_ratio: np.ndarray
    slip_angle_rad: np.ndarray
    steer_angle_rad: np.ndarray
    rack_m: float
    time_s: float

    def as_dict(self) -> dict[str, Any]:
        """Return the state as a dict of floats and lists (for logs and JSON)."""
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            out[name] = v.tolist() if isinstance(v, np.ndarray) else float(v)
        return out


def frozen_array(values: Any) -> np.ndarray:
    """Return a read-only float copy of ``values`` (for ChassisState fields)."""
    arr = np.array(values, dtype=float)
    arr.setflags(write=False)
    return arr


def wheel_arrays(values: list[float]) -> tuple[np.ndarray, ...]:
    """Return read-only views (4, 4, 4, 4, 2) of 18 values: wheel speed, load, slip
    ratio, slip angle, steer — one array allocation for the five state arrays."""
    arr = np.array(values, dtype=float)
    arr.setflags(write=False)
    return arr[0:4], arr[4:8], arr[8:12], arr[12:16], arr[16:18]


# --------------------------------------------------------------------------- base class


class Chassis(abc.ABC):
    """A chassis: ``reset`` places the car, ``step`` integrates one command.

    Subclasses integrate with their own physics step ``physics_dt_s``; ``step(dt_s)``
    requires dt_s to be a positive whole multiple of it. After an unhealthy step
    (``health()`` not None) the chassis stops integrating until the next ``reset``.
    """

    kind: str = ""
    physics_dt_s: float

    def __init__(self, setup: ChassisSetup, options: ChassisOptions) -> None:
        self.setup = setup
        self.options = options
        self._mass_kg = setup.total_mass_kg
        self._state: ChassisState | None = None
        self._health: str | None = None

    # -- public API ------------------------------------------------------------------
    @abc.abstractmethod
    def reset(self, x_m: float = 0.0, y_m: float = 0.0, yaw_rad: float = 0.0,
              speed_m_s: float = 0.0) -> ChassisState:
        """Return the state after placing the car at rest on its wheels, rolling at speed."""

    @abc.abstractmethod
    def step(self, cmd: WheelCommand, dt_s: float) -> ChassisState:
        """Return the state after integrating ``cmd`` for ``dt_s`` seconds."""

    @property
    def state(self) -> ChassisState:
        """Return the current state (``reset`` must have been called)."""
        if self._state is None:
            raise RuntimeError("call reset() before reading the chassis state")
        return self._state

    @property
    def mass_kg(self) -> float:
        """Return the current vehicle mass [kg]."""
        return self._mass_kg

    @mass_kg.setter
    def mass_kg(self, value: float) -> None:
        v = require_range("chassis.mass_kg", value, 0.5 * self.setup.total_mass_kg,
                          1.5 * self.setup.total_mass_kg, unit="kg")
        self._set_mass(v)
        self._mass_kg = v

    def health(self) -> str | None:
        """Return None while the simulation is sound, else the reason ("nan", ...)."""
        return self._health

    @property
    def energy_J(self) -> dict[str, float]:
        """Return the energies accumulated since ``reset`` [J] (see subclasses)."""
        return dict(self._energy)

    # -- helpers for subclasses -----------------------------------------------------
    @abc.abstractmethod
    def _set_mass(self, mass_kg: float) -> None:
        """Apply a new vehicle mass to the model."""

    def _substeps(self, dt_s: float) -> int:
        try:
            dt = float(dt_s)
        except (TypeError, ValueError):
            raise ValueError(f"dt_s={dt_s!r} is not a number") from None
        n = round(dt / self.physics_dt_s) if math.isfinite(dt) else 0
        if n < 1 or abs(n * self.physics_dt_s - dt) > 1e-9 * max(1.0, dt):
            raise ValueError(
                f"dt_s={dt_s!r} must be a positive multiple of the physics step "
                f"{self.physics_dt_s:g} s"
            )
        return n

    def _clip_rack(self, rack_m: float) -> float:
        lim = self.setup.rack_limit_m
        return min(max(rack_m, -lim), lim)

    def _begin_step(self, cmd: WheelCommand, dt_s: float) -> tuple[int, tuple[float, float]] | None:
        """Return (substeps, front steer angles) for ``step``, or None if the chassis is unhealthy.

        Checks that ``reset`` ran and that ``dt_s`` is a multiple of the physics step, then
        clips the rack (stored as ``_rack``) and turns it into Ackermann angles.
        """
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        n = self._substeps(dt_s)
        if self._health is not None:
            return None
        rack = self._clip_rack(cmd.rack_m)
        self._rack = rack
        steer = ackermann_angles_rad(rack, self.setup.steering_ratio_rad_per_m,
                                     self.setup.wheelbase_m, self.setup.track_front_m)
        return n, steer


# --------------------------------------------------------------------------- factory


RENAMED_OPTIONS = {
    "driveline_inertia_kg_m2": "driveline_inertia_kgm2",  # old spelling
    "steer_damping_Nm_s_rad": "steer_damping_Nms_rad",  # old spelling
}
"""Chassis options renamed to the unit-suffix convention: {old: new}; :func:`make_chassis`
takes the old spelling, with a ``DeprecationWarning``, for one release."""


def make_chassis(kind: str, vehicle: Any, options: ChassisOptions | None = None,
                 **option_overrides: Any) -> Chassis:
    """Return a chassis of ``kind`` ("mujoco" or "point") for a built ``Vehicle``.

    ``option_overrides`` are :class:`ChassisOptions` fields (e.g. ``physics_dt_s=0.002``).
    Raises ValueError naming the bad kind and the allowed ones.
    """
    if kind not in CHASSIS_KINDS:
        raise ValueError(f"chassis kind {kind!r} is unknown; allowed kinds: "
                         f"{', '.join(CHASSIS_KINDS)}")
    if option_overrides:
        names = set(ChassisOptions.__dataclass_fields__)
        for old, new in RENAMED_OPTIONS.items():
            if old in option_overrides:
                warn_renamed(f"chassis option {old!r}", repr(new))
                option_overrides[new] = option_overrides.pop(old)
        for key in option_overrides:
            if key not in names:
                raise unknown_name_error("chassis option", key, names)
        base = options or ChassisOptions()
        options = ChassisOptions(**{**base.__dict__, **option_overrides})
    options = options or ChassisOptions()
    setup = ChassisSetup.from_vehicle(vehicle, options)
    if kind == "mujoco":
        from hev_gym.sim.chassis.mujoco_chassis import MujocoChassis  # mujoco only when asked

        return MujocoChassis(setup, options)
    from hev_gym.sim.chassis.point import PointChassis

    return PointChassis(setup, options)
