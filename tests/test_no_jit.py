"""``NUMBA_DISABLE_JIT=1``: the envs run on the kernels as plain Python, with the compiled results.

The kernels are plain Python functions under a numba decorator (SPEC §11), so with the
JIT disabled every env step runs the same equations in the interpreter, where a debugger
can stop in them. A subprocess with ``NUMBA_DISABLE_JIT=1`` steps a short HEVCycle-v0
episode, its vector env (N = 2) and HEVLap-v0 on both chassis; its observations must equal
those of the compiled run in this process.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

SCRIPT = r'''
import json

import gymnasium as gym
import numpy as np

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.kernels import powertrain as kernel_powertrain

T = np.arange(0.0, 21.0)
V = np.interp(T, [0, 4, 12, 20], [0, 10, 10, 4])
SHORT = (T, V)  # 20 s: stand, accelerate to 36 km/h, cruise, slow down


def episode(env, actions, seed=0):
    obs, _ = env.reset(seed=seed)
    out = [np.asarray(obs, dtype=np.float64).ravel().tolist()]
    for a in actions:
        obs, reward, _, _, info = env.step(a)
        row = [np.ravel(obs), np.ravel(reward), np.ravel(info["soc"]), np.ravel(info["fuel_g"])]
        out.append(np.concatenate(row).astype(np.float64).tolist())
    return out


def observations():
    split = [np.array([u], dtype=np.float32) for u in (0.3, 0.3, 0.8, -0.4, 0.0, 0.5)]
    out = {"compiled": hasattr(kernel_powertrain.solve, "py_func")}  # a numba dispatcher
    cycle = gym.make("HEVCycle-v0", cycle=SHORT, control="split")
    out["cycle"] = episode(cycle, split * 2)
    vec = gym.make_vec("HEVCycle-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       cycle=SHORT, control="split")
    out["vector"] = episode(vec, [np.array([[u], [-u]], dtype=np.float32) for u in (0.3, 0.7, -0.2)])
    for chassis in ("point", "mujoco"):
        lap = gym.make("HEVLap-v0", chassis=chassis, control="split")
        out[f"lap_{chassis}"] = episode(lap, split[:3])
    return out


if __name__ == "__main__":
    print(json.dumps(observations()))
'''


def _plain_python_run() -> dict:
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr[-4000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def runs() -> tuple[dict, dict]:
    namespace: dict = {"__name__": "hev_gym_no_jit_script"}
    exec(compile(SCRIPT, "<no_jit script>", "exec"), namespace)
    return _plain_python_run(), namespace["observations"]()


def test_the_subprocess_runs_plain_python_and_this_process_compiled(runs):
    plain, compiled = runs
    assert plain["compiled"] is False
    assert compiled["compiled"] is True


@pytest.mark.parametrize("case", ["cycle", "vector", "lap_point", "lap_mujoco"])
def test_plain_python_observations_equal_the_compiled_ones(runs, case):
    plain, compiled = runs
    assert len(plain[case]) == len(compiled[case])
    for i, (a, b) in enumerate(zip(plain[case], compiled[case], strict=True)):
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-9, err_msg=f"{case}, step {i}")
