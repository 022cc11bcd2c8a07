"""Fuel tank — thesis §12, (85), (86).

The tank holds gasoline (ρφ = 0.7 kg/L, LHV = 43 MJ/kg). Each step the engine's fuel
burn is taken from the tank mass (85) and the result is the next step's initial mass
(86). The runtime object is stateless: the caller (the powertrain) carries the fuel
used so far, and the tank answers what remains, whether it is empty, and how much of
a requested burn can actually be delivered.

The thesis updates the tank once per engine cycle, Δt = 4π/ωt; we update it once per
simulation step with the fuel burnt in that step. The mass taken is the same; only the
bookkeeping instant differs (see ``docs/deviations/electric.md``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.core.checks import require_range
from hev_gym.core.constants import GASOLINE_DENSITY_KG_L, GASOLINE_LHV_J_KG


@dataclass(frozen=True)
class FuelTankDesign:
    """Design of the fuel tank (§12.1): volume and initial fill.

    The default 43.143 L is the tank the thesis's bundled vehicles carry: their mass
    splits (Fig. 84, 91, 98) show 30.200 kg of fuel, i.e. 30.200/0.7 = 43.143 L full.
    """

    capacity_L: float = 43.143
    """Vφ,0 [L]: tank volume, user-chosen in the thesis (§12.1)."""
    initial_fill: float = 1.0
    """Initial fill fraction of the tank volume [-], in [0, 1]."""

    def __post_init__(self) -> None:
        require_range("fuel_tank.capacity_L", self.capacity_L, 0.0, None, low_open=True, unit="L")
        require_range("fuel_tank.initial_fill", self.initial_fill, 0.0, 1.0)

    @property
    def mass_kg(self) -> float:
        """Return the full tank's fuel mass mφ,0 = ρφ·Vφ,0 [kg] (§12.1)."""
        return self.capacity_L * GASOLINE_DENSITY_KG_L

    @property
    def initial_mass_kg(self) -> float:
        """Return the fuel mass at the start [kg]: fill fraction times the full mass."""
        return self.initial_fill * self.mass_kg

    def build(self) -> FuelTank:
        """Return the runtime ``FuelTank`` of this design (cached per design)."""
        return _build_fuel_tank(self)


@functools.lru_cache(maxsize=64)
def _build_fuel_tank(design: FuelTankDesign) -> FuelTank:
    return FuelTank(design)


def _require_non_negative(name: str, value) -> np.ndarray:
    """Return ``value`` as a float array, raising ``ValueError`` if any entry is < 0 or NaN."""
    v = np.asarray(value, dtype=float)
    if np.any(~(v >= 0.0)) or np.any(np.isinf(v)):
        raise ValueError(f"{name}={value!r} must be finite and >= 0 kg")
    return v


class FuelTank:
    """Runtime fuel tank: remaining mass and the burn it can deliver (85)(86).

    Methods are pure and vectorised; masses in kg. Negative or NaN masses raise
    ``ValueError``.
    """

    def __init__(self, design: FuelTankDesign) -> None:
        self.design = design
        self.capacity_kg = design.mass_kg
        self.initial_mass_kg = design.initial_mass_kg

    def __repr__(self) -> str:
        return f"FuelTank({self.design!r})"

    def remaining_kg(self, fuel_used_kg: ArrayLike) -> np.ndarray:
        """Return the fuel left in the tank [kg] after ``fuel_used_kg`` burnt (never < 0)."""
        used = _require_non_negative("fuel_used_kg", fuel_used_kg)
        # (85) mtank = mφ,0 - mφ, summed over the steps so far
        return np.maximum(self.initial_mass_kg - used, 0.0)

    def is_empty(self, fuel_used_kg: ArrayLike) -> np.ndarray:
        """Return True where no fuel is left."""
        return self.remaining_kg(fuel_used_kg) <= 0.0

    def burnable_kg(self, fuel_used_kg: ArrayLike, burn_kg: ArrayLike) -> np.ndarray:
        """Return the part of a requested burn [kg] the tank can deliver, min(burn, remaining)."""
        burn = _require_non_negative("burn_kg", burn_kg)
        return np.minimum(burn, self.remaining_kg(fuel_used_kg))

    def fuel_mass_after(self, fuel_used_kg: ArrayLike, burn_kg: ArrayLike) -> np.ndarray:
        """Return the tank mass [kg] after burning ``burn_kg`` more (never < 0).

        (85) mtank(t) = mφ,0(t) - mφ(t) and (86) mφ,0(t + Δt) = mtank(t): the mass
        after this step is the mass before it, ``remaining_kg(fuel_used_kg)``, less the
        burn the tank can deliver.
        """
        before = self.remaining_kg(fuel_used_kg)
        burn = _require_non_negative("burn_kg", burn_kg)
        # (85) take the burn from the current mass, (86) it becomes the next initial mass
        return before - np.minimum(burn, before)

    def fuel_energy_J(self, fuel_kg: ArrayLike) -> np.ndarray:
        """Return the chemical energy LHV·mφ [J] of a fuel mass (20)."""
        return GASOLINE_LHV_J_KG * _require_non_negative("fuel_kg", fuel_kg)
