"""One evaluation loop for every policy (baselines and SB3 models alike).

A policy is anything with the SB3 signature
``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any, Protocol

import numpy as np

from hev_gym.kernels.objective import fuel_L_per_100km, soc_corrected_fuel_kg

TRACE_KEYS = (
    "t_s", "distance_m", "speed_kmh", "accel_m_s2", "gear", "soc", "fuel_g", "x_m", "y_m",
    "ice_torque_Nm", "ice_rpm", "etm_torque_Nm", "etm_rpm", "brake_torque_Nm",
    "throttle_pedal", "brake_pedal", "split", "esp_active", "winding_C", "magnet_C",
)


class Policy(Protocol):
    """Anything that acts like an SB3 model."""

    def predict(
        self,
        obs: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


def run_episode(env: Any, policy: Policy, seed: int | None = 0) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Run one episode; return (the result row of SPEC §6, the per-step trace arrays)."""
    obs, info = env.reset(seed=seed)
    u = env.unwrapped
    keys = TRACE_KEYS + tuple(k for k in ("target_speed_kmh",) if k in info)
    trace: dict[str, list] = {k: [info[k]] for k in keys}
    state = None
    start = True
    t0 = time.perf_counter()
    ret = 0.0
    while True:
        action, state = policy.predict(obs, state=state, episode_start=np.array([start]), deterministic=True)
        start = False
        obs, reward, terminated, truncated, info = env.step(action)
        ret += float(reward)
        for k in keys:
            trace[k].append(info[k])
        if terminated or truncated:
            break
    wall = time.perf_counter() - t0
    arrays = {k: np.asarray(v, dtype=float) for k, v in trace.items()}
    row = result_row(u, info, wall, ret)
    return row, arrays


def result_row(env: Any, info: dict[str, Any], wall_s: float, episode_return: float) -> dict[str, Any]:
    """Return the ``lap --json`` / ``cycle --json`` row of SPEC §6 from the last info, with
    the env's undiscounted ``return``."""
    if env.env_id == "HEVCycle-v0":  # the cycle env builds its own row (cycle, speed RMSE)
        row = env.result_row(info, wall_s, episode_return)
        row["return"] = float(episode_return)
        return row
    pt = env.powertrain
    e = pt.state.energy_J
    fuel_kg = pt.state.fuel_used_kg
    dist = float(info["distance_m"])
    soc0 = env.soc_init
    soc1 = float(info["soc"])
    pack = env.design.battery.energy_J
    completed = info["failure"] is None and "lap_time_s" in info
    corrected = soc_corrected_fuel_kg(fuel_kg, soc0, soc1, pack)
    sim = float(info["t_s"])
    return {
        "policy": None,
        "vehicle": env.design.name,
        "track": env.track.name,
        "completed": bool(completed),
        "failure": info["failure"],
        "lap_time_s": float(info["lap_time_s"]) if completed else None,
        "distance_m": dist,
        "fuel_g": fuel_kg * 1000.0,
        "fuel_L_per_100km": fuel_L_per_100km(fuel_kg, dist),
        "Et_MJ": e["fuel"] / 1e6,
        "Ee_MJ": e["electrochemical"] / 1e6,
        "energy_MJ": (e["fuel"] + e["electrochemical"]) / 1e6,
        "regen_MJ": e["regen"] / 1e6,
        "soc_start": soc0,
        "soc_end": soc1,
        "FO": float(info["FO"]),
        "alpha": env.alpha,
        "sim_s": sim,
        "wall_s": wall_s,
        "realtime_factor": sim / wall_s if wall_s > 0 else float("inf"),
        "soc_corrected_fuel_L_per_100km": fuel_L_per_100km(corrected, dist),
        "wheel_positive_MJ": e["wheel_positive"] / 1e6,
        "return": float(episode_return),
        "objective": env.objective,
        "laps": env.laps,
        "braking_time_fraction": float(info["braking_time_fraction"]),
        "pedal_reversals": int(info["pedal_reversals"]),
    }


SEED_STD_KEYS = ("soc_corrected_fuel_L_per_100km", "fuel_g", "FO", "soc_end", "lap_time_s")
"""Row entries :func:`evaluate_policy_seeds` also reports as ``*_std``."""


def evaluate_policy_seeds(
    make_env: Callable[[], Any], policy: Policy | Sequence[Policy], seeds: Iterable[int]
) -> dict[str, Any]:
    """Return the SPEC §6 row of the mean over evaluation seeds, with ``*_std`` and ``n_seeds``.

    ``make_env()`` builds a fresh env for each run; ``policy`` is one policy, or a list of
    policies (e.g. one per *training* seed: SB3 models loaded with
    :func:`hev_gym.agents.sb3.load_model`), each run on every seed of ``seeds``. Numeric entries are
    averaged over all runs; ``*_std`` (population std, ddof = 0) is given for
    :data:`SEED_STD_KEYS` present in the rows (``lap_time_s`` only when every lap
    finished). ``completed`` is True only when every run completed; ``failure`` lists the
    failures seen (None when there were none). With several policies the row also has
    ``n_policies`` and ``soc_corrected_fuel_L_per_100km_std_over_policies`` (the spread of
    the per-policy means: the spread over training seeds) and ``per_policy`` (each
    policy's mean SOC-corrected fuel).

    Note:
        HEVLap-v0 and HEVCycle-v0 are deterministic: ``reset(seed)`` only seeds
        ``np_random``, which the physics never draws from, and the policies evaluate
        deterministically, so the std over evaluation seeds is 0 by construction (it is not
        a measure of robustness). The honest spread is over training seeds (pass several
        policies) or over tracks/cycles.

    Raises:
        ValueError: no seeds or no policies.
    """
    seeds = list(seeds)
    policies = list(policy) if isinstance(policy, (list, tuple)) else [policy]
    if not seeds:
        raise ValueError("evaluate_policy_seeds needs at least one seed")
    if not policies:
        raise ValueError("evaluate_policy_seeds needs at least one policy")
    rows: list[dict[str, Any]] = []
    per_policy: list[list[float]] = []
    for p in policies:
        fuels = []
        for s in seeds:
            env = make_env()
            try:
                row, _ = run_episode(env, p, seed=s)
            finally:
                env.close()
            rows.append(row)
            fuels.append(row["soc_corrected_fuel_L_per_100km"])
        per_policy.append(fuels)
    out: dict[str, Any] = {}
    for k, v in rows[0].items():
        vals = [r.get(k) for r in rows]
        numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in vals)
        if k == "completed":
            out[k] = all(bool(x) for x in vals)
        elif k == "failure":
            seen = sorted({str(x) for x in vals if x is not None})
            out[k] = ", ".join(seen) if seen else None
        elif numeric:
            out[k] = float(np.mean(vals))
        elif k == "lap_time_s":
            out[k] = None
        else:
            out[k] = v
    for k in SEED_STD_KEYS:
        vals = [r.get(k) for r in rows]
        if k in rows[0] and all(isinstance(x, (int, float)) for x in vals):
            out[f"{k}_std"] = float(np.std(vals))
        elif k in rows[0]:
            out[f"{k}_std"] = None
    out["n_seeds"] = len(seeds)
    if len(policies) > 1:
        means = [float(np.mean(f)) for f in per_policy]
        out["n_policies"] = len(policies)
        out["soc_corrected_fuel_L_per_100km_std_over_policies"] = float(np.std(means))
        out["per_policy"] = means
    return out
