"""Power electronics between battery and motor — thesis §10, (57), (69), (70).

Battery -> bidirectional DC/DC buck-boost converter -> DC bus (held at Ubus,ref by a
PI controller on the duty ratio ξ) -> three-phase voltage source inverter (VSI) ->
ETM. Both converters are efficiency models, as in the thesis: the VSI with ηVSI =
0.95 (motoring) and 1/0.95 (generating) of (57), the DC/DC with 95 % in boost and
90 % in buck mode (§10.3).

Sign convention: bus power > 0 flows from the bus to the motor (motoring, battery
discharging); < 0 is regeneration. Every converter exposes its loss so that
``input power == output power + loss`` holds exactly for the audit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.core.checks import require_range

_DUTY_TOL = 1e-12
"""Tolerance of the duty-range checks, so that a battery voltage exactly on a range end
(480 V -> ξ = 0.2 at 600 V) is not rejected by the rounding of 1 - Ubat/Ubus."""

# --------------------------------------------------------------------------- design


@dataclass(frozen=True)
class PowerElectronicsDesign:
    """Design of the DC/DC converter, its bus-voltage PI controller and the VSI (§10).

    The thesis gives no PI gains. The controller acts on the normalised bus-voltage
    error ε = (Ubus,ref - Ubus)/Ubus,ref, so the gains are independent of the bus
    voltage. With the ideal converter (70) the plant gain is dε/dξ = -1/(1 - ξ) and
    the closed loop is first order with time constant τ = (1 + kp·g)/(ki·g), g =
    1/(1 - ξ*). kp = 0.1 and ki = 200 1/s give τ ≈ 3.7 ms at the default 380 V / 600 V
    (ξ* ≈ 0.37) and 2-4.5 ms over the whole duty range: the few-millisecond settling of
    the outer voltage loop of an automotive DC/DC converter (loop bandwidth some tens
    of Hz, well below a 10-20 kHz switching frequency), and fast against the driver
    and vehicle time scales.
    """

    bus_voltage_V: float = 600.0
    """Ubus,ref [V]: DC-bus reference voltage (§10.2, 600 V for current ETMs)."""
    vsi_efficiency: float = 0.95
    """ηVSI [-] (57): 0.95 motoring; its inverse 1/0.95 is used when generating."""
    boost_efficiency: float = 0.95
    """ηboost [-]: DC/DC efficiency in boost mode, battery -> bus (§10.3)."""
    buck_efficiency: float = 0.90
    """ηbuck [-]: DC/DC efficiency in buck mode, bus -> battery (§10.3)."""
    duty_min: float = 0.2
    """ξmin [-]: lowest usable duty ratio (§10.2, ξ ∈ [0.2, 0.7])."""
    duty_max: float = 0.7
    """ξmax [-]: highest usable duty ratio (§10.2)."""
    pi_kp: float = 0.1
    """kP [-]: proportional gain of the Ubus PI, duty per unit of normalised error."""
    pi_ki: float = 200.0
    """kI [1/s]: integral gain of the Ubus PI, duty per second per unit normalised error."""
    max_modulation: float = math.sqrt(3.0) / (2.0 * math.sqrt(2.0))
    """m̂VSI,max [-]: linear-modulation limit of the VSI, √3/(2√2) (§10.1, (57))."""

    def __post_init__(self) -> None:
        require_range(
            "power_electronics.bus_voltage_V",
            self.bus_voltage_V,
            0.0,
            None,
            low_open=True,
            unit="V",
        )
        for name in ("vsi_efficiency", "boost_efficiency", "buck_efficiency"):
            require_range(f"power_electronics.{name}", getattr(self, name), 0.0, 1.0, low_open=True)
        require_range("power_electronics.duty_min", self.duty_min, 0.0, 1.0, high_open=True)
        require_range(
            "power_electronics.duty_max",
            self.duty_max,
            self.duty_min,
            1.0,
            low_open=True,
            high_open=True,
        )
        require_range("power_electronics.pi_kp", self.pi_kp, 0.0, None)
        require_range("power_electronics.pi_ki", self.pi_ki, 0.0, None, low_open=True, unit="1/s")
        require_range(
            "power_electronics.max_modulation", self.max_modulation, 0.0, 1.0, low_open=True
        )

    @property
    def battery_voltage_range_V(self) -> tuple[float, float]:
        """Return the battery voltages [V] that (70) maps to ξ ∈ [ξmin, ξmax] at Ubus,ref."""
        return (
            (1.0 - self.duty_max) * self.bus_voltage_V,
            (1.0 - self.duty_min) * self.bus_voltage_V,
        )

    @property
    def max_phase_voltage_V(self) -> float:
        """Return the largest phase voltage m̂max·Ubus,ref [V] in linear modulation (57)."""
        return self.max_modulation * self.bus_voltage_V

    def validate_battery_voltage(self, battery_voltage_V: float) -> float:
        """Return ``battery_voltage_V`` if the converter can boost it to Ubus,ref, else raise.

        (70) with ξ ∈ [ξmin, ξmax] needs Ubat ∈ [(1 - ξmax), (1 - ξmin)]·Ubus,ref
        ([180, 480] V for the defaults). The error names
        ``battery.open_circuit_voltage_V`` and this range.
        """
        low_V, high_V = self.battery_voltage_range_V
        unit = f"V (duty ratio in [{self.duty_min:g}, {self.duty_max:g}] at a {self.bus_voltage_V:g} V bus)"
        try:
            u = float(battery_voltage_V)
        except (TypeError, ValueError):
            u = math.nan
        if low_V * (1.0 - _DUTY_TOL) <= u <= high_V * (1.0 + _DUTY_TOL):
            return u
        return require_range(
            "battery.open_circuit_voltage_V", battery_voltage_V, low_V, high_V, unit=unit
        )

    def build(self) -> PowerElectronics:
        """Return the runtime ``PowerElectronics`` of this design (cached per design)."""
        return _build_power_electronics(self)


@functools.lru_cache(maxsize=64)
def _build_power_electronics(design: PowerElectronicsDesign) -> PowerElectronics:
    return PowerElectronics(design)


# --------------------------------------------------------------------------- runtime


class PowerElectronics:
    """Runtime DC/DC converter and VSI: duty ratios, power conversion and losses.

    Methods are pure and vectorised (arrays or scalars in, arrays out).
    """

    def __init__(self, design: PowerElectronicsDesign) -> None:
        self.design = design
        self.bus_voltage_V = design.bus_voltage_V
        self.duty_min = design.duty_min
        self.duty_max = design.duty_max
        self.max_modulation = design.max_modulation
        self._eta_vsi = design.vsi_efficiency
        self._eta_boost = design.boost_efficiency
        self._eta_buck = design.buck_efficiency

    def __repr__(self) -> str:
        return f"PowerElectronics({self.design!r})"

    # ---- DC/DC converter (69)(70)

    def duty_ratio(self, battery_voltage_V: ArrayLike) -> np.ndarray:
        """Return the ideal duty ratio ξ = 1 - Ubat/Ubus,ref [-] of (70) (not saturated)."""
        # (70) Ubus = Ubat / (1 - ξ)
        return 1.0 - np.asarray(battery_voltage_V, dtype=float) / self.bus_voltage_V

    def duty_ratio_in_range(self, battery_voltage_V: ArrayLike) -> np.ndarray:
        """Return True where the ideal duty ratio lies in [ξmin, ξmax]."""
        xi = self.duty_ratio(battery_voltage_V)
        return (xi >= self.duty_min - _DUTY_TOL) & (xi <= self.duty_max + _DUTY_TOL)

    def converter_loss_W(self, bus_power_W: ArrayLike) -> np.ndarray:
        """Return the DC/DC loss [W] (>= 0) for a bus-side power (>0 motoring)."""
        return self.battery_power_W(bus_power_W) - np.asarray(bus_power_W, dtype=float)

    def battery_power_W(self, bus_power_W: ArrayLike) -> np.ndarray:
        """Return the battery-side power [W] for a bus-side power ``bus_power_W``.

        Boost (bus power > 0): the battery supplies P/ηboost. Buck (< 0, regeneration):
        the battery receives |P|·ηbuck. ``battery_power_W == bus_power_W +
        converter_loss_W``.
        """
        p = np.asarray(bus_power_W, dtype=float)
        return np.where(p > 0.0, p / self._eta_boost, p * self._eta_buck)

    def bus_power_for_battery_power_W(self, battery_power_W: ArrayLike) -> np.ndarray:
        """Return the bus-side power [W] for a battery-side power (inverse of ``battery_power_W``)."""
        p = np.asarray(battery_power_W, dtype=float)
        return np.where(p > 0.0, p * self._eta_boost, p / self._eta_buck)

    # ---- VSI (57)

    def vsi_bus_power_W(self, ac_power_W: ArrayLike) -> np.ndarray:
        """Return the DC-bus power [W] for an AC (motor terminal) power ``ac_power_W``.

        (57) ηVSI·Ibus = m̂ᵀ·Iph: motoring (> 0) draws ac/0.95 from the bus, generating
        (< 0) returns ac·0.95 (ηVSI = 1/0.95).
        """
        p = np.asarray(ac_power_W, dtype=float)
        return np.where(p > 0.0, p / self._eta_vsi, p * self._eta_vsi)

    def vsi_ac_power_for_bus_power_W(self, bus_power_W: ArrayLike) -> np.ndarray:
        """Return the AC power [W] for a DC-bus power (inverse of ``vsi_bus_power_W``)."""
        p = np.asarray(bus_power_W, dtype=float)
        return np.where(p > 0.0, p * self._eta_vsi, p / self._eta_vsi)

    def vsi_loss_W(self, ac_power_W: ArrayLike) -> np.ndarray:
        """Return the VSI loss [W] (>= 0); ``vsi_bus_power_W == ac_power_W + vsi_loss_W``."""
        return self.vsi_bus_power_W(ac_power_W) - np.asarray(ac_power_W, dtype=float)

    def modulation_index(
        self,
        phase_voltage_V: ArrayLike,
        bus_voltage_V: ArrayLike | None = None,
    ) -> np.ndarray:
        """Return m̂VSI = Uph/Ubus [-] of (57) (``bus_voltage_V`` defaults to Ubus,ref)."""
        u_bus = self.bus_voltage_V if bus_voltage_V is None else bus_voltage_V
        return np.asarray(phase_voltage_V, dtype=float) / np.asarray(u_bus, dtype=float)

    def modulation_in_range(
        self,
        phase_voltage_V: ArrayLike,
        bus_voltage_V: ArrayLike | None = None,
    ) -> np.ndarray:
        """Return True where the VSI stays in linear modulation, m̂VSI <= √3/(2√2)."""
        return self.modulation_index(phase_voltage_V, bus_voltage_V) <= self.max_modulation

    def bus_voltage_controller(self) -> BusVoltageController:
        """Return a new ``BusVoltageController`` for this design, reset."""
        return BusVoltageController(self.design)


class BusVoltageController:
    """PI control of the DC-bus voltage through the duty ratio ξ (§10.2, §10.3).

    The controller is the continuous-time PI ``ξ = kp·ε + z``, ``dz/dt = ki·ε`` on the
    normalised error ε = (Ubus,ref - Ubus)/Ubus,ref, with the ideal converter (70)
    ``Ubus = Ubat/(1 - ξ)`` as plant (the converter's own inductor/capacitor
    dynamics, at the switching time scale, are far faster than any vehicle step).
    One ``step`` integrates the loop over ``dt_s`` by backward Euler, which is stable
    for any step (the explicit update diverges once ki·dt·g > 2 - 2·kp·g): the new
    duty solves ``ξ = z + (kp + ki·dt)·ε(ξ)``, a quadratic in ξ. ξ is saturated to
    [ξmin, ξmax]; the integrator is clamped to the same range (anti-windup), so it
    recovers at once when the battery voltage returns in range.

    When Ubat < (1 - ξmax)·Ubus,ref the duty stays at ξmax and the bus voltage is
    below the reference; when Ubat > (1 - ξmin)·Ubus,ref it stays at ξmin, above.
    """

    def __init__(self, design: PowerElectronicsDesign, initial_duty: float | None = None) -> None:
        self.design = design
        self.reset(initial_duty)

    def reset(self, initial_duty: float | None = None) -> None:
        """Reset the integrator to ``initial_duty`` (default ξmin, a soft start)."""
        d = self.design
        duty = (
            d.duty_min
            if initial_duty is None
            else require_range("initial_duty", initial_duty, d.duty_min, d.duty_max)
        )
        self._integral = float(duty)
        self._duty = float(duty)
        self._bus_voltage_V = math.nan

    @property
    def duty(self) -> float:
        """Return the duty ratio ξ [-] applied in the last step."""
        return self._duty

    @property
    def bus_voltage_V(self) -> float:
        """Return the bus voltage Ubus [V] after the last step (NaN before the first)."""
        return self._bus_voltage_V

    def step(self, battery_voltage_V: float, dt_s: float) -> tuple[float, float]:
        """Return ``(duty, bus_voltage_V)`` after one control step of ``dt_s`` seconds.

        Args:
            battery_voltage_V: battery terminal voltage Ubat [V] during the step (> 0).
            dt_s: step length [s] (> 0).
        """
        u_bat = require_range(
            "battery_voltage_V", battery_voltage_V, 0.0, None, low_open=True, unit="V"
        )
        dt = require_range("dt_s", dt_s, 0.0, None, low_open=True, unit="s")
        d = self.design
        r = u_bat / d.bus_voltage_V
        z = self._integral
        c = d.pi_kp + d.pi_ki * dt
        # backward Euler of the PI loop: ξ = z + c·(1 - r/(1 - ξ)), i.e.
        # ξ² - (1 + z + c)·ξ + (z + c·(1 - r)) = 0; the root below 1 is the physical one
        b = 1.0 + z + c
        q = z + c * (1.0 - r)
        disc = b * b - 4.0 * q  # > 0: the polynomial is -c·r < 0 at ξ = 1
        xi = 2.0 * q / (b + math.sqrt(disc))
        xi = min(max(xi, d.duty_min), d.duty_max)
        # (70) with the applied duty
        u_bus = u_bat / (1.0 - xi)
        error = (d.bus_voltage_V - u_bus) / d.bus_voltage_V
        self._integral = min(max(z + d.pi_ki * dt * error, d.duty_min), d.duty_max)
        self._duty = xi
        self._bus_voltage_V = u_bus
        return xi, u_bus
