"""Benchmark: the first-call compile time of the kernels (``kernel_compile_s``, SPEC §10).

The kernels are ``numba.njit(cache=True)`` functions: the first call on a machine compiles
them and writes the machine code to numba's on-disk cache; every later process loads it
from there. This script measures what a new user pays once, in fresh subprocesses whose
``NUMBA_CACHE_DIR`` points at a new, empty temporary directory (so the cache next to the
sources does not hide the compile):

1. cold: ``import hev_gym``, then build one ``HEVCycle-v0`` env (UDDS, split control),
   reset it and step it once with a constant split, then the same with one
   ``HEVLap-v0`` env on the point chassis; the wall time from ``import hev_gym`` to the
   end of the lap env's first step. This compiles every kernel those two envs call and
   fills the cache.
2. warm: the same in another fresh subprocess with the cache just filled (best of two).

``kernel_compile_s`` = cold − warm: the compile time, less the time to load the same
machine code from the cache (both runs build the same tables, read the same cycle and
track, import the same modules). Not included: the kernels that only the vector env's
batched step, the DP, or the MuJoCo chassis call (they compile on their own first call).

Run: ``.venv/bin/python benchmarks/compile.py [--json]``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import json
import time

import gymnasium as gym
import numba  # noqa: F401 - imported before the clock starts, like numpy and gymnasium
import numpy as np

t0 = time.perf_counter()
import hev_gym  # noqa: F401,E402 - registers the env ids
t1 = time.perf_counter()
split = np.array([0.5], dtype=np.float32)
cycle = gym.make("HEVCycle-v0", cycle="UDDS", control="split")
cycle.reset(seed=0)
cycle.step(split)
t2 = time.perf_counter()
lap = gym.make("HEVLap-v0", chassis="point", control="split")
lap.reset(seed=0)
lap.step(split)
t3 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "cycle_s": t2 - t1, "lap_point_s": t3 - t2,
                  "total_s": t3 - t0}))
"""


def first_step_s(cache_dir: str) -> dict[str, float]:
    """Return the child's timings [s] in a fresh process whose numba cache is ``cache_dir``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir, MPLBACKEND="Agg")
    env.pop("NUMBA_DISABLE_JIT", None)
    done = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True,
                          timeout=900)
    if done.returncode != 0:
        raise RuntimeError(f"compile benchmark child failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def measure(warm_repeats: int = 2) -> dict[str, float]:
    """Return ``kernel_compile_s`` and the cold and warm timings it is the difference of."""
    with tempfile.TemporaryDirectory(prefix="hev_gym_numba_cache_") as cache:
        cold = first_step_s(cache)
        warm = min((first_step_s(cache) for _ in range(warm_repeats)), key=lambda r: r["total_s"])
    return {
        "kernel_compile_s": cold["total_s"] - warm["total_s"],
        "kernel_cold_first_step_s": cold["total_s"],
        "kernel_warm_first_step_s": warm["total_s"],
        "kernel_compile_cycle_s": cold["import_s"] + cold["cycle_s"] - warm["import_s"] - warm["cycle_s"],
        "kernel_compile_lap_point_s": cold["lap_point_s"] - warm["lap_point_s"],
    }


if __name__ == "__main__":
    r = measure()
    if "--json" in sys.argv:
        print(json.dumps(r))
    else:
        print(f"kernel_compile_s          {r['kernel_compile_s']:7.2f} s  (cold - warm)")
        print(f"  cold first steps        {r['kernel_cold_first_step_s']:7.2f} s  (empty numba cache)")
        print(f"  warm first steps        {r['kernel_warm_first_step_s']:7.2f} s  (cache filled)")
        print(f"  of which HEVCycle-v0    {r['kernel_compile_cycle_s']:7.2f} s, "
              f"HEVLap-v0 point {r['kernel_compile_lap_point_s']:.2f} s")
