"""Both chassis against the thesis's longitudinal equilibrium (1)(6)(9), and each other.

The reference is the 1-D road-load ODE of §3.1 on a flat road,
m_eff·v̇ = ΣC/Re − Daero − ϕ·(m·g − Laero), with m_eff = m + ΣJw/Re² (the wheels'
spin inertia, (6)) and Re the static rolling radius — integrated here with RK4.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hev_gym.core.constants import GRAVITY_M_S2
from hev_gym.sim.chassis import WheelCommand, make_chassis

KINDS = ("point", "mujoco")
TOL = {"point": 0.005, "mujoco": 0.01}


def _rolling_radii(setup):
    wf, wr = setup.static_axle_loads_N
    k = setup.radial_stiffness_N_m
    return [setup.wheel_radius_m - 0.5 * w / k for w in (wf, wf, wr, wr)]


def _road_load_ode(setup, v0, torque_per_wheel_Nm, t_end, dt=1e-3, stop=False):
    """Return (v, x) after t_end of the 1-D model (torques > 0 drive, < 0 brake)."""
    re = _rolling_radii(setup)
    m = setup.total_mass_kg
    m_eff = m + sum(j / r**2 for j, r in zip(setup.wheel_inertia_kgm2, re, strict=True))
    aero = setup.aero
    kd = float(aero.drag_N_s2_m2)
    kl = float(aero.body_lift_N_s2_m2 + aero.addon_lift_N_s2_m2)
    phi = setup.rolling_resistance
    push = sum(t / r for t, r in zip(torque_per_wheel_Nm, re, strict=True))

    def acc(v):
        return (push - kd * v * abs(v) - phi * (m * GRAVITY_M_S2 - kl * v * v)) / m_eff

    v, x, t = v0, 0.0, 0.0
    while t < t_end - 1e-12:
        k1 = acc(v)
        k2 = acc(v + 0.5 * dt * k1)
        k3 = acc(v + 0.5 * dt * k2)
        k4 = acc(v + dt * k3)
        dv = dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        if stop and v + dv <= 0.0:
            x += 0.5 * v * v / max(-k1, 1e-9)
            return 0.0, x
        x += dt * (v + 0.5 * dv)
        v += dv
        t += dt
    return v, x


@pytest.mark.parametrize("kind", KINDS)
def test_coast_down_decelerates_by_drag_and_rolling_and_stays_straight(kind, vehicle, setup):
    c = make_chassis(kind, vehicle)
    c.reset(speed_m_s=20.0)
    speeds = []
    for _ in range(100):
        s = c.step(WheelCommand.coast(), 0.1)
        speeds.append(s.vx_m_s)
    assert c.health() is None
    assert np.all(np.diff(speeds) < 0.0)  # decelerates throughout
    v_ref, x_ref = _road_load_ode(setup, 20.0, [0.0] * 4, 10.0)
    assert s.vx_m_s == pytest.approx(v_ref, rel=TOL[kind])
    assert s.x_m == pytest.approx(x_ref, rel=TOL[kind])
    assert abs(s.y_m) < 1e-6 and abs(s.yaw_rad) < 1e-6 and abs(s.vy_m_s) < 1e-6
    assert s.ax_m_s2 < 0.0


@pytest.mark.parametrize("kind", KINDS)
def test_constant_drive_torque_accelerates(kind, vehicle, setup):
    torque = [0.0, 0.0, 600.0, 600.0]
    c = make_chassis(kind, vehicle)
    c.reset(speed_m_s=5.0)
    cmd = WheelCommand(torque, np.zeros(4), 0.0)
    for _ in range(50):
        s = c.step(cmd, 0.1)
    v_ref, _ = _road_load_ode(setup, 5.0, torque, 5.0)
    assert s.vx_m_s > 5.0 + 5.0
    assert s.vx_m_s == pytest.approx(v_ref, rel=2 * TOL[kind])
    assert s.slip_ratio[2] > 0.0 and s.slip_ratio[3] > 0.0  # driven rear wheels slip ahead
    assert s.ax_m_s2 > 0.0


@pytest.mark.parametrize("kind", KINDS)
def test_launch_from_rest(kind, vehicle):
    c = make_chassis(kind, vehicle)
    c.reset()
    cmd = WheelCommand([0.0, 0.0, 800.0, 800.0], np.zeros(4), 0.0)
    for _ in range(30):
        s = c.step(cmd, 0.1)
    assert c.health() is None
    assert 3.0 < s.vx_m_s < 10.0
    assert np.all(s.wheel_speed_rad_s > 0.0)


@pytest.mark.parametrize("kind", KINDS)
def test_braking_stops_the_car_and_wheels_never_reverse(kind, vehicle, setup):
    brake = [800.0, 800.0, 400.0, 400.0]  # below the lock limit
    c = make_chassis(kind, vehicle)
    c.reset(speed_m_s=20.0)
    cmd = WheelCommand(np.zeros(4), brake, 0.0)
    stopped_at = None
    for _ in range(150):
        s = c.step(cmd, 0.1)
        assert np.all(s.wheel_speed_rad_s >= 0.0)
        if stopped_at is None and s.speed_m_s < 1e-3:
            stopped_at = s.x_m
    assert c.health() is None
    assert stopped_at is not None
    _, x_ref = _road_load_ode(setup, 20.0, [-b for b in brake], 30.0, stop=True)
    assert stopped_at == pytest.approx(x_ref, rel=0.03)
    assert s.speed_m_s < 1e-3 and np.all(s.wheel_speed_rad_s == 0.0)


@pytest.mark.parametrize("kind", KINDS)
def test_braked_wheel_at_rest_stays_at_rest(kind, vehicle):
    c = make_chassis(kind, vehicle)
    c.reset()
    # drive torque below the brake's capacity: nothing moves
    cmd = WheelCommand([0.0, 0.0, 300.0, -300.0], [500.0] * 4, 0.0)
    for _ in range(20):
        s = c.step(cmd, 0.1)
        assert np.all(s.wheel_speed_rad_s == 0.0)
    assert abs(s.x_m) < 1e-3 and abs(s.y_m) < 1e-3 and abs(s.yaw_rad) < 1e-3
    # and with nothing applied the rolling resistance holds it too
    for _ in range(10):
        s = c.step(WheelCommand.coast(), 0.1)
    assert np.all(s.wheel_speed_rad_s == 0.0)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("rack", [0.01, -0.01])
def test_steady_turn_follows_the_rack_sign(kind, rack, vehicle, setup):
    """Δrp > 0 is a right turn (§14.2): negative yaw rate in ISO axes, and vice versa."""
    c = make_chassis(kind, vehicle)
    c.reset(speed_m_s=10.0)
    # hold ~10 m/s against drag and rolling resistance
    cmd = WheelCommand([0.0, 0.0, 120.0, 120.0], np.zeros(4), rack)
    rates = []
    for _ in range(80):
        s = c.step(cmd, 0.1)
        rates.append(s.yaw_rate_rad_s)
    assert c.health() is None
    assert math.copysign(1.0, s.yaw_rate_rad_s) == -math.copysign(1.0, rack)
    assert np.all(np.sign(s.steer_angle_rad) == -np.sign(rack))
    assert abs(rates[-1] - rates[-11]) < 0.01 * abs(rates[-1])  # steady over the last second
    # near the kinematic yaw rate v·δ/L at this moderate lateral acceleration (~2 m/s²)
    kinematic = s.vx_m_s * math.tan(setup.steering_ratio_rad_per_m * abs(rack)) / setup.wheelbase_m
    assert abs(s.yaw_rate_rad_s) == pytest.approx(kinematic, rel=0.25)
    # slip angles: the tyres push towards the turn centre
    assert np.all(np.sign(s.slip_angle_rad) == -np.sign(rack))


@pytest.mark.parametrize("kind", KINDS)
def test_single_wheel_brake_and_vectoring_yaw_the_car(kind, vehicle):
    """Braking the front-left wheel yaws left (ESP, §7.5); more torque on the rear-left
    wheel than on the rear-right yaws right (torque vectoring, §14.2)."""
    c = make_chassis(kind, vehicle)
    c.reset(speed_m_s=20.0)
    s = c.step(WheelCommand(np.zeros(4), [600.0, 0.0, 0.0, 0.0], 0.0), 0.5)
    assert s.yaw_rate_rad_s > 0.01
    c.reset(speed_m_s=20.0)
    s = c.step(WheelCommand([0.0, 0.0, 700.0, 100.0], np.zeros(4), 0.0), 0.5)
    assert s.yaw_rate_rad_s < -0.01


@pytest.mark.parametrize("kind", KINDS)
def test_determinism(kind, vehicle):
    rng = np.random.default_rng(7)
    cmds = [WheelCommand(np.r_[0, 0, rng.uniform(-500, 1500, 2)],
                         rng.uniform(0, 800, 4) * (rng.random() < 0.3), rng.uniform(-0.05, 0.05))
            for _ in range(60)]
    runs = []
    for _ in range(2):
        c = make_chassis(kind, vehicle)
        c.reset(x_m=3.0, y_m=-2.0, yaw_rad=0.4, speed_m_s=12.0)
        runs.append([c.step(cmd, 0.05).as_dict() for cmd in cmds])
    assert runs[0] == runs[1]


@pytest.mark.parametrize("kind", KINDS)
def test_reset_pose_and_heading(kind, vehicle):
    c = make_chassis(kind, vehicle)
    s = c.reset(x_m=10.0, y_m=5.0, yaw_rad=2.5, speed_m_s=8.0)
    assert (s.x_m, s.y_m) == pytest.approx((10.0, 5.0))
    assert s.yaw_rad == pytest.approx(2.5)
    assert s.vx_m_s == pytest.approx(8.0) and abs(s.vy_m_s) < 1e-12
    s = c.step(WheelCommand.coast(), 1.0)
    # it rolls along its heading
    assert math.atan2(s.y_m - 5.0, s.x_m - 10.0) == pytest.approx(2.5, abs=1e-6)
    assert s.time_s == pytest.approx(1.0)


@pytest.mark.parametrize("kind", KINDS)
def test_heavier_car_coasts_further(kind, vehicle):
    """The mass setter follows fuel burn: a lighter car loses speed faster to drag."""
    out = []
    for dm in (0.0, -150.0):
        c = make_chassis(kind, vehicle)
        c.reset(speed_m_s=25.0)
        c.mass_kg = vehicle.mass_kg + dm
        for _ in range(50):
            s = c.step(WheelCommand.coast(), 0.1)
        out.append(s.vx_m_s)
    assert out[0] > out[1]


def test_point_and_mujoco_agree_on_a_manoeuvre(vehicle):
    """Accelerate, brake, turn: the two chassis stay within a few percent on speed."""
    seq = ([WheelCommand([0, 0, 700, 700], np.zeros(4), 0.0)] * 40
           + [WheelCommand(np.zeros(4), [700, 700, 350, 350], 0.0)] * 20
           + [WheelCommand([0, 0, 150, 150], np.zeros(4), 0.006)] * 40)
    speeds = {}
    for kind in KINDS:
        c = make_chassis(kind, vehicle)
        c.reset(speed_m_s=8.0)
        speeds[kind] = [c.step(cmd, 0.1).speed_m_s for cmd in seq]
    np.testing.assert_allclose(speeds["point"], speeds["mujoco"], rtol=0.03)


@pytest.mark.parametrize("kind", KINDS)
def test_pickled_chassis_continues_identically(kind, vehicle):
    import pickle

    c = make_chassis(kind, vehicle)
    c.reset(speed_m_s=10.0)
    cmd = WheelCommand([0.0, 0.0, 300.0, 300.0], np.zeros(4), 0.01)
    c.step(cmd, 0.1)
    twin = pickle.loads(pickle.dumps(c))
    assert c.step(cmd, 0.5).as_dict() == twin.step(cmd, 0.5).as_dict()
