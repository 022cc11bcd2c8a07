"""Power split device: the Fig. 18 saturation logic, the (24) adaptation and (22)."""

from __future__ import annotations

import numpy as np
import pytest

from hev_gym.components.psd import (
    PsdDesign,
    adapt_equivalence_factor,
    equivalent_fuel_rate_kg_s,
    saturate_split,
)


def test_split_inside_limits_is_23():
    ce, ct = saturate_split(1000.0, 0.3, 2000.0, -2000.0, 2000.0)
    assert ce == pytest.approx(300.0)
    assert ct == pytest.approx(700.0)


def test_electric_saturation_transfers_to_engine():
    ce, ct = saturate_split(1000.0, 1.0, 400.0, -400.0, 2000.0)
    assert ce == pytest.approx(400.0)
    assert ct == pytest.approx(600.0)


def test_thermal_saturation_transfers_to_motor():
    ce, ct = saturate_split(1000.0, 0.0, 2000.0, -2000.0, 300.0)
    assert ct == pytest.approx(300.0)
    assert ce == pytest.approx(700.0)


def test_both_saturated_demand_not_met():
    ce, ct = saturate_split(1000.0, 0.5, 200.0, -200.0, 300.0)
    assert ce + ct == pytest.approx(500.0)


def test_negative_split_engine_charges():
    ce, ct = saturate_split(1000.0, -0.5, 2000.0, -2000.0, 5000.0)
    assert ce == pytest.approx(-500.0)
    assert ct == pytest.approx(1500.0)
    assert ce + ct == pytest.approx(1000.0)


def test_negative_split_limited_by_generator():
    ce, ct = saturate_split(1000.0, -1.0, 2000.0, -200.0, 5000.0)
    assert ce == pytest.approx(-200.0)
    assert ct == pytest.approx(1200.0)


def test_vectorised_over_split_grid():
    u = np.linspace(-1, 1, 21)
    ce, ct = saturate_split(800.0, u, 600.0, -300.0, 1000.0)
    assert ce.shape == u.shape
    assert np.all(ce + ct <= 800.0 + 1e-9)
    assert np.all(ce <= 600.0) and np.all(ce >= -300.0) and np.all(ct <= 1000.0)


def test_adaptation_24():
    d = PsdDesign(soc_ref=0.6, kp=10.0)
    assert adapt_equivalence_factor(2.0, 3.0, 0.6, d) == pytest.approx(2.5)
    assert adapt_equivalence_factor(2.0, 3.0, 0.5, d) == pytest.approx(3.5)  # low SOC: electricity dearer
    assert adapt_equivalence_factor(2.0, 3.0, 0.7, d) == pytest.approx(1.5)


def test_equivalent_fuel_penalises_discharge():
    j_dis = equivalent_fuel_rate_kg_s(0.001, 10e3, 2.5, 43e6)
    j_chg = equivalent_fuel_rate_kg_s(0.001, -10e3, 2.5, 43e6)
    assert j_dis > 0.001 > j_chg


@pytest.mark.parametrize(
    "kwargs,field",
    [
        ({"soc_ref": 1.2}, "psd.soc_ref"),
        ({"kp": -1.0}, "psd.kp"),
        ({"adapt_period_s": 0.0}, "psd.adapt_period_s"),
        ({"s_init": 0.0}, "psd.s_init"),
        ({"split_points": 2}, "psd.split_points"),
    ],
)
def test_bad_psd_values(kwargs, field):
    with pytest.raises(ValueError, match=field):
        PsdDesign(**kwargs)
