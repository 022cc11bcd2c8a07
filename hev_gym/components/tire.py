"""Tyre-to-ground contact: vertical force (18), magic formula, rolling resistance (9).

Vertical force (§5.2, (18)): Fvert = Kw,rad·pw + ϱw,rad·ṗw with the penetration
pw = Rw - Re, clamped at >= 0 (the road can only push) and 0 out of contact (pw <= 0).

Contact forces (§5.2): the magic formula of E. Bakker, L. Nyborg and H. B. Pacejka,
"Tyre modelling for use in vehicle dynamics studies", SAE paper 870421 (1987), with the
coefficient set published there (also tabulated in J. Y. Wong, Theory of Ground Vehicles
[4], ch. 1)::

    y(x) = D·sin(C·arctan(B·φ)) + Sv,   φ = (1 - E)·(x + Sh) + (E/B)·arctan(B·(x + Sh))

with the load Fz in kN, the longitudinal slip in % (x = 100·κ), the slip angle and the
camber in degrees, forces in N and the aligning torque in N·m, as in the paper:

* longitudinal Fx: C = 1.65, D = b1·Fz² + b2·Fz, BCD = (b3·Fz² + b4·Fz)·exp(-b5·Fz),
  E = b6·Fz² + b7·Fz + b8;
* lateral Fy: C = 1.30, D = a1·Fz² + a2·Fz, BCD = a3·sin(a4·arctan(a5·Fz)),
  E = a6·Fz² + a7·Fz + a8; camber γ: Sh = a9·γ, Sv = (a10·Fz² + a11·Fz)·γ,
  B -> B·(1 - a12·|γ|) (a13 = 0 in the published set, its term is omitted);
* aligning Mz: C = 2.40, D = c1·Fz² + c2·Fz, BCD = (c3·Fz² + c4·Fz)·exp(-c5·Fz),
  E = c6·Fz² + c7·Fz + c8 (camber terms c9-c13 are not used: the thesis neither gives
  nor optimises camber, Part III §3.1, and the chassis runs at zero camber).

Signs (the paper's, which match ISO 8855 with z up): Fx > 0 for κ > 0 (driving),
Fy > 0 for α > 0, and Mz < 0 for α > 0 (self-aligning: the lateral force acts behind the
contact centre). The caller defines α so that the tyre force opposes the contact
patch's lateral sliding, e.g. α = -atan(vy,contact/|vx|) in the wheel's ISO axes.

Road friction µttg: the published set is a dry road (peak µ ~ 1). ``road_friction``
scales the peaks D (and Sv) and divides B by the same factor, so the slip stiffness BCD,
a property of the carcass, is unchanged on a slippery road; only saturation comes earlier.

Loads beyond the measured range: the quadratic D(Fz) of the fit turns over at 23 kN
(lateral) and the fit was made for passenger-car loads. Above ``max_model_load_N`` the
coefficients are held at that load and the forces scaled in proportion to Fz (constant
friction coefficient), so a transient load spike in the chassis never reduces grip.

Combined slip: the normalised-slip method proposed with the model by Bakker, Nyborg and
Pacejka (1987). With κp(Fz), αp(Fz) the slips at which the pure curves peak,
sx = κ/κp, sy = α/αp, s = sqrt(sx² + sy²)::

    Fx = (sx/s)·Fx0(s·κp),   Fy = (sy/s)·Fy0(s·αp),   Mz = (sy/s)·Mz0(s·αp)

Pure slip is recovered exactly (sy = 0 or sx = 0), both forces reach their peaks at the
same normalised slip s = 1, and (Fx/Dx)² + (Fy/Dy)² <= 1 (the friction ellipse). The
paper's further ε-correction of Fy at large longitudinal slip and the Fx·(lateral
deflection) part of Mz are not included. |Fx| and |Fy| are capped at their pure-slip
values at the same κ and α (``combined_forces``). κp and αp are tabulated over the load
once per design.

Rolling resistance (9): Rx = ϕ·W, returned as a magnitude (it opposes rolling).

Runtime: the formulas are written once, as compiled functions in ``hev_gym.kernels.tire``
(which the chassis call in their step loops); :class:`Tire` builds their per-design
tables and evaluates them over numpy arrays for plots, docs and tests.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.core.checks import require_range
from hev_gym.kernels import tire as kernel
from hev_gym.kernels.tire import (
    ALIGNING_1987,
    LATERAL_1987,
    LONGITUDINAL_1987,
    SHAPE_ALIGNING,
    SHAPE_LATERAL,
    SHAPE_LONGITUDINAL,
)

__all__ = [
    "ALIGNING_1987",
    "LATERAL_1987",
    "LONGITUDINAL_1987",
    "SHAPE_ALIGNING",
    "SHAPE_LATERAL",
    "SHAPE_LONGITUDINAL",
    "Tire",
    "TireDesign",
    "coefficients_1987",
]


# --------------------------------------------------------------------------- design


@dataclass(frozen=True)
class TireDesign:
    """Design of one tyre/wheel (§5.2): size, radial stiffness and damping (18), ϕ (9), µttg.

    Defaults are for the 245/45 R18 tyre of a BMW 6-series E63 on an 18-inch alloy rim.
    """

    radius_m: float = 0.339
    """Rw [m]: unloaded radius, 18 in/2 + 0.45·245 mm = 0.2286 + 0.1103 m (ETRTO size)."""
    radial_stiffness_N_m: float = 250e3
    """Kw,rad [N/m]: radial stiffness (18). A 245/45 R18 at 2.3-2.5 bar deflects about
    16 mm under 4 kN; passenger-car tyres measure 200-300 kN/m (Wong [4], ch. 1)."""
    radial_damping_Ns_m: float = 500.0
    """ϱw,rad [N·s/m]: radial damping (18). Rolling tyres have little damping: with a
    ~45 kg unsprung corner this is ζ = c/(2·sqrt(k·m)) = 0.07, inside the 0.03-0.1 band
    used for radial tyres in ride models."""
    rolling_resistance: float = 0.013
    """ϕ [-]: rolling-resistance coefficient (9), the same on both axles (§3.1)."""
    road_friction: float = 1.0
    """µttg [-]: tyre-to-ground friction relative to the dry road of the 1987 data."""
    rim_tire_inertia_kgm2: float = 1.2
    """Iw [kg·m²]: spin inertia of rim + tyre. A 245/45 R18 tyre (~11 kg, tread and belts
    near 0.3 m: ~0.9 kg·m²) on an 18 in alloy rim (~11 kg, ~0.3 kg·m²)."""
    mass_kg: float = 23.0
    """Mass of one rim + tyre [kg] (245/45 R18 ~11-12 kg, 18 in 8J alloy rim ~11-12 kg)."""
    max_model_load_N: float = 8000.0
    """Load above which the 1987 coefficients are held (module notes) [N]: twice a static
    corner load of the thesis cars, the top of the paper's passenger-car load range."""

    def __post_init__(self) -> None:
        require_range("tire.radius_m", self.radius_m, 0.1, 1.0, unit="m")
        require_range(
            "tire.radial_stiffness_N_m",
            self.radial_stiffness_N_m,
            0.0,
            None,
            low_open=True,
            unit="N/m",
        )
        require_range(
            "tire.radial_damping_Ns_m", self.radial_damping_Ns_m, 0.0, None, unit="N·s/m"
        )
        require_range("tire.rolling_resistance", self.rolling_resistance, 0.0, 0.1)
        require_range("tire.road_friction", self.road_friction, 0.0, 2.0, low_open=True)
        require_range(
            "tire.rim_tire_inertia_kgm2",
            self.rim_tire_inertia_kgm2,
            0.0,
            None,
            low_open=True,
            unit="kg·m²",
        )
        require_range("tire.mass_kg", self.mass_kg, 0.0, None, low_open=True, unit="kg")
        require_range("tire.max_model_load_N", self.max_model_load_N, 1000.0, 20000.0, unit="N")

    def build(self) -> Tire:
        """Return the runtime tyre for this design (cached per design)."""
        return _build_tire(self)


@functools.lru_cache(maxsize=64)
def _build_tire(design: TireDesign) -> Tire:
    return Tire(design)


# --------------------------------------------------------------------------- laws


def coefficients_1987(
    fz_kN: ArrayLike, road_friction: float = 1.0, curves: str = "xyz"
) -> dict[str, np.ndarray]:
    """Return the magic-formula factors B, C, D, E of Fx, Fy, Mz at loads ``fz_kN``.

    The laws of Bakker, Nyborg & Pacejka (1987) at zero camber (module docstring,
    ``kernels.tire.load_factors``), with D scaled by µttg and B = BCD/(C·D) so that BCD
    does not depend on µttg. Keys ``B_x``, ``C_x``, ... ``E_z`` for the ``curves`` asked
    for (x Fx, y Fy, z Mz); units of the paper (kN, %, deg, N, N·m).
    """
    f = np.asarray(fz_kN, dtype=float)
    flat = np.ascontiguousarray(f.ravel())
    rows = np.empty((flat.size, 9))
    kernel.factors_many(flat, float(road_friction), rows)
    out: dict[str, np.ndarray] = {}
    for j, curve in enumerate("xyz"):
        if curve in curves:
            shape = (SHAPE_LONGITUDINAL, SHAPE_LATERAL, SHAPE_ALIGNING)[j]
            b, d, e = (rows[:, 3 * j + k].reshape(f.shape) for k in range(3))
            out.update({f"B_{curve}": b, f"C_{curve}": shape, f"D_{curve}": d, f"E_{curve}": e})
    return out


# --------------------------------------------------------------------------- runtime


def _flat(*values: ArrayLike) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Return (broadcast shape, contiguous flat float copies) of the arguments."""
    arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in values))
    return arrays[0].shape, [np.ascontiguousarray(a.ravel()) for a in arrays]


class Tire:
    """Runtime tyre: vertical force (18), pure and combined magic formula, ϕ (9).

    Every method broadcasts over arrays of wheels (or of time steps) and evaluates the
    compiled kernel (``hev_gym.kernels.tire``) element by element. Loads in N, slips as
    a ratio κ and an angle α in rad. The 1987 laws are evaluated exactly at every call;
    only the peak slips of the combined-slip normalisation come from a table built once
    per design (``tables``, which the chassis read too).
    """

    def __init__(self, design: TireDesign) -> None:
        self.design = design
        self.radius_m = design.radius_m
        self.inertia_kgm2 = design.rim_tire_inertia_kgm2
        self.mass_kg = design.mass_kg
        self.tables = kernel.tire_tables(design)
        """The :class:`~hev_gym.kernels.tire.TireTables` of this design."""

    def _curve(self, which: int, x: ArrayLike, fz_N: ArrayLike, y: ArrayLike = 0.0):
        shape, (xs, ys, fz) = _flat(x, y, fz_N)
        out = np.empty(xs.size)
        kernel.curve_many(self.tables, which, xs, ys, fz, out)
        return out.reshape(shape)[()]

    # ----------------------------------------------------------------- vertical (18)

    def vertical_force_N(
        self, penetration_m: ArrayLike, penetration_rate_m_s: ArrayLike
    ) -> np.ndarray:
        """Return Fvert = Kw,rad·pw + ϱw,rad·ṗw [N] (18), >= 0 and 0 when pw <= 0."""
        return self._curve(7, penetration_m, 0.0, penetration_rate_m_s)

    def effective_radius_m(self, penetration_m: ArrayLike) -> np.ndarray:
        """Return Re = Rw - pw [m] (§5.2), pw clipped at >= 0."""
        return self.radius_m - np.maximum(np.asarray(penetration_m, dtype=float), 0.0)

    # ----------------------------------------------------------------- pure slip

    def pure_longitudinal_N(self, kappa: ArrayLike, fz_N: ArrayLike) -> np.ndarray:
        """Return the pure-slip longitudinal force Fx0(κ, Fz) [N]; κ is the slip ratio."""
        return self._curve(0, kappa, fz_N)

    def pure_lateral_N(
        self, alpha_rad: ArrayLike, fz_N: ArrayLike, camber_rad: ArrayLike = 0.0
    ) -> np.ndarray:
        """Return the pure-slip lateral force Fy0(α, Fz, γ) [N] (module notes for signs).

        Camber γ > 0 gives a positive camber thrust Sv = (a10·Fz² + a11·Fz)·γ, shifts the
        curve by Sh = a9·γ and lowers B by the factor (1 - a12·|γ|).
        """
        return self._curve(1, alpha_rad, fz_N, camber_rad)

    def aligning_torque_Nm(self, alpha_rad: ArrayLike, fz_N: ArrayLike) -> np.ndarray:
        """Return the pure-slip aligning torque Mz0(α, Fz) [N·m], < 0 for α > 0."""
        return self._curve(2, alpha_rad, fz_N)

    def max_longitudinal_N(self, fz_N: ArrayLike) -> np.ndarray:
        """Return Flong,MAX = µttg·Dx(Fz) [N], the peak of |Fx0| over κ (for (12))."""
        return self._curve(3, 0.0, fz_N)

    def max_lateral_N(self, fz_N: ArrayLike) -> np.ndarray:
        """Return µttg·Dy(Fz) [N], the peak of |Fy0| over α at zero camber."""
        return self._curve(4, 0.0, fz_N)

    def peak_slips(self, fz_N: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Return (κp, αp [rad]): slips at which the pure Fx0 and Fy0 peak at this load."""
        return self._curve(5, 0.0, fz_N), self._curve(6, 0.0, fz_N)

    # ----------------------------------------------------------------- combined slip

    def combined_forces(
        self, kappa: ArrayLike, alpha_rad: ArrayLike, fz_N: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (fx_N, fy_N, mz_Nm) under combined slip, normalised-slip method.

        See the module docstring. Pure slip is recovered, the forces lie inside the
        friction ellipse of the two peaks, and neither exceeds its pure-slip value at
        the same κ or α: the fit's curves are not exactly star-shaped at high load
        (strongly negative E of Fy above ~6 kN), so |Fx|, |Fy| are capped at |Fx0(κ)|,
        |Fy0(α)| (a combined slip never yields more force in one direction than pure
        slip; without the cap the excess is < 2e-4 of the force).
        """
        shape, (k, a, fz) = _flat(kappa, alpha_rad, fz_N)
        fx, fy, mz = np.empty(k.size), np.empty(k.size), np.empty(k.size)
        kernel.combined_many(self.tables, k, a, fz, fx, fy, mz)
        return fx.reshape(shape)[()], fy.reshape(shape)[()], mz.reshape(shape)[()]

    # ----------------------------------------------------------------- resistance (9)

    def rolling_resistance_N(self, fz_N: ArrayLike) -> np.ndarray:
        """Return the rolling resistance Rx = ϕ·W [N] (9), a magnitude (it opposes rolling)."""
        return self._curve(8, 0.0, fz_N)
