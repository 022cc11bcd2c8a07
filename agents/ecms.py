"""ECMS with a constant equivalence factor (§6.3, (22)), and a tuner for charge sustaining."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from hev_gym.sim.powertrain import aecms_split


class ECMSPolicy:
    """Equivalent consumption minimisation with a constant s (22) — no adaptation (24).

    Same minimisation as A-ECMS (every candidate split through the powertrain's own
    ``solve``), only s stays fixed; :func:`tune_equivalence_factor` finds the s that ends a
    run charge-sustaining. Reads the env's public interface only: the controller's inputs
    (``split_inputs()``), the vehicle, and in ``full`` control the driver's pedal
    (``driver_pedal()``). HEVLap-v0 and HEVCycle-v0, single env.
    """

    def __init__(self, env: Any, s: float = 2.5) -> None:
        if not (np.isfinite(s) and s > 0):
            raise ValueError(f"s={s!r} must be a finite equivalence factor > 0")
        self.env = env.unwrapped
        if self.env.control not in ("split", "full"):
            raise ValueError(f"ECMSPolicy needs a split action; env control={self.env.control!r}")
        self.s = float(s)

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return (action, state): u* of (22) at the fixed s."""
        env = self.env
        u = aecms_split(env.vehicle, s=self.s, **env.split_inputs())
        if env.control == "split":
            return np.array([u], dtype=np.float32), state
        return np.array([env.driver_pedal(), u], dtype=np.float32), state


def tune_ecms(
    make_env: Callable[[], Any],
    low: float = 0.5,
    high: float = 8.0,
    tol: float = 0.01,
    max_iter: int = 30,
    strict: bool = True,
    soc_change: float = 0.0,
) -> tuple[float, float]:
    """Return (s, ΔSOC): the ECMS equivalence factor that ends an episode of the env built
    by ``make_env()`` charge-sustaining (|SOC_end − SOC_start| < ``tol``), by bisection,
    and the ΔSOC it ends with. Works on HEVLap-v0 and HEVCycle-v0 (``control="split"``).

    ``strict=False``: where no s in [low, high] can end charge-sustaining (a flat-out lap
    leaves the engine no torque to charge with), return the end of the range that comes
    closest instead of raising. ``soc_change``: the ΔSOC to end at instead of 0 (a task
    whose optimum uses its SOC window, e.g. HEVLap-v0's endurance stint).
    """
    from hev_gym.envs.evaluate import run_episode

    env = make_env()
    seen: dict[float, float] = {}

    def final_soc_error(s: float) -> float:
        row, _ = run_episode(env, ECMSPolicy(env, s), seed=0)
        seen[s] = float(row["soc_end"]) - float(row["soc_start"]) - soc_change
        return seen[s]

    try:
        s = tune_equivalence_factor(final_soc_error, low, high, tol, max_iter)
    except ValueError:
        if strict:
            raise
        s = min((low, high), key=lambda x: abs(seen[x]))
    return s, (seen[s] if s in seen else final_soc_error(s)) + soc_change


FLOOR_MARGIN = 0.01
"""On a task with a SOC floor, ECMS is tuned to end this far [-] above it."""


def task_soc_change(env: Any) -> tuple[float, float]:
    """Return (the ΔSOC a tuned ECMS should end an episode of ``env`` with, its tolerance):
    0 ± 0.01 (charge sustaining), or on a task with a SOC floor (HEVLap-v0's endurance
    stint, whose optimum uses its window) :data:`FLOOR_MARGIN` above the floor ± half that."""
    u = env.unwrapped
    floor = float(u.soc_floor)
    if floor > 0.0:
        return floor + FLOOR_MARGIN - float(u.soc_init), 0.5 * FLOOR_MARGIN
    return 0.0, 0.01


def tune_ecms_for_task(make_env: Callable[[], Any]) -> tuple[float, float]:
    """Return (s, ΔSOC) of :func:`tune_ecms` at the env's own target (:func:`task_soc_change`)."""
    target, tol = task_soc_change(make_env())
    return tune_ecms(make_env, strict=False, soc_change=target, tol=tol)


def tune_equivalence_factor(
    final_soc_error: Callable[[float], float],
    low: float = 0.5,
    high: float = 8.0,
    tol: float = 0.01,
    max_iter: int = 30,
) -> float:
    """Return s such that a run ends charge-sustaining, by bisection on s.

    ``final_soc_error(s)`` runs an episode with ``ECMSPolicy(env, s)`` and returns
    SOC_end − SOC_start; it rises with s (dearer electricity, less discharge). The search
    stops when |ΔSOC| < ``tol`` or the bracket is narrower than 1e-3.

    Raises:
        ValueError: if [low, high] does not bracket charge sustaining.
    """
    e_lo, e_hi = final_soc_error(low), final_soc_error(high)
    if abs(e_lo) < tol:
        return low
    if abs(e_hi) < tol:
        return high
    if e_lo > 0 or e_hi < 0:
        raise ValueError(
            f"s in [{low}, {high}] does not bracket charge sustaining "
            f"(ΔSOC {e_lo:+.4f} at s={low}, {e_hi:+.4f} at s={high}); widen the range"
        )
    for _ in range(max_iter):
        mid = 0.5 * (low + high)
        e = final_soc_error(mid)
        if abs(e) < tol or high - low < 1e-3:
            return mid
        if e < 0:
            low = mid
        else:
            high = mid
    return 0.5 * (low + high)
