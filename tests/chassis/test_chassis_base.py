"""Interface, options, setup, steering geometry and factory of hev_gym.sim.chassis.base."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hev_gym.components.vehicle import REFERENCE_CHASSIS_MASS_KG
from hev_gym.core.constants import GRAVITY_M_S2
from hev_gym.sim.chassis import (
    CHASSIS_KINDS,
    ChassisOptions,
    ChassisSetup,
    WheelCommand,
    ackermann_angles_rad,
    driveline_inertia_from_90,
    make_chassis,
)

# --------------------------------------------------------------------------- command


def test_wheel_command_accepts_lists_and_freezes_arrays():
    cmd = WheelCommand([1, 2, 3, 4], (0, 0, 5, 5), 0.01)
    assert cmd.drive_torque_Nm.tolist() == [1.0, 2.0, 3.0, 4.0]
    assert cmd.rack_m == 0.01
    with pytest.raises(ValueError):
        cmd.drive_torque_Nm[0] = 9.0  # read-only


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"drive_torque_Nm": [1, 2, 3]}, "drive_torque_Nm"),
        ({"drive_torque_Nm": 5.0}, "drive_torque_Nm"),
        ({"drive_torque_Nm": [0, 0, np.nan, 0]}, "drive_torque_Nm"),
        ({"brake_torque_Nm": [0, 0, 0, np.inf]}, "brake_torque_Nm"),
        ({"brake_torque_Nm": [0, -1, 0, 0]}, "brake_torque_Nm"),
        ({"brake_torque_Nm": [[0, 0], [0, 0]]}, "brake_torque_Nm"),
        ({"rack_m": np.nan}, "rack_m"),
        ({"rack_m": "left"}, "rack_m"),
    ],
)
def test_wheel_command_rejects_bad_values(kwargs, field):
    base = {"drive_torque_Nm": np.zeros(4), "brake_torque_Nm": np.zeros(4), "rack_m": 0.0}
    with pytest.raises(ValueError, match=field):
        WheelCommand(**{**base, **kwargs})


# --------------------------------------------------------------------------- options


@pytest.mark.parametrize(
    "field, value",
    [
        ("physics_dt_s", 0.0),
        ("physics_dt_s", 0.02),
        ("physics_dt_s", math.nan),
        ("driveline_inertia_kgm2", -1.0),
        ("driveline_inertia_kgm2", 1e3),
        ("slip_speed_floor_m_s", 0.0),
        ("slip_speed_floor_m_s", 10.0),
        ("hub_mass_kg", -1.0),
        ("suspension_travel_m", 0.0),
        ("steer_stiffness_Nm_rad", 0.0),
        ("steer_damping_Nms_rad", -1.0),
        ("roll_gyration_fraction", 0.0),
        ("pitch_to_yaw_inertia", 5.0),
    ],
)
def test_options_reject_every_bad_value(field, value):
    with pytest.raises(ValueError, match=f"chassis_options.{field}"):
        ChassisOptions(**{field: value})


def test_options_defaults_are_valid():
    o = ChassisOptions()
    assert o.physics_dt_s is None and o.driveline_inertia_kgm2 is None


# --------------------------------------------------------------------------- setup


def test_suspension_scaling_17(vehicle, setup):
    """(17): K = Kref·m/mref for springs and anti-roll bars (damping: sqrt, documented)."""
    d = vehicle.design.chassis
    scale = vehicle.mass_kg / REFERENCE_CHASSIS_MASS_KG
    assert setup.suspension_scale == pytest.approx(scale, rel=1e-12)
    assert setup.suspension_stiffness_N_m == pytest.approx(
        (d.suspension_stiffness_front_N_m * scale,) * 2 + (d.suspension_stiffness_rear_N_m * scale,) * 2)
    assert setup.antiroll_front_Nm_rad == pytest.approx(d.antiroll_front_Nm_rad * scale)
    assert setup.antiroll_rear_Nm_rad == pytest.approx(d.antiroll_rear_Nm_rad * scale)
    assert setup.suspension_damping_Ns_m[0] == pytest.approx(
        d.suspension_damping_front_Ns_m * math.sqrt(scale))


def test_driveline_inertia_default_is_90_in_third_gear(vehicle, setup):
    d = vehicle.design
    re = d.tire.radius_m
    expected = 0.5 * 0.0025 * (d.differential.ratio * d.gearbox.ratios[2]) ** 2 * vehicle.mass_kg * re**2
    assert driveline_inertia_from_90(vehicle.mass_kg, d.differential.ratio, d.gearbox.ratios[2],
                                     re) == pytest.approx(expected, rel=1e-12)
    rim = d.tire.rim_tire_inertia_kgm2
    assert setup.wheel_inertia_kgm2[2] == pytest.approx(rim + d.brakes.inertia_rear_kgm2 + expected)
    assert setup.wheel_inertia_kgm2[0] == pytest.approx(rim + d.brakes.inertia_front_kgm2)


def test_driveline_inertia_override(vehicle):
    s = ChassisSetup.from_vehicle(vehicle, ChassisOptions(driveline_inertia_kgm2=2.0))
    d = vehicle.design
    assert s.wheel_inertia_kgm2[3] == pytest.approx(
        d.tire.rim_tire_inertia_kgm2 + d.brakes.inertia_rear_kgm2 + 2.0)


def test_static_axle_loads_sum_to_weight(setup):
    wf, wr = setup.static_axle_loads_N
    assert wf + wr == pytest.approx(setup.total_mass_kg * GRAVITY_M_S2, rel=1e-12)
    assert wf / (wf + wr) == pytest.approx(setup.cg_to_rear_m / setup.wheelbase_m)


@pytest.mark.parametrize(
    "kwargs, field",
    [({"total_mass_kg": 10.0}, "total_mass_kg"), ({"suspension_scale": 0.0}, "suspension_scale"),
     ({"driveline_inertia_kgm2": -1.0}, "driveline_inertia_kgm2")],
)
def test_setup_from_parts_rejects_bad_values(vehicle, kwargs, field):
    d = vehicle.design
    base = dict(chassis=d.chassis, tire=vehicle.tire, aero=vehicle.aero, brakes=d.brakes,
                total_mass_kg=1500.0, suspension_scale=1.25, driveline_inertia_kgm2=1.0)
    with pytest.raises(ValueError, match=field):
        ChassisSetup.from_parts(**{**base, **kwargs})


# --------------------------------------------------------------------------- steering


def test_ackermann_straight_is_exactly_zero():
    assert ackermann_angles_rad(0.0, 8.1, 2.78, 1.558) == (0.0, 0.0)


@pytest.mark.parametrize("rack", [0.005, 0.03, 0.075])
def test_ackermann_geometry_and_sign(rack):
    """Δrp > 0 is a right turn (§14.2): both angles < 0 (ISO), the inner (right) one larger,
    and both wheel axes meet on the rear-axle line: cot δo − cot δi = wv/L."""
    L, wv, ratio = 2.78, 1.558, 8.1
    left, right = ackermann_angles_rad(rack, ratio, L, wv)
    assert left < 0.0 and right < 0.0
    assert abs(right) > abs(left)
    assert 1.0 / math.tan(-left) - 1.0 / math.tan(-right) == pytest.approx(wv / L, rel=1e-9)
    # mirror symmetry for a left turn
    l2, r2 = ackermann_angles_rad(-rack, ratio, L, wv)
    assert (l2, r2) == pytest.approx((-right, -left), rel=1e-12)
    # the mean (bicycle) angle follows the rack through the steering ratio
    bicycle = math.atan(L / (L / math.tan(-left) - wv / 2))
    assert math.tan(bicycle) == pytest.approx(math.tan(ratio * rack), rel=1e-9)


# --------------------------------------------------------------------------- factory


def test_make_chassis_rejects_unknown_kind(vehicle):
    with pytest.raises(ValueError) as err:
        make_chassis("robotran", vehicle)
    msg = str(err.value)
    assert "robotran" in msg
    assert all(k in msg for k in CHASSIS_KINDS)


def test_make_chassis_rejects_unknown_option(vehicle):
    with pytest.raises(ValueError, match="physics_dt_s"):
        make_chassis("point", vehicle, physics_dt=0.005)


def test_make_chassis_applies_options(vehicle):
    c = make_chassis("point", vehicle, physics_dt_s=0.0025)
    assert c.physics_dt_s == 0.0025
    assert c.kind == "point"


def test_step_rejects_bad_dt_and_requires_reset(chassis):
    with pytest.raises(RuntimeError):
        chassis.step(WheelCommand.coast(), chassis.physics_dt_s)
    with pytest.raises(RuntimeError):
        _ = chassis.state
    chassis.reset()
    for bad in (0.0, -0.01, 1.5 * chassis.physics_dt_s, math.nan, "x"):
        with pytest.raises(ValueError, match="dt_s"):
            chassis.step(WheelCommand.coast(), bad)


@pytest.mark.parametrize("kwargs, field", [({"speed_m_s": -1.0}, "speed_m_s"),
                                           ({"x_m": math.inf}, "x_m"),
                                           ({"yaw_rad": math.nan}, "yaw_rad")])
def test_reset_rejects_bad_values(chassis, kwargs, field):
    with pytest.raises(ValueError, match=field):
        chassis.reset(**kwargs)


def test_mass_setter_validates(chassis):
    chassis.reset()
    m = chassis.mass_kg
    with pytest.raises(ValueError, match="chassis.mass_kg"):
        chassis.mass_kg = 0.1 * m
    chassis.mass_kg = m - 20.0
    assert chassis.mass_kg == pytest.approx(m - 20.0)


def test_rack_is_clipped_and_reported(chassis, setup):
    chassis.reset(speed_m_s=5.0)
    s = chassis.step(WheelCommand.coast(rack_m=0.5), 0.01)
    assert s.rack_m == setup.rack_limit_m
    s = chassis.step(WheelCommand.coast(rack_m=-0.5), 0.01)
    assert s.rack_m == -setup.rack_limit_m
