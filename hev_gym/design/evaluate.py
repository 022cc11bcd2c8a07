"""The simulator and evaluator of the design loop (Part II §3.4–§3.5): one candidate
vehicle, one HEVLap-v0 rollout, its FO (120) — or the failure penalty.

:func:`evaluate_candidate` is a pure function of plain, picklable arguments: it runs the
same in the calling process, in a spawned worker of a ``ProcessPoolExecutor`` or as a
Ray task, and the same arguments give the same result everywhere.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hev_gym.components.vehicle import VehicleDesign, load_vehicle

if TYPE_CHECKING:
    import gymnasium as gym

    from hev_gym.envs.evaluate import Policy

POLICIES = ("aecms", "rule")
"""The registry's policies the design loop runs (:mod:`hev_gym.agents.registry`: causal, no
tuning or solve per candidate); any other value is the path of a saved SB3 model (.zip)."""
CHASSIS = ("point", "mujoco")

UNBUILDABLE = "unbuildable"
"""``failure`` of a candidate the data conditioner cannot turn into a vehicle."""
SIMULATION_ERROR = "simulation_error"
"""``failure`` of a rollout that raised a numerical error (ValueError, ArithmeticError)."""

LAP_TIME_LIMIT_S = 240.0
"""HEVLap-v0's default time limit of one lap (``max_time_s=None``) [s]; the penalty of an
unbuildable candidate uses it (a test keeps it equal to the env's)."""

RESULT_KEYS = ("FO", "lap_time_s", "energy_MJ", "completed", "failure", "wall_s", "distance_m", "error", "lap")


def check_policy(policy: str) -> str:
    """Return ``policy`` if it is a built-in name or an existing model file, else raise ValueError."""
    if not isinstance(policy, str):
        raise ValueError(f"policy={policy!r} must be one of {', '.join(POLICIES)} or a saved SB3 model path")
    if policy in POLICIES:
        return policy
    if Path(policy).is_file():
        return policy
    raise ValueError(
        f"policy {policy!r} is neither {' nor '.join(POLICIES)} nor an existing SB3 model file (.zip)"
    )


def check_chassis(chassis: str) -> str:
    """Return ``chassis`` if it is ``point`` or ``mujoco``, else raise ValueError."""
    if chassis not in CHASSIS:
        raise ValueError(f"chassis={chassis!r} is not allowed; allowed: {', '.join(CHASSIS)}")
    return chassis


def make_lap_env(design: VehicleDesign, alpha: float, chassis: str, track: str) -> gym.Env:
    """Return the HEVLap-v0 env that scores ``design``: one lap, the thesis's FO (120)
    (``objective="thesis"``), split control, SOC(t0) from the design."""
    import gymnasium as gym

    import hev_gym  # noqa: F401 - registers the env ids

    return gym.make(
        "HEVLap-v0", vehicle=design, track=track, chassis=chassis, alpha=float(alpha),
        objective="thesis", laps=1, control="split", soc_init=float(design.battery.soc_init),
    )


def make_policy(policy: str, env: Any) -> Policy:
    """Return the policy object for ``policy`` (a built-in name or an SB3 model path,
    :func:`check_policy`), built by :func:`hev_gym.agents.registry.make_policy`."""
    from hev_gym.agents.registry import make_policy as build

    return build(check_policy(policy), env)


def unbuildable_objective(base: str | Path | VehicleDesign, alpha: float, track: str = "reference") -> float:
    """Return the FO of a candidate that never leaves the start line (Part II §3.5).

    The env's failure penalty (:func:`hev_gym.kernels.objective.failure_objective`) at zero
    distance (clipped to 1 m there), with HEVLap-v0's time limit, the lap length and the
    energy cap (a full tank plus a full battery) of the base vehicle: worse than every
    candidate that moves. Needs no build, so it holds even when nothing builds.
    """
    from hev_gym.core.constants import GASOLINE_LHV_J_KG
    from hev_gym.kernels.objective import failure_objective
    from hev_gym.sim.tracks import load_track

    d = load_vehicle(base)
    cap_J = d.fuel_tank.initial_mass_kg * GASOLINE_LHV_J_KG + d.battery.energy_J
    return failure_objective(0.0, load_track(track).length_m, LAP_TIME_LIMIT_S, float(alpha), cap_J)


def evaluate_candidate(
    base_name_or_path: str | Path | VehicleDesign,
    overrides: Mapping[str, Any],
    alpha: float,
    chassis: str = "point",
    policy: str = "aecms",
    track: str = "reference",
    seed: int = 0,
) -> dict[str, Any]:
    """Return the evaluator's result for one candidate: FO, lap time, energy, failure.

    Data conditioner → simulator → evaluator (Part II §3.1): the base vehicle with the
    dotted ``overrides`` is conditioned and built, one lap of HEVLap-v0 runs with the
    policy (``control="split"``, the thesis driver drives, SOC(t0) = ``battery.soc_init``)
    and the lap's FO (120) is returned. A candidate that cannot be built (a ValueError
    from the design or its build, e.g. Rir + ePM + eag ≥ Ros) or whose rollout raises a
    numerical error is scored as a failure with the thesis penalty; it never raises.

    Args:
        base_name_or_path: bundled vehicle name, TOML path or VehicleDesign.
        overrides: dotted parameter values (``DesignSpace.overrides``).
        alpha: αFO of (120).
        chassis: ``point`` or ``mujoco``.
        policy: ``aecms``, ``rule`` or the path of a saved SB3 model.
        track: track of the lap (bundled name, file or ``random:SEED``).
        seed: ``reset`` seed of the episode.

    Returns:
        dict with ``FO``, ``lap_time_s`` (None unless completed), ``energy_MJ`` (Et + Ee,
        None if unbuildable), ``completed``, ``failure`` (None, an env failure,
        ``unbuildable`` or ``simulation_error``), ``wall_s``, ``distance_m`` and
        ``error`` (the message of an unbuildable candidate or a simulation error) and
        ``lap`` (the lap's time, distance, position and speed every second, for the
        report; None without a finished rollout).

    Raises:
        ValueError: bad arguments of the loop itself (policy, chassis, alpha, base vehicle).
    """
    t0 = time.perf_counter()
    check_policy(policy)
    check_chassis(chassis)
    if not (isinstance(alpha, (int, float)) and math.isfinite(alpha) and alpha >= 0):
        raise ValueError(f"alpha={alpha!r} must be a finite number >= 0")
    base = load_vehicle(base_name_or_path)
    try:
        design = load_vehicle(base, **dict(overrides)).conditioned()
        design.build()
        env = make_lap_env(design, alpha, chassis, track)
    except ValueError as e:
        return _result(unbuildable_objective(base, alpha, track), None, None, False, UNBUILDABLE,
                       time.perf_counter() - t0, 0.0, str(e))
    from hev_gym.envs.evaluate import run_episode

    try:
        pol = make_policy(policy, env)  # a model that cannot be loaded is the loop's error
        try:
            row, trace = run_episode(env, pol, seed=seed)
        except (ValueError, ArithmeticError) as e:
            u = env.unwrapped
            return _result(_penalty(u, alpha, float(u.distance_m)), None, _energy_MJ(u), False,
                           SIMULATION_ERROR, time.perf_counter() - t0, float(u.distance_m),
                           f"{type(e).__name__}: {e}")
    finally:
        env.close()
    fo = float(row["FO"])
    failure = row["failure"]
    if not math.isfinite(fo):  # never tell CMA-ES a NaN
        fo = _penalty(env.unwrapped, alpha, float(row["distance_m"]))
        failure = failure or "instability"
    from hev_gym.analysis.report import candidate_lap

    return _result(fo, row["lap_time_s"], float(row["energy_MJ"]), bool(row["completed"]),
                   failure, time.perf_counter() - t0, float(row["distance_m"]), None,
                   candidate_lap(trace, env.unwrapped.decision_dt))


def _penalty(env, alpha: float, distance_m: float) -> float:
    from hev_gym.kernels.objective import failure_objective

    return failure_objective(distance_m, env.total_distance_m, env.max_time_s, float(alpha),
                             env.energy_cap_J)


def _energy_MJ(env) -> float:
    e = env.powertrain.state.energy_J
    return (e["fuel"] + e["electrochemical"]) / 1e6


def _result(fo, lap_time_s, energy_MJ, completed, failure, wall_s, distance_m, error,
            lap=None) -> dict[str, Any]:
    return dict(zip(RESULT_KEYS, (float(fo), lap_time_s, energy_MJ, completed, failure, wall_s,
                                  distance_m, error, lap), strict=True))
