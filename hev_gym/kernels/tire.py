"""The tyre, compiled: vertical force (18), Bakker magic formula, rolling resistance (9).

The one runtime copy of the tyre of thesis §5.2 (the model, its coefficient set and its
sign conventions are described in ``hev_gym.components.tire``, which builds the tables
and wraps these functions for numpy arrays). Units as in Bakker, Nyborg & Pacejka
(1987): load Fz in kN inside the laws, longitudinal slip in %, slip angle in degrees;
every public function takes N, slip ratios and radians.

Per design, :func:`tire_tables` builds a :class:`TireTables` once: the peak slips κp(Fz),
αp(Fz) of the combined-slip normalisation on a 50 N load grid, and the load-dependent
factors on a 5 N grid for the chassis step loops (:func:`coefficients_lookup`; linear
interpolation, < 1e-6 of the peak force from the exact factors of :func:`coefficients`).

Per load, ``co = coefficients(tt, fz_N)`` (or ``coefficients_lookup``) returns the tuple
(Bx, Dx, Ex, By, Dy, Ey, Bz, Dz, Ez, κp, αp) with the peaks D already multiplied by µttg
and by the load clamp's scale; per slip pair, ``combined_slip(kappa, alpha_rad, co, ...)``
returns (Fx, Fy, Mz, ∂Fx/∂κ).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from hev_gym.kernels.jit import jit

LATERAL_1987 = (-22.1, 1011.0, 1078.0, 1.82, 0.208, 0.000, -0.354, 0.707,
                0.028, 0.000, 14.8, 0.022, 0.000)
"""a1..a13 of Bakker, Nyborg & Pacejka (1987) for Fy (N, kN, deg); shape factor 1.30."""

ALIGNING_1987 = (-2.72, -2.28, -1.86, -2.73, 0.110, -0.070, 0.643, -4.04,
                 0.015, -0.066, 0.945, 0.030, 0.070)
"""c1..c13 of Bakker, Nyborg & Pacejka (1987) for Mz (N·m, kN, deg); shape factor 2.40."""

LONGITUDINAL_1987 = (-21.3, 1144.0, 49.6, 226.0, 0.069, -0.006, 0.056, 0.486)
"""b1..b8 of Bakker, Nyborg & Pacejka (1987) for Fx (N, kN, %); shape factor 1.65."""

SHAPE_LATERAL = 1.30
SHAPE_ALIGNING = 2.40
SHAPE_LONGITUDINAL = 1.65

MIN_LOAD_KN = 1e-6
"""The factors are evaluated at >= 1 mN so that B = BCD/(C·D) never divides 0 by 0;
the force is then scaled by Fz/Fz,eval, so it still goes to 0 with the load."""

PEAK_TABLE_POINTS = 161
"""Load grid of the peak-slip table (50 N steps up to 8 kN). Linear interpolation on it
gives κp to 2e-5 and αp to 6e-4 (worst, near zero load) of their values; the
normalisation only needs the peak positions approximately (pure slip is recovered
exactly for any positive κp, αp)."""

COEFFICIENT_STEP_N = 5.0
"""Load step of the chassis's factor table [N]."""
COEFFICIENT_MIN_N = 200.0
"""Below this load the table is not used: the factors curve strongly near zero load."""
COEFFICIENT_SPAN = 2.5
"""The factor table reaches 2.5 × the model load; above it the factors are exact."""

_RAD_TO_DEG = 180.0 / math.pi

Coefficients = tuple[float, float, float, float, float, float, float, float, float, float, float]
"""(Bx, Dx, Ex, By, Dy, Ey, Bz, Dz, Ez, κp, αp) of one load (:func:`coefficients`)."""


class TireTables(NamedTuple):
    """What the tyre kernels read for one ``TireDesign`` (units in the names)."""

    radius_m: float
    radial_stiffness_N_m: float
    radial_damping_Ns_m: float
    rolling_resistance: float
    road_friction: float
    max_model_load_N: float
    peak_load_N: np.ndarray
    """(161,) uniform load grid of the peak slips [N], 0 .. max_model_load_N."""
    peak_kappa: np.ndarray
    """(161,) κp: slip ratio at which the pure Fx0 peaks."""
    peak_alpha_rad: np.ndarray
    """(161,) αp [rad]: slip angle at which the pure Fy0 peaks."""
    coefficient_inv_step_per_N: float
    coefficient_min_N: float
    coefficient_max_N: float
    """Loads in [min, max) are interpolated in ``coefficient_table``, others exact."""
    coefficient_table: np.ndarray
    """(n, 11) :func:`coefficients` at the loads i·5 N (1 mN at i = 0)."""


# --------------------------------------------------------------------------- the 1987 laws


@jit
def magic(bx: float, c: float, d: float, e: float) -> float:
    """Return D·sin(C·arctan(B·φ)), B·φ = B·x − E·(B·x − arctan(B·x)), given B·x.

    The 1987 form y(x) = D·sin(C·arctan(B·φ)) with φ = (1 − E)·x + (E/B)·arctan(B·x)
    (shifts Sh, Sv applied by the caller).
    """
    bphi = bx - e * (bx - math.atan(bx))
    return d * math.sin(c * math.atan(bphi))


@jit
def magic_slope(bx: float, c: float, d: float, e: float) -> tuple[float, float]:
    """Return (y, dy/d(B·x)) of :func:`magic` at B·x (times B gives dy/dx)."""
    atan_bx = math.atan(bx)
    bphi = bx - e * (bx - atan_bx)
    angle = c * math.atan(bphi)
    slope = d * math.cos(angle) * c / (1.0 + bphi * bphi) * (1.0 - e + e / (1.0 + bx * bx))
    return d * math.sin(angle), slope


@jit
def load_factors(f_kN: float, mu: float) -> tuple[float, ...]:
    """Return (Bx, Dx, Ex, By, Dy, Ey, Bz, Dz, Ez) of the 1987 laws at the load f [kN].

    Zero camber, Dx, Dy, Dz scaled by µttg and B = BCD/(C·D) divided by it, so that the
    slip stiffness BCD does not depend on the road (module notes of ``components.tire``):

    * Fx: D = b1·Fz² + b2·Fz, BCD = (b3·Fz² + b4·Fz)·exp(−b5·Fz), E = b6·Fz² + b7·Fz + b8;
    * Fy: D = a1·Fz² + a2·Fz, BCD = a3·sin(a4·arctan(a5·Fz)), E = a6·Fz² + a7·Fz + a8;
    * Mz: D = c1·Fz² + c2·Fz, BCD = (c3·Fz² + c4·Fz)·exp(−c5·Fz), E = c6·Fz² + c7·Fz + c8.
    """
    b1, b2, b3, b4, b5, b6, b7, b8 = LONGITUDINAL_1987
    a1, a2, a3, a4, a5, a6, a7, a8 = LATERAL_1987[:8]
    c1, c2, c3, c4, c5, c6, c7, c8 = ALIGNING_1987[:8]
    f = f_kN
    lin_x = b1 * f + b2
    bx = (b3 * f + b4) * math.exp(-b5 * f) / (SHAPE_LONGITUDINAL * lin_x) / mu
    ex = (b6 * f + b7) * f + b8
    lin_y = a1 * f + a2
    by = a3 * math.sin(a4 * math.atan(a5 * f)) / (SHAPE_LATERAL * lin_y * f) / mu
    ey = (a6 * f + a7) * f + a8
    lin_z = c1 * f + c2
    bz = (c3 * f + c4) * math.exp(-c5 * f) / (SHAPE_ALIGNING * lin_z) / mu
    ez = (c6 * f + c7) * f + c8
    return (bx, mu * lin_x * f, ex, by, mu * lin_y * f, ey, bz, mu * lin_z * f, ez)


@jit
def load_clamp(tt: TireTables, fz_N: float) -> tuple[float, float]:
    """Return (Fz,eval [kN], scale) of the load clamp of ``components.tire``.

    Fz,eval = clip(Fz, 1 mN, Fz,max); scale = max(Fz, 0)/Fz,eval: 0 off the ground, 1 in
    the model's range, Fz/Fz,max above it (constant friction coefficient).
    """
    fk = fz_N * 1e-3
    f = min(max(fk, MIN_LOAD_KN), tt.max_model_load_N * 1e-3)
    return f, max(fk, 0.0) / f


@jit
def peak_slips(tt: TireTables, fz_N: float) -> tuple[float, float]:
    """Return (κp, αp [rad]) at the load, linear in the 50 N table (clamped at its ends)."""
    grid = tt.peak_load_N
    f = min(max(fz_N, 0.0), tt.max_model_load_N)
    i = int(f / (grid[1] - grid[0]))
    if i >= grid.size - 1:
        i = grid.size - 2
    t = (f - grid[i]) / (grid[i + 1] - grid[i])
    kp, ap = tt.peak_kappa, tt.peak_alpha_rad
    return kp[i] + t * (kp[i + 1] - kp[i]), ap[i] + t * (ap[i + 1] - ap[i])


@jit
def coefficients(tt: TireTables, fz_N: float) -> Coefficients:
    """Return (Bx, Dx, Ex, By, Dy, Ey, Bz, Dz, Ez, κp, αp) at the load Fz [N], exact.

    D includes µttg and the clamp's scale, so every force is 0 at Fz <= 0.
    """
    f, scale = load_clamp(tt, fz_N)
    bx, dx, ex, by, dy, ey, bz, dz, ez = load_factors(f, tt.road_friction)
    kp, ap = peak_slips(tt, fz_N)
    return (bx, dx * scale, ex, by, dy * scale, ey, bz, dz * scale, ez, kp, ap)


@jit
def coefficients_lookup(tt: TireTables, fz_N: float) -> Coefficients:
    """Return :func:`coefficients` interpolated in the 5 N table where it holds, else exact."""
    if fz_N < tt.coefficient_min_N or fz_N >= tt.coefficient_max_N:
        return coefficients(tt, fz_N)
    u = fz_N * tt.coefficient_inv_step_per_N
    i = int(u)
    t = u - i
    a = tt.coefficient_table[i]
    b = tt.coefficient_table[i + 1]
    return (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2]),
            a[3] + t * (b[3] - a[3]), a[4] + t * (b[4] - a[4]), a[5] + t * (b[5] - a[5]),
            a[6] + t * (b[6] - a[6]), a[7] + t * (b[7] - a[7]), a[8] + t * (b[8] - a[8]),
            a[9] + t * (b[9] - a[9]), a[10] + t * (b[10] - a[10]))


# --------------------------------------------------------------------------- forces


@jit
def pure_longitudinal(co: Coefficients, kappa: float) -> float:
    """Return Fx0(κ) [N] of the pure-slip curve (slip in % inside the law)."""
    return magic(co[0] * (100.0 * kappa), SHAPE_LONGITUDINAL, co[1], co[2])


@jit
def pure_lateral(tt: TireTables, fz_N: float, alpha_rad: float, camber_rad: float) -> float:
    """Return Fy0(α, γ) [N]; camber shifts the curve by Sh = a9·γ, adds the thrust
    Sv = µttg·(a10·Fz² + a11·Fz)·γ and lowers B by (1 − a12·|γ|) (γ in degrees)."""
    a9, a10, a11, a12 = LATERAL_1987[8:12]
    f, scale = load_clamp(tt, fz_N)
    mu = tt.road_friction
    _, _, _, by, dy, ey, _, _, _ = load_factors(f, mu)
    gamma = camber_rad * _RAD_TO_DEG
    b = by * (1.0 - a12 * abs(gamma))
    sv = mu * (a10 * f + a11) * f * gamma
    x = alpha_rad * _RAD_TO_DEG + a9 * gamma
    return scale * (magic(b * x, SHAPE_LATERAL, dy, ey) + sv)


@jit
def aligning_torque(co: Coefficients, alpha_rad: float) -> float:
    """Return Mz0(α) [N·m] of the pure-slip curve, < 0 for α > 0."""
    return magic(co[6] * (alpha_rad * _RAD_TO_DEG), SHAPE_ALIGNING, co[7], co[8])


@jit
def combined_slip(kappa: float, alpha_rad: float, co: Coefficients, with_aligning: bool,
                  with_cap: bool) -> tuple[float, float, float, float]:
    """Return (Fx [N], Fy [N], Mz [N·m], ∂Fx/∂κ [N]) under combined slip.

    Normalised slip (Bakker, Nyborg & Pacejka 1987): sx = κ/κp, sy = α/αp,
    s = sqrt(sx² + sy²); Fx = (sx/s)·Fx0(s·κp), Fy = (sy/s)·Fy0(s·αp),
    Mz = (sy/s)·Mz0(s·αp). ``with_cap`` caps |Fx|, |Fy| at the pure-slip |Fx0(κ)|,
    |Fy0(α)| (the cap changes the forces by < 2e-4 of their value);
    ``with_aligning=False`` returns Mz = 0. ∂Fx/∂κ is at constant α and load (the
    linearly implicit wheel spin of the chassis); at zero slip it is the slip stiffness.
    """
    bx, dx, ex, by, dy, ey, bz, dz, ez, kp, ap = co
    sx = kappa / kp
    sy = alpha_rad / ap
    s = math.sqrt(sx * sx + sy * sy)
    if s < 1e-12:
        return 0.0, 0.0, 0.0, 100.0 * bx * magic_slope(0.0, SHAPE_LONGITUDINAL, dx, ex)[1]
    wx = sx / s
    wy = sy / s
    # longitudinal at the effective slip s·κp (in %)
    fx0, slope = magic_slope(bx * (100.0 * s * kp), SHAPE_LONGITUDINAL, dx, ex)
    fx = wx * fx0
    # ∂(wx·Fx0(s·κp))/∂κ: ∂wx/∂κ = wy²/(κp·s), ∂(s·κp)/∂κ = wx
    dfx = wy * wy / (kp * s) * fx0 + wx * wx * 100.0 * bx * slope
    # lateral and aligning at s·αp (in degrees)
    y = s * ap * _RAD_TO_DEG
    fy = wy * magic(by * y, SHAPE_LATERAL, dy, ey)
    mz = wy * magic(bz * y, SHAPE_ALIGNING, dz, ez) if with_aligning else 0.0
    if with_cap:
        bxk = bx * (100.0 * kappa)
        fxp = magic(bxk, SHAPE_LONGITUDINAL, dx, ex)
        if abs(fx) > abs(fxp):
            fx = math.copysign(abs(fxp), kappa)
            dfx = 100.0 * bx * magic_slope(bxk, SHAPE_LONGITUDINAL, dx, ex)[1]
        fyp = magic(by * (alpha_rad * _RAD_TO_DEG), SHAPE_LATERAL, dy, ey)
        if abs(fy) > abs(fyp):
            fy = math.copysign(abs(fyp), alpha_rad)
    return fx, fy, mz, dfx


# --------------------------------------------------------------------------- (18) and (9)


@jit
def vertical_force(tt: TireTables, penetration_m: float, penetration_rate_m_s: float) -> float:
    """Return Fvert = Kw,rad·pw + ϱw,rad·ṗw [N] (18), >= 0 and 0 when pw <= 0."""
    if not penetration_m > 0.0:
        return 0.0
    f = tt.radial_stiffness_N_m * penetration_m + tt.radial_damping_Ns_m * penetration_rate_m_s
    return f if f > 0.0 else 0.0


@jit
def rolling_resistance(phi: float, fz_N: float) -> float:
    """Return the rolling resistance Rx = ϕ·W [N] (9), a magnitude (it opposes rolling)."""
    return phi * max(fz_N, 0.0)


# --------------------------------------------------------------------------- build time


@jit
def peak_position(b: float, c: float, e: float) -> float:
    """Return the x > 0 at which the magic formula peaks, i.e. B·φ(x) = tan(π/(2C)).

    B·φ(x) is strictly increasing for E < 1, so bisection converges (build time only).
    """
    target = math.tan(math.pi / (2.0 * c))
    hi = 1.0
    for _ in range(60):  # grow the bracket until B·φ(hi) >= target
        bx = b * hi
        if bx - e * (bx - math.atan(bx)) >= target:
            break
        hi *= 2.0
    lo = 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        bx = b * mid
        if bx - e * (bx - math.atan(bx)) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@jit
def _peak_table(grid_N: np.ndarray, mu: float, kappa: np.ndarray, alpha: np.ndarray) -> None:
    for i in range(grid_N.size):
        bx, _, ex, by, _, ey, _, _, _ = load_factors(max(grid_N[i] * 1e-3, MIN_LOAD_KN), mu)
        kappa[i] = peak_position(bx, SHAPE_LONGITUDINAL, ex) / 100.0
        alpha[i] = peak_position(by, SHAPE_LATERAL, ey) * (math.pi / 180.0)


@jit
def _coefficient_table(tt: TireTables, step_N: float, out: np.ndarray) -> None:
    for i in range(out.shape[0]):
        row = coefficients(tt, max(i * step_N, 1e-3))
        for j in range(11):
            out[i, j] = row[j]


def tire_tables(design: Any) -> TireTables:
    """Return the :class:`TireTables` of a ``TireDesign`` (any object with its fields)."""
    max_load = float(design.max_model_load_N)
    mu = float(design.road_friction)
    grid = np.linspace(0.0, max_load, PEAK_TABLE_POINTS)
    kappa = np.empty_like(grid)
    alpha = np.empty_like(grid)
    _peak_table(grid, mu, kappa, alpha)
    n = int(math.ceil(COEFFICIENT_SPAN * max_load / COEFFICIENT_STEP_N)) + 1
    tt = TireTables(
        radius_m=float(design.radius_m),
        radial_stiffness_N_m=float(design.radial_stiffness_N_m),
        radial_damping_Ns_m=float(design.radial_damping_Ns_m),
        rolling_resistance=float(design.rolling_resistance),
        road_friction=mu,
        max_model_load_N=max_load,
        peak_load_N=grid,
        peak_kappa=kappa,
        peak_alpha_rad=alpha,
        coefficient_inv_step_per_N=1.0 / COEFFICIENT_STEP_N,
        coefficient_min_N=COEFFICIENT_MIN_N,
        coefficient_max_N=(n - 2) * COEFFICIENT_STEP_N,
        coefficient_table=np.zeros((n, 11)),
    )
    _coefficient_table(tt, COEFFICIENT_STEP_N, tt.coefficient_table)
    return tt


# --------------------------------------------------------------------------- batched


@jit
def combined_many(tt: TireTables, kappa: np.ndarray, alpha: np.ndarray, fz: np.ndarray,
                  fx: np.ndarray, fy: np.ndarray, mz: np.ndarray) -> None:
    """Fill fx, fy, mz with :func:`combined_slip` (exact factors, with the cap and Mz)."""
    for i in range(fx.size):
        fx[i], fy[i], mz[i], _ = combined_slip(kappa[i], alpha[i], coefficients(tt, fz[i]),
                                               True, True)


@jit
def curve_many(tt: TireTables, which: int, x: np.ndarray, y: np.ndarray, fz: np.ndarray,
               out: np.ndarray) -> None:
    """Fill ``out`` with one tyre quantity per element (exact factors at the load ``fz``).

    which: 0 Fx0(κ = x), 1 Fy0(α = x, camber γ = y), 2 Mz0(α = x), 3 peak Dx, 4 peak Dy,
    5 κp, 6 αp, 7 vertical force (18) at (pw = x, ṗw = y), 8 rolling resistance (9).
    """
    for i in range(out.size):
        f = fz[i]
        if which == 1:
            out[i] = pure_lateral(tt, f, x[i], y[i])
        elif which == 5:
            out[i] = peak_slips(tt, f)[0]
        elif which == 6:
            out[i] = peak_slips(tt, f)[1]
        elif which == 7:
            out[i] = vertical_force(tt, x[i], y[i])
        elif which == 8:
            out[i] = rolling_resistance(tt.rolling_resistance, f)
        else:
            co = coefficients(tt, f)
            if which == 0:
                out[i] = pure_longitudinal(co, x[i])
            elif which == 2:
                out[i] = aligning_torque(co, x[i])
            elif which == 3:
                out[i] = co[1]
            else:
                out[i] = co[4]


@jit
def factors_many(f_kN: np.ndarray, mu: float, out: np.ndarray) -> None:
    """Fill the (n, 9) ``out`` with :func:`load_factors` at the loads (>= 1 mN) [kN]."""
    for i in range(f_kN.size):
        row = load_factors(max(f_kN[i], MIN_LOAD_KN), mu)
        for j in range(9):
            out[i, j] = row[j]
