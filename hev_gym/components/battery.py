"""Battery pack of IFP1865140A-9 Li-ion cells — thesis §9, (59)-(68), T7.

The pack is a grid of ``n_series`` cells in series per branch and ``n_parallel``
branches (59). Every cell is assumed to be discharged at the same rate, so one cell
described by the combined model (64) represents the whole pack (66). The state of
charge follows the coulomb count (65) and the current is limited by (67).

Sign convention: ``current_A > 0`` is DISCHARGE (current out of the pack, power to
the DC bus); ``current_A < 0`` is charge. The thesis is inconsistent here: (64)'s
``-Rc·Ic`` term is the discharge-positive convention of its source [18] (Plett),
while (65) uses ``Ibat > 0`` for charge. We keep one convention everywhere
(discharge positive), which is what (64) and every BMS text use; see
``docs/deviations/electric.md``.

Energy accounting (for the energy audit, (19)/(122)):
``electrochemical_power_W(I) == terminal_power_W(soc, I) + loss_W(soc, I)`` and
``loss_W == ohmic_loss_W + coulombic_loss_W``, with ``loss_W >= 0`` in both
directions. ``electrochemical_power_W`` is the energy taken from (or stored in) the
chemistry as the thesis values it, ``-energy_J · dSOC/dt``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.core.checks import require_range
from hev_gym.kernels.powertrain import combined_model_ocv_many

_SOC_MODEL_EPS = 0.01
"""The combined model (64) is evaluated on SOC clipped to [0.01, 0.99].

Its ln(SOC), 1/SOC and ln(1 - SOC) terms diverge at empty and full. Inside 1 % of
either end the T7 fit still gives a finite open-circuit voltage inside the LFP cell's
physical range (2.76 V at 1 %, 3.38 V at 99 %; an LFP cell is specified 2.0-3.65 V),
and with it the (19) accounting keeps ``loss_W >= 0`` for every current (the open-circuit
voltage stays between 0.75·Uc,0 and Uc,0/0.95 of the default coulombic efficiencies).
The SOC window keeps a running vehicle far from these ends; the clip only keeps logs and
plots finite.
"""

_WINDOW_MARGIN = 1e-9
"""Relative margin of the SOC-window current limits, so float rounding of one step's
coulomb count can never put the SOC an ulp outside ``[soc_min, soc_max]``."""

_CEIL_TOL = 1e-9
"""Tolerance of ``ceil(Ubat,0/Uc,0)``: a voltage that is an exact multiple of Uc,0 in
decimal (351.2 V = 100 cells) must not round up to one more cell by float error."""


# --------------------------------------------------------------------------- design


@dataclass(frozen=True)
class CellParameters:
    """Parameters of one IFP1865140A-9 cell for the combined model (64), T7.

    Source: thesis T7, calibration of Wang, Zhang and Chen [3] and the manufacturer's
    datasheet (Hefei Guoxuan High-Tech).
    """

    open_circuit_voltage_V: float = 3.5120
    """Uc,0 [V]: constant term of the combined model (64), the cell's rated voltage."""
    capacity_Ah: float = 9.2
    """Qc [Ah]: cell capacity."""
    mass_kg: float = 0.332
    """mcell [kg]: cell mass (68)."""
    resistance_ohm: float = 0.0134
    """Rc [Ω]: internal cell resistance, constant (59)."""
    k0_V: float = 0.0004
    """kc,0 [V]: coefficient of the 1/SOC (Shepherd) term of (64), see module notes."""
    k1_V: float = 0.2759
    """kc,1 [V]: coefficient of the SOC (universal) term of (64), see module notes."""
    k2_V: float = 0.1532
    """kc,2 [V]: coefficient of the ln(SOC) (Nernst) term of (64)."""
    k3_V: float = -0.0313
    """kc,3 [V]: coefficient of the ln(1 - SOC) (Nernst) term of (64)."""

    def __post_init__(self) -> None:
        require_range(
            "battery.cell.open_circuit_voltage_V",
            self.open_circuit_voltage_V,
            0.0,
            None,
            low_open=True,
            unit="V",
        )
        require_range(
            "battery.cell.capacity_Ah", self.capacity_Ah, 0.0, None, low_open=True, unit="Ah"
        )
        require_range("battery.cell.mass_kg", self.mass_kg, 0.0, None, low_open=True, unit="kg")
        require_range(
            "battery.cell.resistance_ohm", self.resistance_ohm, 0.0, None, low_open=True, unit="ohm"
        )
        for name in ("k0_V", "k1_V", "k2_V", "k3_V"):
            require_range(f"battery.cell.{name}", getattr(self, name), unit="V")

    def open_circuit_voltage_at_V(self, soc: ArrayLike) -> np.ndarray:
        """Return the cell's open-circuit voltage Uc(SOC, Ic = 0) [V] from (64).

        The thesis prints (64) as ``Uc0 - Rc·Ic - kc0·SOC - kc1/SOC + kc2·ln SOC +
        kc3·ln(1 - SOC)``. Its source, the combined model of Plett [18] that Wang et
        al. [3] calibrated, is ``K0 - R·i - K1/z - K2·z + K3·ln z + K4·ln(1 - z)`` with
        T7's kc,0..kc,3 = K1..K4; the printed (64) swaps SOC and 1/SOC. With T7's values
        the printed form gives 1.9 V at SOC 0.2 (below any LFP cut-off); the source form
        gives the flat 3.2-3.3 V LFP plateau with a knee near empty that Fig. 34 shows.
        We use the source form.

        SOC is clipped to ``[0.01, 0.99]`` (see ``_SOC_MODEL_EPS``).
        """
        s = np.asarray(soc, dtype=float)
        flat = np.ascontiguousarray(s.reshape(-1))
        out = np.empty(flat.size)
        combined_model_ocv_many(float(self.open_circuit_voltage_V), float(self.k0_V),
                                float(self.k1_V), float(self.k2_V), float(self.k3_V),
                                _SOC_MODEL_EPS, flat, out)
        return out.reshape(s.shape)[()]


@dataclass(frozen=True)
class BatteryDesign:
    """Design of the battery pack (§9): pack voltage, summed capacity, SOC window.

    Cell counts follow the data conditioner of §9.5: ``n_series = ceil(Ubat,0/Uc,0)``
    so that the pack reaches at least Ubat,0, and ``n_parallel = max(1,
    round(Qbat,0 / (Qc·n_series)))`` whole branches (round half up). This reproduces
    the battery masses of T16/T20/T24 exactly (557.760, 470.444, 320.712 kg).
    """

    open_circuit_voltage_V: float = 380.0
    """Ubat,0 [V]: requested open-circuit pack voltage (59); sets ``n_series``."""
    total_cell_capacity_Ah: float = 12753.0
    """Qbat,0 [Ah]: summed capacity of ALL cells, ncell·Qc (59); sets ``n_parallel``."""
    soc_init: float = 0.6
    """SOC(t0) [-]: initial state of charge (65), inside the SOC window."""
    soc_min: float = 0.2
    """SOCmin [-]: lowest allowed SOC. The thesis names 20 % only as the worst case of
    (67); a 20-90 % window is the usual charge-sustaining HEV window."""
    soc_max: float = 0.9
    """SOCmax [-]: highest allowed SOC (thesis silent; usual HEV window top)."""
    charge_efficiency: float = 0.75
    """ηc in charge [-] (65): SOC rises by 0.75 of the charged Ah."""
    discharge_efficiency: float = 0.95
    """1/ηc in discharge [-] (65): SOC falls by the discharged Ah / 0.95."""
    cell: CellParameters = field(default_factory=CellParameters)
    """The cell type (T7)."""

    def __post_init__(self) -> None:
        require_range(
            "battery.open_circuit_voltage_V",
            self.open_circuit_voltage_V,
            0.0,
            None,
            low_open=True,
            unit="V",
        )
        require_range(
            "battery.total_cell_capacity_Ah",
            self.total_cell_capacity_Ah,
            0.0,
            None,
            low_open=True,
            unit="Ah",
        )
        require_range("battery.soc_min", self.soc_min, 0.0, 1.0, high_open=True)
        require_range("battery.soc_max", self.soc_max, self.soc_min, 1.0, low_open=True)
        require_range("battery.soc_init", self.soc_init, 0.0, 1.0)
        require_range("battery.soc_init", self.soc_init, self.soc_min, self.soc_max)
        require_range("battery.charge_efficiency", self.charge_efficiency, 0.0, 1.0, low_open=True)
        require_range(
            "battery.discharge_efficiency", self.discharge_efficiency, 0.0, 1.0, low_open=True
        )
        if not isinstance(self.cell, CellParameters):
            raise ValueError(f"battery.cell={self.cell!r} must be a CellParameters")

    @property
    def n_series(self) -> int:
        """Return ncell,s, the cells in series per branch, ceil(Ubat,0/Uc,0) (59)."""
        ratio = self.open_circuit_voltage_V / self.cell.open_circuit_voltage_V
        return max(1, math.ceil(ratio - _CEIL_TOL))

    @property
    def n_parallel(self) -> int:
        """Return n‖, the parallel branches, max(1, round(Qbat,0/(Qc·ncell,s))) (59)."""
        ratio = self.total_cell_capacity_Ah / (self.cell.capacity_Ah * self.n_series)
        return max(1, math.floor(ratio + 0.5))

    @property
    def n_cells(self) -> int:
        """Return ncell = n‖·ncell,s (59)."""
        return self.n_series * self.n_parallel

    @property
    def mass_kg(self) -> float:
        """Return the pack mass mbat = ncell·mcell [kg] (68)."""
        return self.n_cells * self.cell.mass_kg

    @property
    def capacity_Ah(self) -> float:
        """Return the pack capacity n‖·Qc [Ah], the charge one branch-set holds (65)."""
        return self.n_parallel * self.cell.capacity_Ah

    @property
    def nominal_voltage_V(self) -> float:
        """Return the built pack's rated voltage ncell,s·Uc,0 [V] (59)."""
        return self.n_series * self.cell.open_circuit_voltage_V

    @property
    def energy_J(self) -> float:
        """Return the pack energy Ebat = 3600·ncell·Qc·Uc,0 [J] used in (19)/(122).

        The thesis writes Ebat = 3600·Qbat,0·Ubat,0; with its Qbat,0 = ncell·Qc and
        Ubat,0 = ncell,s·Uc,0 that counts ncell,s twice. The stored energy is the
        pack capacity times the pack voltage, (n‖·Qc)·(ncell,s·Uc,0) (SPEC §2.3).
        """
        return 3600.0 * self.n_cells * self.cell.capacity_Ah * self.cell.open_circuit_voltage_V

    @property
    def resistance_ohm(self) -> float:
        """Return the pack resistance Rbat = ncell,s/n‖·Rc [Ω] (59)."""
        return self.n_series / self.n_parallel * self.cell.resistance_ohm

    @property
    def max_cell_current_A(self) -> float:
        """Return Ic,Max [A] of (67): the ohmic drop Rc·Ic,Max is half of Uc at SOC 0.2.

        (67) asks that the cell voltage does not fall by 50 % or more of its value
        when the current is applied, in the worst case SOC = 0.2. We read "its last
        value" as the open-circuit voltage Uc(0.2, 0) and take the bound itself:
        Ic,Max = 0.5·Uc(0.2, 0)/Rc (≈ 120 A, 13 C, for T7). At SOC 0.2 this is also the
        current of maximum terminal power.
        """
        u_ref_V = float(self.cell.open_circuit_voltage_at_V(0.2))
        return 0.5 * u_ref_V / self.cell.resistance_ohm

    @property
    def max_current_A(self) -> float:
        """Return Ibat,Max = n‖·Ic,Max [A] (67), for discharge and for charge."""
        return self.n_parallel * self.max_cell_current_A

    def build(self) -> Battery:
        """Return the runtime ``Battery`` of this design (cached per design)."""
        return _build_battery(self)


@functools.lru_cache(maxsize=64)
def _build_battery(design: BatteryDesign) -> Battery:
    return Battery(design)


# --------------------------------------------------------------------------- runtime


class Battery:
    """Runtime battery pack: voltages, currents, SOC update and power flows.

    All methods are pure and vectorised: numpy arrays (or scalars) in, arrays out.
    ``current_A > 0`` is discharge.
    """

    soc_model_eps = _SOC_MODEL_EPS
    """The SOC clip of the combined model (64) (module ``_SOC_MODEL_EPS``)."""
    window_margin = _WINDOW_MARGIN
    """The relative margin of the SOC-window current limits (module ``_WINDOW_MARGIN``)."""

    def __init__(self, design: BatteryDesign) -> None:
        self.design = design
        self.cell = design.cell
        self.n_series = design.n_series
        self.n_parallel = design.n_parallel
        self.resistance_ohm = design.resistance_ohm
        self.energy_J = design.energy_J
        self.max_current_A = design.max_current_A
        self.soc_min = design.soc_min
        self.soc_max = design.soc_max
        self._charge_C = 3600.0 * design.capacity_Ah  # pack charge [C] in (65)
        self._eta_charge = design.charge_efficiency
        self._eta_discharge = design.discharge_efficiency

    def __repr__(self) -> str:
        return f"Battery({self.design!r})"

    # ---- voltages (64), (66)

    def cell_voltage_V(self, soc: ArrayLike, cell_current_A: ArrayLike) -> np.ndarray:
        """Return the cell terminal voltage Uc [V] of the combined model (64).

        Args:
            soc: state of charge [-] (clipped to [0.01, 0.99] inside the model).
            cell_current_A: cell current Ic [A], > 0 discharge.
        """
        ic = np.asarray(cell_current_A, dtype=float)
        # (64) combined model: open-circuit part minus the ohmic drop
        return self.cell.open_circuit_voltage_at_V(soc) - self.cell.resistance_ohm * ic

    def open_circuit_voltage_V(self, soc: ArrayLike) -> np.ndarray:
        """Return the pack open-circuit voltage ncell,s·Uc(SOC, 0) [V] (66)."""
        return self.n_series * self.cell.open_circuit_voltage_at_V(soc)

    def terminal_voltage_V(self, soc: ArrayLike, current_A: ArrayLike) -> np.ndarray:
        """Return the pack terminal voltage Ubat [V] at pack current ``current_A`` (>0 discharge)."""
        # (60) branch current, (66) series cells
        ic = np.asarray(current_A, dtype=float) / self.n_parallel
        return self.n_series * self.cell_voltage_V(soc, ic)

    def terminal_power_W(self, soc: ArrayLike, current_A: ArrayLike) -> np.ndarray:
        """Return the terminal power Ubat·Ibat [W] (> 0 delivered to the bus)."""
        i = np.asarray(current_A, dtype=float)
        return self.terminal_voltage_V(soc, i) * i

    # ---- power <-> current

    def max_discharge_power_W(self, soc: ArrayLike) -> np.ndarray:
        """Return the largest terminal power [W] the pack can deliver at this SOC.

        It is the power at the smaller of the current limit (67) and the current of
        maximum power E/(2·Rbat) (E the pack open-circuit voltage).
        """
        e = self.open_circuit_voltage_V(soc)
        i = np.minimum(self.max_current_A, e / (2.0 * self.resistance_ohm))
        return (e - self.resistance_ohm * i) * i

    def max_charge_power_W(self, soc: ArrayLike) -> np.ndarray:
        """Return the largest terminal power [W] (a positive number) the pack can absorb.

        It is the power at the charge current limit (67), |I| = Ibat,Max.
        """
        e = self.open_circuit_voltage_V(soc)
        i = self.max_current_A
        return (e + self.resistance_ohm * i) * i

    def current_for_power(self, power_W: ArrayLike, soc: ArrayLike) -> np.ndarray:
        """Return the pack current [A] (>0 discharge) that gives terminal power ``power_W``.

        Solves (E - Rbat·I)·I = P for the physical (small-magnitude) root, continuous
        through P = 0. Where P exceeds ``max_discharge_power_W`` or falls below
        ``-max_charge_power_W`` the result is NaN, so the caller must limit first.

        Args:
            power_W: terminal power P [W], > 0 discharge, < 0 charge.
            soc: state of charge [-].
        """
        p = np.asarray(power_W, dtype=float)
        e = self.open_circuit_voltage_V(soc)
        r = self.resistance_ohm
        disc = e * e - 4.0 * r * p
        with np.errstate(invalid="ignore"):
            root = np.sqrt(np.maximum(disc, 0.0))
            # I = (E - sqrt(E² - 4RP)) / (2R), written without cancellation
            current = 2.0 * p / (e + root)
        feasible = (p <= self.max_discharge_power_W(soc)) & (p >= -self.max_charge_power_W(soc))
        return np.where(feasible, current, np.nan)

    # ---- current limits (67) and SOC window

    def current_limits_A(self, soc: ArrayLike, dt_s: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(max_discharge_A, max_charge_A)``, both >= 0, for one step of ``dt_s``.

        Each is the smaller of the current limit (67) and the current that would take
        the SOC to the window edge in one step by (65), so a step at or below the limit
        never leaves ``[soc_min, soc_max]``.
        """
        s = np.asarray(soc, dtype=float)
        dt = np.asarray(dt_s, dtype=float)
        if np.any(~(dt > 0)):
            raise ValueError(f"dt_s={dt_s!r} must be > 0 s")
        shrink = 1.0 - _WINDOW_MARGIN
        # (65) inverted: SOC falls by I·dt/(ηd·Q) in discharge, rises by ηc·|I|·dt/Q in charge
        i_dis = np.maximum(s - self.soc_min, 0.0) * self._eta_discharge * self._charge_C / dt
        i_chg = np.maximum(self.soc_max - s, 0.0) * self._charge_C / (self._eta_charge * dt)
        return (
            np.minimum(i_dis * shrink, self.max_current_A),
            np.minimum(i_chg * shrink, self.max_current_A),
        )

    # ---- SOC (65)

    def soc_derivative_per_s(self, current_A: ArrayLike) -> np.ndarray:
        """Return dSOC/dt [1/s] by (65) with the coulombic efficiencies (>0 discharge current)."""
        i = np.asarray(current_A, dtype=float)
        # (65) ηc = 1/ηd in discharge, ηc in charge; pack charge n‖·Qc
        eta = np.where(i > 0.0, 1.0 / self._eta_discharge, self._eta_charge)
        return -eta * i / self._charge_C

    def next_soc(self, soc: ArrayLike, current_A: ArrayLike, dt_s: ArrayLike) -> np.ndarray:
        """Return the SOC after ``dt_s`` seconds at constant ``current_A`` (65)."""
        return np.asarray(soc, dtype=float) + self.soc_derivative_per_s(current_A) * dt_s

    # ---- power flows for the energy audit (19)

    def electrochemical_power_W(self, current_A: ArrayLike) -> np.ndarray:
        """Return the power taken from the chemistry, -Ebat·dSOC/dt [W] (the (19) integrand)."""
        return -self.energy_J * self.soc_derivative_per_s(current_A)

    def ohmic_loss_W(self, current_A: ArrayLike) -> np.ndarray:
        """Return the Joule loss Rbat·I² [W] in the cells' internal resistance (59)."""
        i = np.asarray(current_A, dtype=float)
        return self.resistance_ohm * i * i

    def loss_W(self, soc: ArrayLike, current_A: ArrayLike) -> np.ndarray:
        """Return all pack losses [W]: electrochemical power minus terminal power (>= 0).

        Holds ``electrochemical_power_W == terminal_power_W + loss_W``. The loss is the
        ohmic loss plus ``coulombic_loss_W``.
        """
        return self.electrochemical_power_W(current_A) - self.terminal_power_W(soc, current_A)

    def coulombic_loss_W(self, soc: ArrayLike, current_A: ArrayLike) -> np.ndarray:
        """Return the non-ohmic loss [W]: coulombic efficiency and the Uc,0 - Uc(SOC, 0) gap.

        (19) values every unit of SOC at Ebat, i.e. at the rated voltage Uc,0 and through
        the coulombic efficiencies of (65); the open-circuit voltage is below Uc,0, so
        this part is ``(ncell,s·Uc,0·ηc - E(SOC))·I >= 0``.
        """
        return self.loss_W(soc, current_A) - self.ohmic_loss_W(current_A)
