"""The reward terms of one car's env step, compiled: the one definition of every objective.

:func:`reward_terms` evaluates the terms of ``hev_gym.sim.rewards``'s objectives for one
car (the lap calls it once per env step, ``kernels.cycle.reward_rows`` once per car of the
batch); the objectives, their weights and units are described there. The terms are written
into a row of :data:`TERM_FIELDS` (``T_*`` the columns); a term an objective does not have
is 0.0.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hev_gym.kernels.jit import jit
from hev_gym.kernels.objective import lap_objective

TERM_FIELDS = (
    "time",
    "energy",
    "fuel",
    "electric_equivalent",
    "tracking",
    "soc_terminal",
    "failure",
)
"""Columns of a reward row: the terms of every objective (``hev_gym.sim.rewards``)."""
T_TIME, T_ENERGY, T_FUEL, T_ELECTRIC, T_TRACKING, T_SOC_TERMINAL, T_FAILURE = range(
    len(TERM_FIELDS)
)
N_TERMS = len(TERM_FIELDS)


class RewardWeights(NamedTuple):
    """An objective's weights (``hev_gym.sim.rewards.Objective.weights``; units in the names)."""

    fo: bool
    """True: the objective is FO (120) in seconds (time, energy, failure); False: grams of fuel."""
    alpha: float
    """αFO of (120) [-]."""
    electric_weight: float
    """Grams of fuel per gram of fuel-energy-equivalent electrochemical energy [-]."""
    soc_terminal_weight: float
    """Grams of fuel per gram of fuel-energy-equivalent pack energy of abs(ΔSOC) at the end [-]."""
    failure_g: float
    """Grams of fuel a failed episode pays per unit of the progress it did not make [g]."""
    tracking_weight: float
    """Penalty per (m/s)²·s of speed-tracking error (the objective's unit)."""
    lhv_J_kg: float
    """The fuel's lower heating value [J/kg]."""
    worst_fo_s: float
    """FO (120) of the worst finisher (the time limit, full tank and pack) [s]: a failure's FO
    is this × total distance / distance covered (Part II §3.5)."""


@jit
def reward_terms(
    w: RewardWeights, dt_s: float, fuel0_J: float, ec0_J: float, fuel1_J: float,
    ec1_J: float, sq_error_m2_s: float, t1_s: float, dsoc: float, pack_energy_J: float,
    distance_m: float, total_m: float, progress: float, ended: bool, failed: bool,
    out: np.ndarray,
) -> float:
    """Write one env step's reward terms into ``out`` (:data:`TERM_FIELDS`); return FO (120)
    after the step (a failure's FO on a failed step of an FO objective).

    The step took ``dt_s`` [s] and moved the fuel energy from ``fuel0_J`` to ``fuel1_J`` and
    the electrochemical energy from ``ec0_J`` to ``ec1_J`` [J]; ``sq_error_m2_s`` is its
    increment of ∫(v − v*)² dt; ``t1_s`` the clock after it; ``dsoc`` SOC − SOC_init;
    ``progress`` the share of the episode done [-]; ``ended``: the episode ends with this
    step; ``failed``: it ends unfinished (the failure term applies).

    FO objective (s): time −Δt; energy −αFO·sFO·(√E1 − √E0), E = Et + Ee (120), so the
    return of a finished episode is −FO; failure −(FO_fail − FO) with FO_fail =
    ``worst_fo_s``·total/max(distance, 1 m), so the return is −FO_fail. Grams objective: fuel
    −ΔEt/LHV; electric_equivalent −s·ΔEe/LHV; soc_terminal at the end
    −w_SOC·abs(ΔSOC)·E_pack/LHV; failure −failure_g·(1 − progress). Both: tracking
    −w_track·Δ∫(v − v*)² dt.
    """
    for j in range(N_TERMS):
        out[j] = 0.0
    e0 = fuel0_J + ec0_J
    e1 = fuel1_J + ec1_J
    fo = lap_objective(t1_s, e1, w.alpha)
    out[T_TRACKING] = -w.tracking_weight * sq_error_m2_s
    if w.fo:
        out[T_TIME] = -dt_s
        out[T_ENERGY] = -(lap_objective(0.0, e1, w.alpha) - lap_objective(0.0, e0, w.alpha))
        if failed:
            fail_fo = w.worst_fo_s * total_m / (distance_m if distance_m > 1.0 else 1.0)
            out[T_FAILURE] = -(fail_fo - fo)
            fo = fail_fo
    else:
        g_per_J = 1000.0 / w.lhv_J_kg
        out[T_FUEL] = -(fuel1_J - fuel0_J) * g_per_J
        out[T_ELECTRIC] = -w.electric_weight * (ec1_J - ec0_J) * g_per_J
        if ended:
            out[T_SOC_TERMINAL] = -w.soc_terminal_weight * abs(dsoc) * pack_energy_J * g_per_J
        if failed:
            out[T_FAILURE] = -w.failure_g * (1.0 - progress)
    return fo
