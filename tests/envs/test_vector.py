"""HEVCycle-v0 vector env: make_vec entry point, equality with single envs, autoreset modes."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from hev_gym.agents.aecms import AECMSPolicy

import hev_gym  # noqa: F401 - registers the env ids
import hev_gym.sim.cycle as cycle_module
from hev_gym.envs.vector import HEVCycleVectorEnv

T_60 = np.arange(0.0, 61.0)
V_60 = np.interp(T_60, [0, 5, 20, 35, 45, 55, 60], [0, 0, 15, 15, 8, 0, 0])
SHORT = (T_60, V_60)
T_12 = np.arange(0.0, 13.0)
V_12 = np.interp(T_12, [0, 1, 7, 12], [0, 0, 9, 0])
TINY = (T_12, V_12)
"""A 12-s cycle for the autoreset tests."""


def make_vec(n, **kw):
    kw.setdefault("cycle", SHORT)
    return gym.make_vec("HEVCycle-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw)


def make_single(**kw):
    kw.setdefault("cycle", SHORT)
    return gym.make("HEVCycle-v0", **kw)


def test_make_vec_builds_the_numpy_batch_with_batched_spaces():
    venv = make_vec(3, control="full")
    assert isinstance(venv, HEVCycleVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert venv.num_envs == 3
    assert venv.action_space.shape == (3, 2) and venv.single_action_space.shape == (2,)
    n_obs = len(venv.obs_names)
    assert venv.observation_space.shape == (3, n_obs)
    obs, info = venv.reset(seed=0)
    assert obs.shape == (3, n_obs) and obs.dtype == np.float32
    assert venv.observation_space.contains(obs)
    assert info["t_s"].shape == (3,) and info["_t_s"].all()


def _actions(rng, control, n_steps, n):
    n_act = 2 if control == "full" else 1
    a = rng.uniform(-1.0, 1.0, (n_steps, n, n_act)).astype(np.float32)
    if control in ("driver", "full"):
        a[:, :, 0] = rng.uniform(-0.3, 0.6, (n_steps, n))  # drive somewhere
    return a


def _compare(control, cycle, n_steps, n=4):
    """Step a vector env and n single envs with the same per-env actions; return the max
    difference of obs and rewards and the vector env's terminations."""
    rng = np.random.default_rng(11)
    acts = _actions(rng, control, n_steps, n)
    venv = make_vec(n, control=control, cycle=cycle)
    singles = [make_single(control=control, cycle=cycle) for _ in range(n)]
    obs, _ = venv.reset(seed=5)
    ref = np.stack([s.reset(seed=100 + i)[0] for i, s in enumerate(singles)])
    worst = float(np.max(np.abs(obs - ref)))
    ended = np.zeros(n, dtype=bool)
    terms = []
    for k in range(n_steps):
        obs, rew, term, trunc, info = venv.step(acts[k])
        terms.append(term.copy())
        for i, s in enumerate(singles):
            if ended[i]:  # next-step autoreset: the vector env ignores this action
                o, r, t = s.reset()[0], 0.0, False
            else:
                o, r, t, tr, si = s.step(acts[k, i])
                assert info["soc"][i] == pytest.approx(si["soc"], abs=1e-12)
            assert bool(term[i]) == t and not trunc[i]
            worst = max(worst, float(np.max(np.abs(obs[i] - o))), abs(float(rew[i]) - r))
            ended[i] = t
    return worst, np.array(terms)


def test_vector_equals_four_single_envs_over_a_full_cycle_and_the_autoreset():
    worst, terms = _compare("full", SHORT, 62)
    assert worst <= 1e-9
    assert terms[59].all() and not terms[60].any()  # ends at 60 s, reset on the next step


@pytest.mark.parametrize("control", ["split", "driver"])
def test_vector_equals_single_envs_in_every_control_mode(control):
    worst, terms = _compare(control, TINY, 14, n=3)
    assert worst <= 1e-9
    assert terms[11].all()


def test_vector_with_aecms_policy_matches_singles_and_closes_the_audit():
    venv = make_vec(2, control="split")
    single = make_single(control="split")
    pol_v, pol_s = AECMSPolicy(venv), AECMSPolicy(single)
    obs_v, _ = venv.reset(seed=0)
    obs_s, _ = single.reset(seed=0)
    while True:
        a_v, _ = pol_v.predict(obs_v)
        a_s, _ = pol_s.predict(obs_s)
        assert a_v.shape == (2, 1) and a_s.shape == (1,)
        assert np.array_equal(a_v[0], a_s) and np.array_equal(a_v[1], a_s)
        obs_v, r_v, term_v, _, info_v = venv.step(a_v)
        obs_s, r_s, term_s, _, info_s = single.step(a_s)
        assert np.array_equal(obs_v[0], obs_s) and r_v[0] == r_s
        if term_s:
            break
    assert term_v.all() and info_v["_energy_audit"].all()
    rel = info_v["energy_audit"]["relative_error"]
    assert np.all(np.abs(rel) < 2e-3)
    assert rel[0] == info_s["energy_audit"]["relative_error"]


def test_aecms_policy_full_control_on_a_vector_env():
    venv = make_vec(3, control="full")
    pol = AECMSPolicy(venv)
    obs, _ = venv.reset(seed=0)
    for _ in range(10):
        a, _ = pol.predict(obs)
        assert a.shape == (3, 2) and a.dtype == np.float32
        obs, *_ = venv.step(a)
    assert np.all(obs[:, 0] > 0.0)


def test_step_is_batched_not_a_loop_over_envs():
    for n in (2, 16):
        venv = make_vec(n, control="driver")
        venv.reset(seed=0)
        batch = venv.unwrapped.batch
        calls = []
        real = cycle_module._cycle_step_parallel if n >= batch.PARALLEL_FROM else cycle_module._cycle_step

        def counting(*args, _real=real, _calls=calls, **kwargs):
            _calls.append(args[2].shape[0])  # the state matrix: every car at once
            return _real(*args, **kwargs)

        batch._step_kernel = counting
        venv.step(np.full((n, 1), 0.2, dtype=np.float32))
        # one kernel call per env step for the whole batch, whatever N
        assert calls == [n]


def test_same_step_autoreset_returns_final_obs_and_reset_obs():
    venv = make_vec(2, cycle=TINY, autoreset_mode="SameStep")
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs0, _ = venv.reset(seed=0)
    a = np.zeros((2, 1), dtype=np.float32)
    for _ in range(12):
        obs, rew, term, trunc, info = venv.step(a)
    assert term.all()
    assert info["_final_obs"].all() and info["final_obs"][0].shape == obs0[0].shape
    assert np.array_equal(obs, obs0)  # already reset in the same step
    assert info["final_info"]["t_s"][0] == pytest.approx(12.0)
    assert info["final_info"]["_energy_audit"].all()
    assert info["t_s"][0] == 0.0
    obs, rew, term, _, info = venv.step(a)  # the next step runs the new episode
    assert not term.any() and info["t_s"][0] == pytest.approx(1.0)


def test_disabled_autoreset_needs_reset_mask():
    venv = make_vec(2, cycle=TINY, autoreset_mode=AutoresetMode.DISABLED)
    venv.reset(seed=0)
    a = np.zeros((2, 1), dtype=np.float32)
    for _ in range(12):
        _, _, term, _, _ = venv.step(a)
    assert term.all()
    with pytest.raises(RuntimeError, match="reset_mask"):
        venv.step(a)
    obs, info = venv.reset(options={"reset_mask": np.array([True, False])})
    assert info["t_s"][0] == 0.0 and info["t_s"][1] == pytest.approx(12.0)
    with pytest.raises(RuntimeError, match=r"\[1\]"):
        venv.step(a)
    venv.reset(options={"reset_mask": np.array([False, True])})
    _, _, term, _, _ = venv.step(a)
    assert not term.any()


def test_vector_is_deterministic_and_pickles():
    def roll(venv):
        obs, _ = venv.reset(seed=2)
        out = [obs.ravel()]
        rng = np.random.default_rng(0)
        for _ in range(15):
            obs, r, *_ = venv.step(rng.uniform(-1, 1, (3, 2)).astype(np.float32))
            out += [obs.ravel(), r]
        return np.concatenate(out)

    a = make_vec(3, control="full")
    b = make_vec(3, control="full")
    clone = pickle.loads(pickle.dumps(a.unwrapped))
    ra = roll(a)
    assert np.array_equal(ra, roll(b)) and np.array_equal(ra, roll(clone))


@pytest.mark.parametrize(
    "bad, fragment",
    [
        (np.zeros((3, 1)), "shape"),
        (np.zeros(2), "shape"),
        (np.array([[0.1], [np.nan]]), "nan"),
        (np.array([[0.1], [np.inf]]), "inf"),
    ],
)
def test_bad_batched_actions_raise(bad, fragment):
    venv = make_vec(2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=fragment):
        venv.step(bad)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"num_envs": 0}, "num_envs=0"),
        ({"num_envs": 2.5}, "num_envs=2.5"),
        ({"autoreset_mode": "Later"}, "autoreset_mode='Later'"),
        ({"control": "steer"}, "'steer'"),
        ({"preview": 5.0}, "did you mean 'preview_s'"),
    ],
)
def test_bad_vector_kwargs(kwargs, fragment):
    kw = {"num_envs": 2, "cycle": TINY, **kwargs}
    with pytest.raises(ValueError, match=fragment):
        HEVCycleVectorEnv(**kw)


def test_reset_mask_shape_is_checked():
    venv = make_vec(2, cycle=TINY)
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.ones(3, dtype=bool)})
