"""The drive-cycle follower of ``HEVCycle-v0``: feed-forward + PI on the speed error.

The thesis's driver (§4) reads the road ahead of a track; a drive cycle instead prescribes
the speed v*(t). The follower is the usual dynamometer driver model (as in FASTSim or
ADVISOR): a feed-forward force from the trace's acceleration and the road load, and a PI
correction on the speed error, turned into the thesis's pedal through the same limits the
powertrain applies:

    F* = me·(v*(t + Δt) − v*(t))/Δt + Rx(v) + Daero(v)         feed-forward, (1)(9)(96)
       + me·(kP·e + kI·∫e dt),   e = v*(t) − v                 PI on the speed error
    C* = F*·Re
    C* ≥ 0:  throttle k  = C*/(Ce,Max + Ct,Max)                 Fig. 18: Cw = k·(Ce,Max + Ct,Max)
    C* < 0:  brake    kb = −C*/(2·Cb,f + Cb,r)|kb=1             (25)-(29), regeneration included

The pedal is one signed number p ∈ [-1, 1] (> 0 throttle k, < 0 brake kb), the
convention of the env's ``driver`` action. The gains are written per unit effective
mass, so the closed loop me·ė = −me·(kP·e + kI·∫e) is s² + kP·s + kI = 0 whatever the
vehicle: kP = 2ζωn, kI = ωn².

Anti-windup: the integral only runs while the pedal is not saturated in the direction
of the error, and is clamped to ±``integral_limit_m``. At a standstill target with the
car at rest the pedal is released (the rolling resistance holds the car, §`longitudinal`)
and the integral is cleared, so a stop never carries a correction into the next launch.

Pure and vectorised: every argument may be an array of shape (N,).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.core.checks import require_range
from hev_gym.sim.chassis.longitudinal import LongitudinalChassis


@dataclass(frozen=True)
class CycleFollowerDesign:
    """Gains of the cycle follower (the thesis has no cycle driver; SPEC §3.2)."""

    bandwidth_rad_s: float = 1.0
    """ωn [rad/s] of the speed loop. 1 rad/s (a ~1 s time constant) is a human dynamometer
    driver's reaction (about 1 s) and stays stable up to a 1-s controller step: with
    kP = 2 /s, kI = 1 /s² the discrete loop is dead-beat at Δt = 1 s (both poles at z = 0)
    and has a double pole at z = 0.9 at Δt = 0.1 s."""
    damping_ratio: float = 1.0
    """ζ [-] of the speed loop; 1 (critically damped) never overshoots the trace."""
    integral_limit_m: float = 2.0
    """Bound on ∫e dt [m] (anti-windup clamp): kI·2 m = 2 m/s² of correction, more than any
    standard cycle's acceleration (WLTC 1.67 m/s²)."""
    standstill_m_s: float = 0.05
    """Speed [m/s] below which a car and a target count as stopped; 5 cm/s is far below
    the ±2 km/h (0.56 m/s) tolerance of the regulations."""

    def __post_init__(self) -> None:
        require_range(
            "cycle_driver.bandwidth_rad_s",
            self.bandwidth_rad_s,
            0.0,
            20.0,
            low_open=True,
            unit="rad/s",
        )
        require_range("cycle_driver.damping_ratio", self.damping_ratio, 0.0, 5.0, low_open=True)
        require_range("cycle_driver.integral_limit_m", self.integral_limit_m, 0.0, 100.0, unit="m")
        require_range("cycle_driver.standstill_m_s", self.standstill_m_s, 0.0, 1.0, unit="m/s")

    @property
    def kp_per_s(self) -> float:
        """Return kP = 2ζωn [1/s]."""
        return 2.0 * self.damping_ratio * self.bandwidth_rad_s

    @property
    def ki_per_s2(self) -> float:
        """Return kI = ωn² [1/s²]."""
        return self.bandwidth_rad_s**2

    def build(self, chassis: LongitudinalChassis, max_brake_torque_Nm: float) -> CycleFollower:
        """Return the runtime follower for a chassis and its brake torque at kb = 1 [N·m]."""
        return CycleFollower(self, chassis, max_brake_torque_Nm)


class CycleFollower:
    """Runtime cycle follower: :meth:`pedal` is pure; the env keeps the integral state."""

    def __init__(
        self, design: CycleFollowerDesign, chassis: LongitudinalChassis, max_brake_torque_Nm: float
    ) -> None:
        require_range(
            "max_brake_torque_Nm", max_brake_torque_Nm, 0.0, None, low_open=True, unit="N·m"
        )
        self.design = design
        self.chassis = chassis
        self.max_brake_torque_Nm = float(max_brake_torque_Nm)
        self.kp_per_s = design.kp_per_s
        self.ki_per_s2 = design.ki_per_s2

    def feed_forward_force_N(
        self,
        speed_m_s: ArrayLike,
        target_m_s: ArrayLike,
        target_next_m_s: ArrayLike,
        mass_kg: ArrayLike,
        effective_mass_kg: ArrayLike,
        dt_s: float,
    ) -> np.ndarray:
        """Return the force [N] that follows the trace's acceleration against the road
        load: me·Δv*/Δt + Rx (9) + Daero (96) at the current speed."""
        v = np.maximum(np.asarray(speed_m_s, dtype=float), 0.0)
        accel = (
            np.asarray(target_next_m_s, dtype=float) - np.asarray(target_m_s, dtype=float)
        ) / dt_s
        moving = (v > self.design.standstill_m_s) | (
            np.asarray(target_next_m_s) > self.design.standstill_m_s
        )
        road = np.where(moving, self.chassis.road_load_N(mass_kg, v), 0.0)
        return np.asarray(effective_mass_kg, dtype=float) * accel + road

    def pedal(
        self,
        speed_m_s: ArrayLike,
        target_m_s: ArrayLike,
        target_next_m_s: ArrayLike,
        integral_m: ArrayLike,
        mass_kg: ArrayLike,
        effective_mass_kg: ArrayLike,
        drive_max_Nm: ArrayLike,
        dt_s: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return (pedal p ∈ [-1, 1], the next ∫e dt [m]) for one controller step.

        Args:
            speed_m_s: the car's speed v [m/s].
            target_m_s: v*(t) [m/s]; ``target_next_m_s``: v*(t + Δt) [m/s].
            integral_m: ∫e dt so far [m].
            mass_kg: m [kg] (rolling resistance); ``effective_mass_kg``: me [kg] (90).
            drive_max_Nm: Ce,Max + Ct,Max at the axle [N·m] (the pedal's full scale, Fig. 18).
            dt_s: controller step Δt [s].
        """
        d = self.design
        v = np.maximum(np.asarray(speed_m_s, dtype=float), 0.0)
        target = np.asarray(target_m_s, dtype=float)
        target_next = np.asarray(target_next_m_s, dtype=float)
        me = np.asarray(effective_mass_kg, dtype=float)
        integral = np.asarray(integral_m, dtype=float)
        err = target - v
        force = self.feed_forward_force_N(v, target, target_next, mass_kg, me, dt_s)
        force = force + me * (self.kp_per_s * err + self.ki_per_s2 * integral)
        torque = force * self.chassis.wheel_radius_m
        full = np.maximum(np.asarray(drive_max_Nm, dtype=float), 1e-9)
        raw = np.where(torque >= 0.0, torque / full, torque / self.max_brake_torque_Nm)
        pedal = np.clip(raw, -1.0, 1.0)
        # anti-windup: integrate unless saturated in the direction of the error
        saturated = ((raw >= 1.0) & (err > 0.0)) | ((raw <= -1.0) & (err < 0.0))
        integral_next = np.where(saturated, integral, integral + err * dt_s)
        integral_next = np.clip(integral_next, -d.integral_limit_m, d.integral_limit_m)
        at_rest = (
            (v <= d.standstill_m_s)
            & (target <= d.standstill_m_s)
            & (target_next <= d.standstill_m_s)
        )
        pedal = np.where(at_rest, 0.0, pedal)
        integral_next = np.where(at_rest, 0.0, integral_next)
        return pedal, integral_next
