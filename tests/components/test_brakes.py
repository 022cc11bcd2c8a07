"""Tests of the brakes, regenerative blending and the ESP (thesis §7, (25)-(33))."""

from __future__ import annotations

import numpy as np
import pytest

from hev_gym.components.brakes import WHEEL_ORDER, BrakesDesign

BR = BrakesDesign().build()
ESP = BR.esp


# --------------------------------------------------------------------------- design checks

BAD_VALUES = [
    ("front_disc_radius_m", 0.0),
    ("front_disc_radius_m", -0.2),
    ("front_disc_radius_m", 0.8),
    ("front_disc_radius_m", float("nan")),
    ("rear_to_front_radius", 0.0),
    ("rear_to_front_radius", 3.0),
    ("max_pressure_Pa", 0.0),
    ("max_pressure_Pa", 1e9),
    ("pad_friction", 0.0),
    ("pad_friction", 1.5),
    ("pad_area_m2", 0.0),
    ("pad_area_m2", 1.0),
    ("esp_enabled", "yes"),
    ("esp_yaw_threshold_rad_s", -0.01),
    ("esp_relative_threshold", -0.1),
    ("esp_relative_threshold", 1.5),
    ("esp_gain_Nms_rad", -1.0),
    ("esp_max_torque_Nm", -10.0),
    ("esp_min_speed_m_s", -1.0),
    ("esp_min_speed_m_s", float("inf")),
]


@pytest.mark.parametrize(("field", "value"), BAD_VALUES)
def test_bad_design_value_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"brakes.{field}"):
        BrakesDesign(**{field: value})


# --------------------------------------------------------------------------- (25)-(28)


def test_full_pedal_torques_25_26_28():
    front, rear = BR.torques_Nm(1.0)
    pb = 100e5 / 4.0  # (25), pb = pb,mc/4
    assert front == pytest.approx(2 * 0.40 * pb * 0.2 * 80e-4)  # (26): 3200 N·m
    assert rear == pytest.approx(4 * 0.40 * pb * 0.1 * 80e-4)  # (28): 3200 N·m
    assert front == pytest.approx(3200.0) and rear == pytest.approx(3200.0)
    assert BR.max_front_per_wheel_Nm == pytest.approx(front)
    assert BR.max_rear_axle_Nm == pytest.approx(rear)


def test_torque_is_linear_in_pedal_and_pedal_is_clipped():
    front, rear = BR.torques_Nm(np.array([0.0, 0.25, 0.5, 1.0, 1.5, -0.3]))
    np.testing.assert_allclose(front, 3200.0 * np.array([0.0, 0.25, 0.5, 1.0, 1.0, 0.0]))
    np.testing.assert_allclose(rear, front)  # default radii ratio 1/2 gives equal axle totals


def test_black_box_pad_friction_scales_torque():
    front, _ = BrakesDesign(pad_friction=0.46).build().torques_Nm(1.0)
    assert front == pytest.approx(3200.0 * 0.46 / 0.40)


# --------------------------------------------------------------------------- (29)


def test_regen_takes_all_when_within_limit():  # (29a)
    regen, friction = BR.blend_regen(1000.0, 2000.0)
    assert regen == 1000.0 and friction == 0.0


def test_regen_saturates_and_discs_take_the_rest():  # (29b)
    regen, friction = BR.blend_regen(3000.0, 2000.0)
    assert regen == 2000.0 and friction == 500.0


def test_regen_blend_conserves_demand_and_handles_no_regen():
    rng = np.random.default_rng(3)
    demand = rng.uniform(0.0, 4000.0, 200)
    cap = rng.uniform(-500.0, 3000.0, 200)
    regen, friction = BR.blend_regen(demand, cap)
    np.testing.assert_allclose(regen + 2.0 * friction, demand, rtol=1e-15)
    assert np.all(regen >= 0.0) and np.all(friction >= 0.0)
    assert np.all(regen <= np.maximum(cap, 0.0))


# --------------------------------------------------------------------------- (30)(31)


def test_masses_and_inertias_30_31():
    d = BrakesDesign()
    assert d.rear_disc_radius_m == pytest.approx(0.1)
    assert d.mass_front_kg == pytest.approx(5 + 1.6 + 7.0 * 0.2)
    assert d.mass_rear_kg == pytest.approx(5 + 1.6 + 7.0 * 0.1)
    assert d.total_mass_kg == pytest.approx(2 * (8.0 + 7.3))
    assert d.inertia_front_kgm2 == pytest.approx(8.0 * 0.2**2)
    assert d.inertia_rear_kgm2 == pytest.approx(7.3 * 0.1**2)


def test_friction_power_is_heat():
    t = np.array([100.0, 100.0, 50.0, 50.0])
    w = np.array([30.0, -30.0, 30.0, 30.0])
    assert BR.friction_power_W(t, w) == pytest.approx(9000.0)


# --------------------------------------------------------------------------- ESP (32)(33)

L, WV = 2.78, 1.58


def test_desired_yaw_rate_zero_when_straight():
    assert ESP.desired_yaw_rate(30.0, 0.0, L, WV) == 0.0


def test_desired_yaw_rate_matches_32_33():
    delta, vx = 0.1, 20.0
    r_fl = abs(L / np.sin(delta))  # (33)
    r_left = np.hypot(L / 2, r_fl * np.cos(delta) + WV / 2)  # FL inner in a left turn
    r_right = np.hypot(L / 2, r_fl * np.cos(delta) - WV / 2)  # FL outer in a right turn
    assert ESP.desired_yaw_rate(vx, delta, L, WV) == pytest.approx(vx / r_left)
    assert ESP.desired_yaw_rate(vx, -delta, L, WV) == pytest.approx(-vx / r_right)


def test_desired_yaw_rate_small_angle_is_kinematic():
    delta = 1e-4
    assert ESP.desired_yaw_rate(10.0, delta, L, WV) == pytest.approx(10.0 * delta / L, rel=1e-3)


def wheel(torques):
    nz = np.flatnonzero(torques)
    assert nz.size == 1
    return WHEEL_ORDER[int(nz[0])]


@pytest.mark.parametrize(
    ("want", "actual", "expected"),
    [
        (0.3, 0.6, "front_right"),  # left turn, oversteer: outer front
        (0.3, 0.05, "rear_left"),  # left turn, understeer: inner rear
        (-0.3, -0.6, "front_left"),  # right turn, oversteer: outer front
        (-0.3, -0.05, "rear_right"),  # right turn, understeer: inner rear
        (0.3, -0.3, "rear_left"),  # turning the wrong way: yaw left with the inner rear
        (0.0, 0.5, "front_right"),  # spin on a straight: oversteer
    ],
)
def test_esp_brakes_the_right_wheel(want, actual, expected):
    torques, active = ESP.wheel_brake_torques(want, actual, 20.0)
    assert bool(active)
    assert wheel(torques) == expected


def test_esp_yaw_moment_opposes_the_error():
    # braking a left wheel yaws left (+), a right wheel right (-)
    side = np.array([+1.0, -1.0, +1.0, -1.0])
    rng = np.random.default_rng(5)
    want = rng.uniform(-0.8, 0.8, 500)
    actual = want + rng.uniform(-0.5, 0.5, 500)
    torques, active = ESP.wheel_brake_torques(want, actual, 25.0)
    moment = torques @ side
    err = actual - want
    assert np.all(moment[active] * err[active] < 0.0)
    assert np.all(torques[~active] == 0.0)


def test_esp_dead_band_speed_and_switch():
    torques, active = ESP.wheel_brake_torques(0.3, 0.3 + 0.05 + 0.03 - 1e-6, 20.0)
    assert not active and np.all(torques == 0.0)
    torques, active = ESP.wheel_brake_torques(0.3, 0.7, 4.0)  # below 5 m/s
    assert not active and np.all(torques == 0.0)
    off = BrakesDesign(esp_enabled=False).build().esp
    torques, active = off.wheel_brake_torques(0.3, 0.7, 20.0)
    assert not active and np.all(torques == 0.0)


def test_esp_torque_is_proportional_and_capped():
    band = 0.05 + 0.10 * 0.3
    torques, _ = ESP.wheel_brake_torques(0.3, 0.3 + band + 0.2, 20.0)
    assert torques.max() == pytest.approx(2000.0 * 0.2)
    torques, _ = ESP.wheel_brake_torques(0.3, 3.0, 20.0)
    assert torques.max() == pytest.approx(1500.0)
    # rear single-wheel cap is that wheel's full-pressure torque (1600 N·m)
    strong = BrakesDesign(esp_max_torque_Nm=5000.0).build().esp
    torques, _ = strong.wheel_brake_torques(0.3, -3.0, 20.0)
    assert wheel(torques) == "rear_left" and torques.max() == pytest.approx(1600.0)


def test_esp_is_vectorised():
    torques, active = ESP.wheel_brake_torques(np.zeros((3, 2)), np.full((3, 2), 0.4), 20.0)
    assert torques.shape == (3, 2, 4) and active.shape == (3, 2)


# --------------------------------------------------------------------------- the ESP kernel

# Reference values computed with the numpy StabilityProgram of commit 949a9f5, before the
# ESP moved into hev_gym.kernels.driveline (the scalar twin the lap used gave the same).
YAW_CASES = [(30.0, 0.0), (20.0, 0.1), (20.0, -0.1), (10.0, 1e-4), (-5.0, 0.3), (25.0, -0.6)]
"""(vx [m/s], front-left steer angle [rad]) on L = 2.78 m, wv = 1.58 m."""
WANT = [0.0, 0.7009881912593254, -0.7420286496866999, 0.00035970200921747535,
        -0.5063138082161558, -7.029575543045423]
ESP_CASES = [(0.3, 0.6, 20.0), (0.3, 0.05, 20.0), (-0.3, -0.6, 20.0), (-0.3, -0.05, 20.0),
             (0.3, -0.3, 20.0), (0.0, 0.5, 20.0), (0.3, 0.3799999, 20.0), (0.3, 0.7, 4.0),
             (0.3, 3.0, 20.0), (0.3, -3.0, 20.0), (0.0, 0.0, 20.0), (0.2, 0.9, -6.0)]
"""(wanted yaw rate, yaw rate [rad/s], vx [m/s])."""
ESP_DEFAULT = [
    (0.0, 439.99999999999994, 0.0, 0.0, True), (0.0, 0.0, 339.99999999999994, 0.0, True),
    (439.99999999999994, 0.0, 0.0, 0.0, True), (0.0, 0.0, 0.0, 339.99999999999994, True),
    (0.0, 0.0, 1040.0, 0.0, True), (0.0, 900.0, 0.0, 0.0, True), (0.0, 0.0, 0.0, 0.0, False),
    (0.0, 0.0, 0.0, 0.0, False), (0.0, 1500.0, 0.0, 0.0, True), (0.0, 0.0, 1500.0, 0.0, True),
    (0.0, 0.0, 0.0, 0.0, False), (0.0, 1259.9999999999998, 0.0, 0.0, True),
]
ESP_STRONG = [  # esp_max_torque_Nm = 5000: the wheels' own full-pedal torques cap
    (0.0, 439.99999999999994, 0.0, 0.0, True), (0.0, 0.0, 339.99999999999994, 0.0, True),
    (439.99999999999994, 0.0, 0.0, 0.0, True), (0.0, 0.0, 0.0, 339.99999999999994, True),
    (0.0, 0.0, 1040.0, 0.0, True), (0.0, 900.0, 0.0, 0.0, True), (0.0, 0.0, 0.0, 0.0, False),
    (0.0, 0.0, 0.0, 0.0, False), (0.0, 3200.000000000001, 0.0, 0.0, True),
    (0.0, 0.0, 1600.0000000000005, 0.0, True), (0.0, 0.0, 0.0, 0.0, False),
    (0.0, 1259.9999999999998, 0.0, 0.0, True),
]


def test_esp_kernel_reproduces_the_reference():
    from hev_gym.kernels import driveline as kernel

    want = [kernel.esp_desired_yaw_rate(ESP.tables, v, d, L, WV) for v, d in YAW_CASES]
    np.testing.assert_allclose(want, WANT, rtol=1e-13, atol=0.0)
    vx, delta = np.array(YAW_CASES).T
    np.testing.assert_allclose(ESP.desired_yaw_rate(vx, delta, L, WV), WANT, rtol=1e-13, atol=0.0)
    strong = BrakesDesign(esp_max_torque_Nm=5000.0).build().esp
    for esp, expected in ((ESP, ESP_DEFAULT), (strong, ESP_STRONG)):
        rows = [kernel.esp_wheel_brake_torques(esp.tables, *c) for c in ESP_CASES]
        assert [r[4] for r in rows] == [e[4] for e in expected]
        np.testing.assert_allclose([r[:4] for r in rows], [e[:4] for e in expected],
                                   rtol=1e-13, atol=0.0)
        torques, active = esp.wheel_brake_torques(*np.array(ESP_CASES).T)
        np.testing.assert_array_equal(torques, [r[:4] for r in rows])
        np.testing.assert_array_equal(active, [r[4] for r in rows])


def test_esp_tables_are_the_design_and_the_wheel_caps():
    t = ESP.tables
    # the tables carry the design's numbers unchanged: bit identity is the point here
    assert t.esp_enabled == 1.0 and t.esp_gain_Nms_rad == 2000.0  # exact: flag and gain copied as given
    assert t.esp_cap_front_Nm == min(1500.0, BR.max_front_per_wheel_Nm)
    assert t.esp_cap_rear_Nm == min(1500.0, 0.5 * BR.max_rear_axle_Nm)
    assert np.isnan(t.split_mode)  # the differential's half is not the brakes'
    assert BrakesDesign(esp_enabled=False).build().esp.tables.esp_enabled == 0.0  # exact: a 0/1 flag
