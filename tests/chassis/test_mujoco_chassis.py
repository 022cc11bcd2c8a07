"""The MuJoCo chassis: model build, statics, kinematics, reliability (SPEC §2.9, §9)."""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np
import pytest

from hev_gym.core.constants import GRAVITY_M_S2
from hev_gym.kernels import chassis as kc
from hev_gym.sim.chassis import ChassisOptions, ChassisSetup, WheelCommand, make_chassis
from hev_gym.sim.chassis.mujoco_chassis import MujocoChassis


@pytest.fixture
def mj(vehicle):
    return make_chassis("mujoco", vehicle)


def test_model_flags_masses_and_inertias(mj, vehicle):
    m = mj.model
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET
    assert m.opt.timestep == pytest.approx(0.002)
    assert mujoco.mj_getTotalmass(m) == pytest.approx(vehicle.mass_kg, rel=1e-9)
    lay = mj.layout
    assert lay.sprung_mass_kg == pytest.approx(vehicle.mass_kg - sum(lay.unsprung_mass_kg))
    # spin inertia: rim+tyre on the body, brake (31) and driveline (90) as armature
    s = mj.setup
    for i, name in enumerate(("FL", "FR", "RL", "RR")):
        dof = m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"spin_{name}")]
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"wheel_{name}")
        assert m.dof_armature[dof] + m.body_inertia[body][1] == pytest.approx(
            s.wheel_inertia_kgm2[i])
    # the car's CG is the chassis body origin, at height h
    d = mj.data
    mj.reset()
    com = d.subtree_com[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "chassis")]
    assert com == pytest.approx([0.0, 0.0, s.cg_height_m], abs=1e-9)
    # the geoms do not collide
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)


def test_suspension_stiffness_is_scaled_by_17(vehicle):
    """K = Kref·m/mref in the MuJoCo joints; a 30 % heavier car gets 30 % stiffer springs."""
    d = vehicle.design
    stiff = []
    for mass in (1500.0, 1950.0):
        setup = ChassisSetup.from_parts(
            chassis=d.chassis, tire=vehicle.tire, aero=vehicle.aero, brakes=d.brakes,
            total_mass_kg=mass, suspension_scale=mass / 1200.0, driveline_inertia_kgm2=5.0)
        c = MujocoChassis(setup)
        k = []
        for name in ("FL", "FR", "RL", "RR"):
            j = mujoco.mj_name2id(c.model, mujoco.mjtObj.mjOBJ_JOINT, f"susp_{name}")
            k.append(c.model.jnt_stiffness[j])
        np.testing.assert_allclose(k, setup.suspension_stiffness_N_m, rtol=1e-12)
        assert k[0] == pytest.approx(d.chassis.suspension_stiffness_front_N_m * mass / 1200.0)
        stiff.append(k)
    np.testing.assert_allclose(np.array(stiff[1]) / np.array(stiff[0]), 1.3, rtol=1e-12)


def test_static_loads_after_settling(mj, setup):
    s = mj.reset()
    for _ in range(20):
        s = mj.step(WheelCommand.coast(), 0.1)
    weight = setup.total_mass_kg * GRAVITY_M_S2
    assert s.wheel_load_N.sum() == pytest.approx(weight, rel=0.01)
    wf, wr = setup.static_axle_loads_N
    assert s.wheel_load_N[:2].sum() == pytest.approx(wf, rel=0.01)
    assert s.wheel_load_N[2:].sum() == pytest.approx(wr, rel=0.01)
    assert abs(s.x_m) < 1e-6 and abs(s.vx_m_s) < 1e-6  # a car at rest stays put


def _perturbed(mj, seed):
    rng = np.random.default_rng(seed)
    mj.reset(speed_m_s=12.0, yaw_rad=0.7)
    d = mj.data
    d.qvel[:] += rng.normal(0.0, 0.3, mj.model.nv)
    quat = np.array([math.cos(0.35), 0.03, -0.02, math.sin(0.35)])
    d.qpos[3:7] = quat / np.linalg.norm(quat)
    for q in mj._susp_q:
        d.qpos[q] = rng.uniform(-0.03, 0.03)
    for q in mj._steer_q:
        d.qpos[q] = rng.uniform(-0.2, 0.2)
    mujoco.mj_forward(mj.model, d)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_wheel_kinematics_match_mujoco(mj, seed):
    """The kernel's wheel-centre kinematics equal MuJoCo's xpos and body velocity."""
    _perturbed(mj, seed)
    d = mj.data
    rot = kc.body_rotation(d.qpos, d.qvel)
    heights, vlong, vlat, vz, hx, hy = zip(
        *(kc.wheel_kinematics(mj.tables, d.qpos, d.qvel, rot, i) for i in range(4)), strict=True)
    vel = np.zeros(6)
    for i, body in enumerate(mj._wheel_body):
        assert heights[i] == pytest.approx(d.xpos[body][2], abs=1e-12)
        mujoco.mj_objectVelocity(mj.model, d, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
        v = vel[3:]  # linear velocity of the wheel centre, world frame
        assert (v[0] * hx[i] + v[1] * hy[i]) == pytest.approx(vlong[i], abs=1e-9)
        assert (-v[0] * hy[i] + v[1] * hx[i]) == pytest.approx(vlat[i], abs=1e-9)
        assert v[2] == pytest.approx(vz[i], abs=1e-9)
        # heading: the (steered) wheel's x axis on the road
        x_axis = d.xmat[body].reshape(3, 3)[:, 0]
        assert math.atan2(x_axis[1], x_axis[0]) == pytest.approx(math.atan2(hy[i], hx[i]), abs=1e-9)


def test_step_forces_equal_reference_kinematics(mj):
    """The loads and slips the step loop uses equal those measured on the state (18)."""
    _perturbed(mj, 5)
    mj._measure()
    ref = mj._make_state(0.0)
    mj._state = ref
    s = mj.step(WheelCommand.coast(), mj.physics_dt_s)
    for name in ("wheel_load_N", "slip_ratio", "slip_angle_rad"):
        np.testing.assert_allclose(getattr(s, name), getattr(ref, name), rtol=1e-12, atol=1e-12)


def test_random_command_soak_20k_steps(vehicle, setup):
    """SPEC §9: random torques, brakes and rack within limits -> no NaN, no warning."""
    c = make_chassis("mujoco", vehicle)
    rng = np.random.default_rng(2024)
    c.reset(speed_m_s=15.0)
    t0 = time.perf_counter()
    cmd = WheelCommand.coast()
    for k in range(20000):
        if k % 20 == 0:
            drive = np.r_[0.0, 0.0, rng.uniform(-1500.0, 3400.0, 2)]
            brake = rng.uniform(0.0, 3200.0, 4) * (rng.random() < 0.3)
            cmd = WheelCommand(drive, brake, rng.uniform(-1.2, 1.2) * setup.rack_limit_m)
        s = c.step(cmd, c.physics_dt_s)
        assert c.health() is None, (k, c.health())
    assert time.perf_counter() - t0 < 30.0
    assert all(math.isfinite(v) for v in (s.x_m, s.y_m, s.vx_m_s, s.yaw_rate_rad_s))
    assert s.time_s == pytest.approx(20000 * c.physics_dt_s)
    assert c.data.warning.number.sum() == 0


def test_nan_is_reported_and_integration_stops(mj):
    mj.reset(speed_m_s=10.0)
    mj.data.qvel[3] = np.nan
    s = mj.step(WheelCommand.coast(), 0.01)
    assert mj.health() == "nan"
    assert s.time_s == 0.0
    s2 = mj.step(WheelCommand.coast(), 0.01)
    assert s2 is s  # no further integration
    mj.reset()
    assert mj.health() is None


def test_mujoco_warning_is_reported_and_no_reset_teleports(mj):
    mj.reset(speed_m_s=10.0)
    s = mj.step(WheelCommand([0.0, 0.0, 1e14, 1e14], np.zeros(4), 0.0), 0.01)
    assert mj.health() == "mujoco warning mjWARN_BADQACC"
    # MuJoCo's auto-reset is off: time ran forward (one physics step), never back to 0
    assert s.time_s == pytest.approx(mj.physics_dt_s)
    assert mj.data.time == pytest.approx(mj.physics_dt_s)
    mj.step(WheelCommand.coast(), 0.01)
    assert mj.data.time == pytest.approx(mj.physics_dt_s)
    assert mj.reset().time_s == 0.0 and mj.health() is None


def test_floor_realtime_factor_leaves_the_state(mj):
    s0 = mj.reset(speed_m_s=5.0)
    rtf = mj.floor_realtime_factor(0.2)
    assert rtf > 0.0
    assert mj.data.time == 0.0 and mj.state is s0


def test_steering_servos_track_ackermann(mj):
    mj.reset(speed_m_s=12.0)
    for _ in range(30):
        s = mj.step(WheelCommand([0, 0, 150, 150], np.zeros(4), 0.02), 0.1)
    from hev_gym.sim.chassis import ackermann_angles_rad

    st = mj.setup
    target = ackermann_angles_rad(0.02, st.steering_ratio_rad_per_m, st.wheelbase_m, st.track_front_m)
    np.testing.assert_allclose(s.steer_angle_rad, target, atol=1e-3)
    # lateral load transfer: the outer (left) wheels of a right turn carry more
    assert s.wheel_load_N[0] > s.wheel_load_N[1] and s.wheel_load_N[2] > s.wheel_load_N[3]


def test_energy_audit_coast_down(mj):
    """Mechanical energy lost = aero + rolling + tyre slip, up to the dampers' share."""
    mj.reset(speed_m_s=20.0)
    e0 = mj.energy_J
    for _ in range(50):
        mj.step(WheelCommand.coast(), 0.1)
    e1 = mj.energy_J
    lost = (e0["kinetic_J"] + e0["potential_J"]) - (e1["kinetic_J"] + e1["potential_J"])
    named = e1["aero_J"] + e1["rolling_J"] + e1["tyre_slip_J"]
    assert lost == pytest.approx(named, rel=0.01)
    assert e1["drive_J"] == 0.0 and e1["brake_J"] == 0.0


def test_mass_setter_changes_the_sprung_body(mj, vehicle):
    mj.reset()
    b = mj._chassis_body
    before = float(mj.model.body_mass[b])
    mj.mass_kg = vehicle.mass_kg - 25.0
    assert float(mj.model.body_mass[b]) == pytest.approx(before - 25.0)
    assert mujoco.mj_getTotalmass(mj.model) == pytest.approx(vehicle.mass_kg - 25.0)


def test_other_physics_steps_are_stable(vehicle):
    c = make_chassis("mujoco", vehicle, options=ChassisOptions(physics_dt_s=0.004))
    c.reset(speed_m_s=15.0)
    for _ in range(50):
        s = c.step(WheelCommand([0, 0, 400, 400], np.zeros(4), 0.01), 0.1)
    assert c.health() is None and s.speed_m_s > 10.0
