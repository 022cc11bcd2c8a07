"""Tests of the rear differential (thesis §14, (91)-(94))."""

from __future__ import annotations

import numpy as np
import pytest

from hev_gym.components.differential import DIFFERENTIAL_MODES, DifferentialDesign

RNG = np.random.default_rng(7)


def build(mode: str = "vectoring", **kw):
    return DifferentialDesign(mode=mode, **kw).build()


# --------------------------------------------------------------------------- design checks

BAD_VALUES = [
    ("ratio", 0.0),
    ("ratio", -4.5),
    ("ratio", 25.0),
    ("ratio", float("nan")),
    ("efficiency", 0.0),
    ("efficiency", 1.05),
    ("mode", "locked"),
    ("mode", "vector"),
    ("lsd_transfer", -0.01),
    ("lsd_transfer", 0.6),
    ("lsd_smoothing_rad_s", 0.0),
    ("lsd_smoothing_rad_s", -1.0),
    ("vectoring_gain_per_mm", -1.0),
    ("vectoring_gain_per_mm", float("inf")),
    ("max_transfer", -0.1),
    ("max_transfer", 0.6),
    ("mass_kg", -35.0),
]


@pytest.mark.parametrize(("field", "value"), BAD_VALUES)
def test_bad_design_value_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"differential.{field}"):
        DifferentialDesign(**{field: value})


def test_unknown_mode_suggests_the_nearest():
    with pytest.raises(ValueError, match="did you mean 'vectoring'"):
        DifferentialDesign(mode="vector")


def test_defaults_and_mass():
    d = build()
    assert d.ratio == 4.5 and d.mass_kg == 35.0
    assert build() is build()


# --------------------------------------------------------------------------- (93)


def test_axle_torque_driving_and_overrun():  # (93)
    d = build()
    assert d.axle_torque_Nm(100.0) == pytest.approx(4.5 * 0.95 * 100.0)
    assert d.axle_torque_Nm(-100.0) == pytest.approx(4.5 * -100.0 / 0.95)
    assert d.axle_torque_Nm(0.0) == 0.0


def test_shaft_speed_is_ratio_times_mean_wheel_speed():  # (93)
    assert build().shaft_speed_rad_s(40.0, 44.0) == pytest.approx(4.5 * 42.0)


def test_final_drive_power_balance_exact_and_loss_nonnegative():
    d = build()
    c = RNG.uniform(-400.0, 600.0, 500)
    w = RNG.uniform(0.0, 900.0, 500)
    loss = d.loss_W(c, w)
    np.testing.assert_allclose(
        c * w, d.axle_torque_Nm(c) * w / d.ratio + loss, rtol=1e-12, atol=1e-9
    )
    assert np.all(loss >= -1e-9)


# --------------------------------------------------------------------------- split


@pytest.mark.parametrize("mode", DIFFERENTIAL_MODES)
def test_split_conserves_axle_torque_exactly(mode):
    d = build(mode)
    c = RNG.uniform(-3000.0, 3000.0, 400)
    rack = RNG.uniform(-0.075, 0.075, 400)
    wl = RNG.uniform(0.0, 150.0, 400)
    wr = wl + RNG.normal(0.0, 5.0, 400)
    left, right = d.split(c, rack, wl, wr)
    # right = C - left, so the sum is C to the last bit of rounding (1 ulp)
    np.testing.assert_allclose(left + right, c, rtol=2.3e-16, atol=0.0)


@pytest.mark.parametrize("mode", DIFFERENTIAL_MODES)
def test_wheel_power_identity(mode):
    d = build(mode)
    c = RNG.uniform(-3000.0, 3000.0, 300)
    rack = RNG.uniform(-0.05, 0.05, 300)
    wl = RNG.uniform(0.0, 150.0, 300)
    wr = wl + RNG.normal(0.0, 5.0, 300)
    left, right = d.split(c, rack, wl, wr)
    np.testing.assert_allclose(
        d.wheel_power_W(left, right, wl, wr),
        c * 0.5 * (wl + wr) + d.transfer_power_W(left, right, wl, wr),
        rtol=1e-12,
        atol=1e-6,
    )


def test_open_is_fifty_fifty():
    left, right = build("open").split(1000.0, 0.05, 10.0, 30.0)
    assert left == right == 500.0


def test_vectoring_right_turn_sends_torque_to_the_outer_left_wheel():  # (91)(92)
    d = build("vectoring")
    rack = 0.010  # 10 mm right turn: tvec = 1.07 %/mm · 10 mm = 0.107
    left, right = d.split(1000.0, rack, 30.0, 28.0)
    assert left == pytest.approx(500.0 + 0.107 * 1000.0)
    assert right == pytest.approx(500.0 - 0.107 * 1000.0)
    left_l, right_l = d.split(1000.0, -rack, 28.0, 30.0)  # mirrored left turn
    assert right_l == pytest.approx(left) and left_l == pytest.approx(right)


def test_vectoring_is_capped_at_90_10():
    d = build("vectoring")
    assert d.vectoring_fraction(0.075) == pytest.approx(0.4)
    left, right = d.split(1000.0, 0.075, 30.0, 28.0)
    assert left == pytest.approx(900.0) and right == pytest.approx(100.0)


def test_vectoring_uses_absolute_torque_in_overrun():  # (91) uses |Cw|
    left, right = build("vectoring").split(-1000.0, 0.010, 30.0, 28.0)
    assert left == pytest.approx(-500.0 + 107.0)
    assert right == pytest.approx(-500.0 - 107.0)


def test_vectoring_straight_is_open():
    left, right = build("vectoring").split(800.0, 0.0, 30.0, 35.0)
    assert left == right == 400.0


def test_lsd_moves_torque_to_the_slower_wheel_up_to_tdiff():
    d = build("lsd")
    left, right = d.split(1000.0, 0.0, 60.0, 30.0)  # left spinning
    assert right > left
    assert right - 500.0 <= 0.06 * 1000.0 + 1e-12
    assert right - 500.0 == pytest.approx(60.0, rel=1e-6)  # saturated at tdiff·|C|
    # mirrored
    left_m, right_m = d.split(1000.0, 0.0, 30.0, 60.0)
    assert left_m == pytest.approx(right) and right_m == pytest.approx(left)


def test_lsd_is_smooth_and_open_at_equal_speeds():
    d = build("lsd")
    assert d.split(1000.0, 0.0, 30.0, 30.0) == (500.0, 500.0)
    dw = np.linspace(-0.2, 0.2, 41)
    left, _ = d.split(1000.0, 0.0, 30.0 + dw, 30.0)
    assert np.all(np.abs(np.diff(left)) < 0.06 * 1000.0 * 0.02)  # no jump at dw = 0
    assert np.all(np.diff(left) <= 0.0)


def test_lsd_transfer_power_is_dissipation():
    d = build("lsd")
    c = RNG.uniform(-2000.0, 2000.0, 300)
    wl = RNG.uniform(0.0, 100.0, 300)
    wr = RNG.uniform(0.0, 100.0, 300)
    left, right = d.split(c, 0.0, wl, wr)
    assert np.all(d.transfer_power_W(left, right, wl, wr) <= 1e-12)


def test_vectoring_in_a_normal_turn_needs_power():
    d = build("vectoring")
    left, right = d.split(1000.0, 0.02, 32.0, 28.0)  # right turn, outer left faster
    assert d.transfer_power_W(left, right, 32.0, 28.0) > 0.0


# --------------------------------------------------------------------------- the split kernel

# Reference values computed with Differential.split of commit 949a9f5, before the split
# moved into hev_gym.kernels.driveline (the scalar twin the lap used gave the same).
SPLIT_CASES = [(1000.0, 0.010, 30.0, 28.0), (1000.0, -0.010, 28.0, 30.0),
               (1000.0, 0.075, 30.0, 28.0), (-1000.0, 0.010, 30.0, 28.0),
               (800.0, 0.0, 30.0, 35.0), (1000.0, 0.0, 60.0, 30.0), (1000.0, 0.0, 30.0, 60.0),
               (1234.5, 0.0031, 30.3, 30.0), (-777.7, -0.02, 40.0, 41.5)]
"""(axle torque [N·m], rack [m], rear-left and rear-right speeds [rad/s])."""
SPLIT_REFERENCE = {
    "open": [(500.0, 500.0), (500.0, 500.0), (500.0, 500.0), (-500.0, -500.0), (400.0, 400.0),
             (500.0, 500.0), (500.0, 500.0), (617.25, 617.25), (-388.85, -388.85)],
    "lsd": [(442.158345195451, 557.8416548045491), (557.841654804549, 442.15834519545103),
            (442.158345195451, 557.8416548045491), (-557.841654804549, -442.15834519545103),
            (447.9956418046046, 352.0043581953954), (440.0, 560.0), (560.0, 440.0),
            (595.6724747957106, 638.8275252042894), (-346.61397218842325, -431.0860278115768)],
    "vectoring": [(607.0, 393.0), (393.0, 607.0), (900.0, 100.0), (-393.0, -607.0),
                  (400.0, 400.0), (500.0, 500.0), (500.0, 500.0), (658.198365, 576.301635),
                  (-555.2778000000001, -222.42219999999998)],
}


@pytest.mark.parametrize("mode", DIFFERENTIAL_MODES)
def test_split_kernel_reproduces_the_reference(mode):
    from hev_gym.kernels.driveline import differential_split

    d = build(mode)
    got = [differential_split(d.tables, *c) for c in SPLIT_CASES]
    np.testing.assert_allclose(got, SPLIT_REFERENCE[mode], rtol=1e-13, atol=0.0)
    left, right = d.split(*np.array(SPLIT_CASES).T)
    np.testing.assert_array_equal(np.stack([left, right], axis=1), got)


def test_split_tables_follow_the_mode():
    from hev_gym.kernels import driveline as kernel

    for mode in DIFFERENTIAL_MODES:
        t = build(mode).tables
        assert kernel.SPLIT_MODES[int(t.split_mode)] == mode
        assert np.isnan(t.esp_gain_Nms_rad)  # the brakes' half is not the differential's
    t = build("lsd", lsd_transfer=0.1, lsd_smoothing_rad_s=2.0).tables
    assert (t.lsd_transfer, t.lsd_smoothing_rad_s) == (0.1, 2.0)


def test_driveline_tables_of_a_vehicle_join_brakes_and_differential():
    from hev_gym.components.vehicle import load_vehicle
    from hev_gym.kernels.driveline import DrivelineTables, driveline_tables

    vehicle = load_vehicle("thesis_neutral").build()
    t = driveline_tables(vehicle)
    esp, split = vehicle.brakes.esp.tables, vehicle.differential.tables
    for name in DrivelineTables._fields:
        half = esp if name.startswith("esp_") else split
        assert getattr(t, name) == getattr(half, name), name
