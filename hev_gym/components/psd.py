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

from hev_gym.core.checks import require_int, require_range
from hev_gym.kernels import powertrain as pk
from hev_gym.kernels.driveline import broadcast_flat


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
    """Return (electric_Nm, thermal_Nm) wheel torques after the Fig. 18 saturation, over
    broadcast arrays (:func:`hev_gym.kernels.powertrain.saturate_split`)."""
    shape, flat = broadcast_flat(demand_Nm, split, electric_max_Nm, electric_min_Nm,
                                 thermal_max_Nm)
    ce = np.empty(flat[0].size)
    ct = np.empty(flat[0].size)
    pk.saturate_split_many(*flat, ce, ct)
    return ce.reshape(shape)[()], ct.reshape(shape)[()]

equivalent_fuel_rate_kg_s = pk.equivalent_fuel_rate_kg_s
"""J of (22) for one step (the kernel's; scalars)."""


def adapt_equivalence_factor(s_prev: float, s_prev2: float, soc: float, design: PsdDesign) -> float:
    """Return s(t) by (24) with the design's kP and SOCref (the kernel's formula)."""
    return float(pk.equivalence_factor(float(s_prev), float(s_prev2), float(soc), float(design.kp),
                                       float(design.soc_ref)))
