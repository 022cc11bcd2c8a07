"""evaluate_candidate: the simulator + evaluator of one candidate, failures scored, never raised."""

from __future__ import annotations

import math
import pickle

import pytest

from hev_gym.components.vehicle import VehicleDesign
from hev_gym.design.evaluate import (
    RESULT_KEYS,
    SIMULATION_ERROR,
    UNBUILDABLE,
    evaluate_candidate,
    unbuildable_objective,
)
from hev_gym.kernels.objective import failure_objective

BORE_BLOCKED = {"etm.outer_stator_radius_m": 0.12, "etm.inner_rotor_radius_m": 0.09}
"""Rir + ePM + eag = 0.09 + 0.03 + 0.002 ≥ Ros = 0.12: the ETM geometry check fails."""


def test_unbuildable_candidate_is_a_scored_failure():
    r = evaluate_candidate("thesis_neutral", BORE_BLOCKED, alpha=1.0, chassis="point")
    assert set(r) == set(RESULT_KEYS)
    assert r["failure"] == UNBUILDABLE and r["completed"] is False
    assert r["lap_time_s"] is None and r["energy_MJ"] is None and r["distance_m"] == 0.0
    assert "etm.outer_stator_radius_m" in r["error"]
    assert math.isfinite(r["FO"]) and r["FO"] == unbuildable_objective("thesis_neutral", 1.0)
    # worse than a lap that failed half-way with the same vehicle limits (Part II §3.5)
    half = failure_objective(450.0, 900.0, 240.0, 1.0, 1.0e9)
    assert r["FO"] > half
    again = evaluate_candidate("thesis_neutral", BORE_BLOCKED, alpha=1.0, chassis="point")
    assert {k: v for k, v in again.items() if k != "wall_s"} == {k: v for k, v in r.items() if k != "wall_s"}


def test_a_build_that_raises_is_a_scored_failure(monkeypatch):
    def broken(self):
        raise ValueError("etm: the temperature fixed point diverged")

    monkeypatch.setattr(VehicleDesign, "build", broken)
    r = evaluate_candidate("thesis_neutral", {"etm.wire_section_mm2": 11.0}, alpha=1.0)
    assert r["failure"] == UNBUILDABLE and "diverged" in r["error"]


def test_a_rollout_error_is_a_scored_failure(monkeypatch):
    import hev_gym.envs.evaluate

    def blows_up(env, policy, seed=0):
        env.reset(seed=seed)
        raise FloatingPointError("overflow in the tyre model")

    monkeypatch.setattr(hev_gym.envs.evaluate, "run_episode", blows_up)
    r = evaluate_candidate("thesis_neutral", {}, alpha=1.0)
    assert r["failure"] == SIMULATION_ERROR and "FloatingPointError" in r["error"]
    assert math.isfinite(r["FO"]) and r["completed"] is False


def test_bad_loop_arguments_raise():
    with pytest.raises(ValueError, match="policy"):
        evaluate_candidate("thesis_neutral", {}, 1.0, policy="greedy")
    with pytest.raises(ValueError, match="chassis"):
        evaluate_candidate("thesis_neutral", {}, 1.0, chassis="robotran")
    with pytest.raises(ValueError, match="alpha"):
        evaluate_candidate("thesis_neutral", {}, -1.0)
    with pytest.raises(ValueError, match="vehicle"):
        evaluate_candidate("thesis_nuetral", {}, 1.0)


def test_evaluate_candidate_is_a_picklable_function():
    f = pickle.loads(pickle.dumps(evaluate_candidate))
    assert f is evaluate_candidate


def test_unbuildable_penalty_uses_the_envs_limits():
    from hev_gym.components.vehicle import load_vehicle
    from hev_gym.core.constants import GASOLINE_LHV_J_KG
    from hev_gym.design.evaluate import LAP_TIME_LIMIT_S, make_lap_env

    env = make_lap_env(load_vehicle("thesis_neutral"), 1.0, "point", "reference").unwrapped
    assert env.max_time_s == LAP_TIME_LIMIT_S
    d = load_vehicle("thesis_neutral")
    assert env.energy_cap_J == pytest.approx(d.fuel_tank.initial_mass_kg * GASOLINE_LHV_J_KG + d.battery.energy_J)
    assert unbuildable_objective(d, 1.0) == failure_objective(0.0, env.total_distance_m, env.max_time_s, 1.0,
                                                              env.energy_cap_J)


def test_a_finished_lap_scores_fo_120():
    from hev_gym.kernels.objective import FO_SCALE_S_PER_SQRT_J

    r = evaluate_candidate("thesis_neutral", {"gearbox.min_shift_rpm": 2000.0}, alpha=10.0, policy="rule")
    assert r["completed"] and r["failure"] is None and r["error"] is None
    expected = r["lap_time_s"] + 10.0 * FO_SCALE_S_PER_SQRT_J * math.sqrt(max(r["energy_MJ"] * 1e6, 0.0))
    assert r["FO"] == pytest.approx(expected, rel=1e-12)
    assert r["distance_m"] >= 900.0 - 1.0


def test_a_model_that_cannot_be_loaded_is_an_error_not_a_failure(tmp_path):
    bad = tmp_path / "model.zip"
    bad.write_bytes(b"not a model")
    with pytest.raises((ValueError, ImportError)):
        evaluate_candidate("thesis_neutral", {}, alpha=1.0, policy=str(bad))
