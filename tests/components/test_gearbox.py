"""Tests of the six-speed gearbox (thesis §13, (87)-(90)) and its shift schedule."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hev_gym.components.gearbox import GearboxDesign, ShiftState
from hev_gym.core.constants import RPM_TO_RAD_S

GB = GearboxDesign().build()
RATIOS = np.array(GearboxDesign().ratios)


# --------------------------------------------------------------------------- design checks

BAD_VALUES = [
    ("ratios", (3.5, 2.2, 1.7, 1.3, 1.0)),
    ("ratios", (3.5, 2.2, 1.7, 1.3, 1.0, 0.8, 0.7)),
    ("ratios", (3.5, 2.2, 2.2, 1.3, 1.0, 0.8)),
    ("ratios", (3.5, 2.2, 2.5, 1.3, 1.0, 0.8)),
    ("ratios", (6.5, 2.2, 1.7, 1.3, 1.0, 0.8)),
    ("ratios", (3.5, 2.2, 1.7, 1.3, 1.0, 0.3)),
    ("ratios", (3.5, 2.2, 1.7, 1.3, 1.0, float("nan"))),
    ("ratios", (3.5, 2.2, 1.7, 1.3, 1.0, "x")),
    ("ratios", 3.5),
    ("min_shift_rpm", 900.0),
    ("min_shift_rpm", 6100.0),
    ("min_shift_rpm", float("nan")),
    ("max_shift_rpm", 2289.0),
    ("max_shift_rpm", 2000.0),
    ("max_shift_rpm", 6500.0),
    ("shift_time_s", 0.0),
    ("shift_time_s", -0.1),
    ("shift_time_s", 5.0),
    ("throttle_min", -0.1),
    ("throttle_min", 1.0),
    ("throttle_max", 0.2),
    ("throttle_max", 1.1),
    ("brake_min", -0.1),
    ("brake_min", 1.0),
    ("brake_max", 0.1),
    ("brake_max", 1.5),
    ("hysteresis", 0.0),
    ("hysteresis", -0.1),
    ("hysteresis", 0.5),
    ("eta0", 0.0),
    ("eta0", 1.01),
    ("eta1_per_rad_s", -0.01),
    ("eta1_per_rad_s", 1.0),
    ("omega1_rad_s", 0.0),
    ("omega1_rad_s", float("inf")),
    ("idle_rpm", 0.0),
    ("max_ice_rpm", 900.0),
]


@pytest.mark.parametrize(("field", "value"), BAD_VALUES)
def test_bad_design_value_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"gearbox.{field}"):
        GearboxDesign(**{field: value})


def test_default_design_is_valid_and_build_is_cached():
    d = GearboxDesign()
    assert d.build() is GearboxDesign().build()
    assert d.ratios == (3.5, 2.2, 1.7, 1.3, 1.0, 0.8)
    assert GearboxDesign(ratios=[4.0, 2.5, 1.8, 1.4, 1.1, 0.9]).ratios == (
        4.0,
        2.5,
        1.8,
        1.4,
        1.1,
        0.9,
    )


# --------------------------------------------------------------------------- (87) (88)


def test_engine_speed_is_ratio_times_shaft_speed():  # (87)
    np.testing.assert_allclose(GB.engine_speed_rad_s([1, 3, 6], 100.0), RATIOS[[0, 2, 5]] * 100)
    np.testing.assert_allclose(GB.shaft_speed_rad_s(2, 440.0), 200.0)


def test_efficiency_formula_88():
    w = 200.0
    base = 0.95 - 0.02 / 400.0 * w
    assert GB.efficiency(w, 1.0) == pytest.approx(base)
    assert GB.efficiency(w, -5.0) == pytest.approx(1.0 / base)
    assert GB.efficiency(w, 0.0) == pytest.approx(1.0)
    # falls with speed
    assert GB.efficiency(600.0, 1.0) < GB.efficiency(100.0, 1.0)


def test_shaft_torque_driving_and_engine_braking():
    w = 300.0
    eta = 0.95 - 0.02 / 400.0 * w
    assert GB.shaft_torque_Nm(1, 200.0, w) == pytest.approx(3.5 * eta * 200.0)
    assert GB.shaft_torque_Nm(1, -30.0, w) == pytest.approx(3.5 * -30.0 / eta)
    assert GB.shaft_torque_Nm(4, 0.0, w) == 0.0


def test_power_balance_is_exact_and_loss_nonnegative():
    rng = np.random.default_rng(0)
    gear = rng.integers(1, 7, 1000)
    torque = rng.uniform(-80.0, 300.0, 1000)
    w_t = rng.uniform(0.0, 628.0, 1000)
    c_sh = GB.shaft_torque_Nm(gear, torque, w_t)
    w_sh = w_t / RATIOS[gear - 1]
    loss = GB.loss_W(gear, torque, w_t)
    np.testing.assert_allclose(torque * w_t, c_sh * w_sh + loss, rtol=1e-12, atol=1e-9)
    assert np.all(loss >= -1e-9)
    assert np.all(loss[torque > 1.0] > 0.0)


def test_bad_gear_raises():
    for bad in (0, 7, 2.5, -1):
        with pytest.raises(ValueError, match="gear"):
            GB.ratio(bad)


# --------------------------------------------------------------------------- (89) (90)


def test_mass_89():
    assert GB.mass_kg(261.1) == pytest.approx(26.614 + 0.047 * 261.1)


def test_effective_mass_factor_90():
    assert GB.effective_mass_factor(4.5, 1) == pytest.approx(1.04 + 0.0025 * (4.5 * 3.5) ** 2)
    np.testing.assert_allclose(
        GB.effective_mass_factor(4.5, [1, 6]), 1.04 + 0.0025 * (4.5 * RATIOS[[0, 5]]) ** 2
    )


# --------------------------------------------------------------------------- schedule


def shaft_for(gear: int, engine_rpm: float) -> float:
    return engine_rpm * RPM_TO_RAD_S / RATIOS[gear - 1]


@pytest.mark.parametrize(
    ("throttle", "line_rpm"),
    [(0.0, 2289.0), (0.2, 2289.0), (0.55, 2996.5), (0.9, 3704.0), (1.0, 3704.0)],
)
def test_upshift_line_follows_throttle(throttle, line_rpm):
    assert GB.select_gear(2, shaft_for(2, line_rpm * 1.01), throttle, 0.0) == 3
    assert GB.select_gear(2, shaft_for(2, line_rpm * 0.99), throttle, 0.0) == 2


def test_downshift_needs_the_hysteresis_band():
    h = GearboxDesign().hysteresis
    # in gear 3, down-shift when the engine in gear 2 would be below (1 - h)·ω_up
    line = (1 - h) * 2289.0
    w_lo = line * 0.99 * RPM_TO_RAD_S / RATIOS[1]
    w_hi = line * 1.01 * RPM_TO_RAD_S / RATIOS[1]
    assert GB.select_gear(3, w_lo, 0.1, 0.0) == 2
    assert GB.select_gear(3, w_hi, 0.1, 0.0) == 3


def test_harder_braking_downshifts_earlier():
    # gear 4; the engine in gear 3 would run at 2600 rpm
    w = shaft_for(3, 2600.0)
    assert GB.select_gear(4, w, 0.0, 0.05) == 4  # light braking keeps 4th
    assert GB.select_gear(4, w, 0.0, 0.7) == 3  # hard braking drops to 3rd
    # the braking down-shift speed grows with kb
    lines = GB.downshift_speed_rad_s(0.0, np.array([0.05, 0.1, 0.4, 0.7, 1.0]))
    assert np.all(np.diff(lines) >= 0.0) and lines[-1] > lines[0]


def test_no_upshift_while_braking():
    w = shaft_for(2, 3000.0)
    assert GB.select_gear(2, w, 0.0, 0.0) > 2  # lift-off: up (here straight to 4th)
    assert GB.select_gear(2, w, 0.0, 0.3) == 2


# the bundled vehicles' gearboxes (T16, T20, T24) and a wide-step one
DESIGNS = [
    GearboxDesign(),
    GearboxDesign(
        ratios=(3.5, 2.2, 1.7, 1.3, 1.05, 0.95), min_shift_rpm=1812.0, max_shift_rpm=3005.0
    ),
    GearboxDesign(min_shift_rpm=2145.0, max_shift_rpm=4185.0),
    GearboxDesign(
        ratios=(5.9, 2.0, 1.2, 0.8, 0.5, 0.32), min_shift_rpm=1000.0, max_shift_rpm=6000.0
    ),
]


@pytest.mark.parametrize("design", DESIGNS)
def test_schedule_is_a_fixed_point_no_hunting(design):
    """After one decision, deciding again at the same state never changes the gear."""
    gb = design.build()
    gears = np.arange(1, 7)
    w = np.linspace(0.0, 900.0, 181)
    kt = np.linspace(0.0, 1.0, 11)
    kb = np.array([0.0, 0.05, 0.3, 0.7, 1.0])
    g, ws, t, b = (a.ravel() for a in np.meshgrid(gears, w, kt, kb, indexing="ij"))
    first = gb.select_gear(g, ws, t, b)
    second = gb.select_gear(first, ws, t, b)
    np.testing.assert_array_equal(first, second)


@pytest.mark.parametrize("design", DESIGNS[:3])
def test_guards_engine_speed_limits(design):
    gb = design.build()
    ratios = np.array(design.ratios)
    gears = np.arange(1, 7)
    w = np.linspace(0.0, 1000.0, 401)
    kt = np.linspace(0.0, 1.0, 6)
    kb = np.array([0.0, 0.5, 1.0])
    g, ws, t, b = (a.ravel() for a in np.meshgrid(gears, w, kt, kb, indexing="ij"))
    new = gb.select_gear(g, ws, t, b)
    eng = ws * ratios[new - 1]
    assert np.all((eng <= gb.max_engine_speed_rad_s) | (new == 6))
    assert np.all((eng >= gb.idle_speed_rad_s) | (new == 1))


def test_overspeed_forces_upshift_even_when_braking():
    w = shaft_for(1, 6500.0)
    new = GB.select_gear(1, w, 0.0, 1.0)
    assert new > 1
    assert w * RATIOS[new - 1] <= GB.max_engine_speed_rad_s


def test_standstill_selects_first_gear():
    assert GB.select_gear(5, 0.0, 0.0, 0.5) == 1
    assert GB.select_gear(5, 0.0, 0.3, 0.0) == 1


def test_select_gear_vectorised_matches_scalar():
    rng = np.random.default_rng(1)
    g = rng.integers(1, 7, 200)
    w = rng.uniform(0, 700, 200)
    kt = rng.uniform(0, 1, 200)
    kb = np.where(rng.uniform(size=200) < 0.3, rng.uniform(0, 1, 200), 0.0)
    vec = GB.select_gear(g, w, kt, kb)
    scalar = [GB.select_gear(int(a), b, c, d) for a, b, c, d in zip(g, w, kt, kb, strict=True)]
    np.testing.assert_array_equal(vec, scalar)


# --------------------------------------------------------------------------- shifting


def test_shift_takes_shift_time_and_torque_is_continuous():
    st = ShiftState(GB, 2)
    w_up = shaft_for(2, 3800.0)  # above every up-shift line
    dt = 0.01
    ratios, torques = [float(st.ratio)], [float(st.shaft_torque_Nm(200.0, 3800 * RPM_TO_RAD_S))]
    steps_shifting = 0
    for _ in range(15):
        st.step(w_up, 0.9, 0.0, dt)
        steps_shifting += bool(st.shifting)
        ratios.append(float(st.ratio))
        torques.append(float(st.shaft_torque_Nm(200.0, 3800 * RPM_TO_RAD_S)))
    assert int(st.gear) == 3
    assert ratios[-1] == pytest.approx(RATIOS[2])
    # ten 10 ms steps of a 0.1 s shift: 9 steps still shifting, the 10th completes it
    assert steps_shifting == 9
    jumps = np.abs(np.diff(torques))
    assert jumps.max() <= abs(torques[0] - torques[-1]) / 10 * 1.0001
    assert not st.shifting


def test_no_new_shift_during_a_shift_and_energy_balance():
    st = ShiftState(GB, 1)
    st.step(shaft_for(1, 3800.0), 0.9, 0.0, 0.03)
    assert st.shifting and int(st.gear) == 2 and int(st.from_gear) == 1
    # a request that would go further is ignored until the shift ends
    st.step(shaft_for(2, 5000.0), 0.9, 0.0, 0.03)
    assert int(st.gear) == 2
    w_t = float(st.engine_speed_rad_s(150.0))
    c_sh = st.shaft_torque_Nm(180.0, w_t)
    assert 180.0 * w_t == pytest.approx(c_sh * 150.0 + st.loss_W(180.0, w_t), rel=1e-12)
    assert RATIOS[1] < float(st.ratio) < RATIOS[0]


def test_shift_state_is_vectorised():
    gears = np.array([1, 3, 6, 4])
    w = np.array(
        [shaft_for(1, 4000.0), shaft_for(3, 2500.0), shaft_for(6, 900.0), shaft_for(4, 2000.0)]
    )
    kt = np.array([0.9, 0.2, 0.5, 0.0])
    kb = np.array([0.0, 0.0, 0.0, 0.6])
    vec = ShiftState(GB, gears)
    singles = [ShiftState(GB, int(g)) for g in gears]
    for _ in range(25):
        vec.step(w, kt, kb, 0.013)
        for i, st in enumerate(singles):
            st.step(w[i], kt[i], kb[i], 0.013)
        np.testing.assert_array_equal(vec.gear, [int(st.gear) for st in singles])
        np.testing.assert_allclose(vec.ratio, [float(st.ratio) for st in singles])
    assert vec.ratio.shape == (4,)
    assert not np.array_equal(vec.gear, gears)


def test_shift_state_reset_and_bad_dt():
    st = ShiftState(GB, 4)
    st.reset(2)
    assert int(st.gear) == 2 and not st.shifting
    with pytest.raises(ValueError, match="dt_s"):
        st.step(100.0, 0.5, 0.0, -0.01)
    with pytest.raises(ValueError, match="gear"):
        ShiftState(GB, 8)


def test_every_gear_pair_is_reachable():
    # kick-down and lift-off jump several gears at once
    pairs = set()
    for g, w in itertools.product(range(1, 7), np.linspace(10, 700, 70)):
        for kt in (0.0, 1.0):
            pairs.add((g, int(GB.select_gear(g, w, kt, 0.0))))
    assert (5, 3) in pairs or (6, 4) in pairs  # kick-down over two gears
    assert any(b - a >= 2 for a, b in pairs)  # lift-off skip-shift
