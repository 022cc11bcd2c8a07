"""A charge-sustaining rule-based power split, in the spirit of FASTSim's HEV controller,
on HEVLap-v0 and HEVCycle-v0."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from hev_gym.kernels.tables import powertrain_tables
from hev_gym.sim.powertrain import path_limits

if TYPE_CHECKING:
    from hev_gym.components.ice import ICE


def best_bsfc_torque_line(engine: ICE) -> tuple[np.ndarray, np.ndarray]:
    """Return (speed_rad_s, torque_Nm): the engine torque of minimum BSFC at each map speed."""
    m = engine.maps
    bsfc = np.where(np.isfinite(m.bsfc_g_kWh) & (m.torque_Nm > 0), m.bsfc_g_kWh, np.inf)
    i = np.argmin(bsfc, axis=0)
    return m.speed_rad_s, m.torque_Nm[i, np.arange(m.speed_rad_s.size)]


class RuleBasedPolicy:
    """Rules on SOC and power demand; no optimisation, no knowledge of the future.

    1. Pure electric (u = 1) when the SOC is above ``soc_high``, or when the wheel power
       demand is below ``ev_power_W`` and the SOC above ``soc_low``.
    2. Otherwise the engine runs on its best-BSFC line at the current engine speed; the
       motor adds the rest of the demand, or — when the best-BSFC torque exceeds the
       demand — absorbs the surplus and charges (u < 0).
    3. Below ``soc_low`` the engine always runs on that line (never pure electric).

    ``soc_low`` and ``soc_high`` default to 0.5 and 0.7, or, on a task with a SOC floor
    (HEVLap-v0's endurance stint), to the floor + 0.01 and the initial SOC: the rules keep
    inside the task's window.
    The Fig. 18 saturation of the powertrain handles torque limits. Reads the env's public
    interface only (``split_inputs()``, the vehicle, ``soc_floor``, ``soc_init``, and in
    ``full`` control ``driver_pedal()``); HEVLap-v0 and HEVCycle-v0, single env.
    """

    def __init__(
        self,
        env: Any,
        soc_low: float | None = None,
        soc_high: float | None = None,
        ev_power_W: float = 15e3,
    ) -> None:
        floor = float(env.unwrapped.soc_floor)
        if soc_low is None:
            soc_low = floor + 0.01 if floor > 0.0 else 0.5
        if soc_high is None:
            soc_high = float(env.unwrapped.soc_init) if floor > 0.0 else 0.7
        if not (0.0 <= soc_low < soc_high <= 1.0):
            raise ValueError(f"need 0 <= soc_low < soc_high <= 1, got soc_low={soc_low}, soc_high={soc_high}")
        if not ev_power_W >= 0:
            raise ValueError(f"ev_power_W={ev_power_W!r} must be >= 0")
        self.env = env.unwrapped
        if self.env.control not in ("split", "full"):
            raise ValueError(f"RuleBasedPolicy needs a split action; env control={self.env.control!r}")
        self.soc_low, self.soc_high, self.ev_power_W = soc_low, soc_high, ev_power_W
        self._line_w, self._line_t = best_bsfc_torque_line(self.env.vehicle.ice)

    def split(self, gear: int, wheel_speed_rad_s: float, throttle_pedal: float, soc: float, dt_s: float) -> float:
        """Return the rule's split u for one state."""
        v = self.env.vehicle
        ct_max, ce_max, _, w_sh, w_t, ig, available = path_limits(v, gear, wheel_speed_rad_s, soc, dt_s)
        cw = throttle_pedal * (float(ce_max) + float(ct_max))
        if cw <= 0.0:
            return 1.0
        if soc >= self.soc_high or (cw * wheel_speed_rad_s < self.ev_power_W and soc > self.soc_low):
            return 1.0
        if not bool(available):
            return 1.0
        eta_gb = float(v.gearbox.efficiency(w_t, 1.0))
        gain = powertrain_tables(v).thermal_gain * eta_gb * float(ig)  # (7) at the wheels
        ct_best = gain * float(np.interp(float(w_t), self._line_w, self._line_t))
        return float(np.clip(1.0 - ct_best / cw, -1.0, 1.0))  # (23): Ct = (1 − u)·Cw

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return (action, state) for the env's current step."""
        env = self.env
        u = self.split(**env.split_inputs())
        if env.control == "split":
            return np.array([u], dtype=np.float32), state
        return np.array([env.driver_pedal(), u], dtype=np.float32), state
