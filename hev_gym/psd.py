"""Power split device (§6): design parameters, the saturation logic of Fig. 18 and A-ECMS.

The PSD turns the driver's pedal k into a wheel torque demand Cw = k·(Ce,Max + Ct,Max)
and splits it by u (23): Ce = u·Cw on the electric path, Ct = (1 − u)·Cw on the
thermal path. A request beyond one path's limit is transferred to the other path
(Fig. 18). A-ECMS picks u* minimising the equivalent fuel rate (22) with the
equivalence factor adapted by (24).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.checks import require_int, require_range


@dataclass(frozen=True)
class PsdDesign:
    """A-ECMS tuning (§6.4).

    Attributes:
        soc_ref: SOCref [-], the charge-sustaining target of (24) (thesis: 0.6).
        kp: kP,psd [-], proportional gain of the SOC feedback in (24). The thesis gives no
            value; 20 moves s by 0.2 for a 1 % SOC error, enough to pull a lap of a few
            percent SOC swing back within one lap without making s oscillate.
        adapt_period_s: Δt [s] between two updates of s (24). The thesis's source [2]
            used 10 s on 1000-s cycles; a 50-s lap needs a shorter period (2 s).
        s_init: initial equivalence factor s(t0) [-], about 1/(mean electric-path
            efficiency × mean engine efficiency ratio); 2.5 is a typical ECMS start value.
        split_points: size of the u grid on [-1, 1] searched by A-ECMS.
    """

    soc_ref: float = 0.6
    kp: float = 20.0
    adapt_period_s: float = 2.0
    s_init: float = 2.5
    split_points: int = 41

    def __post_init__(self) -> None:
        require_range("psd.soc_ref", self.soc_ref, 0.0, 1.0)
        require_range("psd.kp", self.kp, 0.0, 1e4)
        require_range("psd.adapt_period_s", self.adapt_period_s, 0.0, 3600.0, low_open=True, unit="s")
        require_range("psd.s_init", self.s_init, 0.0, 100.0, low_open=True)
        require_int("psd.split_points", self.split_points, 3, 2001)

    def split_grid(self) -> np.ndarray:
        """Return the candidate splits u searched by A-ECMS, evenly spaced on [-1, 1]."""
        return np.linspace(-1.0, 1.0, self.split_points)


def saturate_split(
    demand_Nm: ArrayLike,
    split: ArrayLike,
    electric_max_Nm: ArrayLike,
    electric_min_Nm: ArrayLike,
    thermal_max_Nm: ArrayLike,
) -> tuple[np.ndarray, np.ndarray]:
    """Return (electric_Nm, thermal_Nm) wheel torques after the Fig. 18 saturation logic.

    ``demand_Nm`` is Cw ≥ 0, ``split`` u ∈ [-1, 1]. ``electric_max_Nm`` ≥ 0 is Ce,Max
    (motoring), ``electric_min_Nm`` ≤ 0 the generating limit, ``thermal_max_Nm`` ≥ 0 is
    Ct,Max. The path asked for more than it has runs at its limit and the rest goes to
    the other path (Fig. 18); if both saturate the demand is not met. For u < 0 the
    engine covers Cw plus the charging torque; if the engine cannot, the charging torque
    shrinks, and a charging torque beyond the generator limit is cut (the engine then
    produces less): the wheel torque always equals Ce + Ct.
    """
    cw = np.asarray(demand_Nm, dtype=float)
    u = np.asarray(split, dtype=float)
    e_max = np.asarray(electric_max_Nm, dtype=float)
    e_min = np.asarray(electric_min_Nm, dtype=float)
    t_max = np.asarray(thermal_max_Nm, dtype=float)
    ce = u * cw  # (23)
    # generating request beyond the generator's limit is cut
    ce = np.maximum(ce, e_min)
    ct = cw - ce
    # electric path over its limit: it runs at Ce,Max, the engine takes the rest (Fig. 18).
    # Ce,Max < 0 means the motor cannot even feed its own losses from the battery: it
    # then drags, and the engine carries the demand (never the drag itself).
    over_e = ce > e_max
    ce = np.where(over_e, e_max, ce)
    ct = np.where(over_e, cw - np.maximum(e_max, 0.0), ct)
    # thermal path over its limit: engine at full load, the motor takes the rest
    over_t = ct > t_max
    ct = np.where(over_t, t_max, ct)
    ce = np.where(over_t, np.minimum(cw - t_max, e_max), ce)
    return ce, ct


def adapt_equivalence_factor(s_prev: float, s_prev2: float, soc: float, design: PsdDesign) -> float:
    """Return s(t) by (24): the mean of the two previous values plus kP·(SOCref − SOC)."""
    return 0.5 * (s_prev + s_prev2) + design.kp * (design.soc_ref - soc)


def equivalent_fuel_rate_kg_s(
    fuel_rate_kg_s: ArrayLike,
    electrochemical_power_W: ArrayLike,
    s: float,
    lhv_J_kg: float,
) -> np.ndarray:
    """Return the equivalent fuel rate J of (22).

    J = ṁφ + s·P_ec/LHV, with P_ec = −Ebat·dSOC/dt the electrochemical power taken
    from the battery (positive when discharging). The thesis writes + s·Ebat/LHV·dSOC/dt,
    which would reward discharging; the sign is corrected here (docs/deviations.md).
    """
    return np.asarray(fuel_rate_kg_s) + s * np.asarray(electrochemical_power_W) / lhv_J_kg
