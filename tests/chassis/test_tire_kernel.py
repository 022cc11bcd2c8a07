"""The compiled tyre (``hev_gym.kernels.tire``): frozen values, slope, tables, (18).

The chassis evaluate the tyre through ``coefficients_lookup`` (the 5 N factor table) and
``combined_slip``; the component ``Tire`` evaluates the same kernel with exact factors.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hev_gym.components.tire import TireDesign
from hev_gym.kernels import tire as kt

FROZEN = [
    # (µttg, κ, α [rad], Fz [N],
    #  (Fx, Fy, Mz, ∂Fx/∂κ) with the pure-slip cap and Mz (MuJoCo chassis),
    #  (Fx, Fy, Mz, ∂Fx/∂κ) without either (point chassis)), factors from the 5 N table.
    # Computed by the plain-float tyre of the step loops before the kernel replaced it
    # (hev_gym/sim/chassis/fast_tire.py: ScalarTire.forces on LoadTable.lookup, commit
    # e949714); the kernel must reproduce them to float round-off.
    (1.0, 0.05, 0.0, 4000.0,
     (3823.6815961286006, 0.0, -0.0, 23943.165224384567),
     (3823.6815961286006, 0.0, 0.0, 23943.165224384567)),
    (1.0, 0.0, 0.05, 4000.0,
     (0.0, 2533.8759268878753, -52.60737234284033, 98587.79850389532),
     (0.0, 2533.8759268878753, 0.0, 98587.79850389532)),
    (1.0, 0.3, -0.2, 3500.0,
     (2979.5517926844273, -1259.0570428695203, -8.100777342688897, -42.64538289935217),
     (2979.5517926844273, -1259.0570428695203, 0.0, -42.64538289935217)),
    (1.0, -0.8, 0.4, 2500.0,
     (-1836.2284064499058, 742.3965571733104, 4.278640049829094, -159.27803394690193),
     (-1836.2284064499058, 742.3965571733104, 0.0, -159.27803394690193)),
    (1.0, 0.02, 0.01, 150.0,
     (65.39640997130306, 25.564817522195366, -0.043395099623590436, 2929.218907120444),
     (65.39640997130306, 25.564817522195366, 0.0, 2929.218907120444)),
    (1.0, -0.05, -0.08, 6200.0,
     (-4887.2818117962215, -3162.773698762538, 31.195298662769734, 44096.32824692354),
     (-4887.2818117962215, -3162.773698762538, 0.0, 44096.32824692354)),
    (1.0, 0.12, 0.03, 9000.0,
     (8527.30238215909, 669.4723747089625, 5.106495675423081, -7166.728695931355),
     (8527.30238215909, 669.4723747089625, 0.0, -7166.728695931355)),
    (1.0, 1.5, 0.3, 13000.0,
     (7670.084066776487, 708.544208269147, 13.01285193221849, -622.0872942597894),
     (7670.084066776487, 708.544208269147, 0.0, -622.0872942597894)),
    (1.0, 0.004, -0.002, 5555.5,
     (754.4684773924577, -123.37859013718932, 4.501864847400442, 186204.45721603397),
     (754.4684773924577, -123.37859013718932, 0.0, 186204.45721603397)),
    (1.0, -0.01, 0.2, 21000.0,
     (-2771.568450712467, 17319.709092997764, -57.093786503704244, 272227.6343552946),
     (-2771.568450712467, 17319.709092997764, 0.0, 272227.6343552946)),
    (1.0, 0.0, 0.0, 4000.0,
     (0.0, 0.0, 0.0, 128816.08312602833),
     (0.0, 0.0, 0.0, 128816.08312602833)),
    (1.0, 0.1, 0.1, 0.0,
     (0.0, 0.0, 0.0, 0.0),
     (0.0, 0.0, 0.0, 0.0)),
    (0.6, 0.05, 0.0, 4000.0,
     (2521.8574366812586, 0.0, -0.0, 3678.868980108931),
     (2521.8574366812586, 0.0, 0.0, 3678.868980108931)),
    (0.6, 0.0, 0.05, 4000.0,
     (0.0, 2002.1532752893504, -21.735309989580447, 73566.46210908712),
     (0.0, 2002.1532752893504, 0.0, 73566.46210908712)),
    (0.6, 0.02, 0.01, 150.0,
     (59.69460069076345, 18.93251061757756, 0.00709376407894967, 2242.893497686572),
     (59.69460069076345, 18.93251061757756, 0.0, 2242.893497686572)),
    (0.6, 0.12, 0.03, 9000.0,
     (4719.957330267602, 387.5880804504399, 5.065236470335647, -7325.325988900263),
     (4719.957330267602, 387.5880804504399, 0.0, -7325.325988900263)),
    (0.6, -0.01, 0.2, 21000.0,
     (-1624.518046424014, 10210.712979507627, 80.67673747017568, 159114.26439542288),
     (-1624.518046424014, 10210.712979507627, 0.0, 159114.26439542288)),
    (0.6, 0.0, 0.0, 4000.0,
     (0.0, 0.0, 0.0, 128816.08312602834),
     (0.0, 0.0, 0.0, 128816.08312602834)),
]


@pytest.fixture(scope="module")
def tables():
    return {mu: TireDesign(road_friction=mu).build().tables for mu in (1.0, 0.6)}


@pytest.mark.parametrize("case", FROZEN)
def test_kernel_reproduces_the_frozen_step_loop_tyre(case, tables):
    mu, kappa, alpha, fz, capped, free = case
    co = kt.coefficients_lookup(tables[mu], fz)
    np.testing.assert_allclose(kt.combined_slip(kappa, alpha, co, True, True), capped,
                               rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(kt.combined_slip(kappa, alpha, co, False, False), free,
                               rtol=1e-12, atol=1e-9)


def _samples(n=1500, seed=0):
    rng = np.random.default_rng(seed)
    kappa = rng.uniform(-1.0, 2.0, n)
    alpha = rng.uniform(-0.5, 0.5, n)
    fz = rng.uniform(-500.0, 14000.0, n)  # off the ground, in range, above the fit range
    kappa[:40] = 0.0  # pure lateral
    alpha[40:80] = 0.0  # pure longitudinal
    kappa[80:90] = alpha[80:90] = 0.0  # no slip
    return kappa, alpha, fz


@pytest.mark.parametrize("road_friction", [1.0, 0.5])
def test_component_tire_is_the_kernel_with_exact_factors(road_friction):
    tire = TireDesign(road_friction=road_friction).build()
    kappa, alpha, fz = _samples()
    fx, fy, mz = tire.combined_forces(kappa, alpha, fz)
    out = np.array([kt.combined_slip(k, a, kt.coefficients(tire.tables, f), True, True)[:3]
                    for k, a, f in zip(kappa, alpha, fz, strict=True)])
    np.testing.assert_array_equal(out, np.stack([fx, fy, mz], axis=1))


def test_uncapped_forces_within_the_documented_excess():
    """Without the pure-slip cap (point chassis) the forces differ by < 2e-4 (tire.py)."""
    tt = TireDesign().build().tables
    kappa, alpha, fz = _samples(seed=3)
    for k, a, f in zip(kappa, alpha, fz, strict=True):
        c = kt.coefficients(tt, f)
        capped = kt.combined_slip(k, a, c, True, True)
        free = kt.combined_slip(k, a, c, False, False)
        scale = 1.0 + abs(capped[0]) + abs(capped[1])
        assert abs(free[0] - capped[0]) <= 2e-4 * scale
        assert abs(free[1] - capped[1]) <= 2e-4 * scale
        assert free[2] == 0.0  # exactly: without the aligning-torque request nothing computes Mz


def test_dfx_dkappa_matches_finite_difference():
    tire = TireDesign().build()
    kappa, alpha, fz = _samples(600, seed=1)
    fz = np.abs(fz) + 100.0
    eps = 1e-7
    for k, a, f in zip(kappa, alpha, fz, strict=True):
        c = kt.coefficients(tire.tables, f)
        d = kt.combined_slip(k, a, c, True, True)[3]
        num = (kt.combined_slip(k + eps, a, c, True, True)[0]
               - kt.combined_slip(k - eps, a, c, True, True)[0]) / (2 * eps)
        assert d == pytest.approx(num, rel=1e-4, abs=1e-2 * (1 + abs(num)) * 1e-2)
    # at zero slip it is the longitudinal slip stiffness BCD (per unit slip)
    stiff = kt.combined_slip(0.0, 0.0, kt.coefficients(tire.tables, 4000.0), True, True)[3]
    assert stiff == pytest.approx(
        (tire.pure_longitudinal_N(1e-6, 4000.0) - tire.pure_longitudinal_N(-1e-6, 4000.0)) / 2e-6,
        rel=1e-5)


def test_load_table_interpolates_closely():
    """Factors to 1e-5 (from 1 kN), forces to 1e-6 of the peak force at every load."""
    tt = TireDesign().build().tables
    for f in np.linspace(1.0, 19000.0, 997):
        exact = kt.coefficients(tt, float(f))
        approx = kt.coefficients_lookup(tt, float(f))
        if f >= 1000.0:
            assert approx == pytest.approx(exact, rel=1e-5)
        for k, a in ((0.05, 0.0), (0.0, 0.05), (0.3, -0.2), (-0.8, 0.4)):
            fe = kt.combined_slip(k, a, exact, True, True)
            fa = kt.combined_slip(k, a, approx, True, True)
            for j in range(3):
                assert fa[j] == pytest.approx(fe[j], abs=1e-6 * (exact[1] + exact[4]))
    assert kt.coefficients_lookup(tt, 30000.0) == kt.coefficients(tt, 30000.0)
    assert kt.coefficients_lookup(tt, 100.0) == kt.coefficients(tt, 100.0)


def test_vertical_force_is_18():
    tire = TireDesign().build()
    tt = tire.tables
    for p, pdot in [(0.01, 0.0), (0.02, -0.5), (-0.01, 1.0), (0.001, -3.0), (0.0, 1.0)]:
        expected = max(250e3 * p + 500.0 * pdot, 0.0) if p > 0.0 else 0.0
        assert kt.vertical_force(tt, p, pdot) == pytest.approx(expected)
        assert float(tire.vertical_force_N(p, pdot)) == kt.vertical_force(tt, p, pdot)


def test_zero_load_gives_zero_force():
    tt = TireDesign().build().tables
    for fz in (0.0, -200.0):
        for lookup in (kt.coefficients, kt.coefficients_lookup):
            assert kt.combined_slip(0.1, 0.1, lookup(tt, fz), True, True) == (0.0, 0.0, 0.0, 0.0)
    assert math.isclose(kt.combined_slip(0.1, 0.1, kt.coefficients(tt, 1e-9), True, True)[0],
                        0.0, abs_tol=1e-6)
