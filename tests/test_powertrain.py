"""The powertrain step: energy balance, SOC window, fuel, limits, A-ECMS."""

from __future__ import annotations

import numpy as np
import pytest

from hev_gym.components.vehicle import load_vehicle
from hev_gym.sim.powertrain import LOSS_NAMES, Powertrain, aecms_split, solve

DT = 0.01


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("thesis_neutral").build()


def scripted_run(vehicle, seconds=60.0, soc=0.6, aecms=False):
    """A 60 s sequence: launch, hard acceleration, cruise with engine charging, braking, coast."""
    pt = Powertrain(vehicle, soc_init=soc)
    r = vehicle.wheel_radius_m
    n = int(round(seconds / DT))
    for i in range(n):
        t = i * DT
        if t < 15:
            v, k, kb, u = 2.0 * t, 0.8, 0.0, 0.5
        elif t < 30:
            v, k, kb, u = 30.0, 0.3, 0.0, -0.4  # engine carries the load and charges
        elif t < 40:
            v, k, kb, u = 30.0 - 2.5 * (t - 30), 0.0, 0.4, 0.0  # braking with regeneration
        elif t < 50:
            v, k, kb, u = 5.0 + 1.0 * (t - 40), 1.0, 0.0, 0.0  # full engine
        else:
            v, k, kb, u = 15.0, 0.0, 0.0, 0.0  # coast
        if aecms:
            u = pt.aecms(v / r, k, DT) if kb == 0 else 0.0
        pt.step(wheel_speed_rad_s=v / r, throttle_pedal=k, brake_pedal=kb, split=u, dt_s=DT)
    return pt


def test_energy_balance_60s(vehicle):
    pt = scripted_run(vehicle)
    a = pt.audit()
    # the run must exercise every path, or the balance proves little
    assert a["fuel_J"] > 1e6
    assert pt.state.energy_J["regen"] > 1e5
    for k in LOSS_NAMES:
        assert a[f"loss_{k}_J"] > 0.0, k
    assert abs(a["relative_error"]) < 2e-3


def test_energy_balance_with_aecms(vehicle):
    pt = scripted_run(vehicle, aecms=True)
    assert abs(pt.audit()["relative_error"]) < 2e-3


def test_fuel_never_negative_and_soc_in_window(vehicle):
    pt = Powertrain(vehicle, soc_init=0.21)
    r = vehicle.wheel_radius_m
    lo, hi = vehicle.design.battery.soc_min, vehicle.design.battery.soc_max
    for _i in range(2000):
        f = pt.step(wheel_speed_rad_s=20.0 / r, throttle_pedal=1.0, brake_pedal=0.0, split=1.0, dt_s=DT)
        assert float(f.fuel_rate_kg_s) >= 0.0
        assert lo - 1e-9 <= pt.state.soc <= hi + 1e-9
    # a depleted battery cannot keep motoring: the engine takes over (Fig. 18 saturation)
    assert float(f.engine_torque_Nm) > 0.0
    pt = Powertrain(vehicle, soc_init=0.895)
    for _i in range(2000):
        pt.step(wheel_speed_rad_s=20.0 / r, throttle_pedal=0.0, brake_pedal=0.8, split=0.0, dt_s=DT)
        assert lo - 1e-9 <= pt.state.soc <= hi + 1e-9


def test_zero_demand_zero_flows(vehicle):
    f = solve(vehicle, gear=3, wheel_speed_rad_s=40.0, throttle_pedal=0.0, brake_pedal=0.0,
              split=0.0, soc=0.6, dt_s=DT)
    assert float(f.fuel_rate_kg_s) == 0.0
    assert float(f.axle_torque_Nm) == pytest.approx(0.0, abs=1e-9)
    assert not bool(f.engine_on)


def test_pure_electric_and_pure_thermal(vehicle):
    kw = dict(gear=3, wheel_speed_rad_s=40.0, throttle_pedal=0.2, brake_pedal=0.0, soc=0.6, dt_s=DT)
    e = solve(vehicle, split=1.0, **kw)
    t = solve(vehicle, split=0.0, **kw)
    assert float(e.fuel_rate_kg_s) == 0.0 and float(e.battery_current_A) > 0
    assert float(t.fuel_rate_kg_s) > 0.0 and float(t.motor_torque_Nm) == pytest.approx(0.0, abs=1e-9)
    assert float(e.axle_torque_Nm) == pytest.approx(float(t.axle_torque_Nm), rel=1e-3)


def test_braking_regenerates_first(vehicle):
    f = solve(vehicle, gear=3, wheel_speed_rad_s=40.0, throttle_pedal=0.0, brake_pedal=0.05,
              split=0.0, soc=0.6, dt_s=DT)
    assert float(f.regen_axle_Nm) > 0
    assert float(f.rear_brake_per_wheel_Nm) == pytest.approx(0.0, abs=1e-9)  # (29a)
    assert float(f.battery_current_A) < 0  # charging


def test_solve_vectorised_matches_scalar(vehicle):
    u = np.linspace(-1, 1, 9)
    kw = dict(gear=2, wheel_speed_rad_s=30.0, throttle_pedal=0.5, brake_pedal=0.0, soc=0.6, dt_s=DT)
    vec = solve(vehicle, split=u, **kw)
    for i, ui in enumerate(u):
        s = solve(vehicle, split=ui, **kw)
        assert float(s.fuel_rate_kg_s) == pytest.approx(vec.fuel_rate_kg_s[i])
        assert float(s.soc_next) == pytest.approx(vec.soc_next[i])


def test_aecms_prefers_electric_when_electricity_cheap(vehicle):
    kw = dict(gear=3, wheel_speed_rad_s=40.0, throttle_pedal=0.2, soc=0.6, dt_s=DT)
    cheap = aecms_split(vehicle, s=0.1, **kw)
    dear = aecms_split(vehicle, s=20.0, **kw)
    assert cheap > dear
    assert cheap == pytest.approx(1.0)


@pytest.mark.parametrize("u", [-1.0, -0.5, 0.0, 0.5, 1.0])
def test_axle_torque_equals_demand_for_every_split(vehicle, u):
    # (23) Cw = Ce + Ct at the wheels, whether the engine charges (u < 0) or not
    f = solve(vehicle, gear=3, wheel_speed_rad_s=40.0, throttle_pedal=0.15, brake_pedal=0.0,
              split=u, soc=0.6, dt_s=DT)
    assert float(f.axle_torque_Nm) == pytest.approx(float(f.demand_Nm), rel=1e-9)
