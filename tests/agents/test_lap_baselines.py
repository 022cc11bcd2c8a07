"""Baseline policies on HEVLap-v0: A-ECMS, ECMS and rule-based share one evaluation loop."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hev_gym.agents.aecms import AECMSPolicy
from hev_gym.agents.ecms import ECMSPolicy, tune_ecms_for_task, tune_equivalence_factor
from hev_gym.agents.rule_based import RuleBasedPolicy, best_bsfc_torque_line

import hev_gym  # noqa: F401
from hev_gym.envs.evaluate import run_episode


def make(**kw):
    """One lap of the thesis task, split control, point chassis."""
    kw.setdefault("objective", "thesis")
    return gym.make("HEVLap-v0", chassis="point", control="split", **kw)


@pytest.mark.parametrize("policy", [AECMSPolicy, ECMSPolicy, RuleBasedPolicy])
def test_every_baseline_finishes_a_lap(policy):
    env = make()
    row, trace = run_episode(env, policy(env), seed=0)
    assert row["completed"], row["failure"]
    assert np.all(trace["soc"] >= 0.2 - 1e-9)


def tuned_ecms(env):
    s, _ = tune_ecms_for_task(lambda: make(objective="endurance"))
    return ECMSPolicy(env, s)


@pytest.mark.parametrize("policy", [AECMSPolicy, tuned_ecms, RuleBasedPolicy],
                         ids=["aecms", "ecms_tuned", "rule"])
def test_every_baseline_finishes_the_endurance_stint_inside_its_window(policy):
    env = make(objective="endurance")
    row, trace = run_episode(env, policy(env), seed=0)
    assert row["completed"], row["failure"]
    assert row["distance_m"] >= 19_000.0  # a 20-km stint: 22 laps of the reference track
    assert np.all(trace["soc"] >= env.unwrapped.soc_floor)


def test_ecms_equivalence_factor_moves_the_split():
    env = make()
    env.reset(seed=0)
    for _ in range(30):  # get rolling on the throttle
        env.step(np.array([0.5], dtype=np.float32))
    env.unwrapped.record.throttle = 0.2  # part load: the split is a real choice
    cheap = ECMSPolicy(env, s=0.05).predict(None)[0][0]
    dear = ECMSPolicy(env, s=50.0).predict(None)[0][0]
    assert cheap > dear


def test_ecms_rejects_bad_s_and_driver_control():
    env = make()
    with pytest.raises(ValueError, match="s="):
        ECMSPolicy(env, s=-1.0)
    with pytest.raises(ValueError, match="control"):
        ECMSPolicy(gym.make("HEVLap-v0", chassis="point", control="driver"))


def test_tuner_bisects_to_charge_sustaining():
    calls = []

    def soc_error(s):  # a monotone stand-in for an episode: ΔSOC = 0.02·(s − 2.7)
        calls.append(s)
        return 0.02 * (s - 2.7)

    s = tune_equivalence_factor(soc_error, 0.5, 8.0, tol=1e-3)
    assert abs(soc_error(s)) < 1e-3
    assert len(calls) < 30


def test_tuner_reports_a_bad_bracket():
    with pytest.raises(ValueError, match="bracket"):
        tune_equivalence_factor(lambda s: 0.1, 0.5, 8.0)


def test_rule_based_is_electric_at_low_demand_and_charges_when_low():
    env = make()
    env.reset(seed=0)
    pol = RuleBasedPolicy(env)
    inp = env.unwrapped.split_inputs()
    assert pol.split(**{**inp, "throttle_pedal": 0.01, "wheel_speed_rad_s": 20.0}) == 1.0
    # 20 rad/s in 1st gear: engine at ~3000 rpm, available
    low = pol.split(**{**inp, "gear": 1, "throttle_pedal": 0.05, "wheel_speed_rad_s": 20.0, "soc": 0.3})
    assert low < 1.0


def test_best_bsfc_line_is_inside_the_full_load_curve():
    env = make()
    eng = env.unwrapped.vehicle.ice
    w, t = best_bsfc_torque_line(eng)
    assert np.all(t > 0) and np.all(t <= eng.max_torque_Nm(w) + 1e-9)
