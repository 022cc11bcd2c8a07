"""The thesis's virtual driver (§4): design parameters.

The pedal law (11)–(16) and the steering law (10) run inside the lap environment
(HEVLap-v0); this module holds the driver's design parameters so that every vehicle
file carries them under the canonical dotted names of SPEC §2.12.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hev_gym.core.checks import require_range
from hev_gym.core.deprecation import warn_renamed
from hev_gym.kernels import driver as kernel
from hev_gym.kernels.jit import FixedTypes

_pedals = FixedTypes(kernel.pedals)
_rack = FixedTypes(kernel.rack_m)
_stopping = FixedTypes(kernel.stopping_distance_m)
_look_ahead = FixedTypes(kernel.look_ahead_m)
"""The kernels the env calls every step, without numba's per-call type dispatch."""


@dataclass(frozen=True)
class DriverDesign:
    """Aggressiveness parameters of the pedal controller (§4.3, T16/T20/T24).

    Attributes:
        ka_per_s: ka [1/s], slope of the throttle ramp k = ka·Δt of (14).
        kmax: kmax [-], the largest throttle the driver ever applies (14).
        ksecu: ksecu [-], security factor on the stopping distance (13).
        kturn_m: kturn [m], turns tighter than this get extra braking margin (13).
        kv_per_s: kv [1/s], corner entry speed vturn = kv·Rturn (15).
        pace_kmh: the driver's pace cap [km/h], the target speed of an endurance stint
            (inf: no cap, the thesis driver, who always races).
    """

    ka_per_s: float = 2.0
    kmax: float = 1.0
    ksecu: float = 0.59
    kturn_m: float = 8.0
    kv_per_s: float = 1.0
    pace_kmh: float = math.inf

    def __post_init__(self) -> None:
        require_range("driver.ka_per_s", self.ka_per_s, 0.0, 100.0, low_open=True, unit="1/s")
        require_range("driver.kmax", self.kmax, 0.0, 1.0, low_open=True)
        require_range("driver.ksecu", self.ksecu, 0.0, 20.0)
        require_range("driver.kturn_m", self.kturn_m, 0.0, 1000.0, unit="m")
        require_range("driver.kv_per_s", self.kv_per_s, 0.0, 20.0, low_open=True, unit="1/s")
        if self.pace_kmh != math.inf:  # inf: no cap
            require_range("driver.pace_kmh", self.pace_kmh, 0.0, 400.0, low_open=True, unit="km/h")


@dataclass(frozen=True)
class SteeringGains:
    """Gains of the steering law (10). The thesis did not design this controller (§4.2)
    and gives no values; these are tuned once for the E63-size chassis at 5–40 m/s.

    Attributes:
        lateral_kp_m_per_m, lateral_ki_m_per_m_s, lateral_kd_m_s_per_m: PID on the
            lateral error εsc [rack m per m of error].
        heading_kp_m_per_rad, heading_kd_m_s_per_rad: PD on the heading error σt − σv at
            the look-ahead point [rack m per rad].
        look_ahead_s: the target point is this many seconds of travel ahead (≥ 3 m).
        integral_limit_m_s: anti-windup bound on the integral of εsc.
    """

    lateral_kp_m_per_m: float = 0.030
    lateral_ki_m_per_m_s: float = 0.002
    lateral_kd_m_s_per_m: float = 0.010
    heading_kp_m_per_rad: float = 0.080
    heading_kd_m_s_per_rad: float = 0.010
    look_ahead_s: float = 0.35
    integral_limit_m_s: float = 2.0


class _TableInput:
    """A controller attribute whose change rebuilds the controller's kernel tables."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.slot = "_" + name

    def __get__(self, obj: Any, objtype: type | None = None) -> Any:
        return self if obj is None else getattr(obj, self.slot)

    def __set__(self, obj: Any, value: Any) -> None:
        setattr(obj, self.slot, value)
        obj.__dict__.pop("_tables", None)


class SteeringController:
    """Steering law (10): Δrp = PID(εsc) + PD(σt − σv) + fR,sc(1/Rturn).

    Sign conventions: the track's lateral error is + left of the centreline and its
    curvature + for a left turn; the rack Δrp is + for a right turn (§14.2). fR,sc is the
    kinematic feed-forward Δrp = −L·κ / (steering ratio), i.e. the Ackermann angle L/R
    of the current curvature turned into rack travel.

    The law is the kernel ``hev_gym.kernels.driver.rack_m``; this class holds its
    parameters (changing one rebuilds :attr:`tables`) and its memory :attr:`state`.

    Attributes:
        state: the integral and derivative memories, a float64 array laid out as
            ``kernels.driver.STEER_STATE``.
    """

    wheelbase_m = _TableInput()
    ratio = _TableInput()
    rack_limit_m = _TableInput()
    gains = _TableInput()

    def __init__(self, wheelbase_m: float, steering_ratio_rad_per_m: float, rack_limit_m: float,
                 gains: SteeringGains | None = None) -> None:
        self.wheelbase_m = wheelbase_m
        self.ratio = steering_ratio_rad_per_m
        self.rack_limit_m = rack_limit_m
        self.gains = gains or SteeringGains()
        self.state = np.zeros(kernel.N_STEER_STATE)

    @property
    def tables(self) -> kernel.DriverTables:
        """Return the kernel's tables of this controller (the pedal half is NaN)."""
        tables = self.__dict__.get("_tables")
        if tables is None:
            tables = self.__dict__["_tables"] = kernel.driver_tables(None, self)
        return tables

    def reset(self) -> None:
        """Clear the integral and derivative memories."""
        kernel.steer_reset(self.state)

    def look_ahead_m(self, speed_m_s: float) -> float:
        """Return the distance to the target point, max(3 m, tla·v) [m] (10)."""
        return float(_look_ahead(self.tables, float(speed_m_s)))

    def rack_m(self, lateral_error_m: float, heading_error_rad: float, curvature_per_m: float,
               dt_s: float) -> float:
        """Return the unclipped rack displacement Δrp [m] of (10) for this step."""
        return float(_rack(self.tables, self.state, float(lateral_error_m), float(heading_error_rad),
                           float(curvature_per_m), float(dt_s)))


class PedalController:
    """Pedal law (11)–(16): accelerate on a ramp while the road ahead is clear, brake to
    enter the next turn at vturn = kv·Rturn.

    ``max_brake_force_N`` is Fb,max of (16b), the braking force of the brake system at
    kb = 1; ``grip_force_N`` is Flong,MAX of (12), what the tyres can transmit. The thesis
    wanted kb·Fb,max < Flong,MAX but did not implement it "due to simulation instability"
    (§4.3); we do: kb never asks for more than the grip, and the stopping distance (12)
    uses the smaller of the two forces.

    The law is the kernel ``hev_gym.kernels.driver.pedals``; this class holds its
    parameters (changing one rebuilds :attr:`tables`) and its memory :attr:`state`.

    Attributes:
        state: the throttle ramp's memory, a float64 array laid out as
            ``kernels.driver.PEDAL_STATE``.
    """

    design = _TableInput()
    mass_kg = _TableInput()
    max_brake_force_N = _TableInput()
    lateral_grip_m_s2 = _TableInput()
    grip_force_N = _TableInput()

    def __init__(self, design: DriverDesign, mass_kg: float, max_brake_force_N: float,
                 lateral_grip_m_s2: float | None = None, grip_force_N: float | None = None) -> None:
        self.design = design
        self.mass_kg = mass_kg
        self.max_brake_force_N = max_brake_force_N
        self.lateral_grip_m_s2 = lateral_grip_m_s2
        self.grip_force_N = max_brake_force_N if grip_force_N is None else grip_force_N
        self.state = np.zeros(kernel.N_PEDAL_STATE)

    @property
    def tables(self) -> kernel.DriverTables:
        """Return the kernel's tables of this controller (the steering half is NaN)."""
        tables = self.__dict__.get("_tables")
        if tables is None:
            tables = self.__dict__["_tables"] = kernel.driver_tables(self, None)
        return tables

    @property
    def throttle_pedal(self) -> float:
        """Return the accelerator pedal k of the ramp (14) after the last step [-]."""
        return float(self.state[kernel.PEDAL_THROTTLE])

    @throttle_pedal.setter
    def throttle_pedal(self, value: float) -> None:
        self.state[kernel.PEDAL_THROTTLE] = value

    @property
    def throttle(self) -> float:
        """Deprecated spelling of :attr:`throttle_pedal` (``throttle`` is the engine's kt)."""
        warn_renamed("PedalController.throttle", "PedalController.throttle_pedal")
        return self.throttle_pedal

    def turn_speed_m_s(self, turn_radius_m: float) -> float:
        """Return vturn of (15), kv·Rturn, capped smoothly by the tyres' lateral grip:
        1/vturn² = 1/(kv·R)² + 1/(agrip·R) (``kernels.driver.turn_speed_m_s``,
        docs/deviations/lap.md)."""
        return float(kernel.turn_speed_m_s(self.tables, float(turn_radius_m)))

    def reset(self) -> None:
        """Release both pedals."""
        kernel.pedal_reset(self.state)

    def stopping_distance_m(self, speed_m_s: float) -> float:
        """Return Lstop of (12): v²/(2·F/m) with F the smaller of Fb,max and Flong,MAX."""
        return float(_stopping(self.tables, float(speed_m_s)))

    def security_distance_m(self, speed_m_s: float, turn_radius_m: float) -> float:
        """Return Lsecu of (13): (1 + ksecu·(1 + kturn/Rturn))·Lstop."""
        return float(kernel.security_distance_m(self.tables, float(speed_m_s), float(turn_radius_m)))

    def pedals(self, speed_m_s: float, roadside_m: float, turn_radius_m: float, dt_s: float) -> tuple[float, float]:
        """Return (throttle k, brake kb) for this step by (14)–(16)."""
        k, kb = _pedals(self.tables, self.state, float(speed_m_s), float(roadside_m),
                        float(turn_radius_m), float(dt_s))
        return float(k), float(kb)
