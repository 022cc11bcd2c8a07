"""Rear differential: final drive, open / limited-slip / torque vectoring — thesis §14.

The hybrid torque Chev = Csh + Cetm (94) enters the differential at the motor-shaft speed
ωsh and leaves on the rear axle as Cw = idiff·ηdiff^sign·Chev, with
ωsh = idiff·(ωw,l + ωw,r)/2 (93). The mesh efficiency is applied in the direction of the
power flow (driving: η, overrun/regeneration: 1/η), as the gearbox does with (88), so the
final-drive mesh loss is >= 0 both ways.

The axle torque is then split between the two rear wheels; the split always conserves
torque, ``left + right == axle`` (the torque balance of the differential carrier):

* ``open``: 50/50.
* ``vectoring`` (91)(92): a fraction tvec = kvec·|Δrp| in [0, tvec,max] of |Cw| is moved to
  the outer wheel (Δrp > 0 is a right turn, so the left wheel is outer; the thesis's rack
  sign convention, §4.2/§14.2). kvec is given in %/mm as T14 prints it.
* ``lsd`` (§14.1): a clutch-pack LSD moves torque from the faster to the slower wheel,
  up to tdiff·|Cw|. Coulomb friction would switch with the sign of the speed
  difference; here the transfer is tdiff·|Cw|·tanh(Δω/ωs), smooth in Δω = ωfast - ωslow
  with ``lsd_smoothing_rad_s`` ωs, so the chassis integrator does not chatter around
  zero slip.

Power accounting (for the energy audit). With ωw = (ωw,l + ωw,r)/2:

* ``Chev·ωsh == Cw·ωw + loss_W`` (final-drive mesh loss, exact);
* ``Cw,l·ωw,l + Cw,r·ωw,r == Cw·ωw + transfer_power_W`` with
  ``transfer_power_W = (Cw,l - Cw,r)(ωw,l - ωw,r)/2`` (exact). It is < 0 when torque
  goes to the slower wheel (LSD, always): heat in the clutch pack. It is > 0 when torque
  goes to the faster wheel (vectoring in a normal turn): power that an active vectoring
  unit must supply. The thesis calls its vectoring "without loss of power" (§14.2) and
  models no such unit; the audit books this term by name.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.core.checks import require_range, unknown_name_error
from hev_gym.kernels import driveline as kernel

DIFFERENTIAL_MODES = kernel.SPLIT_MODES
"""Torque-split modes of the differential (§14)."""


# --------------------------------------------------------------------------- design


@dataclass(frozen=True)
class DifferentialDesign:
    """Design of the rear differential (§14): ratio, efficiency, split mode and gains.

    ``ratio``, ``lsd_transfer`` and ``vectoring_gain_per_mm`` are the thesis's optimisation
    parameters idiff, tdiff and kvec (dotted names ``differential.*``).
    """

    ratio: float = 4.5
    """idiff [-]: final-drive reduction ωsh/ωw (93)."""
    efficiency: float = 0.95
    """ηdiff [-]: final-drive mesh efficiency (93)."""
    mode: str = "vectoring"
    """Torque split: ``"open"``, ``"lsd"`` (§14.1) or ``"vectoring"`` (§14.2)."""
    lsd_transfer: float = 0.06
    """tdiff [-]: largest fraction of |Cw| the LSD moves to the slower wheel (§14.1)."""
    lsd_smoothing_rad_s: float = 1.0
    """ωs [rad/s]: wheel-speed difference at which the LSD transfer reaches tanh(1) = 76 %
    of tdiff·|Cw|. The thesis is silent. 1 rad/s is 0.34 m/s of tread speed on the
    0.339 m tyre, well under the 3-4 rad/s inner/outer difference of a 20 m turn at
    50 km/h, so the clutch pack acts like Coulomb friction in any real slip while the
    transfer stays smooth around zero difference."""
    vectoring_gain_per_mm: float = 1.07
    """kvec [%/mm]: torque-vectoring gain (92), as T14 prints it: tvec = kvec/100·|Δrp[mm]|."""
    max_transfer: float = 0.4
    """tvec,max [-]: cap of the vectoring fraction (92): at most 90 %/10 % of Cw (§14.2)."""
    mass_kg: float = 35.0
    """mdiff [kg]: differential mass (§14.3)."""

    def __post_init__(self) -> None:
        require_range("differential.ratio", self.ratio, 0.0, 20.0, low_open=True)
        require_range("differential.efficiency", self.efficiency, 0.0, 1.0, low_open=True)
        if self.mode not in DIFFERENTIAL_MODES:
            raise unknown_name_error("differential.mode", str(self.mode), DIFFERENTIAL_MODES)
        require_range("differential.lsd_transfer", self.lsd_transfer, 0.0, 0.5)
        require_range(
            "differential.lsd_smoothing_rad_s",
            self.lsd_smoothing_rad_s,
            0.0,
            None,
            low_open=True,
            unit="rad/s",
        )
        require_range(
            "differential.vectoring_gain_per_mm", self.vectoring_gain_per_mm, 0.0, None, unit="%/mm"
        )
        require_range("differential.max_transfer", self.max_transfer, 0.0, 0.5)
        require_range("differential.mass_kg", self.mass_kg, 0.0, None, unit="kg")

    def build(self) -> Differential:
        """Return the runtime differential for this design (cached per design)."""
        return _build_differential(self)


@functools.lru_cache(maxsize=64)
def _build_differential(design: DifferentialDesign) -> Differential:
    return Differential(design)


# --------------------------------------------------------------------------- runtime


class Differential:
    """Runtime differential: final drive (93), wheel split (91)(92) or LSD, power flows.

    Pure, vectorised methods; torques in N·m, speeds in rad/s, rack displacement in m.

    Attributes:
        tables: the kernel's ``DrivelineTables`` of this differential (the ESP half is NaN).
    """

    def __init__(self, design: DifferentialDesign) -> None:
        self.design = design
        self.ratio = design.ratio
        self.mass_kg = design.mass_kg
        self.tables = kernel.driveline_tables_of(None, self)

    # ----------------------------------------------------------------- final drive (93)

    def axle_torque_Nm(self, shaft_torque_Nm: ArrayLike) -> np.ndarray:
        """Return the rear-axle torque Cw = idiff·ηdiff^sign(Chev)·Chev [N·m] (93).

        ``shaft_torque_Nm`` is Chev = Csh + Cetm (94). Driving (Chev > 0) loses the mesh
        loss on the way to the wheels; overrun (Chev < 0, engine or regenerative braking)
        needs |Cw| = idiff·|Chev|/η from the wheels.
        """
        c = np.asarray(shaft_torque_Nm, dtype=float)
        return self.ratio * self.design.efficiency ** np.sign(c) * c  # (93)

    def shaft_speed_rad_s(
        self, wheel_left_rad_s: ArrayLike, wheel_right_rad_s: ArrayLike
    ) -> np.ndarray:
        """Return the motor-shaft speed ωsh = idiff·(ωw,o + ωw,i)/2 [rad/s] (93)."""
        wl = np.asarray(wheel_left_rad_s, dtype=float)
        wr = np.asarray(wheel_right_rad_s, dtype=float)
        return self.ratio * 0.5 * (wl + wr)  # (93)

    def loss_W(self, shaft_torque_Nm: ArrayLike, shaft_speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the final-drive mesh loss [W]: ``Chev·ωsh == Cw·ωsh/idiff + loss_W``."""
        c = np.asarray(shaft_torque_Nm, dtype=float)
        w = np.asarray(shaft_speed_rad_s, dtype=float)
        return c * w - self.axle_torque_Nm(c) * (w / self.ratio)

    # ----------------------------------------------------------------- wheel split

    def vectoring_fraction(self, rack_m: ArrayLike) -> np.ndarray:
        """Return tvec = kvec·|Δrp| clipped to [0, tvec,max] [-] (92); Δrp in m.

        The kernel ``kernels.driveline.vectoring_fraction`` at each entry (plots, docs).
        """
        shape, (rack,) = kernel.broadcast_flat(rack_m)
        out = np.array([kernel.vectoring_fraction(self.tables, r) for r in rack.tolist()])
        return out.reshape(shape)

    def split(
        self,
        axle_torque_Nm: ArrayLike,
        rack_m: ArrayLike,
        wheel_left_rad_s: ArrayLike,
        wheel_right_rad_s: ArrayLike,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return the rear wheel torques (left_Nm, right_Nm); left + right == axle torque.

        The kernel ``kernels.driveline.differential_split`` over broadcast arrays.

        Args:
            axle_torque_Nm: Cw [N·m], from ``axle_torque_Nm``.
            rack_m: rack-and-pinion displacement Δrp [m], > 0 in a right turn (§14.2).
            wheel_left_rad_s, wheel_right_rad_s: rear wheel speeds [rad/s] (LSD only).
        """
        shape, args = kernel.broadcast_flat(axle_torque_Nm, rack_m, wheel_left_rad_s,
                                            wheel_right_rad_s)
        left = np.empty(args[0].size)
        right = np.empty(args[0].size)
        kernel.differential_split_many(self.tables, *args, left, right)
        return left.reshape(shape), right.reshape(shape)

    @staticmethod
    def transfer_power_W(
        left_Nm: ArrayLike,
        right_Nm: ArrayLike,
        wheel_left_rad_s: ArrayLike,
        wheel_right_rad_s: ArrayLike,
    ) -> np.ndarray:
        """Return the power moved by the uneven split [W] (module docstring).

        ``Cl·ωl + Cr·ωr == (Cl + Cr)·(ωl + ωr)/2 + transfer_power_W`` exactly; < 0 is heat
        in the LSD clutch pack, > 0 is supplied by the (ideal) vectoring unit.
        """
        cl = np.asarray(left_Nm, dtype=float)
        cr = np.asarray(right_Nm, dtype=float)
        wl = np.asarray(wheel_left_rad_s, dtype=float)
        wr = np.asarray(wheel_right_rad_s, dtype=float)
        return 0.5 * (cl - cr) * (wl - wr)

    @staticmethod
    def wheel_power_W(
        left_Nm: ArrayLike,
        right_Nm: ArrayLike,
        wheel_left_rad_s: ArrayLike,
        wheel_right_rad_s: ArrayLike,
    ) -> np.ndarray:
        """Return the power delivered to the two rear wheels Cl·ωl + Cr·ωr [W]."""
        return np.asarray(left_Nm, dtype=float) * np.asarray(
            wheel_left_rad_s, dtype=float
        ) + np.asarray(right_Nm, dtype=float) * np.asarray(wheel_right_rad_s, dtype=float)
