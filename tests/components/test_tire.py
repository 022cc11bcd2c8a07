"""Tests of the tyre model (thesis §5.2 (18), (9); Bakker, Nyborg & Pacejka 1987)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hev_gym.components.tire import (
    LATERAL_1987,
    TireDesign,
    coefficients_1987,
)

TY = TireDesign().build()
DEG = math.pi / 180.0


def _magic(x, b, c, d, e):
    """The 1987 form D·sin(C·arctan(B·x − E·(B·x − arctan(B·x)))), written out as the
    test's own oracle (the runtime evaluates ``hev_gym.kernels.tire.magic``)."""
    bx = b * x
    return d * np.sin(c * np.arctan(bx - e * (bx - np.arctan(bx))))

BAD_VALUES = [
    ("radius_m", 0.05),
    ("radius_m", 2.0),
    ("radius_m", float("nan")),
    ("radial_stiffness_N_m", 0.0),
    ("radial_stiffness_N_m", -1.0),
    ("radial_damping_Ns_m", -1.0),
    ("rolling_resistance", -0.01),
    ("rolling_resistance", 0.5),
    ("road_friction", 0.0),
    ("road_friction", 3.0),
    ("rim_tire_inertia_kgm2", 0.0),
    ("mass_kg", 0.0),
    ("mass_kg", float("inf")),
    ("max_model_load_N", 500.0),
    ("max_model_load_N", 50000.0),
]


@pytest.mark.parametrize(("field", "value"), BAD_VALUES)
def test_bad_design_value_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"tire.{field}"):
        TireDesign(**{field: value})


def test_default_radius_is_245_45_r18():
    assert TireDesign().radius_m == pytest.approx(0.5 * 18 * 0.0254 + 0.45 * 0.245, abs=1e-3)


# --------------------------------------------------------------------------- coefficients


def test_published_coefficients_at_4kN():
    co = coefficients_1987(4.0)
    assert co["D_x"] == pytest.approx(-21.3 * 16 + 1144 * 4)  # 4235.2 N
    assert co["D_y"] == pytest.approx(-22.1 * 16 + 1011 * 4)  # 3690.4 N
    assert co["D_z"] == pytest.approx(-2.72 * 16 - 2.28 * 4)  # -52.64 N·m
    bcd_y = 1078 * math.sin(1.82 * math.atan(0.208 * 4))
    assert co["B_y"] * co["C_y"] * co["D_y"] == pytest.approx(bcd_y)
    bcd_x = (49.6 * 16 + 226 * 4) * math.exp(-0.069 * 4)
    assert co["B_x"] * co["C_x"] * co["D_x"] == pytest.approx(bcd_x)
    assert co["E_y"] == pytest.approx(-0.354 * 4 + 0.707)
    assert (co["C_x"], co["C_y"], co["C_z"]) == (1.65, 1.30, 2.40)


def test_runtime_evaluates_the_published_laws():
    fz = np.linspace(1.0, 8000.0, 2001)
    kappa = np.linspace(-0.4, 0.4, 2001)
    alpha = np.linspace(-15, 15, 2001) * DEG
    co = coefficients_1987(fz / 1000.0)
    fx = _magic(100 * kappa, co["B_x"], co["C_x"], co["D_x"], co["E_x"])
    fy = _magic(alpha / DEG, co["B_y"], co["C_y"], co["D_y"], co["E_y"])
    mz = _magic(alpha / DEG, co["B_z"], co["C_z"], co["D_z"], co["E_z"])
    np.testing.assert_allclose(TY.pure_longitudinal_N(kappa, fz), fx, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(TY.pure_lateral_N(alpha, fz), fy, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(TY.aligning_torque_Nm(alpha, fz), mz, rtol=1e-12, atol=1e-9)


# --------------------------------------------------------------------------- pure slip


def test_zero_slip_zero_force():
    assert TY.pure_longitudinal_N(0.0, 4000.0) == 0.0
    assert TY.pure_lateral_N(0.0, 4000.0) == 0.0
    assert TY.aligning_torque_Nm(0.0, 4000.0) == 0.0
    fx, fy, mz = TY.combined_forces(0.0, 0.0, 4000.0)
    assert fx == 0.0 and fy == 0.0 and mz == 0.0


def test_odd_symmetry():
    k = np.linspace(0.001, 1.0, 50)
    a = np.linspace(0.1, 30.0, 50) * DEG
    np.testing.assert_allclose(
        TY.pure_longitudinal_N(-k, 3500.0), -TY.pure_longitudinal_N(k, 3500.0)
    )
    np.testing.assert_allclose(TY.pure_lateral_N(-a, 3500.0), -TY.pure_lateral_N(a, 3500.0))
    np.testing.assert_allclose(TY.aligning_torque_Nm(-a, 3500.0), -TY.aligning_torque_Nm(a, 3500.0))
    fx, fy, mz = TY.combined_forces(k, a, 3500.0)
    fxn, fyn, mzn = TY.combined_forces(-k, -a, 3500.0)
    np.testing.assert_allclose(fxn, -fx)
    np.testing.assert_allclose(fyn, -fy)
    np.testing.assert_allclose(mzn, -mz)


def test_peak_friction_near_one_at_4kN():
    k = np.linspace(0.0, 1.0, 20001)
    a = np.linspace(0.0, 40.0, 20001) * DEG
    mu_x = TY.pure_longitudinal_N(k, 4000.0).max() / 4000.0
    mu_y = TY.pure_lateral_N(a, 4000.0).max() / 4000.0
    assert 0.95 <= mu_x <= 1.1
    assert 0.85 <= mu_y <= 1.0
    assert TY.max_longitudinal_N(4000.0) == pytest.approx(4000.0 * mu_x, rel=1e-6)
    assert TY.max_lateral_N(4000.0) == pytest.approx(4000.0 * mu_y, rel=1e-6)
    kp, ap = TY.peak_slips(4000.0)
    assert k[TY.pure_longitudinal_N(k, 4000.0).argmax()] == pytest.approx(kp, abs=1e-4)
    assert a[TY.pure_lateral_N(a, 4000.0).argmax()] == pytest.approx(ap, abs=1e-4)


def test_saturation_beyond_the_peak():
    peak = TY.max_longitudinal_N(4000.0)
    full_slip = TY.pure_longitudinal_N(1.0, 4000.0)
    assert 0.6 * peak < full_slip < peak
    k = np.linspace(-3.0, 3.0, 3001)
    assert np.all(np.abs(TY.pure_longitudinal_N(k, 4000.0)) <= peak * (1 + 1e-12))
    side = TY.pure_lateral_N(60 * DEG, 4000.0)
    assert 0.6 * TY.max_lateral_N(4000.0) < side < TY.max_lateral_N(4000.0)


def test_aligning_torque_is_self_aligning():
    a = np.linspace(0.1, 8.0, 80) * DEG
    assert np.all(TY.aligning_torque_Nm(a, 4000.0) < 0.0)
    assert TY.aligning_torque_Nm(a, 4000.0).min() == pytest.approx(-2.72 * 16 - 2.28 * 4, rel=1e-3)


def test_camber_thrust():
    gamma = 1.0 * DEG
    a9, a10, a11, a12 = LATERAL_1987[8:12]
    co = coefficients_1987(4.0)
    sv = (a10 * 16 + a11 * 4) * 1.0
    mf = _magic(a9 * 1.0, co["B_y"] * (1 - a12), co["C_y"], co["D_y"], co["E_y"])
    assert TY.pure_lateral_N(0.0, 4000.0, gamma) == pytest.approx(sv + mf, rel=1e-5)
    assert TY.pure_lateral_N(0.0, 4000.0, -gamma) == pytest.approx(-(sv + mf), rel=1e-5)


def test_zero_and_negative_load_zero_force():
    for fz in (0.0, -500.0):
        assert TY.pure_longitudinal_N(0.1, fz) == 0.0
        assert TY.pure_lateral_N(0.1, fz) == 0.0
        assert TY.aligning_torque_Nm(0.05, fz) == 0.0
        assert TY.max_longitudinal_N(fz) == 0.0
        assert TY.combined_forces(0.1, 0.1, fz) == (0.0, 0.0, 0.0)
    # and the force vanishes continuously with the load
    assert abs(TY.pure_longitudinal_N(0.1, 1.0)) < 2.0


def test_above_model_load_force_scales_with_load():
    fmax = TireDesign().max_model_load_N
    assert TY.pure_longitudinal_N(0.05, 2 * fmax) == pytest.approx(
        2 * TY.pure_longitudinal_N(0.05, fmax)
    )
    assert TY.max_lateral_N(1.5 * fmax) == pytest.approx(1.5 * TY.max_lateral_N(fmax))
    loads = np.linspace(100.0, 3 * fmax, 300)
    assert np.all(np.diff(TY.max_longitudinal_N(loads)) > 0.0)  # grip never falls with load


def test_road_friction_scales_peak_not_stiffness():
    icy = TireDesign(road_friction=0.5).build()
    assert icy.max_longitudinal_N(4000.0) == pytest.approx(0.5 * TY.max_longitudinal_N(4000.0))
    stiff = TY.pure_longitudinal_N(1e-5, 4000.0) / 1e-5
    assert icy.pure_longitudinal_N(1e-5, 4000.0) / 1e-5 == pytest.approx(stiff, rel=1e-4)


# --------------------------------------------------------------------------- combined slip


def test_combined_recovers_pure_slip():
    k = np.linspace(-0.5, 0.5, 101)
    a = np.linspace(-20, 20, 101) * DEG
    fx, fy, mz = TY.combined_forces(k, 0.0, 4200.0)
    np.testing.assert_allclose(fx, TY.pure_longitudinal_N(k, 4200.0), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fy, 0.0, atol=1e-12)
    fx, fy, mz = TY.combined_forces(0.0, a, 4200.0)
    np.testing.assert_allclose(fy, TY.pure_lateral_N(a, 4200.0), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(mz, TY.aligning_torque_Nm(a, 4200.0), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fx, 0.0, atol=1e-12)


@pytest.mark.parametrize("fz", [300.0, 2000.0, 4000.0, 6500.0, 8000.0, 12000.0])
def test_combined_inside_pure_slip_envelope(fz):
    k, a = np.meshgrid(np.linspace(-1.0, 1.0, 201), np.linspace(-60, 60, 121) * DEG)
    fx, fy, _ = TY.combined_forces(k, a, fz)
    assert np.all(np.abs(fx) <= np.abs(TY.pure_longitudinal_N(k, fz)) + 1e-9)
    assert np.all(np.abs(fy) <= np.abs(TY.pure_lateral_N(a, fz)) + 1e-9)
    ellipse = (fx / TY.max_longitudinal_N(fz)) ** 2 + (fy / TY.max_lateral_N(fz)) ** 2
    assert np.all(ellipse <= 1.0 + 1e-9)


def test_longitudinal_slip_reduces_cornering_force():
    a = 4.0 * DEG
    fy0 = TY.pure_lateral_N(a, 4000.0)
    _, fy_brake, _ = TY.combined_forces(-0.1, a, 4000.0)
    _, fy_drive, _ = TY.combined_forces(0.1, a, 4000.0)
    assert 0.0 < fy_brake < 0.8 * fy0
    assert 0.0 < fy_drive < 0.8 * fy0
    fx, _, _ = TY.combined_forces(0.05, 8 * DEG, 4000.0)
    assert 0.0 < fx < TY.pure_longitudinal_N(0.05, 4000.0)


def test_combined_is_vectorised_over_wheels():
    fx, fy, mz = TY.combined_forces(
        np.array([0.01, -0.02, 0.0, 0.03]),
        np.array([0.02, 0.0, -0.01, 0.01]),
        np.array([4000.0, 3500.0, 4200.0, 0.0]),
    )
    assert fx.shape == fy.shape == mz.shape == (4,)
    assert fx[3] == fy[3] == mz[3] == 0.0
    fx, _, _ = TY.combined_forces(0.02, np.zeros(3), 4000.0)
    assert fx.shape == (3,)


# --------------------------------------------------------------------------- (18) and (9)


def test_vertical_force_18():
    assert TY.vertical_force_N(0.01, 0.1) == pytest.approx(250e3 * 0.01 + 500.0 * 0.1)
    assert TY.vertical_force_N(-0.01, 0.5) == 0.0  # out of contact
    assert TY.vertical_force_N(0.001, -2.0) == 0.0  # fast rebound: the road cannot pull
    np.testing.assert_allclose(TY.vertical_force_N(np.array([0.0, 0.02]), 0.0), [0.0, 5000.0])
    assert TY.effective_radius_m(0.01) == pytest.approx(TireDesign().radius_m - 0.01)


def test_rolling_resistance_9():
    assert TY.rolling_resistance_N(4000.0) == pytest.approx(0.013 * 4000.0)
    assert TY.rolling_resistance_N(-10.0) == 0.0
