"""Aerodynamic forces on the body and on the add-on wing — thesis §15, (95)-(99).

Body (§15.2, hypotheses of §15.1): drag Daero = ½ρ0·Cx·Sx·vx² (96) and side force
Fy,aero = ½ρ0·Cy·Sy·vy² (97) act at the centre of mass; the body lift
Laero = ½ρ0·Cz·Sz·vx² (98) too (hypothesis 5 places the "natural" forces at the CM).

Add-on (§15.3): one flat wing of lift coefficient Cz,add on its planform
Sadd,z = span·chord (T14: Cz,add = -2.0, i.e. downforce), acting at xL from the CM
(T14: -0.05 m, i.e. 5 cm behind it), and so producing a pitch moment. Its induced drag
coefficient is (99): Cx,add = (cdrag + 1/(π·eOsw·AR))·Cz,add², AR = span/chord = 2.8.
(99) is the lifting-line (parabolic-polar) result, which is referenced to the wing's
planform area, the same area as its lift coefficient; the thesis does not say which
area multiplies Cx,add, so the induced drag is ½ρ0·Cx,add·Sadd,z·vx². The wing's frontal
area Sadd,x = span·height is exposed for reference only (its profile drag is what
cdrag would carry, 0 by thin-airfoil theory).

Body values: BMW 6-series E63 coupé (2003-2010), the body of the thesis's animation;
its Fig. 65 with the values is not in the text. Dimensions from BMW's data sheet:
length 4.820 m, width 1.855 m, height 1.373 m. See each field for its value's source.

Conventions: vehicle axes ISO 8855 (x forward, y left, z up), velocity of the car
through still air (hypothesis 1). ``drag_N`` and ``side_N`` are RESISTIVE magnitudes
with the sign of the velocity component: the force on the car is
(-drag_N, -side_N, +lift_N). ``lift_N`` > 0 is upward (as Laero in (2)); the wing's
downforce makes it negative. ``pitch_moment_Nm`` is the moment about the car's +y axis
(left), > 0 nose-down, = -xL·Ladd. The thesis's Maero in (3)-(5) counts nose-up as
positive, so Maero = -pitch_moment_Nm.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.core.checks import require_range
from hev_gym.core.constants import AIR_DENSITY_KG_M3

# --------------------------------------------------------------------------- design


@dataclass(frozen=True)
class AeroDesign:
    """Aerodynamic design (§15): E63 body coefficients and areas, add-on wing.

    ``addon_lift_coefficient`` and ``lift_point_m`` are the thesis's optimisation
    parameters Cz,add and xL (dotted names ``aero.*``).
    """

    drag_coefficient: float = 0.30
    """Cx [-]: body drag coefficient on Sx (96). BMW's published cd of the E63 coupé is
    0.30 (0.29-0.31 over the variants)."""
    frontal_area_m2: float = 2.16
    """Sx [m²]: projected frontal area (96), 0.85·width·height = 0.85·1.855·1.373, the usual
    fill factor (0.8-0.9) of a passenger-car front view (Hucho, Aerodynamics of Road
    Vehicles)."""
    side_coefficient: float = 1.0
    """Cy [-]: side-force coefficient on Sy (97). The thesis takes it from Genta & Morello
    [27] as a function of width/height, a chart not reproduced in the text. The car's
    cross-section seen by a side flow is a prism of depth/height 1.855/1.373 = 1.35,
    whose 2-D drag coefficient is about 1.6 (Hoerner, Fluid-Dynamic Drag, 1965); the
    finite length (L/H = 3.5) and the ground reduce it to about 1.0, the order measured on
    cars at 90° yaw. Cy/Cx = 3.3, the "Cy >> Cx" of §15.2."""
    side_area_m2: float = 5.3
    """Sy [m²]: projected side area (97): length × (height − 0.13 m ground clearance) ×
    0.88 for the glasshouse taper and wheel arches, 4.820·1.243·0.88."""
    lift_coefficient: float = 0.08
    """Cz [-]: body lift coefficient on the plan area Sz (98), > 0 upward. Saloons and
    coupés lift with CL ≈ 0.3 on the frontal area (Hucho, Aerodynamics of Road
    Vehicles); on Sz that is 0.3·2.16/8.0 = 0.08."""
    plan_area_m2: float = 8.0
    """Sz [m²]: projected plan (Z-axis) area (98), 0.9·length·width = 0.9·4.820·1.855."""
    addon_lift_coefficient: float = -2.0
    """Cz,add [-]: lift coefficient of the add-on wing on Sadd,z, < 0 is downforce (T14)."""
    addon_span_m: float = 1.40
    """Wing span [m] (§15.4: Sadd,x = 140 × 15 cm², Sadd,z = 140 × 50 cm²)."""
    addon_chord_m: float = 0.50
    """Wing (mean) chord [m] (§15.4)."""
    addon_height_m: float = 0.15
    """Wing frontal height [m] (§15.4)."""
    oswald_efficiency: float = 0.8
    """eOsw [-]: Oswald span efficiency in (99). The thesis is silent. A rectangular
    flat wing of AR 2.8 has e ≈ 0.8 (lifting-line theory with the usual viscous
    correction, e.g. Anderson, Fundamentals of Aerodynamics); the ideal elliptic value
    is 1."""
    drag_compressibility: float = 0.0
    """cdrag [-]: the Cz,add²-proportional profile term of (99), 0 by thin-airfoil theory
    (§15.3)."""
    lift_point_m: float = -0.05
    """xL [m]: where the add-on lift acts, from the CM, > 0 forward (T14: -0.05 m)."""
    air_density_kg_m3: float = AIR_DENSITY_KG_M3
    """ρ0 [kg/m³]: air density, 1.184 kg/m³ (§15.2)."""

    def __post_init__(self) -> None:
        require_range("aero.drag_coefficient", self.drag_coefficient, 0.0, 2.0, low_open=True)
        require_range(
            "aero.frontal_area_m2", self.frontal_area_m2, 0.0, 10.0, low_open=True, unit="m2"
        )
        require_range("aero.side_coefficient", self.side_coefficient, 0.0, 3.0)
        require_range("aero.side_area_m2", self.side_area_m2, 0.0, 30.0, unit="m2")
        require_range("aero.lift_coefficient", self.lift_coefficient, -3.0, 3.0)
        require_range("aero.plan_area_m2", self.plan_area_m2, 0.0, 30.0, unit="m2")
        require_range("aero.addon_lift_coefficient", self.addon_lift_coefficient, -4.0, 4.0)
        require_range("aero.addon_span_m", self.addon_span_m, 0.0, 3.0, low_open=True, unit="m")
        require_range("aero.addon_chord_m", self.addon_chord_m, 0.0, 2.0, low_open=True, unit="m")
        require_range("aero.addon_height_m", self.addon_height_m, 0.0, 1.0, unit="m")
        require_range("aero.oswald_efficiency", self.oswald_efficiency, 0.0, 1.0, low_open=True)
        require_range("aero.drag_compressibility", self.drag_compressibility, 0.0, 1.0)
        require_range("aero.lift_point_m", self.lift_point_m, -3.0, 3.0, unit="m")
        require_range(
            "aero.air_density_kg_m3", self.air_density_kg_m3, 0.0, 2.0, low_open=True, unit="kg/m3"
        )

    # ----------------------------------------------------------------- add-on geometry

    @property
    def addon_frontal_area_m2(self) -> float:
        """Return Sadd,x = span·height [m²] (§15.4)."""
        return self.addon_span_m * self.addon_height_m

    @property
    def addon_plan_area_m2(self) -> float:
        """Return Sadd,z = span·chord [m²] (§15.4)."""
        return self.addon_span_m * self.addon_chord_m

    @property
    def aspect_ratio(self) -> float:
        """Return AR = span/mean chord [-] (§15.3; 2.8 with the defaults)."""
        return self.addon_span_m / self.addon_chord_m

    @property
    def induced_drag_coefficient(self) -> float:
        """Return Cx,add = (cdrag + 1/(π·eOsw·AR))·Cz,add² [-] on Sadd,z (99)."""
        k = self.drag_compressibility + 1.0 / (math.pi * self.oswald_efficiency * self.aspect_ratio)
        return k * self.addon_lift_coefficient**2  # (99)

    def build(self) -> Aero:
        """Return the runtime aerodynamics for this design (cached per design)."""
        return _build_aero(self)


@functools.lru_cache(maxsize=64)
def _build_aero(design: AeroDesign) -> Aero:
    return Aero(design)


# --------------------------------------------------------------------------- runtime


class Aero:
    """Runtime aerodynamics: forces and pitch moment (96)-(99), drag power.

    The constant products ½ρ0·C·S are folded at build time (hypothesis 3: coefficients
    do not change with speed). Pure and vectorised over velocities.
    """

    def __init__(self, design: AeroDesign) -> None:
        self.design = design
        d = design
        q = 0.5 * d.air_density_kg_m3
        self.body_drag_N_s2_m2 = q * d.drag_coefficient * d.frontal_area_m2  # (96)
        self.addon_drag_N_s2_m2 = q * d.induced_drag_coefficient * d.addon_plan_area_m2  # (99)
        self.side_N_s2_m2 = q * d.side_coefficient * d.side_area_m2  # (97)
        self.body_lift_N_s2_m2 = q * d.lift_coefficient * d.plan_area_m2  # (98)
        self.addon_lift_N_s2_m2 = q * d.addon_lift_coefficient * d.addon_plan_area_m2
        self.drag_N_s2_m2 = self.body_drag_N_s2_m2 + self.addon_drag_N_s2_m2

    def forces(
        self, vx_m_s: ArrayLike, vy_m_s: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return (drag_N, side_N, lift_N, pitch_moment_Nm) for the car's air velocity.

        ``drag_N`` (body (96) + wing induced drag (99)) and ``side_N`` (97) resist the
        motion (force on the car -drag_N along x, -side_N along y; both odd in their
        velocity). ``lift_N`` = body (98) + wing lift, > 0 upward. ``pitch_moment_Nm``
        = -xL·Ladd about +y, > 0 nose-down (module docstring).
        """
        vx = np.asarray(vx_m_s, dtype=float)
        vy = np.asarray(vy_m_s, dtype=float)
        if vx.shape != vy.shape:
            vx, vy = np.broadcast_arrays(vx, vy)
        vx2 = vx * vx
        drag = self.drag_N_s2_m2 * vx * np.abs(vx)  # (96) + (99)
        side = self.side_N_s2_m2 * vy * np.abs(vy)  # (97)
        addon_lift = self.addon_lift_N_s2_m2 * vx2
        lift = self.body_lift_N_s2_m2 * vx2 + addon_lift  # (98) body + add-on
        pitch = -self.design.lift_point_m * addon_lift  # add-on lift at xL
        return drag, side, lift, pitch

    def drag_N(self, vx_m_s: ArrayLike) -> np.ndarray:
        """Return the total drag (96)+(99) [N], with the sign of vx."""
        vx = np.asarray(vx_m_s, dtype=float)
        return self.drag_N_s2_m2 * vx * np.abs(vx)

    def drag_power_W(self, vx_m_s: ArrayLike) -> np.ndarray:
        """Return the power the drag dissipates Daero·vx [W] (>= 0)."""
        vx = np.asarray(vx_m_s, dtype=float)
        return self.drag_N(vx) * vx

    def power_W(self, vx_m_s: ArrayLike, vy_m_s: ArrayLike) -> np.ndarray:
        """Return the power dissipated by drag and side force together [W] (>= 0)."""
        drag, side, _, _ = self.forces(vx_m_s, vy_m_s)
        return drag * np.asarray(vx_m_s, dtype=float) + side * np.asarray(vy_m_s, dtype=float)
