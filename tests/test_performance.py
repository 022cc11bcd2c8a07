"""Pure performance tests (Part II §2, (100)–(111)) and ``hev-gym perf``.

The thesis's own results (Part III T17, T21, T25) are compared in the module docstring of
``hev_gym.analysis.performance`` and in docs/deviations/performance.md; here the checks are the
physics: finiteness, ranges, integrals, energy balance, force balance, monotone trends.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from hev_gym.analysis.performance import (
    KMH,
    PERFORMANCE_KEYS,
    THESIS_RESULTS,
    accelerate,
    brake_to_stop,
    gradeability,
    road_load_N,
    run_performance,
    run_performance_detailed,
    top_speed,
    tractive_force_N,
)
from hev_gym.apps.perf_cli import add_perf_parser, format_performance, json_object
from hev_gym.components.vehicle import BUNDLED_VEHICLES, load_vehicle
from hev_gym.core.constants import GRAVITY_M_S2
from hev_gym.sim.powertrain import path_limits

V100 = 100.0 * KMH


@pytest.fixture(scope="module")
def results():
    """The detailed study of every bundled vehicle (cached in the module as well)."""
    return {name: run_performance_detailed(name) for name in BUNDLED_VEHICLES}


@pytest.fixture(scope="module")
def neutral():
    return load_vehicle("thesis_neutral").build()


# --------------------------------------------------------------------------- keys


@pytest.mark.parametrize("name", BUNDLED_VEHICLES)
def test_every_key_present_and_finite(results, name):
    d = results[name].as_dict()
    assert tuple(d) == PERFORMANCE_KEYS
    for k, v in d.items():
        assert isinstance(v, float), k
        assert math.isfinite(v), (name, k, v)
        assert v > 0.0, (name, k, v)


def test_run_performance_returns_exactly_the_keys():
    d = run_performance("thesis_neutral")
    assert set(d) == {
        "vmax_kmh",
        "t_0_100_s",
        "d_0_100_m",
        "t_40_120_s",
        "d_40_120_m",
        "t_100_0_s",
        "d_100_0_m",
        "max_grade_pct",
    }
    assert d == run_performance_detailed("thesis_neutral").as_dict()


def test_accepts_a_design_and_a_built_vehicle(neutral):
    by_design = run_performance(load_vehicle("thesis_neutral"))
    by_vehicle = run_performance(neutral)
    assert by_design == by_vehicle


# --------------------------------------------------------------------------- sanity


@pytest.mark.parametrize("name", BUNDLED_VEHICLES)
def test_times_are_physically_plausible(results, name):
    r = results[name]
    assert 3.0 < r.t_0_100_s < 30.0
    assert 2.0 < r.t_40_120_s < 40.0
    # a car on tyres of µ ≈ 1 cannot stop from 100 km/h in less than ≈ 2.5 s
    assert 2.3 < r.t_100_0_s < 4.0
    assert 120.0 < r.vmax_kmh < 300.0
    assert 0.0 < r.max_grade_pct < 150.0


@pytest.mark.parametrize("name", BUNDLED_VEHICLES)
def test_distances_are_the_integral_of_speed(results, name):
    r = results[name]
    for trace, t_end, d_end, v_end in (
        (r.standing_start, r.t_0_100_s, r.d_0_100_m, V100),
        (r.rolling_40_120, r.t_40_120_s, r.d_40_120_m, 120.0 * KMH),
    ):
        keep = trace.time_s < t_end
        t = np.append(trace.time_s[keep], t_end)
        v = np.append(trace.speed_m_s[keep], v_end)
        integral = float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)))
        assert d_end == pytest.approx(integral, rel=2e-3)
        # accelerating from v0 to v_end: the mean speed lies between the two
        v0 = trace.speed_m_s[0]
        assert v0 * t_end < d_end < v_end * t_end
    stop = r.braking_100_0
    integral = float(
        np.sum(0.5 * (stop.speed_m_s[1:] + stop.speed_m_s[:-1]) * np.diff(stop.time_s))
    )
    assert r.d_100_0_m == pytest.approx(integral, rel=1e-9)
    assert stop.speed_m_s[-1] == 0.0
    assert np.all(np.diff(stop.speed_m_s) < 0.0)


@pytest.mark.parametrize("name", BUNDLED_VEHICLES)
def test_stopping_distance_matches_the_tyres_deceleration(results, name):
    """d ≈ v²/(2·a) with a = µ·g, µ the tyre model's peak at the static corner load."""
    r = results[name]
    v = load_vehicle(name).build()
    corner = v.mass_kg * GRAVITY_M_S2 / 4.0
    mu = float(v.tire.max_longitudinal_N(corner)) / corner
    predicted = V100**2 / (2.0 * mu * GRAVITY_M_S2)
    assert r.d_100_0_m == pytest.approx(predicted, rel=0.15)
    mean_decel = V100 / r.t_100_0_s
    assert r.d_100_0_m == pytest.approx(V100**2 / (2.0 * mean_decel), rel=0.15)


def test_stop_energy_balance_is_exact(results, neutral):
    """½·me·v0² = regeneration + discs + road load, step by step (engine declutched)."""
    r = results["thesis_neutral"]
    tr = r.braking_100_0
    dt = np.diff(tr.time_s)
    v_mean = 0.5 * (tr.speed_m_s[1:] + tr.speed_m_s[:-1])
    taken = np.sum(
        (tr.regen_power_W[1:] + tr.friction_brake_power_W[1:] + tr.road_load_N[1:] * v_mean) * dt
    )
    d = neutral.design
    me = (
        neutral.gearbox.effective_mass_factor_at_ratio(d.differential.ratio, 1.0) * neutral.mass_kg
    )  # (90)
    assert taken == pytest.approx(0.5 * me * V100**2, rel=1e-9)
    assert r.braking_energy_100_0_J + float(
        np.sum(tr.road_load_N[1:] * v_mean * dt)
    ) == pytest.approx(taken, rel=1e-9)
    # regeneration takes a real share, the discs the rest; both never negative
    assert 0.1 < r.regen_100_0_J / r.braking_energy_100_0_J < 0.6
    assert np.all(tr.regen_power_W >= 0.0) and np.all(tr.friction_brake_power_W >= -1e-9)


def test_braking_is_held_at_the_tyres_peak(results, neutral):
    """Full pedal far exceeds the grip: both axles at their peak force at their loads (4)(5)."""
    tr = results["thesis_neutral"].braking_100_0
    assert np.all(tr.limited[1:])
    # mean deceleration close to µ·g (drag adds, the concave µ(Fz) under load transfer removes)
    assert 9.5 < V100 / tr.time_s[-1] < 11.0


def test_powertrain_energy_audit_of_the_standing_start(results):
    for r in results.values():
        assert abs(r.audit_relative_error) < 1e-9


# --------------------------------------------------------------------------- trends


def test_heavier_car_is_slower(results):
    base = results["thesis_neutral"]
    heavy = run_performance_detailed(load_vehicle("thesis_neutral", **{"chassis.mass_kg": 1500.0}))
    assert heavy.t_0_100_s > base.t_0_100_s * 1.05
    assert heavy.t_40_120_s > base.t_40_120_s * 1.05
    assert heavy.d_0_100_m > base.d_0_100_m
    assert heavy.vmax_kmh <= base.vmax_kmh + 1e-9
    # the fit's friction falls with the load: a heavier car stops a little longer
    assert heavy.d_100_0_m > base.d_100_0_m
    assert heavy.max_grade_pct < base.max_grade_pct


def test_more_power_is_faster(results):
    base = results["thesis_neutral"]
    for override in ({"ice.displacement_cc": 2400.0}, {"etm.rotor_length_m": 0.5}):
        strong = run_performance_detailed(load_vehicle("thesis_neutral", **override))
        assert strong.t_0_100_s < base.t_0_100_s * 0.97, override
        assert strong.t_40_120_s < base.t_40_120_s * 0.97, override
        assert strong.vmax_kmh >= base.vmax_kmh - 1e-9, override


def test_slippery_road_is_traction_limited(results):
    """On µttg = 0.5 the rear tyres bind: m·a = 2·Dx(Wr(a)/2) − R − D with Wr of (5)."""
    base = results["thesis_neutral"]
    design = load_vehicle("thesis_neutral", **{"tire.road_friction": 0.5})
    wet = run_performance_detailed(design)
    assert wet.traction_limited_s > 0.5 * wet.t_0_100_s
    assert wet.t_0_100_s > base.t_0_100_s
    assert wet.d_100_0_m > 1.7 * base.d_100_0_m
    assert wet.grade_limit == "tyres" and wet.max_grade_pct < 0.6 * base.max_grade_pct
    v = design.build()
    tr = wet.standing_start
    ch = v.design.chassis
    i = int(np.flatnonzero(tr.limited)[len(np.flatnonzero(tr.limited)) // 2])
    a, speed = tr.accel_m_s2[i], tr.speed_m_s[i - 1]
    drag, _, lift, pitch = v.aero.forces(speed, 0.0)
    m, h, wb = v.mass_kg, ch.cg_height_m, ch.wheelbase_m
    rear_share = 1.0 - ch.front_weight_fraction
    wr = (
        m * GRAVITY_M_S2 * rear_share
        + m * a * h / wb
        + (-pitch + drag * h) / wb
        - lift * rear_share
    )  # (5)
    grip = 2.0 * float(v.tire.max_longitudinal_N(wr / 2.0))
    assert m * a + float(road_load_N(v, speed)) == pytest.approx(grip, rel=1e-6)
    assert tr.ground_force_N[i] == pytest.approx(grip, rel=1e-6)


def test_time_step_is_converged(neutral):
    coarse, _ = accelerate(neutral, 0.0, 100.0, dt_s=0.01)
    fine, _ = accelerate(neutral, 0.0, 100.0, dt_s=0.005)
    assert fine.time_s[-1] == pytest.approx(coarse.time_s[-1], rel=5e-3)
    assert fine.distance_m[-1] == pytest.approx(coarse.distance_m[-1], rel=5e-3)


def test_best_gear_is_not_slower_than_the_schedule(neutral):
    sched, _ = accelerate(neutral, 0.0, 100.0)
    best, _ = accelerate(neutral, 0.0, 100.0, gears="best")
    assert best.time_s[-1] <= sched.time_s[-1] * 1.001
    # the schedule shifts through the gears one by one
    assert list(np.unique(sched.gear)) == [1, 2, 3, 4, 5]


# --------------------------------------------------------------------------- top speed


def test_speed_limited_vmax_is_6000_rpm_in_top_gear(results, neutral):
    r = results["thesis_neutral"]
    d = neutral.design
    v_limit = (
        neutral.ice.max_speed_rad_s
        * neutral.wheel_radius_m
        / (d.differential.ratio * min(d.gearbox.ratios))
    )  # (50), (102)
    assert r.vmax_limit == "speed_limit"
    assert r.vmax_kmh == pytest.approx(v_limit / KMH, rel=1e-9)
    # just below the limit the full pedal still beats the road load in 6th
    below = 0.995 * v_limit
    assert float(tractive_force_N(neutral, below, 6)) > float(road_load_N(neutral, below))
    # the forward run gets there
    assert r.standing_start.speed_m_s.max() >= v_limit - 1.0 * KMH


def test_road_load_vmax_is_the_force_balance(results):
    r = results["thesis_eco"]
    v = load_vehicle("thesis_eco").build()
    assert r.vmax_limit == "road_load"
    vmax = r.vmax_kmh * KMH
    vmax_gear = int(
        v.gearbox.select_gear(1, v.design.differential.ratio * vmax / v.wheel_radius_m, 1.0, 0.0)
    )
    soc_end = float(r.standing_start.soc[-1])
    force = float(tractive_force_N(v, vmax, vmax_gear, soc=soc_end))
    assert force == pytest.approx(float(road_load_N(v, vmax)), rel=2e-3)
    assert r.standing_start.speed_m_s.max() >= vmax - 1.0 * KMH
    assert r.t_vmax_s > r.t_0_100_s and r.d_vmax_m > r.d_0_100_m


def test_tractive_force_is_the_powertrains_full_pedal(results, neutral):
    """The run's untraction-limited full-pedal axle force is (Ct,Max + Ce,Max)/Re (101)."""
    tr = results["thesis_neutral"].rolling_40_120
    i = 40
    assert not tr.limited[i]
    speed, gear, soc = tr.speed_m_s[i - 1], int(tr.gear[i]), float(tr.soc[i - 1])
    ct, ce, *_ = path_limits(neutral, gear, speed / neutral.wheel_radius_m, soc, 0.01)
    assert tr.axle_force_N[i] == pytest.approx(float(ct + ce) / neutral.wheel_radius_m, rel=1e-6)


def test_top_speed_vectorised_curves(neutral):
    speeds = np.linspace(5.0, 55.0, 11)[:, None]
    forces = tractive_force_N(neutral, speeds, np.arange(1, 7)[None, :])
    assert forces.shape == (11, 6)
    assert np.all(forces >= 0.0)
    # the envelope over the gears is far above the road load at low speed
    assert forces.max(axis=1)[0] > 5.0 * float(road_load_N(neutral, 5.0))
    vmax, limit, gear = top_speed(neutral, gears="best")
    assert limit == "speed_limit" and gear == 6 and vmax > 55.0


# --------------------------------------------------------------------------- gradeability


def test_gradeability_solves_105_and_110(neutral):
    g = gradeability(neutral)
    m_g = neutral.mass_kg * GRAVITY_M_S2
    phi = neutral.design.tire.rolling_resistance
    a = g["powertrain_rad"]
    # (105) with equality: Fx,r,1,Max = m·g·(sin α + ϕ·cos α)
    assert g["start_force_N"] == pytest.approx(m_g * (math.sin(a) + phi * math.cos(a)), rel=1e-9)
    # (108)(109) with equality at the tyre limit
    ch = neutral.design.chassis
    b_l, h_l = 1.0 - ch.front_weight_fraction, ch.cg_height_m / ch.wheelbase_m
    t = g["tyre_rad"]
    wr = m_g * (math.cos(t) * b_l + math.sin(t) * h_l)  # (109)
    mu = float(neutral.tire.max_longitudinal_N(wr / 2.0)) / (wr / 2.0)
    assert g["tyre_friction"] == pytest.approx(mu, rel=1e-9)
    assert mu * wr == pytest.approx(m_g * (math.sin(t) + phi * math.cos(t)), rel=1e-9)  # (108)
    assert g["max_rad"] == min(a, t)  # (111)
    assert g["max_pct"] == pytest.approx(100.0 * math.tan(min(a, t)))
    assert g["limit"] == ("powertrain" if a <= t else "tyres")


def test_gradeability_small_engine_is_powertrain_limited(results):
    eco = results["thesis_eco"]
    assert eco.grade_limit == "powertrain"
    assert eco.max_grade_pct == pytest.approx(eco.grade_powertrain_pct)
    assert eco.grade_powertrain_pct < eco.grade_tyre_pct


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "call,fragment",
    [
        (lambda: run_performance_detailed("thesis_neutral", gears="fast"), "gears"),
        (lambda: run_performance_detailed("thesis_neutral", dt_s=0.0), "dt_s"),
        (lambda: run_performance_detailed("thesis_neutral", dt_s=0.5), "dt_s"),
        (lambda: run_performance_detailed("thesis_neutral", dt_s=float("nan")), "dt_s"),
        (lambda: run_performance_detailed("thesis_neutral", top_speed_dt_s=-0.1), "top_speed_dt_s"),
        (lambda: accelerate("thesis_neutral", 0.0, 100.0, max_time_s=0.0), "max_time_s"),
        (lambda: brake_to_stop("thesis_neutral", dt_s=1.0), "dt_s"),
        (lambda: brake_to_stop("thesis_neutral", start_kmh=0.0), "start_kmh"),
        (lambda: accelerate("thesis_neutral", -5.0, 100.0), "start_kmh"),
        (lambda: accelerate("thesis_neutral", 100.0, 40.0), "stop_kmh"),
        (lambda: top_speed("thesis_neutral", resolution_m_s=0.0), "resolution_m_s"),
        (lambda: top_speed("thesis_neutral", gears="cvt"), "gears"),
        (lambda: run_performance("no_such_vehicle"), "unknown vehicle"),
    ],
)
def test_bad_input_raises_naming_the_parameter(call, fragment):
    with pytest.raises(ValueError, match=fragment):
        call()


# --------------------------------------------------------------------------- CLI


def _perf(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="hev-gym")
    add_perf_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["perf", *argv])
    return args.func(args)


def test_cli_json_has_exactly_the_keys(results, capsys):
    assert _perf(["thesis_neutral", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out) == list(PERFORMANCE_KEYS)
    assert out == pytest.approx(results["thesis_neutral"].as_dict())


def test_cli_table_shows_the_thesis_values(capsys):
    assert _perf(["thesis_eco"]) == 0
    out = capsys.readouterr().out
    assert "0-100 km/h" in out and "vmax" in out and "max grade" in out
    assert "T17" in out and f"{THESIS_RESULTS['thesis_eco']['t_0_100_s']:.2f}" in out
    assert _perf(["table12"]) == 0
    assert "thesis" not in capsys.readouterr().out.split("\n")[1]


def test_cli_set_override_changes_the_result(results, capsys):
    assert _perf(["thesis_neutral", "--json", "--set", "chassis.mass_kg=1500"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["t_0_100_s"] > results["thesis_neutral"].t_0_100_s


def test_cli_errors_raise_for_the_main_to_report():
    with pytest.raises(ValueError, match="unknown vehicle"):
        _perf(["no_such_vehicle"])
    with pytest.raises(SystemExit):
        _perf(["thesis_neutral", "--gears", "cvt"])


def test_json_object_turns_non_finite_into_null(results):
    r = results["table12"]
    import dataclasses

    slow = dataclasses.replace(r, t_40_120_s=math.inf, d_40_120_m=math.inf)
    obj = json_object(slow)
    assert obj["t_40_120_s"] is None and obj["d_40_120_m"] is None
    assert json.loads(json.dumps(obj)) == obj
    assert "inf" in format_performance(slow)
