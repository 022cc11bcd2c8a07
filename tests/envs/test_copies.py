"""Copies of an env in mid-episode continue exactly; stepping without an episode is one error.

Bit identity IS the point of these tests: a copy (``copy.deepcopy``, ``pickle``,
``cloudpickle``) is what branching, tree search and MCTS build on, so the copy and the
original, given the same actions, must produce the same observations, rewards, flags and
info to the last bit — not merely close values.
"""

from __future__ import annotations

import copy
import pickle

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.envs.lifecycle import STEP_BEFORE_RESET, ResetNeeded
from hev_gym.envs.vector import HEVCycleVectorEnv

T_12 = np.arange(0.0, 13.0)
TINY = (T_12, np.interp(T_12, [0, 1, 7, 12], [0, 0, 9, 0]))
"""A 12-s cycle (m/s): the vector env's sub-envs end and restart inside the test."""
T_60 = np.arange(0.0, 61.0)
SHORT = (T_60, np.interp(T_60, [0, 5, 20, 35, 45, 55, 60], [0, 0, 15, 15, 8, 0, 0]))

COPIES = {
    "deepcopy": copy.deepcopy,
    "pickle": lambda env: pickle.loads(pickle.dumps(env)),
    "cloudpickle": lambda env: cloudpickle.loads(cloudpickle.dumps(env)),
}

SINGLE = {
    "lap_point": (dict(id="HEVLap-v0", chassis="point", control="full"), 25),
    "lap_mujoco": (dict(id="HEVLap-v0", chassis="mujoco", control="split"), 10),
    "cycle_full": (dict(id="HEVCycle-v0", cycle=SHORT, control="full"), 15),
    "cycle_driver": (dict(id="HEVCycle-v0", cycle=SHORT, control="driver"), 15),
}


def assert_identical(a, b, where="") -> None:
    """Assert a == b exactly, through dicts, tuples, lists and numpy arrays."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), where
        for k in a:
            assert_identical(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, (list, tuple)):
        assert type(a) is type(b) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_identical(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype, where
        if a.dtype == object:
            assert_identical(a.tolist(), b.tolist(), where)
        else:
            assert np.array_equal(a, b), where
    else:
        assert type(a) is type(b) and a == b, f"{where}: {a!r} != {b!r}"


def _actions(space, n, seed):
    space = copy.deepcopy(space)
    space.seed(seed)
    return [space.sample() for _ in range(n)]


def _continue(env, actions, stop_at_end=True):
    out = []
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, term, trunc, info))
        if stop_at_end and (term or trunc):
            break
    return out


@pytest.mark.parametrize("how", sorted(COPIES))
@pytest.mark.parametrize("name", sorted(SINGLE))
def test_a_copy_in_mid_episode_continues_bit_for_bit(name, how):
    kw, k = SINGLE[name]
    env = gym.make(**kw)
    env.reset(seed=7)
    for a in _actions(env.action_space, k, seed=1):
        env.step(a)
    clone = COPIES[how](env)
    assert clone.unwrapped is not env.unwrapped
    more = _actions(env.action_space, k, seed=2)
    assert_identical(_continue(clone, more), _continue(env, more))
    # np_random travels too: both draw the same numbers afterwards
    assert clone.unwrapped.np_random.random() == env.unwrapped.np_random.random()


@pytest.mark.parametrize("how", sorted(COPIES))
def test_a_vector_env_copy_continues_bit_for_bit_through_autoresets(how):
    venv = HEVCycleVectorEnv(num_envs=3, cycle=TINY, control="full")
    venv.reset(seed=5)
    for a in _actions(venv.action_space, 9, seed=1):
        venv.step(a)
    clone = COPIES[how](venv)
    more = _actions(venv.action_space, 8, seed=2)  # crosses the 12-s end and the restart
    got, want = _continue(clone, more, False), _continue(venv, more, False)
    assert len(want) == 8 and any(np.any(t[2]) for t in want)
    assert_identical(got, want)
    assert clone.np_random.random() == venv.np_random.random()


@pytest.mark.parametrize("how", sorted(COPIES))
def test_a_copy_of_a_fresh_env_needs_its_own_reset(how):
    env = gym.make("HEVCycle-v0", cycle=SHORT).unwrapped
    clone = COPIES[how](env)
    with pytest.raises(ResetNeeded, match=r"call reset\(\) before step\(\)"):
        clone.step(clone.action_space.sample())
    assert_identical(clone.reset(seed=0), env.reset(seed=0))


def test_rendering_resources_are_not_copied_and_reopen_in_the_copy():
    env = gym.make("HEVLap-v0", chassis="mujoco", render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    clone = copy.deepcopy(env)
    assert clone._renderer is None and clone._viewer is None
    again = clone.render()
    assert again.shape == frame.shape and again.dtype == np.uint8
    assert env.render().shape == frame.shape  # the original's renderer still works
    env.close()
    clone.close()


@pytest.mark.parametrize(
    "make",
    [
        lambda: gym.make("HEVLap-v0", chassis="point").unwrapped,
        lambda: gym.make("HEVLap-v0", chassis="mujoco").unwrapped,
        lambda: gym.make("HEVCycle-v0", cycle=SHORT).unwrapped,
        lambda: HEVCycleVectorEnv(num_envs=2, cycle=SHORT),
    ],
    ids=["lap_point", "lap_mujoco", "cycle", "vector"],
)
def test_step_before_reset_is_one_clear_error_in_every_env(make):
    env = make()
    with pytest.raises(ResetNeeded) as e:
        env.step(env.action_space.sample())
    assert str(e.value) == STEP_BEFORE_RESET
    assert isinstance(e.value, gym.error.ResetNeeded) and isinstance(e.value, RuntimeError)


@pytest.mark.parametrize("env_id", ["HEVLap-v0", "HEVCycle-v0"])
def test_gymnasium_make_raises_gymnasiums_reset_needed_before_reset(env_id):
    env = gym.make(env_id, **({"chassis": "point"} if env_id == "HEVLap-v0" else {}))
    with pytest.raises(gym.error.ResetNeeded):
        env.step(env.action_space.sample())
