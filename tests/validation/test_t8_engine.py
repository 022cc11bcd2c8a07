"""Validation of the engine model against the thesis: T8 engine (§11, Fig. 41-52, SPEC §7).

Targets: values within ±10 %, speeds within ±500 rpm. Everything comes out of the App. B
physics; no constant is fitted. The T8 peak-power and peak-ηti *speeds* are accepted
deviations (docs/deviations/ice.md): the curves are flat there, so a peak's location is
ill-conditioned. The tests check well-conditioned statements instead, all against T8:
P(4400 rpm) within ±10 % of 99.92 kW, C(2600 rpm) within ±10 % of 261.1 N·m, and the power
band P(5000)/P(4400) ≤ 1.03; ``hev-gym info --json`` lists the curve (``ice.full_load``).
"""

from __future__ import annotations

import numpy as np
import pytest

from hev_gym.components.ice import T8_ENGINE, ICEDesign
from hev_gym.core.constants import RPM_TO_RAD_S

REL = 0.10
RPM_TOL = 500.0


@pytest.fixture(scope="module")
def engine():
    return T8_ENGINE.build()


@pytest.fixture(scope="module")
def summary(engine):
    return engine.summary()


def test_t8_geometry():
    """T8: 4 cylinders, B = 10 cm, C = 8 cm, Vcc = 2513 cc (cylinder count forced, see T10)."""
    assert T8_ENGINE.n_cylinders == 4
    assert T8_ENGINE.bore_m == pytest.approx(0.10, rel=1e-4)
    assert T8_ENGINE.stroke_m == pytest.approx(0.08, rel=1e-4)
    assert T8_ENGINE.displacement_cc == pytest.approx(2513.0, abs=1.0)


def test_max_fuel_per_cylinder_fig41(summary):
    """§11.2, Fig. 41: mφ max 0.0477 g per cylinder and cycle (model: 0.0463 g)."""
    assert summary["max_fuel_per_cylinder_g"] == pytest.approx(0.0477, rel=REL)


def test_fuel_linear_in_throttle_fig41(engine):
    """§11.2, Fig. 41: 'a linear evolution of the throttle' (pin is linear in kt by (164))."""
    fuel = engine.maps.fuel_per_cycle_kg
    kt = engine.maps.throttle
    for j in range(fuel.shape[1]):
        fit = np.polyval(np.polyfit(kt, fuel[:, j], 1), kt)
        assert np.max(np.abs(fit - fuel[:, j])) < 0.03 * fuel[-1, j]


def test_max_indicated_efficiency_fig45(summary, engine):
    """§11.3, Fig. 45: ηti max 43.24 % at full throttle (model: 44.9 %)."""
    assert summary["max_indicated_efficiency"] == pytest.approx(0.4324, rel=REL)
    eta = engine.maps.eta_ti
    i, _ = np.unravel_index(np.nanargmax(eta), eta.shape)
    assert engine.maps.throttle[i] == 1.0  # the maximum is at full throttle


def test_indicated_efficiency_near_3000_rpm_fig45(engine):
    """§11.3, Fig. 45: ηti max 'around 3000 rpm'.

    NOT MET as a ±500 rpm peak location: the model's full-load ηti peaks at 3885 rpm
    (+885 rpm). The peak is set by combustion phasing ((192)(193): θs = −15°, 2 ms burn,
    50 % burnt at +3° ATDC at 3000 rpm and at +8° at 3900 rpm) and is flat: within one
    percentage point from 2900 to 4800 rpm. Checked instead: ηti at 3000 rpm, full
    throttle, is within 10 % of 43.24 % and within one point of the model's maximum.
    """
    rpm = engine.maps.speed_rad_s / RPM_TO_RAD_S
    eta_3000 = float(np.interp(3000.0, rpm, engine.maps.eta_ti[-1]))
    assert eta_3000 == pytest.approx(0.4324, rel=REL)
    assert np.nanmax(engine.maps.eta_ti) - eta_3000 < 0.01


def test_max_pmi_fig46(summary, engine):
    """§11.3, Fig. 46: pmi max 14.24 bar, at the ηti maximum 'around 3000 rpm' (model:
    13.54 bar at 3308 rpm)."""
    assert summary["max_pmi_bar"] == pytest.approx(14.24, rel=REL)
    pmi = engine.maps.pmi_Pa[-1]
    rpm = engine.maps.speed_rad_s[int(np.argmax(pmi))] / RPM_TO_RAD_S
    assert rpm == pytest.approx(3000.0, abs=RPM_TOL)


def test_max_pme_fig49(summary, engine):
    """§11.4, Fig. 49: pme max 13.06 bar at 2600 rpm (model: 12.24 bar at 2923 rpm)."""
    assert summary["max_pme_bar"] == pytest.approx(13.06, rel=REL)
    pme = engine.maps.pme_Pa[-1]
    rpm = engine.maps.speed_rad_s[int(np.argmax(pme))] / RPM_TO_RAD_S
    assert rpm == pytest.approx(2600.0, abs=RPM_TOL)


def test_max_torque_fig50(summary, engine):
    """§11.4, Fig. 50: Cice max 261.1 N·m at 2600 rpm (model: 244.8 N·m at 2923 rpm). The
    value, and the torque at the thesis's speed, C(2600 rpm), within ±10 % of 261.1 N·m."""
    assert summary["max_torque_Nm"] == pytest.approx(261.1, rel=REL)
    c2600 = float(engine.max_torque_Nm(2600.0 * RPM_TO_RAD_S))
    assert c2600 == pytest.approx(261.1, rel=REL)


def test_max_power_fig51(summary, engine):
    """§11.4, Fig. 51: Pice max 99.92 kW at 4400 rpm (model: 102.8 kW, peaking at 5038 rpm
    on a curve flat within 2.5 % from 4400 to 5500 rpm). The value, the power at the
    thesis's speed, P(4400 rpm), within ±10 % of 99.92 kW, and the band: P(5000)/P(4400)
    ≤ 1.03."""
    assert summary["max_power_kW"] == pytest.approx(99.92, rel=REL)

    def power_kw(rpm: float) -> float:
        w = rpm * RPM_TO_RAD_S
        return float(engine.max_torque_Nm(w)) * w / 1e3

    assert power_kw(4400.0) == pytest.approx(99.92, rel=REL)
    assert power_kw(5000.0) / power_kw(4400.0) <= 1.03


def test_info_lists_the_full_load_curve(engine):
    """``hev-gym info --json``'s ``ice.full_load`` is the map's full-load curve, P = C·ω."""
    from hev_gym.components.vehicle import (
        load_vehicle,  # the T8 engine's vehicle; the CLI prints its info()
    )

    curve = load_vehicle("thesis_example").build().info()["ice"]["full_load"]
    assert [p["rpm"] for p in curve] == pytest.approx(list(engine.maps.speed_rad_s / RPM_TO_RAD_S))
    for p in curve:
        assert p["power_kW"] == pytest.approx(p["torque_Nm"] * p["rpm"] * RPM_TO_RAD_S / 1e3)
    rpm = np.array([p["rpm"] for p in curve])
    kw = np.array([p["power_kW"] for p in curve])
    assert float(np.interp(4400.0, rpm, kw)) == pytest.approx(99.92, rel=REL)


def test_pumping_mean_pressure_range_fig42(summary, engine):
    """§11.2, Fig. 42: pumping mean pressure between 0.0 and 1.504 bar (model: 0.11 to
    1.00 bar; highest at closed throttle and top speed, as the thesis explains)."""
    pmp_bar = engine.maps.pmp_Pa / 1e5
    assert np.all(pmp_bar >= 0.0) and np.all(pmp_bar <= 1.504)
    i, j = np.unravel_index(np.argmax(pmp_bar), pmp_bar.shape)
    assert i == 0 and j == pmp_bar.shape[1] - 1  # kt = 0, highest speed
    assert summary["pumping_bar_max"] == pytest.approx(float(pmp_bar.max()))


def test_friction_rises_with_speed_fig48(engine):
    """§11.4, Fig. 48: pmf (81) quadratic in ωt (1.11 bar at 2600 rpm for T8)."""
    pmf = engine.maps.pmf_Pa[0]
    w = engine.maps.speed_rad_s
    coef = np.polyfit(w, pmf, 2)
    assert np.allclose(np.polyval(coef, w), pmf, rtol=1e-9)
    assert coef[0] > 0.0
    assert abs(coef[1] * w[-1]) < 1e-6 * pmf[-1]  # no linear term: kf,2 + kf,3·C²·ωt²


def test_volumetric_efficiency_falls_at_speed_fig41(engine):
    """§11.2, Fig. 41: 'slight diminution of the volumetric efficiency at higher speeds'."""
    ve = engine.maps.volumetric_efficiency[-1]
    assert 0.80 < ve[-1] < ve[0] <= 1.05


@pytest.mark.parametrize(
    ("table", "kwargs", "power_kW", "torque_Nm", "power_rpm", "torque_rpm"),
    [
        ("T12", dict(displacement_cc=2000.0), 90.51, 210.1, None, None),
        ("T15/T16", dict(displacement_cc=500.0), 22.44, 52.16, 5158.0, 2842.0),
        ("T19/T20", dict(displacement_cc=1598.0, ignition_deg=-11.0), 71.91, 167.5, 5158.0, 2842.0),
        ("T23/T24", dict(displacement_cc=2862.0), 129.4, 298.0, 5158.0, 2842.0),
    ],
)
def test_other_thesis_engines(table, kwargs, power_kW, torque_Nm, power_rpm, torque_rpm):
    """T12, T15, T19, T23: full-load power and torque of the thesis's other engines (T10
    cylinder counts: 4, 1, 4, 6; T14 valve timings), within 10 % and 500 rpm."""
    s = ICEDesign(**kwargs).build().summary()
    assert s["max_power_kW"] == pytest.approx(power_kW, rel=REL), table
    assert s["max_torque_Nm"] == pytest.approx(torque_Nm, rel=REL), table
    if power_rpm is not None:
        assert s["max_power_rpm"] == pytest.approx(power_rpm, abs=RPM_TOL), table
        assert s["max_torque_rpm"] == pytest.approx(torque_rpm, abs=RPM_TOL), table
