"""1-D longitudinal chassis for drive cycles — thesis (1), (2), (9), (90), (96).

The car moves along a straight, flat road (α = 0). Newton's law (1) along x, with the
driveline inertia folded into the effective mass me of (90), reads

    me·dv/dt = F_axle − F_brake − Rx − Daero,

where F_axle = C_axle/Re is the powertrain's axle torque (regeneration included) at the
rolling radius, F_brake = ΣCb/Re the friction brakes, Rx = ϕ·ΣWi the rolling resistance
(9) with the wheel loads of (2), ΣWi = m·g − Laero (downforce < 0 raises the load), and
Daero = ½ρ0·Cx·Sx·v² (96) plus the add-on wing's induced drag (99).

Effective mass (90): me = (1.04 + 0.0025·(idiff·ig)²)·m with the engaged gear. When the
engine is declutched (engine off: the thesis's PSD opens the clutches when the thermal
path carries no torque), the gearbox and engine no longer turn with the wheels; only the
ETM on the motor shaft (ωsh = idiff·ωw) and the differential do, and the same reflected-
inertia law with the motor-shaft ratio alone gives me = (1.04 + 0.0025·idiff²)·m
(``coupled=False``). The thesis is silent on this case (docs/deviations/cycle_env.md).

Step (``LongitudinalChassis.step``), exact and semi-implicit:

* the drag is linearly implicit, D = c·v0·v1, so the step is unconditionally stable;
* friction brakes, rolling resistance and a braking (negative) axle force are Coulomb
  forces: they can stop the car inside a step but never reverse it. When the free
  update would end below zero speed, the car stops exactly (v1 = 0) and those opposing
  forces are scaled by the one factor λ ∈ [0, 1] that makes the momentum balance hold;
  a car at rest whose push does not beat them stays at rest (static friction);
* the energies are booked with the step's mean speed v̄ = (v0 + v1)/2, so that
  ``drive_J == kinetic_change_J + brake_J + rolling_J + drag_J`` holds exactly (to
  float rounding) for every step: ½·me·(v1² − v0²) = me·(v1 − v0)·v̄ = Δt·v̄·ΣF.

Everything is pure and vectorised: arrays of shape (N,) (a batch of cars) or scalars.
The formulas are written once, as compiled scalar functions in
``hev_gym.kernels.chassis`` (``effective_mass_factor``, ``wheel_load``, ``road_rolling``,
``aero_drag``, ``longitudinal_step``), which compiled step loops call directly with
``LongitudinalChassis.tables``; the methods here evaluate them over numpy arrays.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.core.checks import require_range
from hev_gym.core.constants import GRAVITY_M_S2
from hev_gym.kernels import chassis as kernel

if TYPE_CHECKING:
    from hev_gym.components.vehicle import Vehicle

# --------------------------------------------------------------------------- design


@dataclass(frozen=True)
class LongitudinalChassisDesign:
    """Parameters of the 1-D chassis (§3, §13.4, §15). :meth:`from_vehicle` fills them
    from a built vehicle; every field is validated.

    Mass that follows the fuel (SPEC §2.10) is passed to each step, so the design holds
    no mass; the effective mass comes from :meth:`LongitudinalChassis.effective_mass_kg`.
    """

    wheel_radius_m: float = 0.339
    """Re [m]: rolling radius that turns the axle torque into a road force (6)."""
    rolling_resistance: float = 0.013
    """ϕ [-]: rolling-resistance coefficient of (9), the same on every wheel."""
    drag_N_s2_m2: float = 0.62
    """½ρ0·Cx·Sx (96) + ½ρ0·Cx,add·Sadd (99) [N·s²/m²]: total drag per speed squared."""
    lift_N_s2_m2: float = -0.45
    """½ρ0·(Cz·Sz + Cz,add·Sadd) (98) [N·s²/m²]: lift per speed squared (< 0: downforce),
    which unloads the wheels in (2) and so changes the rolling resistance (9)."""
    diff_ratio: float = 4.5
    """idiff [-]: differential ratio, ωsh = idiff·ωw (93), in the effective mass (90)."""
    gear_ratios: tuple[float, ...] = (3.5, 2.2, 1.7, 1.3, 1.0, 0.8)
    """ig,1..ig,n [-]: gearbox ratios ωt/ωsh (87), in the effective mass (90)."""
    gravity_m_s2: float = GRAVITY_M_S2
    """g [m/s²]."""

    def __post_init__(self) -> None:
        require_range("longitudinal.wheel_radius_m", self.wheel_radius_m, 0.1, 1.0, unit="m")
        require_range("longitudinal.rolling_resistance", self.rolling_resistance, 0.0, 0.1)
        require_range("longitudinal.drag_N_s2_m2", self.drag_N_s2_m2, 0.0, 10.0, unit="N·s²/m²")
        require_range("longitudinal.lift_N_s2_m2", self.lift_N_s2_m2, -10.0, 10.0, unit="N·s²/m²")
        require_range("longitudinal.diff_ratio", self.diff_ratio, 0.5, 20.0)
        try:
            ratios = tuple(float(r) for r in self.gear_ratios)
        except (TypeError, ValueError):
            raise ValueError(
                f"longitudinal.gear_ratios={self.gear_ratios!r} must be a sequence of numbers"
            ) from None
        if not 1 <= len(ratios) <= 12:
            raise ValueError(
                f"longitudinal.gear_ratios={self.gear_ratios!r} must hold 1 to 12 ratios"
            )
        for j, r in enumerate(ratios, start=1):
            require_range(f"longitudinal.gear_ratios[{j}]", r, 0.0, 10.0, low_open=True)
        object.__setattr__(self, "gear_ratios", ratios)
        require_range("longitudinal.gravity_m_s2", self.gravity_m_s2, 0.0, 30.0, low_open=True)

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle) -> LongitudinalChassisDesign:
        """Return the design of a built :class:`hev_gym.components.vehicle.Vehicle`'s 1-D chassis."""
        d = vehicle.design
        aero = vehicle.aero
        return cls(
            wheel_radius_m=float(vehicle.wheel_radius_m),
            rolling_resistance=float(d.tire.rolling_resistance),
            drag_N_s2_m2=float(aero.drag_N_s2_m2),
            lift_N_s2_m2=float(aero.body_lift_N_s2_m2) + float(aero.addon_lift_N_s2_m2),
            diff_ratio=float(d.differential.ratio),
            gear_ratios=tuple(float(r) for r in d.gearbox.ratios),
        )

    def build(self) -> LongitudinalChassis:
        """Return the runtime chassis for this design (cached per design)."""
        return _build_chassis(self)


@functools.lru_cache(maxsize=64)
def _build_chassis(design: LongitudinalChassisDesign) -> LongitudinalChassis:
    return LongitudinalChassis(design)


# --------------------------------------------------------------------------- runtime


@dataclass(frozen=True)
class LongitudinalStep:
    """What one chassis step did (arrays broadcast over the batch).

    Forces are the ones actually applied (after the stop logic), positive in their own
    sense: ``drive_force_N`` along the motion (< 0 when the axle brakes), the other
    three resisting. Energies over the step [J] satisfy
    ``drive_J == kinetic_change_J + brake_J + rolling_J + drag_J``.
    """

    speed_m_s: np.ndarray
    accel_m_s2: np.ndarray
    stopped: np.ndarray
    drive_force_N: np.ndarray
    brake_force_N: np.ndarray
    rolling_force_N: np.ndarray
    drag_force_N: np.ndarray
    drive_J: np.ndarray
    brake_J: np.ndarray
    rolling_J: np.ndarray
    drag_J: np.ndarray
    kinetic_change_J: np.ndarray


def _flat(*values: ArrayLike) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Return (broadcast shape, contiguous flat float copies) of the arguments."""
    arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in values))
    return arrays[0].shape, [np.ascontiguousarray(a.ravel()) for a in arrays]


class LongitudinalChassis:
    """Runtime 1-D chassis: effective mass (90), resistances (9)(96), the exact step.

    ``tables`` (:class:`~hev_gym.kernels.chassis.LongitudinalTables`) is what the
    compiled kernels read.
    """

    def __init__(self, design: LongitudinalChassisDesign) -> None:
        self.design = design
        self.wheel_radius_m = design.wheel_radius_m
        self.ratios = np.asarray(design.gear_ratios, dtype=float)
        self.tables = kernel.longitudinal_tables(design)
        # (90): me/m per gear when the gearbox turns with the wheels, and declutched
        self.coupled_factors = self.tables.coupled_factors
        self.declutched_factor = self.tables.declutched_factor

    # ----------------------------------------------------------------- (90)

    def effective_mass_factor(self, gear: ArrayLike, coupled: ArrayLike = True) -> np.ndarray:
        """Return me/m of (90) [-]: the engaged gear's when ``coupled``, else the motor
        shaft's alone (engine declutched)."""
        g = np.asarray(gear)
        if not np.all((g >= 1) & (g <= self.ratios.size)):
            raise ValueError(
                f"gear={gear!r} is out of range; allowed gears are 1..{self.ratios.size}"
            )
        coupled_f = self.coupled_factors[np.asarray(g, dtype=int) - 1]
        return np.where(np.asarray(coupled, dtype=bool), coupled_f, self.declutched_factor)

    def effective_mass_kg(
        self, mass_kg: ArrayLike, gear: ArrayLike, coupled: ArrayLike = True
    ) -> np.ndarray:
        """Return me = (1.04 + 0.0025·(idiff·ig)²)·m [kg] (90) (``coupled=False``: ig → 1)."""
        return self.effective_mass_factor(gear, coupled) * np.asarray(mass_kg, dtype=float)

    # ----------------------------------------------------------------- resistances

    def _road(self, which: int, mass_kg: ArrayLike, speed_m_s: ArrayLike) -> np.ndarray:
        shape, (m, v) = _flat(mass_kg, speed_m_s)
        out = np.empty(m.size)
        kernel.road_loads_many(self.tables, which, m, v, out)
        return out.reshape(shape)[()]

    def wheel_load_N(self, mass_kg: ArrayLike, speed_m_s: ArrayLike) -> np.ndarray:
        """Return ΣWi = m·g − Laero [N] (2) on a flat road (≥ 0)."""
        return self._road(0, mass_kg, speed_m_s)

    def rolling_resistance_N(self, mass_kg: ArrayLike, speed_m_s: ArrayLike) -> np.ndarray:
        """Return Rx = ϕ·ΣWi [N] (9), a magnitude (it opposes rolling)."""
        return self._road(1, mass_kg, speed_m_s)

    def drag_N(self, speed_m_s: ArrayLike) -> np.ndarray:
        """Return Daero = ½ρ0·Cx·Sx·v² (96) plus the wing's induced drag (99) [N] (v ≥ 0)."""
        return self._road(2, 0.0, speed_m_s)

    def road_load_N(self, mass_kg: ArrayLike, speed_m_s: ArrayLike) -> np.ndarray:
        """Return Rroad = Rx + Daero [N] (95) on a flat road at steady speed (v ≥ 0)."""
        return self._road(3, mass_kg, speed_m_s)

    # ----------------------------------------------------------------- step (1)

    def step(
        self,
        speed_m_s: ArrayLike,
        drive_force_N: ArrayLike,
        brake_force_N: ArrayLike,
        mass_kg: ArrayLike,
        effective_mass_kg: ArrayLike,
        dt_s: float,
    ) -> LongitudinalStep:
        """Return the :class:`LongitudinalStep` of one exact semi-implicit step of (1).

        Args:
            speed_m_s: v0 ≥ 0 at the start of the step (negative values are taken as 0).
            drive_force_N: F_axle = C_axle/Re [N], signed (< 0: the axle brakes, e.g. regen).
            brake_force_N: friction-brake force ΣCb/Re ≥ 0 [N].
            mass_kg: m [kg], the load for the rolling resistance (2)(9).
            effective_mass_kg: me [kg] of (90) for this step.
            dt_s: step length [s] > 0.
        """
        if not dt_s > 0.0:
            raise ValueError(f"dt_s={dt_s!r} must be > 0")
        shape, (v0, f, fb, m, me) = _flat(
            speed_m_s, drive_force_N, brake_force_N, mass_kg, effective_mass_kg)
        out = np.empty((12, v0.size))
        kernel.longitudinal_many(self.tables, v0, f, fb, m, me, float(dt_s), out)
        r = [row.reshape(shape) for row in out]
        return LongitudinalStep(
            speed_m_s=r[0],
            accel_m_s2=r[1],
            stopped=r[2] > 0.5,
            drive_force_N=r[3],
            brake_force_N=r[4],
            rolling_force_N=r[5],
            drag_force_N=r[6],
            drive_J=r[7],
            brake_J=r[8],
            rolling_J=r[9],
            drag_J=r[10],
            kinetic_change_J=r[11],
        )
