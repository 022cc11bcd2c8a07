"""Disc brakes, regenerative blending and the stability program (ESP) — thesis §7.

Hydraulics (25)-(28): the pedal load kb sets the master-cylinder pressure
pb,mc = kb·pb,max (25), each caliper sees pb = pb,mc/4 (§7.1), and a disc of radius Rb
with two pads of area Ab and friction µb gives 2·µb·pb·Rb·Ab per wheel (26); the rear
axle demand is the sum of its two wheels, 4·µb·pb·Rb,r·Ab (28). The front/rear balance is
fixed by the disc radii (Rb,r/Rb,f, T14: 1/2).

Regeneration (29): the rear-axle demand goes to the ETM first, up to Cb,e,max (from the
ETM/battery limits, computed elsewhere), and only the excess goes to the two rear discs,
half each.

Masses and inertias (30)(31) per wheel: mb = 5 + 2·0.8 + 7.00·Rb [kg] (caliper and pistons
5 kg, two pads 0.8 kg each, disc linear in Rb) and Ib = mb·Rb² [kg·m²].

µb: §7.1 (27) gives µb = 0.40, the black box of Fig. 22 prints 0.46 (and 0.40 beside
it). The text value 0.40 (mean of ceramic-pad data the text cites) is the default; the
black-box value is available by setting ``pad_friction``.

ESP (§7.5, (32)(33)): the wanted yaw rate Ẏr,want = vx/Rturn from the front-left steer
angle; ``StabilityProgram`` compares it with the measured yaw rate and brakes one wheel.
The thesis's Fig. 23 (its decision logic) is not in the text; the decision follows
standard ESP practice (van Zanten, "Bosch ESP systems: 5 years of experience", SAE
2000-01-1633): oversteer (|Ẏr| > |Ẏr,want|) brakes the OUTER FRONT wheel, understeer
(|Ẏr| < |Ẏr,want|) the INNER REAR wheel, both giving a yaw moment against the error.
Thresholds and gain are design fields (see their docstrings).

Sign conventions: brake torques are magnitudes >= 0 that oppose wheel rotation; their
dissipation is ``friction_power_W``. Yaw rates and steer angles are ISO 8855 (z up):
> 0 is a LEFT turn. Wheel order everywhere: front-left, front-right, rear-left, rear-right.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.core.checks import require_range
from hev_gym.core.deprecation import renamed_module_attributes
from hev_gym.kernels import driveline as kernel

WHEEL_ORDER = ("front_left", "front_right", "rear_left", "rear_right")
"""Order of the last axis of every per-wheel array of this module."""


# --------------------------------------------------------------------------- design


@dataclass(frozen=True)
class BrakesDesign:
    """Design of the four disc brakes (§7) and of the stability program (§7.5).

    ``front_disc_radius_m`` and ``rear_to_front_radius`` are the thesis's optimisation
    parameters Rb,f and Rb,r/Rb,f (dotted names ``brakes.*``; T14: 200 mm and 1/2).
    """

    front_disc_radius_m: float = 0.2
    """Rb,f [m]: front disc (effective friction) radius (26)."""
    rear_to_front_radius: float = 0.5
    """Rb,r/Rb,f [-]: rear-to-front disc radius ratio; fixes the brake balance (§7.4)."""
    max_pressure_Pa: float = 100e5
    """pb,max [Pa]: master-cylinder pressure at full pedal, 100 bar (25)."""
    pad_friction: float = 0.40
    """µb [-]: pad-to-disc friction coefficient (27); Fig. 22 prints 0.46 (module notes)."""
    pad_area_m2: float = 80e-4
    """Ab [m²]: pad contact area, 80 cm² (27), same front and rear."""
    esp_enabled: bool = True
    """Whether the ESP (§7.5) may brake single wheels."""
    esp_yaw_threshold_rad_s: float = 0.05
    """ESP dead band, absolute part [rad/s]. The thesis gives none. 0.05 rad/s (2.9 °/s)
    is above the noise and offset of a production yaw-rate sensor and well below the
    error of a car that has started to slide."""
    esp_relative_threshold: float = 0.10
    """ESP dead band, relative part [-] of |Ẏr,want|: the kinematic target (32) ignores
    the tyres' slip angles, so a normally understeering car is 5-10 % below it in a
    steady turn; 10 % keeps the ESP out of normal cornering."""
    esp_gain_Nms_rad: float = 2000.0
    """ESP proportional gain [N·m per rad/s of yaw-rate error beyond the dead band].
    A wheel torque C at the half-track wv/2 ~ 0.79 m on a 0.339 m tyre is a yaw moment
    ~2.3·C; with a yaw inertia of ~2500 kg·m² (1.5 t coupé) 2000 N·m per rad/s corrects
    an error in about 0.5 s, the response time of a production ESP."""
    esp_max_torque_Nm: float = 1500.0
    """ESP cap on the single-wheel torque [N·m]: about half the front wheel's full-pedal
    torque (3200 N·m with the defaults), so the intervention corrects without locking the
    wheel; also capped at the wheel's own maximum."""
    esp_min_speed_m_s: float = 5.0
    """Speed below which the ESP stays off [m/s]: (32) divides by a turn radius that the
    kinematic model only gives at speed, and the tyre model is not valid at walking pace
    (Part II §3.5 stops below 10 km/h)."""

    def __post_init__(self) -> None:
        require_range(
            "brakes.front_disc_radius_m",
            self.front_disc_radius_m,
            0.0,
            0.5,
            low_open=True,
            unit="m",
        )
        require_range(
            "brakes.rear_to_front_radius", self.rear_to_front_radius, 0.0, 2.0, low_open=True
        )
        require_range(
            "brakes.max_pressure_Pa", self.max_pressure_Pa, 0.0, 300e5, low_open=True, unit="Pa"
        )
        require_range("brakes.pad_friction", self.pad_friction, 0.0, 1.0, low_open=True)
        require_range("brakes.pad_area_m2", self.pad_area_m2, 0.0, 0.1, low_open=True, unit="m2")
        if not isinstance(self.esp_enabled, (bool, np.bool_)):
            raise ValueError(f"brakes.esp_enabled={self.esp_enabled!r} must be True or False")
        require_range(
            "brakes.esp_yaw_threshold_rad_s", self.esp_yaw_threshold_rad_s, 0.0, None, unit="rad/s"
        )
        require_range("brakes.esp_relative_threshold", self.esp_relative_threshold, 0.0, 1.0)
        require_range(
            "brakes.esp_gain_Nms_rad", self.esp_gain_Nms_rad, 0.0, None, unit="N·m·s/rad"
        )
        require_range("brakes.esp_max_torque_Nm", self.esp_max_torque_Nm, 0.0, None, unit="N·m")
        require_range("brakes.esp_min_speed_m_s", self.esp_min_speed_m_s, 0.0, None, unit="m/s")

    # ----------------------------------------------------------------- derived (30)(31)

    @property
    def rear_disc_radius_m(self) -> float:
        """Return Rb,r = (Rb,r/Rb,f)·Rb,f [m]."""
        return self.rear_to_front_radius * self.front_disc_radius_m

    @property
    def mass_front_kg(self) -> float:
        """Return the brake mass of ONE front wheel mb,f = 5 + 2·0.8 + 7.00·Rb,f [kg] (30)."""
        return 5.0 + 2.0 * 0.8 + 7.00 * self.front_disc_radius_m  # (30)

    @property
    def mass_rear_kg(self) -> float:
        """Return the brake mass of ONE rear wheel mb,r = 5 + 2·0.8 + 7.00·Rb,r [kg] (30)."""
        return 5.0 + 2.0 * 0.8 + 7.00 * self.rear_disc_radius_m  # (30)

    @property
    def inertia_front_kgm2(self) -> float:
        """Return the brake inertia of ONE front wheel Ib,f = mb,f·Rb,f² [kg·m²] (31)."""
        return self.mass_front_kg * self.front_disc_radius_m**2  # (31)

    @property
    def inertia_rear_kgm2(self) -> float:
        """Return the brake inertia of ONE rear wheel Ib,r = mb,r·Rb,r² [kg·m²] (31)."""
        return self.mass_rear_kg * self.rear_disc_radius_m**2  # (31)

    @property
    def total_mass_kg(self) -> float:
        """Return the mass of the four brakes 2·(mb,f + mb,r) [kg] (30)."""
        return 2.0 * (self.mass_front_kg + self.mass_rear_kg)

    def build(self) -> Brakes:
        """Return the runtime brakes (with their ``esp``) for this design (cached)."""
        return _build_brakes(self)


@functools.lru_cache(maxsize=64)
def _build_brakes(design: BrakesDesign) -> Brakes:
    return Brakes(design)


# --------------------------------------------------------------------------- runtime


class Brakes:
    """Runtime brakes: pedal -> disc torques (25)-(28), regenerative blending (29).

    Attributes:
        esp: the ``StabilityProgram`` of this design.
        max_front_per_wheel_Nm: Cb,f at kb = 1 [N·m].
        max_rear_axle_Nm: Cb,r at kb = 1 [N·m].
    """

    def __init__(self, design: BrakesDesign) -> None:
        self.design = design
        d = design
        caliper_pressure_max_Pa = d.max_pressure_Pa / 4.0
        # (26) per front wheel and (28) rear axle, per unit caliper pressure
        self._front_per_Pa = 2.0 * d.pad_friction * d.front_disc_radius_m * d.pad_area_m2
        self._rear_axle_per_Pa = 4.0 * d.pad_friction * d.rear_disc_radius_m * d.pad_area_m2
        self.max_front_per_wheel_Nm = self._front_per_Pa * caliper_pressure_max_Pa
        self.max_rear_axle_Nm = self._rear_axle_per_Pa * caliper_pressure_max_Pa
        self.esp = StabilityProgram(self)

    def caliper_pressure_Pa(self, brake_load: ArrayLike) -> np.ndarray:
        """Return pb = kb·pb,max/4 [Pa] (25); kb is clipped to [0, 1]."""
        kb = np.clip(np.asarray(brake_load, dtype=float), 0.0, 1.0)
        return kb * self.design.max_pressure_Pa / 4.0  # (25) and pb = pb,mc/4

    def torques_Nm(self, brake_load: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Return (front_per_wheel_Nm, rear_axle_Nm) demanded by the pedal kb (25)(26)(28).

        ``front_per_wheel_Nm`` = Cb,f,l = Cb,f,r = 2·µb·pb·Rb,f·Ab (26) for EACH front wheel;
        ``rear_axle_Nm`` = Cb,r = 4·µb·pb·Rb,r·Ab (28) for the whole rear axle, before the
        regenerative blending of ``blend_regen``.
        """
        pb = self.caliper_pressure_Pa(brake_load)
        return self._front_per_Pa * pb, self._rear_axle_per_Pa * pb  # (26), (28)

    @staticmethod
    def blend_regen(
        rear_axle_Nm: ArrayLike, regen_max_Nm: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return (regen_Nm, rear_per_wheel_friction_Nm) by the priority rule (29a)(29b).

        Args:
            rear_axle_Nm: rear-axle demand Cb,r >= 0 [N·m] from ``torques_Nm``.
            regen_max_Nm: Cb,e,max >= 0, the largest braking torque the ETM can absorb AT
                THE AXLE [N·m] (negative values are treated as 0).

        ``regen_Nm`` (Cb,e, at the axle) + 2·``rear_per_wheel_friction_Nm`` == rear demand.
        """
        demand = np.maximum(np.asarray(rear_axle_Nm, dtype=float), 0.0)
        cap = np.maximum(np.asarray(regen_max_Nm, dtype=float), 0.0)
        regen = np.minimum(demand, cap)  # (29a) Cb,e = Cb,r if Cb,r <= Cb,e,max
        friction_per_wheel = 0.5 * (demand - regen)  # (29b) ½(Cb,r - Cb,e,max)
        return regen, friction_per_wheel

    @staticmethod
    def friction_power_W(torques_Nm: ArrayLike, wheel_speeds_rad_s: ArrayLike) -> np.ndarray:
        """Return the heat in the discs Σ|Cb·ωw| [W] (torques and speeds broadcast;
        summed over the last axis, e.g. the four wheels)."""
        t = np.abs(np.asarray(torques_Nm, dtype=float))
        w = np.abs(np.asarray(wheel_speeds_rad_s, dtype=float))
        return np.sum(t * w, axis=-1)


class StabilityProgram:
    """Electronic stability program (§7.5): wanted yaw rate (32)(33) and wheel braking.

    Built by ``Brakes``; uses the ``esp_*`` fields of the brake design. The law is the
    kernel ``hev_gym.kernels.driveline`` (``esp_desired_yaw_rate``,
    ``esp_wheel_brake_torques``); these methods broadcast numpy arrays over it.

    Attributes:
        tables: the kernel's ``DrivelineTables`` of these brakes (the split half is NaN).
    """

    def __init__(self, brakes: Brakes) -> None:
        self.design = brakes.design
        self.tables = kernel.driveline_tables_of(brakes, None)

    def desired_yaw_rate(
        self,
        vx_m_s: ArrayLike,
        front_left_steer_rad: ArrayLike,
        wheelbase_m: ArrayLike,
        track_m: ArrayLike,
    ) -> np.ndarray:
        """Return the yaw rate the driver wants Ẏr,want = vx/Rturn [rad/s] (32)(33).

        Rturn,f,l = |L/sin δ| (33) is the radius of the front-left wheel about the
        instantaneous centre on the rear-axle line; the centre of the car lies wv/2
        further out when that wheel is inside the turn (δ > 0, left turn) and wv/2 further
        in when it is outside (δ < 0), and L/2 ahead of the rear axle (32)
        (``kernels.driveline.esp_desired_yaw_rate``). Arguments broadcast.
        """
        shape, args = kernel.broadcast_flat(vx_m_s, front_left_steer_rad, wheelbase_m, track_m)
        out = np.empty(args[0].size)
        kernel.esp_desired_yaw_rate_many(self.tables, *args, out)
        return out.reshape(shape)

    def wheel_brake_torques(
        self, desired_yaw_rad_s: ArrayLike, actual_yaw_rad_s: ArrayLike, vx_m_s: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return (torques_Nm, active): the ESP's extra brake torque per wheel and a flag.

        ``torques_Nm`` has a last axis of 4 in ``WHEEL_ORDER`` (>= 0, at most one non-zero
        entry per vehicle); ``active`` is True where the ESP brakes a wheel.

        The yaw-rate error e = Ẏr - Ẏr,want is acted on outside the dead band
        ``esp_yaw_threshold_rad_s + esp_relative_threshold·|Ẏr,want|``, with torque
        ``esp_gain·(|e| - band)`` capped per wheel. A left wheel braked gives a yaw moment
        to the left (+), a right wheel to the right (-), so the wheel on the side of -e is
        braked: on the front axle when the car turns more than wanted (oversteer: e has
        the sign of the turn, the braked wheel is the outer front), on the rear axle when
        it turns less (understeer: the inner rear). The turn's sign is that of Ẏr,want,
        or of Ẏr when nothing is wanted (a spin on a straight is oversteer).
        """
        shape, args = kernel.broadcast_flat(desired_yaw_rad_s, actual_yaw_rad_s, vx_m_s)
        torques = np.empty((args[0].size, 4))
        active = np.empty(args[0].size, dtype=np.bool_)
        kernel.esp_wheel_brake_torques_many(self.tables, *args, torques, active)
        return torques.reshape(shape + (4,)), active.reshape(shape)



__getattr__ = renamed_module_attributes(__name__, {"BrakeDesign": "BrakesDesign"}, globals())  # old spelling
