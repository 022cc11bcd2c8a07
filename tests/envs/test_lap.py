"""HEVLap-v0: API conformance, determinism, reward, rendering, failures, bad input."""

from __future__ import annotations

import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from hev_gym.agents.aecms import AECMSPolicy

import hev_gym  # noqa: F401 - registers the env ids
import hev_gym.sim.lap as lap_sim
from hev_gym.components.driver import SteeringController
from hev_gym.components.vehicle import BUNDLED_VEHICLES
from hev_gym.envs.evaluate import run_episode
from hev_gym.kernels.objective import FO_SCALE_S_PER_SQRT_J


def make(**kw):
    """HEVLap-v0 on the point chassis, one lap of the thesis task (the endurance task, the
    default, has its own tests in test_lap_tasks.py)."""
    kw.setdefault("chassis", "point")
    kw.setdefault("objective", "thesis")
    return gym.make("HEVLap-v0", **kw)


@pytest.mark.parametrize("chassis", ["point", "mujoco"])
@pytest.mark.parametrize("control", ["split", "driver", "full", "equivalence"])
def test_gymnasium_and_sb3_check_env_without_warnings(control, chassis):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = make(control=control, chassis=chassis)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)


def test_obs_names_match_the_space():
    env = make()
    assert len(env.unwrapped.obs_names) == env.observation_space.shape[0]


def _rollout(env, n, seed=3):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        out.append(np.concatenate([obs, [r, info["soc"], info["fuel_g"], info["t_s"]]]))
        if term or trunc:
            obs, _ = env.reset()
    return np.concatenate([np.ravel(o) for o in out])


@pytest.mark.parametrize("chassis", ["point", "mujoco"])
def test_seeded_determinism_two_instances_200_steps(chassis):
    a = _rollout(make(control="full", chassis=chassis), 200)
    b = _rollout(make(control="full", chassis=chassis), 200)
    assert np.array_equal(a, b)


def test_pickle_round_trip_gives_the_same_episode():
    env = make(control="split").unwrapped
    clone = pickle.loads(pickle.dumps(env))
    assert np.array_equal(_rollout(env, 50), _rollout(clone, 50))


def test_reward_is_sum_of_terms_and_thesis_return_is_minus_fo():
    env = make(control="split", alpha=1.0)
    pol = AECMSPolicy(env)
    obs, _ = env.reset(seed=0)
    total = 0.0
    while True:
        a, _ = pol.predict(obs)
        obs, r, term, trunc, info = env.step(a)
        assert r == pytest.approx(sum(info["reward_terms"].values()), abs=1e-12)
        total += r
        if term or trunc:
            break
    assert info["failure"] is None and "lap_time_s" in info
    e = info["Et_J"] + info["Ee_J"]
    fo = info["lap_time_s"] + FO_SCALE_S_PER_SQRT_J * math.sqrt(e)  # (120), αFO = 1
    assert total == pytest.approx(-fo, rel=1e-9)
    assert info["FO"] == pytest.approx(fo, rel=1e-9)


def test_rgb_array_returns_an_image():
    env = make(render_mode="rgb_array", chassis="mujoco")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.shape[0] > 100 and img.shape[1] > 100
    assert img.std() > 1.0  # not a blank frame
    env.close()


def test_top_down_fallback_image():
    from hev_gym.envs.render import top_down_frame

    env = make(render_mode="rgb_array")
    env.reset(seed=0)
    img = top_down_frame(env.unwrapped)
    assert img.dtype == np.uint8 and img.shape[2] == 3 and img.std() > 1.0


def test_mujoco_soak_20k_random_steps_no_nan_no_warning():
    env = make(control="full", chassis="mujoco", dt=0.02, inner_dt=0.02)
    env.reset(seed=11)
    env.action_space.seed(11)
    steps = 0
    resets = 0
    while steps < 20_000:
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        steps += 1
        assert np.all(np.isfinite(obs)) and math.isfinite(r)
        assert info["failure"] != "instability", f"step {steps}: {env.unwrapped.chassis.health()}"
        if term or trunc:
            env.reset()
            resets += 1
    assert env.unwrapped.chassis.health() is None


@pytest.mark.parametrize("chassis", ["point", "mujoco"])
@pytest.mark.parametrize("vehicle", BUNDLED_VEHICLES)
def test_every_bundled_vehicle_finishes_the_reference_lap(vehicle, chassis):
    env = make(vehicle=vehicle, chassis=chassis, control="split")
    row, trace = run_episode(env, AECMSPolicy(env), seed=0)
    assert row["completed"], row["failure"]
    assert 35.0 < row["lap_time_s"] < 90.0
    assert np.all(np.isfinite(trace["speed_kmh"]))
    assert row["fuel_g"] >= 0.0


def test_lap_ordering_of_part_iii():
    rows = {}
    for v in ("thesis_eco", "thesis_neutral", "thesis_sport"):
        env = make(vehicle=v, control="split")
        rows[v], _ = run_episode(env, AECMSPolicy(env), seed=0)
    t = {v: r["lap_time_s"] for v, r in rows.items()}
    e = {v: r["energy_MJ"] for v, r in rows.items()}
    assert t["thesis_sport"] < t["thesis_neutral"] < t["thesis_eco"]
    assert e["thesis_eco"] < e["thesis_neutral"] < e["thesis_sport"]


# -- failures, each from a scripted case -------------------------------------------------


def _run_until_done(env, action, max_steps=3000):
    env.reset(seed=0)
    for _ in range(max_steps):
        obs, r, term, trunc, info = env.step(np.asarray(action, dtype=np.float32))
        if term or trunc:
            return info, r
    raise AssertionError("episode did not end")


def test_failure_lane_departure(monkeypatch):
    env = make(control="split")
    env.unwrapped.steering.gains = SteeringController(2.78, 8.1, 0.075).gains.__class__(
        lateral_kp_m_per_m=0.0, lateral_ki_m_per_m_s=0.0, lateral_kd_m_s_per_m=0.0,
        heading_kp_m_per_rad=0.0, heading_kd_m_s_per_rad=0.0,
    )
    monkeypatch.setattr(env.unwrapped.steering, "wheelbase_m", 0.0)  # no feed-forward either
    info, r = _run_until_done(env, [1.0])
    assert info["failure"] == "lane_departure"
    assert "failure" in info["reward_terms"] and info["reward_terms"]["failure"] < 0


def test_failure_rack_limit():
    env = make(control="split", vehicle=hev_gym.load_vehicle("thesis_neutral", **{"chassis.rack_limit_m": 0.012}))
    info, _ = _run_until_done(env, [1.0])
    assert info["failure"] == "rack_limit"


def test_failure_etm_overtemp(monkeypatch):
    monkeypatch.setattr(lap_sim, "WINDING_LIMIT_C", 40.0)
    env = make(control="split")
    info, _ = _run_until_done(env, [1.0])
    assert info["failure"] == "etm_overtemp"


def test_failure_too_slow():
    env = make(control="driver")
    env.reset(seed=0)
    for _ in range(60):  # 6 s full throttle: well past 20 km/h
        _, _, term, _, info = env.step(np.array([1.0], dtype=np.float32))
        assert not term
    assert info["speed_kmh"] > 20.0
    info, _ = _run_until_done_from_here(env, [-1.0])
    assert info["failure"] == "too_slow"


def _run_until_done_from_here(env, action, max_steps=500):
    for _ in range(max_steps):
        _, r, term, trunc, info = env.step(np.asarray(action, dtype=np.float32))
        if term or trunc:
            return info, r
    raise AssertionError("episode did not end")


def test_failure_instability(monkeypatch):
    env = make(control="split")
    env.reset(seed=0)
    monkeypatch.setattr(env.unwrapped.chassis, "health", lambda: "nan")
    _, _, term, _, info = env.step(np.array([0.5], dtype=np.float32))
    assert term and info["failure"] == "instability"


def test_failure_fuel_empty():
    v = hev_gym.load_vehicle("thesis_neutral", **{"fuel_tank.initial_fill": 0.0005})
    env = make(control="split", vehicle=v)
    info, _ = _run_until_done(env, [0.0])  # all on the engine
    assert info["failure"] == "fuel_empty"


def test_failed_lap_is_worse_than_any_finisher_and_grows_as_distance_shrinks():
    from hev_gym.kernels.objective import failure_objective

    worst_finisher = 240.0 + FO_SCALE_S_PER_SQRT_J * math.sqrt(1e9)
    a = failure_objective(800.0, 900.0, 240.0, 1.0, 1e9)
    b = failure_objective(100.0, 900.0, 240.0, 1.0, 1e9)
    assert worst_finisher < a < b


# -- bad input ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs,fragment",
    [
        ({"control": "splitt"}, "did you mean 'split'"),
        ({"chassis": "mujoko"}, "did you mean 'mujoco'"),
        ({"objective": "thesys"}, "did you mean 'thesis'"),
        ({"laps": 0}, "laps"),
        ({"alpha": -1.0}, "alpha"),
        ({"dt": 0.03}, "dt=0.03"),
        ({"soc_init": 1.5}, "soc_init"),
        ({"track": "no_such_track"}, "reference"),
        ({"vehicle": "no_such_vehicle"}, "thesis_neutral"),
    ],
)
def test_bad_kwargs_give_clear_errors(kwargs, fragment):
    with pytest.raises(ValueError, match=fragment):
        make(**kwargs)


@pytest.mark.parametrize("bad", [[np.nan], [np.inf], [0.1, 0.2], [[0.1]]])
def test_bad_actions_raise_and_lose_nothing(bad):
    env = make(control="split")
    env.reset(seed=0)
    env.step(np.array([0.5], dtype=np.float32))
    before = (env.unwrapped.t_s, env.unwrapped.powertrain.state.soc)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array(bad, dtype=np.float64))
    assert (env.unwrapped.t_s, env.unwrapped.powertrain.state.soc) == before
    env.step(np.array([0.5], dtype=np.float32))  # still usable


def test_out_of_range_action_is_clipped():
    a = make(control="split")
    b = make(control="split")
    a.reset(seed=0)
    b.reset(seed=0)
    oa = a.step(np.array([5.0], dtype=np.float32))[0]
    ob = b.step(np.array([1.0], dtype=np.float32))[0]
    assert np.array_equal(oa, ob)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_procedural_tracks_run(seed):
    env = make(track=f"random:{seed}", control="split")
    obs, _ = env.reset(seed=0)
    for _ in range(30):
        obs, r, term, trunc, info = env.step(np.array([0.5], dtype=np.float32))
        assert np.all(np.isfinite(obs))
        if term or trunc:
            break


def test_time_limit_scores_like_a_failure():
    env = make(control="driver", max_time_s=5.0, alpha=100.0)
    env.reset(seed=0)
    total = 0.0
    while True:
        _, r, term, trunc, info = env.step(np.array([0.0], dtype=np.float32))  # never moves
        total += r
        if term or trunc:
            break
    assert trunc and not term
    assert "failure" in info["reward_terms"]
    finisher_bound = 5.0 + 100.0 * FO_SCALE_S_PER_SQRT_J * math.sqrt(env.unwrapped.energy_cap_J)
    assert -total > finisher_bound
    assert info["FO"] == pytest.approx(-total)


def test_the_drivers_pedal_for_the_coming_inner_step_is_observed():
    """The observation carries the pedal the thesis driver presses in the coming inner step
    (what A-ECMS in ``full`` control splits at): with one inner step per env step it is the
    pedal the next step applies."""
    env = make(control="split", objective="endurance", dt=0.02, inner_dt=0.02)
    obs, _ = env.reset(seed=0)
    i = env.unwrapped.obs_names.index("driver_pedal")
    seen = []
    for _ in range(400):
        coming = float(obs[i])
        obs, _, term, trunc, info = env.step(np.array([0.3], dtype=np.float32))
        applied = info["throttle_pedal"] if info["brake_pedal"] <= 0.0 else -info["brake_pedal"]
        assert coming == pytest.approx(applied, abs=1e-6)  # float32 observation
        seen.append(applied)
        assert not (term or trunc)
    assert max(seen) > 0.05 and np.ptp(seen) > 0.05  # the pedal moves


def test_reading_the_coming_pedal_does_not_advance_the_driver():
    """``coming_pedal()`` reads a copy of the driver's state: reading it any number of times
    leaves the episode bit-identical (bit-identity is the point: nothing may change)."""
    def episode(extra_reads):
        env = make(control="split", objective="endurance", laps=1)
        obs, _ = env.reset(seed=0)
        out = []
        for _ in range(300):
            for _ in range(extra_reads):
                env.unwrapped.sim.coming_pedal()
            obs, r, *_ = env.step(np.array([0.2], dtype=np.float32))
            out.append(np.concatenate([obs, [r]]))
        return np.concatenate(out)

    assert np.array_equal(episode(0), episode(3))


def _equivalence_vs_split(a):
    """Return the (equivalence env, split env) step rows of one endurance lap: the first
    driven by the constant action ``a``, the second by the ECMS split at s = 2.5·4^a."""
    from hev_gym.sim.config import equivalence_factor_from_action

    s = equivalence_factor_from_action(a)
    rows = []
    for control in ("equivalence", "split"):
        env = make(control=control, objective="endurance", laps=1)
        obs, _ = env.reset(seed=0)
        out, done = [], False
        while not done:
            act = (np.array([a]) if control == "equivalence"
                   else np.array([env.unwrapped.ecms_split(s)]))  # float64: nothing rounded
            obs, r, term, trunc, info = env.step(act)
            done = term or trunc
            out.append(np.concatenate([obs, [r, info["split"], info["soc"]]]))
        rows.append(np.array(out))
    return rows


def test_equivalence_control_splits_as_ecms_at_the_s_it_sets():
    """``control="equivalence"``: the action a sets s = 2.5·4^a and the env splits by the
    ECMS minimisation (22) at it, the same computation as a split env driven by
    ``ecms_split(s)`` (bit-identity is the point: one code path)."""
    from hev_gym.sim.config import equivalence_factor_from_action

    assert equivalence_factor_from_action(-1.0) == pytest.approx(0.625)
    assert equivalence_factor_from_action(0.0) == pytest.approx(2.5)
    assert equivalence_factor_from_action(1.0) == pytest.approx(10.0)
    eq, split = _equivalence_vs_split(0.3)
    assert np.array_equal(eq, split)
    cheap, _ = _equivalence_vs_split(-0.5)
    assert cheap[-1, -1] < eq[-1, -1] - 0.002  # cheaper electricity: a lower final SOC
    assert np.ptp(eq[:, -2]) > 0.5  # the split moves with the demand


def test_equivalence_control_is_a_lap_mode_with_clear_errors():
    env = make(control="equivalence")
    env.reset(seed=0)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="equivalence factor"):
            env.unwrapped.ecms_split(bad)
    with pytest.raises(ValueError, match="equivalence"):  # the cycle has no such mode
        gym.make("HEVCycle-v0", control="equivalence")
    with pytest.raises(ValueError, match="drives the split"):
        AECMSPolicy(env)
