"""HEVCycle-v0: 1-D chassis, cycle follower, API conformance, physics invariants, bad input."""

from __future__ import annotations

import pickle
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from hev_gym.agents.aecms import AECMSPolicy

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.components.vehicle import load_vehicle
from hev_gym.core.constants import GRAVITY_M_S2
from hev_gym.envs.cycle import HEVCycleEnv, cycle_result_row
from hev_gym.sim import cycles
from hev_gym.sim.chassis.longitudinal import LongitudinalChassisDesign
from hev_gym.sim.cycle_driver import CycleFollowerDesign
from hev_gym.sim.cycles import MissingCycleDependencyError

T_60 = np.arange(0.0, 61.0)
V_60 = np.interp(T_60, [0, 5, 20, 35, 45, 55, 60], [0, 0, 15, 15, 8, 0, 0])
SHORT = (T_60, V_60)
"""A 60-s cycle (m/s): stand, accelerate to 54 km/h, cruise, two decelerations, stand."""


def make(**kw):
    kw.setdefault("cycle", SHORT)
    return gym.make("HEVCycle-v0", **kw)


def run_aecms(env):
    """Return (last info, trace of speeds, rewards, the infos' reward-term sums)."""
    pol = AECMSPolicy(env)
    obs, info = env.reset(seed=0)
    speeds, rewards, sums = [info["speed_kmh"]], [], []
    while True:
        a, _ = pol.predict(obs)
        obs, r, term, trunc, info = env.step(a)
        speeds.append(info["speed_kmh"])
        rewards.append(r)
        sums.append(sum(info["reward_terms"].values()))
        assert not trunc
        if term:
            return info, np.array(speeds), np.array(rewards), np.array(sums)


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("thesis_neutral").build()


@pytest.fixture(scope="module")
def udds_run():
    env = make(cycle="UDDS", control="split")
    info, speeds, rewards, sums = run_aecms(env)
    return env, info, speeds, rewards, sums


# ---------------------------------------------------------------- 1-D chassis


@pytest.fixture(scope="module")
def chassis(vehicle):
    return LongitudinalChassisDesign.from_vehicle(vehicle).build()


@pytest.mark.parametrize(
    "field, bad",
    [
        ("wheel_radius_m", 0.0),
        ("wheel_radius_m", float("nan")),
        ("rolling_resistance", -0.01),
        ("rolling_resistance", 0.5),
        ("drag_N_s2_m2", -1.0),
        ("lift_N_s2_m2", 50.0),
        ("diff_ratio", 0.0),
        ("gear_ratios", ()),
        ("gear_ratios", (3.0, -1.0)),
        ("gear_ratios", ("a",)),
        ("gravity_m_s2", 0.0),
    ],
)
def test_longitudinal_design_rejects_every_bad_value(field, bad):
    with pytest.raises(ValueError, match=field):
        LongitudinalChassisDesign(**{field: bad})


def test_effective_mass_is_eq_90_in_gear_and_etm_only_when_declutched(chassis, vehicle):
    d = vehicle.design
    i_diff, ratios = d.differential.ratio, d.gearbox.ratios
    for g, ig in enumerate(ratios, start=1):
        assert chassis.effective_mass_factor(g, True) == pytest.approx(
            1.04 + 0.0025 * (i_diff * ig) ** 2
        )
    assert chassis.effective_mass_factor(3, False) == pytest.approx(1.04 + 0.0025 * i_diff**2)
    m = chassis.effective_mass_kg(
        np.array([1500.0, 1500.0]), np.array([1, 6]), np.array([True, False])
    )
    assert m[0] > m[1] > 1500.0
    with pytest.raises(ValueError, match="gear"):
        chassis.effective_mass_factor(7)


def test_rolling_resistance_is_eq_9_with_the_loads_of_eq_2(chassis):
    d = chassis.design
    assert chassis.rolling_resistance_N(2000.0, 0.0) == pytest.approx(
        d.rolling_resistance * 2000.0 * GRAVITY_M_S2
    )
    # downforce (lift < 0) loads the wheels
    v = 30.0
    assert chassis.wheel_load_N(2000.0, v) == pytest.approx(
        2000.0 * GRAVITY_M_S2 - d.lift_N_s2_m2 * v * v
    )
    assert chassis.drag_N(v) == pytest.approx(d.drag_N_s2_m2 * v * v)


def test_steady_speed_when_drive_equals_road_load(chassis):
    m, v = 1800.0, 25.0
    f = chassis.road_load_N(m, v)
    st = chassis.step(v, f, 0.0, m, 1.1 * m, 0.1)
    assert float(st.speed_m_s) == pytest.approx(v, rel=1e-12)


def test_coast_down_without_drag_is_exactly_linear():
    ch = LongitudinalChassisDesign(drag_N_s2_m2=0.0, lift_N_s2_m2=0.0).build()
    m, me, dt = 1500.0, 1600.0, 0.1
    st = ch.step(10.0, 0.0, 0.0, m, me, dt)
    decel = ch.design.rolling_resistance * m * GRAVITY_M_S2 / me
    assert float(st.speed_m_s) == pytest.approx(10.0 - decel * dt, rel=1e-13)


def test_semi_implicit_drag_step(chassis):
    c = chassis.design.drag_N_s2_m2
    m, me, dt, v0, f = 1500.0, 1600.0, 0.5, 40.0, 800.0
    fr = chassis.rolling_resistance_N(m, v0)
    st = chassis.step(v0, f, 0.0, m, me, dt)
    assert float(st.speed_m_s) == pytest.approx(
        (me * v0 + dt * (f - fr)) / (me + dt * c * v0), rel=1e-14
    )


def test_each_step_balances_energy_exactly(chassis):
    rng = np.random.default_rng(4)
    n = 2000
    v0 = rng.uniform(0.0, 40.0, n) * (rng.random(n) > 0.1)
    drive = rng.uniform(-6000.0, 8000.0, n)
    brake = rng.uniform(0.0, 9000.0, n) * (rng.random(n) > 0.5)
    m = rng.uniform(1200.0, 2500.0, n)
    st = chassis.step(v0, drive, brake, m, 1.2 * m, 0.1)
    lhs = st.drive_J
    rhs = st.kinetic_change_J + st.brake_J + st.rolling_J + st.drag_J
    scale = (
        np.abs(st.drive_J)
        + st.brake_J
        + st.rolling_J
        + st.drag_J
        + np.abs(st.kinetic_change_J)
        + 1e-9
    )
    assert np.max(np.abs(lhs - rhs) / scale) < 1e-12
    assert np.all(st.speed_m_s >= 0.0)
    # momentum balance holds in the stopping steps too
    net = st.drive_force_N - st.brake_force_N - st.rolling_force_N - st.drag_force_N
    assert np.allclose(1.2 * m * (st.speed_m_s - v0), 0.1 * net, rtol=1e-10, atol=1e-6)
    assert np.any(st.stopped)


def test_braked_car_at_rest_stays_at_rest_and_braking_stops_at_zero(chassis):
    st = chassis.step(0.0, 0.0, 5000.0, 1500.0, 1600.0, 0.1)
    assert float(st.speed_m_s) == 0.0 and float(st.brake_J) == 0.0
    # a regenerating axle at rest does not drive the car backwards
    st = chassis.step(0.0, -3000.0, 0.0, 1500.0, 1600.0, 0.1)
    assert float(st.speed_m_s) == 0.0
    # a small push does not beat the rolling resistance (static friction)
    st = chassis.step(0.0, 10.0, 0.0, 1500.0, 1600.0, 0.1)
    assert float(st.speed_m_s) == 0.0
    st = chassis.step(0.3, 0.0, 20000.0, 1500.0, 1600.0, 0.1)
    assert float(st.speed_m_s) == 0.0 and bool(st.stopped)
    assert float(st.brake_force_N) < 20000.0
    with pytest.raises(ValueError, match="dt_s"):
        chassis.step(1.0, 0.0, 0.0, 1500.0, 1600.0, 0.0)


# ---------------------------------------------------------------- cycle follower


@pytest.mark.parametrize(
    "field, bad",
    [
        ("bandwidth_rad_s", 0.0),
        ("bandwidth_rad_s", float("inf")),
        ("damping_ratio", 0.0),
        ("damping_ratio", 10.0),
        ("integral_limit_m", -1.0),
        ("standstill_m_s", 2.0),
    ],
)
def test_follower_design_rejects_every_bad_value(field, bad):
    with pytest.raises(ValueError, match=field):
        CycleFollowerDesign(**{field: bad})


def test_follower_gains_and_build_check(chassis):
    d = CycleFollowerDesign(bandwidth_rad_s=0.5, damping_ratio=0.8)
    assert d.kp_per_s == pytest.approx(0.8) and d.ki_per_s2 == pytest.approx(0.25)
    with pytest.raises(ValueError, match="max_brake_torque_Nm"):
        d.build(chassis, 0.0)


def test_follower_feed_forward_throttle_and_brake(chassis):
    fol = CycleFollowerDesign().build(chassis, 9600.0)
    m, me, dt, v = 2000.0, 2200.0, 0.1, 10.0
    road = float(chassis.road_load_N(m, v))
    # on the trace: the pedal is the feed-forward force through the pedal's full scale
    p, i_next = fol.pedal(v, v, v + 0.1, 0.0, m, me, 5000.0, dt)
    expect = (me * 1.0 + road) * chassis.wheel_radius_m / 5000.0
    assert float(p) == pytest.approx(expect) and float(i_next) == 0.0
    # a hard deceleration needs the brake: negative pedal over the brake's full torque
    p, _ = fol.pedal(v, v, v - 0.3, 0.0, m, me, 5000.0, dt)
    expect = (me * -3.0 + road) * chassis.wheel_radius_m / 9600.0
    assert float(p) == pytest.approx(expect) and float(p) < 0.0
    # at rest on a standstill target: released, integral cleared
    p, i_next = fol.pedal(0.0, 0.0, 0.0, 1.5, m, me, 5000.0, dt)
    assert float(p) == 0.0 and float(i_next) == 0.0


def test_follower_anti_windup(chassis):
    fol = CycleFollowerDesign().build(chassis, 9600.0)
    # far below the trace with little torque: pedal saturated, integral frozen
    p, i_next = fol.pedal(5.0, 20.0, 20.0, 0.7, 2000.0, 2200.0, 100.0, 0.1)
    assert float(p) == 1.0 and float(i_next) == 0.7
    # not saturated: it integrates, but within the clamp
    p, i_next = fol.pedal(9.9, 10.0, 10.0, 1.99, 2000.0, 2200.0, 1e6, 0.1)
    assert float(p) < 1.0 and float(i_next) == pytest.approx(CycleFollowerDesign().integral_limit_m)


# ---------------------------------------------------------------- env API


@pytest.mark.parametrize("control", ["split", "driver", "full"])
def test_gymnasium_and_sb3_check_env_without_warnings(control):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = make(control=control)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)


def test_default_env_is_wltc_and_obs_names_match_the_space():
    env = gym.make("HEVCycle-v0")
    u = env.unwrapped
    assert u.cycle.name == "WLTC" and u.control == "split" and u.objective == "charge_sustaining"
    assert len(u.obs_names) == env.observation_space.shape[0] == 17 + 10
    assert u.obs_names[-1] == "target_speed_m_s_in_10s" and u.dt == 1.0
    no_preview = make(preview_s=0.0)
    assert no_preview.observation_space.shape == (17,)


def test_preview_observes_the_trace_ahead():
    env = make(preview_s=4.0)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step(np.zeros(1, dtype=np.float32))
    names = env.unwrapped.obs_names
    for dt in (1, 2, 3, 4):
        want = np.interp(5.0 + dt, T_60, V_60) / 50.0
        assert obs[names.index(f"target_speed_m_s_in_{dt}s")] == pytest.approx(want, rel=1e-6)
    assert obs[names.index("target_speed_m_s")] == pytest.approx(np.interp(5.0, T_60, V_60) / 50.0)


def test_the_follower_pedal_for_the_coming_step_is_observed():
    """The observation carries the pedal the follower will press over the coming step (the
    throttle A-ECMS splits), so a learned split sees what the baseline reads."""
    env = make(control="split")
    obs, _ = env.reset(seed=0)
    names = env.unwrapped.obs_names
    i = names.index("follower_pedal")
    seen = []
    for _ in range(20):
        coming = env.unwrapped.driver_pedal()
        assert obs[i] == pytest.approx(coming, abs=1e-6)  # float32 observation
        seen.append(coming)
        obs, *_ = env.step(np.array([0.3], dtype=np.float32))
    assert max(seen) > 0.05 and np.ptp(seen) > 0.05  # the pedal moves on this trace


def _rollout(env, n, seed=3):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(n):
        a = env.action_space.sample()
        obs, r, term, trunc, info = env.step(a)
        out.append(np.concatenate([obs, [r, info["soc"], info["fuel_g"], info["t_s"]]]))
        if term or trunc:
            obs, _ = env.reset()
    return np.concatenate([np.ravel(o) for o in out])


def test_seeded_determinism_two_instances_over_an_episode_and_a_reset():
    a = _rollout(make(control="full"), 70)
    b = _rollout(make(control="full"), 70)
    assert np.array_equal(a, b)


def test_pickle_round_trip_gives_the_same_episode():
    env = make(control="split").unwrapped
    clone = pickle.loads(pickle.dumps(env))
    assert np.array_equal(_rollout(env, 30), _rollout(clone, 30))


@pytest.mark.parametrize("objective", ["charge_sustaining", "soc_corrected", "thesis"])
def test_reward_is_sum_of_terms_and_ends_terminated_at_the_cycle_end(objective):
    env = make(objective=objective, control="split")
    info, speeds, rewards, sums = run_aecms(env)
    assert np.allclose(rewards, sums, rtol=0, atol=1e-12)
    assert info["t_s"] == pytest.approx(60.0, abs=1e-9)
    assert info["failure"] is None
    keys = {"fuel", "electric_equivalent", "tracking", "soc_terminal", "failure"}
    if objective == "thesis":
        keys = {"time", "energy", "tracking", "failure"}
    assert set(info["reward_terms"]) == keys
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1, dtype=np.float32))


def test_thesis_return_without_tracking_is_minus_fo():
    env = make(objective="thesis", alpha=1.0)
    pol = AECMSPolicy(env)
    obs, _ = env.reset(seed=0)
    total = 0.0
    while True:
        obs, r, term, _, info = env.step(pol.predict(obs)[0])
        total += r - info["reward_terms"]["tracking"]
        if term:
            break
    assert total == pytest.approx(-info["FO"], rel=1e-12)
    assert info["FO"] > 60.0


def test_soc_corrected_return_without_tracking_is_minus_the_soc_corrected_fuel():
    """Every step prices the electrochemical energy at 1/(η·LHV) and no terminal term is
    paid: the return is the SOC-corrected fuel of compare's formula, in grams (the battery's
    SOC moves with its electrochemical energy, so the two agree to rounding)."""
    from hev_gym.kernels.objective import soc_corrected_fuel_kg
    from hev_gym.sim.rewards import SOC_CORRECTION_EFFICIENCY

    env = make(objective="soc_corrected", control="split")
    obs, _ = env.reset(seed=0)
    total, ec_price = 0.0, 0.0
    while True:
        obs, r, term, _, info = env.step(np.array([-0.8], dtype=np.float32))  # charges
        total += r - info["reward_terms"]["tracking"]
        ec_price += info["reward_terms"]["electric_equivalent"]
        assert info["reward_terms"]["soc_terminal"] == 0.0  # exact: the term is not paid
        if term:
            break
    pack = float(env.unwrapped.design.battery.energy_J)
    corrected_g = 1000.0 * soc_corrected_fuel_kg(info["fuel_g"] / 1000.0, 0.6, info["soc"], pack,
                                                 SOC_CORRECTION_EFFICIENCY)
    assert info["soc"] > 0.6 + 1e-4 and ec_price > 1.0  # the engine charged: a credit
    assert -total == pytest.approx(corrected_g, rel=1e-9)
    charge = make(objective="charge_sustaining", control="split")
    obs, _ = charge.reset(seed=0)
    while True:
        obs, r, term, _, info_cs = charge.step(np.array([-0.8], dtype=np.float32))
        if term:
            break
    # same physics, different prices: the charge-sustaining run pays the terminal term
    assert info_cs["fuel_g"] == pytest.approx(info["fuel_g"], rel=1e-12)
    assert info_cs["reward_terms"]["soc_terminal"] < 0.0


def test_energy_audit_short_cycle_with_aecms():
    env = make(control="split")
    info, speeds, *_ = run_aecms(env)
    audit = info["energy_audit"]
    assert abs(audit["relative_error"]) < 2e-3
    assert abs(audit["powertrain_relative_error"]) < 1e-12
    assert abs(audit["chassis_relative_error"]) < 1e-12
    for k in (
        "loss_friction_brakes_J",
        "loss_rolling_J",
        "loss_drag_J",
        "loss_ice_J",
        "loss_etm_J",
    ):
        assert audit[k] > 0.0
    lhs = audit["fuel_J"] + audit["electrochemical_J"]
    rhs = audit["kinetic_change_J"] + audit["losses_J"]
    assert lhs == pytest.approx(rhs, rel=2e-3)
    assert speeds.min() >= 0.0


def test_udds_with_aecms_follows_the_trace_and_closes_the_energy_audit(udds_run):
    env, info, speeds, rewards, sums = udds_run
    u = env.unwrapped
    assert info["t_s"] == pytest.approx(u.cycle.duration_s, abs=1e-9)
    assert info["speed_rmse_kmh"] < 2.0
    assert abs(info["energy_audit"]["relative_error"]) < 2e-3
    assert speeds.min() >= 0.0
    assert info["distance_m"] == pytest.approx(u.cycle.distance_m, rel=5e-3)
    assert 0.55 < info["soc"] < 0.65  # A-ECMS sustains the charge around SOCref = 0.6
    assert info["fuel_g"] > 0.0
    assert np.allclose(rewards, sums, rtol=0, atol=1e-12)


def test_cycle_result_row_has_the_spec_keys(udds_run):
    env, info, *_ = udds_run
    row = cycle_result_row(env.unwrapped, info, wall_s=1.0)
    assert row == env.unwrapped.result_row(info, 1.0, 0.0)
    assert (
        row["cycle"] == "UDDS"
        and row["completed"]
        and "lap_time_s" not in row
        and "track" not in row
    )
    for key in (
        "policy",
        "vehicle",
        "failure",
        "distance_m",
        "fuel_g",
        "fuel_L_per_100km",
        "Et_MJ",
        "Ee_MJ",
        "energy_MJ",
        "regen_MJ",
        "soc_start",
        "soc_end",
        "FO",
        "alpha",
        "sim_s",
        "wall_s",
        "realtime_factor",
        "speed_rmse_kmh",
        "soc_corrected_fuel_L_per_100km",
        "wheel_positive_MJ",
    ):
        assert key in row
    assert 3.0 < row["fuel_L_per_100km"] < 20.0


def test_speed_never_negative_under_random_pedals_and_hard_braking():
    env = make(control="driver")
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    speeds = []
    for k in range(60):
        pedal = -1.0 if k % 7 < 3 else rng.uniform(-1.0, 1.0)
        _, _, term, _, info = env.step(np.array([pedal], dtype=np.float32))
        speeds.append(info["speed_kmh"])
        if term:
            break
    assert min(speeds) >= 0.0 and max(speeds) > 1.0


def test_driver_control_uses_aecms_inside_and_full_control_with_the_policy():
    env = make(control="driver")
    env.reset(seed=0)
    for _ in range(15):
        _, _, _, _, info = env.step(np.array([0.3], dtype=np.float32))
    assert info["speed_kmh"] > 5.0 and -1.0 <= info["split"] <= 1.0
    full = make(control="full")
    info, speeds, *_ = run_aecms(full)
    assert info["speed_rmse_kmh"] < 3.0 and speeds.max() > 45.0


def test_aecms_policy_refuses_driver_control():
    with pytest.raises(ValueError, match="driver"):
        AECMSPolicy(make(control="driver"))


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"control": "steer"}, "'steer'"),
        ({"objective": "speed"}, "'speed'"),
        ({"soc_init": 1.5}, "soc_init=1.5"),
        ({"dt": 0.15}, "dt=0.15"),
        ({"inner_dt": 0.0}, "inner_dt=0.0"),
        ({"inner_dt": 2.0, "dt": 2.0}, "inner_dt=2.0"),
        ({"preview_s": -1.0}, "preview_s=-1.0"),
        ({"preview_s": float("nan")}, "preview_s=nan"),
        ({"alpha": -1.0}, "alpha=-1.0"),
        ({"alpha": "1"}, "alpha='1'"),
        ({"render_mode": "ansi"}, "render_mode 'ansi'"),
        ({"cylce": "UDDS"}, "did you mean 'cycle'"),
        ({"cycle": "WLTX"}, "'WLTX'"),
        ({"vehicle": "thesis_neutrl"}, "thesis_neutral"),
    ],
)
def test_bad_kwargs_give_clear_errors(kwargs, fragment):
    kw = {"cycle": SHORT, **kwargs}
    with pytest.raises(ValueError, match=fragment.replace("(", r"\(").replace("[", r"\[")):
        HEVCycleEnv(**kw)


@pytest.mark.parametrize("bad", [[float("nan")], [float("inf")], [0.1, 0.2], [[0.1]], []])
def test_bad_actions_raise_and_lose_nothing(bad):
    env = make(control="split")
    env.reset(seed=0)
    env.step(np.array([0.5], dtype=np.float32))
    with pytest.raises(ValueError, match="action"):
        env.step(np.array(bad, dtype=np.float64))
    ref = make(control="split")
    ref.reset(seed=0)
    ref.step(np.array([0.5], dtype=np.float32))
    a = env.step(np.array([0.2], dtype=np.float32))
    b = ref.step(np.array([0.2], dtype=np.float32))
    assert np.array_equal(a[0], b[0]) and a[1] == b[1]


def test_nan_message_names_the_value():
    env = make(control="full")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="nan"):
        env.step(np.array([0.1, np.nan]))


def test_out_of_range_action_is_clipped():
    a, b = make(control="full"), make(control="full")
    a.reset(seed=0)
    b.reset(seed=0)
    for _ in range(8):
        oa, ra, *_ = a.step(np.array([4.0, -7.0]))
        ob, rb, *_ = b.step(np.array([1.0, -1.0]))
    assert np.array_equal(oa, ob) and ra == rb


def test_missing_cycle_package_says_what_to_install(monkeypatch, tmp_path):
    cycles._builtin_cycle.cache_clear()
    try:
        monkeypatch.setenv("HEV_GYM_CACHE", str(tmp_path))  # no trace on disk either
        monkeypatch.setitem(sys.modules, "fastsim", None)
        with pytest.raises(MissingCycleDependencyError, match="pip install fastsim"):
            HEVCycleEnv(cycle="UDDS")
    finally:
        monkeypatch.undo()
        cycles._builtin_cycle.cache_clear()


def test_csv_cycle_and_arrays_give_the_same_episode(tmp_path):
    cyc = cycles.load_cycle(SHORT)
    path = cyc.to_csv(tmp_path / "short.csv")
    a = _rollout(make(cycle=str(path)), 10)
    b = _rollout(make(cycle=SHORT), 10)
    assert np.allclose(a, b, rtol=1e-9, atol=1e-9)
