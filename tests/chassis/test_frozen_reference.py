"""Both chassis against frozen trajectories of the code before the compiled kernels.

A 3.5 s scripted sequence (launch, braking into a turn, a torque-split turn, regeneration)
from 12 m/s on the ``thesis_neutral`` car, stepped at 0.02 s. The reference values were
computed by the plain-float step loops (``point.PointChassis._integrate`` and
``mujoco_chassis.MujocoChassis._integrate`` with ``fast_tire``, commit e949714, MuJoCo
4.1.0); the kernels reproduce them to float round-off.
"""

from __future__ import annotations

import numpy as np
import pytest

from hev_gym.sim.chassis import WheelCommand, make_chassis

PHASES = [  # (seconds, rear-left torque N·m (rear right 0.9x), brakes FL FR RL RR N·m, rack m)
    (1.0, 1200.0, (0, 0, 0, 0), 0.0),
    (0.5, 0.0, (1400, 1400, 700, 700), 0.004),
    (1.0, 300.0, (0, 0, 0, 0), -0.012),
    (0.5, 800.0, (200, 0, 0, 300), 0.002),
    (0.5, -200.0, (0, 0, 0, 0), 0.0),
]

FROZEN = {
    'point': {
        'state': {
            'x_m': 44.058596863506146,
            'y_m': 4.7337582123480475,
            'yaw_rad': 0.29567421211194195,
            'vx_m_s': 12.586734085884917,
            'vy_m_s': 0.002455503682270337,
            'yaw_rate_rad_s': 0.0008586547833807091,
            'ax_m_s2': -0.6073065649177468,
            'wheel_speed_rad_s': [39.6146790260439, 39.618890089461615, 39.50454604022184, 39.508821972395666],
            'wheel_load_N': [5460.084674704222, 5460.084674704222, 5233.9660034809185, 5233.9660034809185],
            'slip_ratio': [-9.11548547622809e-05, -9.11548547622809e-05, -0.0028700176943154258, -0.0028700176943154258],
            'time_s': 3.5000000000000027,
        },
        'energy_J': {
            'drive_J': 141539.10966002618,
            'brake_J': 96318.86500222339,
            'rolling_J': 12455.994388229967,
            'aero_J': 4574.59345632305,
            'tyre_slip_J': 9772.597275026545,
            'kinetic_J': 205011.35653715595,
        },
    },
    'mujoco': {
        'state': {
            'x_m': 44.145714914601605,
            'y_m': 4.4769720913396664,
            'yaw_rad': 0.28306369363403056,
            'vx_m_s': 12.5957965910745,
            'vy_m_s': 0.002821256638189773,
            'yaw_rate_rad_s': 0.000341224088574686,
            'ax_m_s2': -0.6169397790605595,
            'wheel_speed_rad_s': [39.709258100285005, 39.689641678018376, 39.50888132678897, 39.50210275383659],
            'wheel_load_N': [5455.854722173472, 5416.322900764274, 5286.450528069547, 5258.097515528455],
            'slip_ratio': [-0.0001971208286717476, -0.00023612441230674757, -0.0031218406575679557, -0.002982944458226454],
            'time_s': 3.499999999999836,
        },
        'energy_J': {
            'drive_J': 142374.60843677245,
            'brake_J': 96769.14928450633,
            'rolling_J': 12484.094359797227,
            'aero_J': 4579.842626994254,
            'tyre_slip_J': 9632.238372922635,
            'potential_J': 11943.259492250205,
            'kinetic_J': 205265.84939497436,
        },
    },
}


@pytest.mark.parametrize("kind", ["point", "mujoco"])
def test_kernel_reproduces_the_frozen_trajectory(kind, vehicle):
    chassis = make_chassis(kind, vehicle)
    chassis.reset(speed_m_s=12.0)
    for seconds, torque, brakes, rack in PHASES:
        cmd = WheelCommand([0.0, 0.0, torque, 0.9 * torque], np.asarray(brakes, float), rack)
        for _ in range(int(round(seconds / 0.02))):
            state = chassis.step(cmd, 0.02)
    ref = FROZEN[kind]
    for name, value in ref["state"].items():
        np.testing.assert_allclose(getattr(state, name), value, rtol=1e-9, atol=1e-12,
                                   err_msg=name)
    energy = chassis.energy_J
    for name, value in ref["energy_J"].items():
        assert energy[name] == pytest.approx(value, rel=1e-9), name
