"""HEVCycle-v0 speed: vector-env steps per second and the single env's UDDS wall time.

    .venv/bin/python benchmarks/vector.py [--num-envs 1024] [--steps 20] [--json] [--vector-only]

Measures, in one run:

* ``vector_steps_per_s``: env steps per wall second of ``HEVCycleVectorEnv`` with N envs
  on UDDS, split control, constant split (no policy cost), default ``dt`` = 1 s and
  ``inner_dt`` = 0.1 s (10 powertrain sub-steps per env step); also with the A-ECMS
  policy (one (N, 41) solve per step), and with ``inner_dt`` = 1 s (one sub-step per env
  step, the FASTSim resolution). SPEC §10 goal: 1e6 env steps/s at N = 1024.
  ``--vector-only`` measures only this figure and the process's peak RSS
  (``vector_peak_MiB``, SPEC §10 goal ≤ 300 MiB; ``hev-gym bench`` runs it so in a
  subprocess of its own).
* ``vector_steps_per_s_n1``: env steps per wall second of one ``gym.make("HEVCycle-v0")``
  env (the Gymnasium wrappers included) on UDDS with a constant split, over a whole
  episode.
* ``cycle_udds_wall_s``: one full UDDS episode of the single env with ``AECMSPolicy``,
  ``fastsim_udds_wall_s`` the FASTSim 3 2016 Prius on the same UDDS in the same run (when
  fastsim is installed) and their ratio (SPEC §10 goal ≤ 1.0).

Not part of ``make test`` (SPEC §10: never as timed unit tests).
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np
from hev_gym.agents.registry import make_policy

import hev_gym  # noqa: F401 - registers the env ids


def vector_steps_per_s(num_envs: int, steps: int, inner_dt: float, policy: bool) -> float:
    """Return env steps per wall second of the vector env on UDDS (after one warm-up step)."""
    venv = gym.make_vec(
        "HEVCycle-v0",
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        cycle="UDDS",
        control="split",
        inner_dt=inner_dt,
    )
    obs, _ = venv.reset(seed=0)
    pol = make_policy("aecms", venv) if policy else None
    const = np.full((num_envs, 1), 0.5, dtype=np.float32)
    act = pol.predict(obs)[0] if pol else const
    obs, *_ = venv.step(act)  # warm-up
    t0 = time.perf_counter()
    for _ in range(steps):
        act = pol.predict(obs)[0] if pol else const
        obs, *_ = venv.step(act)
    return num_envs * steps / (time.perf_counter() - t0)


def single_env_steps_per_s(episodes: int = 1) -> float:
    """Return env steps per wall second of one gym.make HEVCycle-v0 env on UDDS, constant
    split, over whole episodes (after one warm-up step; resets not timed)."""
    env = gym.make("HEVCycle-v0", cycle="UDDS", control="split")
    const = np.array([0.5], dtype=np.float32)
    env.reset(seed=0)
    env.step(const)  # warm-up
    steps, wall = 0, 0.0
    for _ in range(episodes):
        t0 = time.perf_counter()
        while True:
            _, _, term, trunc, _ = env.step(const)
            steps += 1
            if term or trunc:
                break
        wall += time.perf_counter() - t0
        env.reset()
    return steps / wall


def single_udds_wall_s() -> tuple[float, dict]:
    """Return (wall time of one UDDS episode with A-ECMS, its last info), after one
    untimed warm-up step and a reset."""
    env = gym.make("HEVCycle-v0", cycle="UDDS", control="split")
    pol = make_policy("aecms", env)
    obs, _ = env.reset(seed=0)
    env.step(pol.predict(obs)[0])  # warm-up: the kernels loaded (or compiled), not timed
    obs, _ = env.reset(seed=0)
    t0 = time.perf_counter()
    while True:
        obs, _, term, trunc, info = env.step(pol.predict(obs)[0])
        if term or trunc:
            return time.perf_counter() - t0, info


def fastsim_udds_wall_s() -> float | None:
    """Return the wall time of FASTSim 3's 2016 Prius on UDDS, or None without fastsim."""
    try:
        import fastsim
    except ImportError:
        return None
    veh = fastsim.Vehicle.from_resource("2016_TOYOTA_Prius_Two.yaml")
    cyc = fastsim.Cycle.from_resource("udds.csv")
    sd = fastsim.SimDrive(veh, cyc)
    run = getattr(sd, "run", None) or sd.walk  # `walk` is deprecated in fastsim >= 3.1
    run()  # warm-up
    sd = fastsim.SimDrive(veh, cyc)
    run = getattr(sd, "run", None) or sd.walk
    t0 = time.perf_counter()
    run()
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> dict:
    """Run the benchmark; print and return its results."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--num-envs", type=int, default=1024)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--vector-only", action="store_true",
                    help="only vector_steps_per_s (constant split) and the peak RSS")
    args = ap.parse_args(argv)
    n = args.num_envs
    if args.vector_only:
        from hev_gym.analysis.bench import peak_rss_MiB

        before = peak_rss_MiB()  # the interpreter with numpy, gymnasium, numba and hev_gym
        out = {"num_envs": n,
               "vector_steps_per_s": vector_steps_per_s(n, args.steps, 0.1, policy=False),
               "vector_peak_MiB": peak_rss_MiB(),
               "vector_peak_before_env_MiB": before}
        print(json.dumps(out) if args.json else "\n".join(f"{k:20s} {v:.4g}" for k, v in out.items()))
        return out
    out = {
        "num_envs": n,
        "vector_steps_per_s": vector_steps_per_s(n, args.steps, 0.1, policy=False),
        "vector_aecms_steps_per_s": vector_steps_per_s(n, args.steps, 0.1, policy=True),
        "vector_inner_dt_1s_steps_per_s": vector_steps_per_s(n, args.steps, 1.0, policy=False),
        "vector_steps_per_s_n1": single_env_steps_per_s(),
    }
    wall, info = single_udds_wall_s()
    fsim = fastsim_udds_wall_s()
    out.update(
        {
            "cycle_udds_wall_s": wall,
            "cycle_udds_realtime_factor": info["t_s"] / wall,
            "cycle_udds_speed_rmse_kmh": info["speed_rmse_kmh"],
            "cycle_udds_audit_relative_error": info["energy_audit"]["relative_error"],
            "fastsim_udds_wall_s": fsim,
            "cycle_vs_fastsim_ratio": wall / fsim if fsim else None,
        }
    )
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:34s} {v:.4g}" if isinstance(v, float) else f"{k:34s} {v}")
    return out


if __name__ == "__main__":
    main()
