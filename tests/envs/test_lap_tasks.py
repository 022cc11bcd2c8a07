"""HEVLap-v0's tasks (SPEC §3.1): the endurance stint (the default), the thesis lap, the
racing driver's reports, and the non-degeneracy of the default task."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from hev_gym.agents.aecms import AECMSPolicy
from hev_gym.agents.constant import SWEEP, ConstantSplitPolicy
from hev_gym.agents.dp import DPPolicy, solve_lap_dp

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.components.vehicle import load_vehicle
from hev_gym.core.constants import GASOLINE_LHV_J_KG
from hev_gym.envs.evaluate import run_episode
from hev_gym.sim import lap as lap_module
from hev_gym.sim.rewards import CHARGE_SUSTAINING_S


def episode_return(env, policy) -> tuple[float, dict]:
    obs, info = env.reset(seed=0)
    total = 0.0
    while True:
        a, _ = policy.predict(obs)
        obs, r, term, trunc, info = env.step(a)
        assert r == pytest.approx(sum(info["reward_terms"].values()), abs=1e-12)
        total += r
        if term or trunc:
            return total, info


def test_the_default_is_the_endurance_stint():
    u = gym.make("HEVLap-v0").unwrapped
    # exact: constants and design values as written, nothing derived
    assert u.objective == "endurance" and lap_module.ENDURANCE_STINT_KM == 20.0
    assert u.laps == 22 == round(20_000.0 / u.track.length_m)  # the 900-m reference track
    assert u.design.driver.kmax == lap_module.ENDURANCE_KMAX
    assert u.design.driver.pace_kmh == lap_module.ENDURANCE_PACE_KMH
    assert u.design.psd.kp == lap_module.ENDURANCE_PSD_KP
    assert u.soc_floor == pytest.approx(u.soc_init - lap_module.ENDURANCE_SOC_WINDOW)
    thesis = gym.make("HEVLap-v0", objective="thesis").unwrapped
    assert thesis.laps == 1 and thesis.soc_floor < 0 and thesis.design.driver.kmax == 1.0  # as written
    assert math.isinf(thesis.design.driver.pace_kmh)


@pytest.mark.parametrize("objective", ["endurance", "thesis", "charge_sustaining"])
@pytest.mark.parametrize("chassis", ["point", "mujoco"])
def test_every_task_passes_gymnasium_and_sb3_check_env(objective, chassis):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make("HEVLap-v0", objective=objective, chassis=chassis)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)


@pytest.mark.parametrize("objective", ["endurance", "thesis", "charge_sustaining"])
def test_every_task_is_deterministic_under_a_seed(objective):
    def rollout():
        env = gym.make("HEVLap-v0", objective=objective, chassis="point", control="full")
        obs, _ = env.reset(seed=5)
        env.action_space.seed(5)
        out = [obs]
        for _ in range(300):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            out.append(np.concatenate([obs, [r, info["soc"], info["fuel_g"]]]))
            if term or trunc:
                break
        return np.concatenate(out)

    assert np.array_equal(rollout(), rollout())  # bit identity is the point


def test_the_endurance_return_is_fuel_plus_priced_electric_energy():
    env = gym.make("HEVLap-v0", chassis="point")
    total, info = episode_return(env, ConstantSplitPolicy(env, 0.0))
    assert info["failure"] is None and "lap_time_s" in info
    assert info["distance_m"] >= env.unwrapped.total_distance_m
    grams = info["fuel_g"] + CHARGE_SUSTAINING_S * info["Ee_J"] / GASOLINE_LHV_J_KG * 1000.0
    assert total == pytest.approx(-grams, rel=1e-9)


def test_the_soc_floor_ends_the_stint_below_every_finisher():
    env = gym.make("HEVLap-v0", chassis="point")
    drained, info = episode_return(env, ConstantSplitPolicy(env, 1.0))  # all electric
    assert info["failure"] == "soc_floor"
    assert info["soc"] == pytest.approx(env.unwrapped.soc_floor, abs=1e-4)
    assert info["distance_m"] < env.unwrapped.total_distance_m
    finished, _ = episode_return(env, ConstantSplitPolicy(env, -1.0))  # the worst finisher here
    assert drained < finished


def test_the_pace_cap_holds_on_the_stint():
    env = gym.make("HEVLap-v0", chassis="point", pace_kmh=50.0, laps=2)
    _, trace = run_episode(env, AECMSPolicy(env), seed=0)
    assert trace["speed_kmh"].max() < 50.0 + 1.0
    with pytest.raises(ValueError, match="pace_kmh"):
        gym.make("HEVLap-v0", pace_kmh=-5.0)


TRACKS = ["reference", "random:1001", "random:1002", "random:1003"]


@pytest.mark.parametrize("track", TRACKS)
def test_the_default_task_is_not_degenerate(track):
    """SPEC §3.1: the DP has the best return of all baselines, the best constant split costs
    ≥ 3 % more than the DP, and A-ECMS beats the best constant (point chassis)."""
    kw = dict(chassis="point", track=track)
    env = gym.make("HEVLap-v0", **kw)
    dp, dp_info = episode_return(env, DPPolicy(env, solve_lap_dp(kw)))
    aecms, _ = episode_return(env, AECMSPolicy(env))
    consts = {u: episode_return(env, ConstantSplitPolicy(env, u))[0] for u in SWEEP}
    best_const = max(consts.values())
    assert dp_info["failure"] is None
    assert dp > aecms and dp > best_const
    assert -best_const >= 1.03 * -dp, (dp, consts)
    assert aecms > best_const, (aecms, consts)


def lap_time(**design) -> float:
    d = load_vehicle("thesis_neutral", **design)
    env = gym.make("HEVLap-v0", chassis="point", objective="thesis", vehicle=d)
    row, _ = run_episode(env, AECMSPolicy(env), seed=0)
    assert row["completed"], row["failure"]
    return row["lap_time_s"]


def test_kv_moves_the_lap_time():
    times = [lap_time(**{"driver.kv_per_s": kv}) for kv in (0.5, 1.0, 2.0)]
    assert times[0] > times[1] > times[2], times


def test_the_driver_races_without_chatter():
    env = gym.make("HEVLap-v0", chassis="point", objective="thesis", dt=0.02)
    row, trace = run_episode(env, AECMSPolicy(env), seed=0)
    assert row["completed"]
    # the reference track has 8 turns: about one throttle→brake→throttle cycle each
    assert 0.0 < row["braking_time_fraction"] < 0.45
    assert 0 < row["pedal_reversals"] <= 20
    kb = trace["brake_pedal"]
    nz = np.sign(trace["throttle_pedal"] - kb)
    nz = nz[nz != 0]
    assert row["pedal_reversals"] == int(np.sum(nz[1:] != nz[:-1]))  # the step trace agrees
    # decisive: braking reaches the grip cap kb·Fb,max = Flong,MAX, and stays there a while
    u = env.unwrapped
    cap = u.pedal.grip_force_N / u.pedal.max_brake_force_N
    assert kb.max() == pytest.approx(cap, rel=1e-9)
    assert np.mean(kb[kb > 0] >= 0.9 * cap) > 0.2


def test_the_charge_sustaining_return_prices_fuel_electric_energy_and_the_soc_deviation():
    env = gym.make("HEVLap-v0", chassis="point", objective="charge_sustaining")
    total, info = episode_return(env, ConstantSplitPolicy(env, 0.0))
    u = env.unwrapped
    assert info["failure"] is None and "lap_time_s" in info
    per_g = 1000.0 / GASOLINE_LHV_J_KG
    grams = (info["fuel_g"] + CHARGE_SUSTAINING_S * info["Ee_J"] * per_g
             + 10.0 * abs(info["soc"] - u.soc_init) * u.design.battery.energy_J * per_g)
    assert total == pytest.approx(-grams, rel=1e-9)
    assert info["reward_terms"]["soc_terminal"] < 0.0
