"""Benchmark: simulated seconds per wall second of the two chassis (SPEC §10).

A scripted 60 s "lap" of the kind the thesis driver produces on its reference track —
full-torque launches, braking into turns, steady left and right turns, cruising — is
replayed on each chassis with the env's decision step (0.1 s) and a finer 0.01 s call
step. The MuJoCo floor is bare ``mj_step`` on the same model without our forces
(``MujocoChassis.floor_realtime_factor``), measured in the same run.

SPEC §10 goals for the whole env: point chassis ≥ 2000× real time; MuJoCo ≥ 200× and
≥ 50 % of the floor.
Run: ``.venv/bin/python benchmarks/chassis.py [--json] [--vehicle NAME]``.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from hev_gym.components.vehicle import load_vehicle
from hev_gym.sim.chassis import WheelCommand, make_chassis

LAP_S = 60.0


def lap_commands(decision_dt_s: float) -> list[WheelCommand]:
    """Return the scripted lap as one command per decision step."""
    phases = [  # (seconds, rear torque per wheel N·m, brakes FL FR RL RR N·m, rack m)
        (8.0, 1200.0, (0, 0, 0, 0), 0.0),
        (3.0, 0.0, (1400, 1400, 700, 700), 0.0),
        (6.0, 250.0, (0, 0, 0, 0), 0.012),
        (6.0, 900.0, (0, 0, 0, 0), 0.0),
        (2.5, 0.0, (1200, 1200, 600, 600), 0.0),
        (7.0, 200.0, (0, 0, 0, 0), -0.018),
        (5.0, 1100.0, (0, 0, 0, 0), 0.002),
        (2.5, -300.0, (600, 600, 0, 0), 0.0),
        (8.0, 300.0, (0, 0, 0, 0), 0.008),
        (6.0, 800.0, (0, 0, 0, 0), -0.004),
        (6.0, 150.0, (300, 300, 150, 150), 0.0),
    ]
    cmds = []
    for seconds, torque, brakes, rack in phases:
        cmd = WheelCommand([0.0, 0.0, torque, torque], np.asarray(brakes, dtype=float), rack)
        cmds += [cmd] * int(round(seconds / decision_dt_s))
    return cmds


def realtime_factor(kind: str, vehicle, decision_dt_s: float, repeats: int = 3) -> dict:
    """Return the best simulated-s-per-wall-s over ``repeats`` laps and the lap's end state."""
    cmds = lap_commands(decision_dt_s)
    best = float("inf")
    chassis = make_chassis(kind, vehicle)
    state = None
    for _ in range(repeats):
        chassis.reset(speed_m_s=5.0)
        t0 = time.perf_counter()
        for cmd in cmds:
            state = chassis.step(cmd, decision_dt_s)
        best = min(best, time.perf_counter() - t0)
    if chassis.health() is not None:
        raise RuntimeError(f"{kind} chassis unhealthy in the benchmark: {chassis.health()}")
    return {"realtime_factor": len(cmds) * decision_dt_s / best, "wall_s": best,
            "distance_m": float(np.hypot(state.x_m, state.y_m)), "chassis": chassis}


def measure(vehicle_name: str = "thesis_neutral") -> dict[str, float]:
    """Return the chassis benchmark numbers, each measured in this run."""
    vehicle = load_vehicle(vehicle_name).build()
    out: dict[str, float] = {}
    for kind in ("point", "mujoco"):
        for dt, tag in ((0.1, ""), (0.01, "_10ms")):
            r = realtime_factor(kind, vehicle, dt)
            out[f"chassis_{kind}_realtime_factor{tag}"] = r["realtime_factor"]
            if kind == "mujoco" and dt == 0.1:
                chassis = r["chassis"]
    floor = max(chassis.floor_realtime_factor(5.0) for _ in range(3))
    out["mujoco_floor_realtime_factor"] = floor
    out["mujoco_vs_floor_ratio"] = out["chassis_mujoco_realtime_factor"] / floor
    out["mujoco_physics_dt_s"] = chassis.physics_dt_s
    out["point_physics_dt_s"] = make_chassis("point", vehicle).physics_dt_s
    return out


if __name__ == "__main__":
    name = sys.argv[sys.argv.index("--vehicle") + 1] if "--vehicle" in sys.argv else "thesis_neutral"
    r = measure(name)
    if "--json" in sys.argv:
        print(json.dumps(r))
    else:
        print(f"point chassis   {r['chassis_point_realtime_factor']:8.0f} x real time "
              f"(0.1 s calls; {r['chassis_point_realtime_factor_10ms']:.0f} x at 0.01 s; "
              f"goal >= 2000)")
        print(f"mujoco chassis  {r['chassis_mujoco_realtime_factor']:8.1f} x real time "
              f"(0.1 s calls; {r['chassis_mujoco_realtime_factor_10ms']:.1f} x at 0.01 s)")
        print(f"mujoco floor    {r['mujoco_floor_realtime_factor']:8.1f} x real time "
              f"(bare mj_step, same model, {r['mujoco_physics_dt_s'] * 1e3:g} ms step)")
