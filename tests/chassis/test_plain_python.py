"""``NUMBA_DISABLE_JIT=1``: the chassis kernels run as plain Python, with the same results."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

SCRIPT = """
import json
import numpy as np
from hev_gym.sim.chassis import WheelCommand, make_chassis
from hev_gym.sim.chassis.longitudinal import LongitudinalChassisDesign
from hev_gym.components.vehicle import load_vehicle

vehicle = load_vehicle("thesis_neutral").build()
out = {}
for kind in ("point", "mujoco"):
    chassis = make_chassis(kind, vehicle)
    chassis.reset(speed_m_s=8.0)
    for k in range(15):
        cmd = WheelCommand([0.0, 0.0, 600.0, 500.0], [0.0, 0.0, 0.0, 0.0] if k < 10
                           else [400.0, 400.0, 200.0, 200.0], 0.01 * (k % 3 - 1))
        state = chassis.step(cmd, 0.02)
    out[kind] = [state.x_m, state.y_m, state.vx_m_s, state.yaw_rate_rad_s,
                 *state.wheel_speed_rad_s.tolist(), *state.wheel_load_N.tolist(),
                 *chassis.energy_J.values()]
step = LongitudinalChassisDesign().build().step(12.0, 900.0, 300.0, 1500.0, 1600.0, 0.1)
out["longitudinal"] = [float(step.speed_m_s), float(step.drag_J)]
fx, fy, mz = vehicle.tire.combined_forces(0.04, 0.03, 4100.0)
out["tire"] = [float(fx), float(fy), float(mz)]
print(json.dumps(out))
"""


def _run(disable_jit: bool) -> dict:
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("NUMBA_DISABLE_JIT", None)
    if disable_jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    done = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                          text=True, timeout=600, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_plain_python_kernels_give_the_compiled_results():
    plain, compiled = _run(True), _run(False)
    assert plain.keys() == compiled.keys()
    for key in compiled:
        np.testing.assert_allclose(plain[key], compiled[key], rtol=1e-12, atol=1e-9, err_msg=key)
