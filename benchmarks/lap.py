"""Benchmark: HEVLap-v0 simulated seconds per wall second, A-ECMS, one lap of the thesis task
on the reference track (SPEC §10).

Measured in the same run, so the ratios compare like with like:
- the full MuJoCo lap (driver + A-ECMS + powertrain + MuJoCo chassis with analytic tyres);
- bare ``mj_step`` of the same MuJoCo model without our forces (the floor);
- the full point-chassis lap.
SPEC §10 goals: MuJoCo ≥ 200× and ≥ 50 % of the floor, point ≥ 2000×.
Run: ``.venv/bin/python benchmarks/lap.py [--json] [--vehicle NAME]``.
"""

from __future__ import annotations

import json
import sys

import gymnasium as gym
from hev_gym.agents.registry import make_policy

import hev_gym  # noqa: F401
from hev_gym.envs.evaluate import run_episode


def lap_rtf(chassis: str, vehicle: str) -> tuple[float, dict]:
    """Return (simulated s per wall s, result row) of one A-ECMS lap.

    One step of another env first, so that loading (or, after a source change, compiling)
    the kernels is not timed."""
    warm = gym.make("HEVLap-v0", vehicle=vehicle, chassis=chassis, control="split", objective="thesis")
    obs, _ = warm.reset(seed=0)
    warm.step(make_policy("aecms", warm).predict(obs)[0])
    env = gym.make("HEVLap-v0", vehicle=vehicle, chassis=chassis, control="split", objective="thesis")
    row, _ = run_episode(env, make_policy("aecms", env), seed=0)
    return row["realtime_factor"], row


def measure(vehicle: str = "thesis_neutral") -> dict[str, float]:
    """Return the lap benchmark figures keyed as in SPEC §10."""
    mj, mj_row = lap_rtf("mujoco", vehicle)
    env = gym.make("HEVLap-v0", vehicle=vehicle, chassis="mujoco")
    floor = env.unwrapped.chassis.floor_realtime_factor(seconds=5.0)
    pt, _ = lap_rtf("point", vehicle)
    return {
        "lap_mujoco_realtime_factor": mj,
        "mujoco_floor_realtime_factor": floor,
        "lap_point_realtime_factor": pt,
        "lap_mujoco_over_floor": mj / floor,
        "lap_time_s": mj_row["lap_time_s"],
    }


if __name__ == "__main__":
    veh = sys.argv[sys.argv.index("--vehicle") + 1] if "--vehicle" in sys.argv else "thesis_neutral"
    r = measure(veh)
    if "--json" in sys.argv:
        print(json.dumps(r))
    else:
        print(f"lap_mujoco_realtime_factor   {r['lap_mujoco_realtime_factor']:8.1f}x  (goal >= 200)")
        print(f"mujoco_floor_realtime_factor {r['mujoco_floor_realtime_factor']:8.1f}x  (bare mj_step, same model)")
        print(f"  full lap / floor           {r['lap_mujoco_over_floor']:8.3f}   (goal >= 0.5)")
        print(f"lap_point_realtime_factor    {r['lap_point_realtime_factor']:8.1f}x  (goal >= 2000)")
