"""The thesis's objective: energies (121)(122), FO (120), the failure penalty, and the
SOC-corrected fuel of SAE J1711 style."""

from __future__ import annotations

import math

from hev_gym.core.constants import GASOLINE_DENSITY_KG_L, GASOLINE_LHV_J_KG
from hev_gym.kernels.jit import jit

FO_SCALE_S_PER_SQRT_J = 1.8e-2
"""sFO of (120): equivalence between lap time and the square root of the energy [s/√J]."""


@jit
def lap_objective(lap_time_s: float, energy_J: float, alpha: float) -> float:
    """Return FO = t_lap + αFO·sFO·√(Et + Ee) of (120) (compiled: the envs' kernels call it).

    A lap that ends with more electrochemical energy stored than fuel burnt (E < 0)
    counts as E = 0 (the square root of (120) needs E ≥ 0; documented deviation).
    """
    return lap_time_s + alpha * FO_SCALE_S_PER_SQRT_J * math.sqrt(energy_J if energy_J > 0.0 else 0.0)


def failure_objective(distance_m: float, total_m: float, max_time_s: float, alpha: float,
                      energy_cap_J: float) -> float:
    """Return the FO of a failed lap: worse than any finisher, growing as distance shrinks.

    Part II §3.5 makes FO "inversely proportional to the distance travelled and weighted
    so that it renders a worse quality vehicle than any that would be able to reach the
    finish line". Any finisher has t < max_time_s and E < energy_cap_J (a full tank and a
    full battery), so FO_fail = (max_time_s + αFO·sFO·√energy_cap)·total/distance is worse.
    """
    worst = lap_objective(max_time_s, energy_cap_J, alpha)
    return worst * total_m / max(distance_m, 1.0)


def soc_corrected_fuel_kg(fuel_kg: float, soc_start: float, soc_end: float, pack_energy_J: float,
                          equivalent_efficiency: float = 0.30) -> float:
    """Return fuel corrected for the change in stored charge (SAE J1711-style).

    The net electrochemical energy drawn, ΔE = (SOC_start − SOC_end)·E_pack, is converted
    to the fuel that would have had to be burnt to put it back, at an equivalent
    engine-to-battery efficiency ``equivalent_efficiency`` (default 0.30: a 33 % engine
    efficiency times a 90 % charging path): fuel + ΔE/(η·LHV). A run that ends with more
    charge than it started gets a credit.
    """
    return fuel_kg + (soc_start - soc_end) * pack_energy_J / (equivalent_efficiency * GASOLINE_LHV_J_KG)


def fuel_L_per_100km(fuel_kg: float, distance_m: float) -> float:
    """Return fuel consumption in L/100 km (NaN for zero distance)."""
    if distance_m <= 0:
        return float("nan")
    return fuel_kg / GASOLINE_DENSITY_KG_L / (distance_m / 1e5)
