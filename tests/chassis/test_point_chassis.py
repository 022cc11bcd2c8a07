"""The point chassis: (4)(5) loads, the tyre kernel in the step, energy closure (SPEC §2.9)."""

from __future__ import annotations

import numpy as np
import pytest

from hev_gym.core.constants import GRAVITY_M_S2
from hev_gym.kernels import chassis as kc
from hev_gym.sim.chassis import WheelCommand, make_chassis


@pytest.fixture
def pt(vehicle):
    return make_chassis("point", vehicle)


def test_static_loads_are_exact(pt, setup):
    s = pt.reset()
    s = pt.step(WheelCommand.coast(), 0.5)
    wf, wr = setup.static_axle_loads_N
    assert s.wheel_load_N.tolist() == pytest.approx([wf / 2, wf / 2, wr / 2, wr / 2], rel=1e-12)
    assert s.wheel_load_N.sum() == pytest.approx(setup.total_mass_kg * GRAVITY_M_S2, rel=1e-12)


def test_loads_follow_4_5_with_aero(pt, setup):
    """Under acceleration and at speed the loads are (4)(5) with the lagged ax."""
    pt.reset(speed_m_s=30.0)
    cmd = WheelCommand([0, 0, 900, 900], np.zeros(4), 0.0)
    pt.step(cmd, pt.physics_dt_s * 40)
    # the loads of a physics step use the speed and the ax of the step before
    vx, ax = pt.state.vx_m_s, pt.flat_state[kc.P_AX]
    assert ax > 1.0
    s = pt.step(cmd, pt.physics_dt_s)
    m, g, h, L = setup.total_mass_kg, GRAVITY_M_S2, setup.cg_height_m, setup.wheelbase_m
    b, c = setup.cg_to_front_m, setup.cg_to_rear_m
    drag, _, lift, pitch = (float(v) for v in setup.aero.forces(vx, 0.0))
    maero = -pitch
    wf = m * g * c / L - m * ax * h / L - (maero + drag * h + lift * c) / L  # (4)
    wr = m * g * b / L + m * ax * h / L + (maero + drag * h - lift * b) / L  # (5)
    assert s.wheel_load_N[:2].sum() == pytest.approx(wf, rel=1e-9)
    assert s.wheel_load_N[2:].sum() == pytest.approx(wr, rel=1e-9)
    # downforce loads the tyres beyond the weight; acceleration shifts load rearwards
    assert s.wheel_load_N.sum() == pytest.approx(m * g - lift, rel=1e-9)
    assert lift < 0.0 and s.wheel_load_N[2] > s.wheel_load_N[0]


def test_step_tyre_equals_combined_forces(pt, setup, vehicle):
    """One physics step from a sliding, yawing state: the lateral acceleration and the
    yaw acceleration equal those of Tire.combined_forces at the reported slips."""
    tire = vehicle.tire
    pt.reset(speed_m_s=15.0)
    st = pt.flat_state
    st[kc.P_VY], st[kc.P_R] = 0.8, 0.25
    st[kc.P_WF] *= 1.02
    st[kc.P_WR] *= 0.97
    vx, vy, r = st[kc.P_VX], st[kc.P_VY], st[kc.P_R]
    dt = pt.physics_dt_s
    s = pt.step(WheelCommand.coast(), dt)
    fy = []
    for axle in (0, 2):
        _, f, _ = tire.combined_forces(s.slip_ratio[axle], s.slip_angle_rad[axle],
                                       s.wheel_load_N[axle])
        fy.append(2.0 * float(f))
    side = float(setup.aero.forces(vx, vy)[1])
    ay = (fy[0] + fy[1] - side) / setup.total_mass_kg
    assert (s.vy_m_s - vy) / dt + r * vx == pytest.approx(ay, rel=5e-4)
    yaw_acc = (setup.cg_to_front_m * fy[0] - setup.cg_to_rear_m * fy[1]) / setup.yaw_inertia_kgm2
    assert (s.yaw_rate_rad_s - r) / dt == pytest.approx(yaw_acc, rel=5e-4)


@pytest.mark.parametrize("drive", [0.0, 700.0])
def test_energy_closes(pt, drive):
    """drive work = Δkinetic + brake + rolling + aero + tyre slip, to the step's accuracy."""
    pt.reset(speed_m_s=20.0)
    e0 = pt.energy_J
    cmd = WheelCommand([0, 0, drive, drive], [0, 0, 0, 0], 0.004)
    for _ in range(100):
        pt.step(cmd, 0.1)
    brake = WheelCommand(np.zeros(4), [500, 500, 250, 250], 0.0)
    for _ in range(30):
        pt.step(brake, 0.1)
    e = pt.energy_J
    lost = e["brake_J"] + e["rolling_J"] + e["aero_J"] + e["tyre_slip_J"]
    residual = e["drive_J"] - (e["kinetic_J"] - e0["kinetic_J"]) - lost
    assert e["brake_J"] > 0.0 and e["rolling_J"] > 0.0 and e["aero_J"] > 0.0
    assert abs(residual) < 0.005 * (lost + e["drive_J"])


def test_wheel_speeds_show_the_turn(pt):
    pt.reset(speed_m_s=10.0)
    for _ in range(30):
        s = pt.step(WheelCommand([0, 0, 120, 120], np.zeros(4), -0.01), 0.1)
    # left turn: the right (outer) wheels turn faster
    assert s.wheel_speed_rad_s[1] > s.wheel_speed_rad_s[0]
    assert s.wheel_speed_rad_s[3] > s.wheel_speed_rad_s[2]
