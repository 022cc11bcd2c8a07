"""The RL Zoo trains on both envs with the shipped hyperparameters, and a shipped agent loads
and evaluates with plain stable-baselines3 (``PPO.load`` + ``VecNormalize.load``)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from hev_gym.agents.sb3 import load_model, vecnormalize_path

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.envs.evaluate import run_episode

ROOT = Path(__file__).resolve().parents[2]
HYPERPARAMS = ROOT / "agents" / "hyperparams"
PRETRAINED = ROOT / "agents" / "pretrained"


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_the_hyperparameter_files_are_zoo_files_for_both_envs(algo):
    conf = yaml.safe_load((HYPERPARAMS / f"{algo}.yml").read_text())
    assert set(conf) == {"HEVCycle-v0", "HEVLap-v0"}
    for entry in conf.values():
        assert entry["policy"] == "MlpPolicy" and "normalize" in entry and entry["n_timesteps"] > 0
        gym.make(next(k for k in conf if conf[k] is entry), **entry["env_kwargs"])  # valid kwargs


@pytest.mark.parametrize(("algo", "env_id"), [("ppo", "HEVCycle-v0"), ("ppo", "HEVLap-v0"),
                                              ("sac", "HEVLap-v0")])
def test_the_zoo_trains_512_steps_with_the_shipped_hyperparameters(tmp_path, algo, env_id):
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", algo, "--env", env_id,
           "--gym-packages", "hev_gym", "-conf", str(HYPERPARAMS / f"{algo}.yml"), "-n", "512",
           "--log-folder", str(tmp_path), "--eval-freq", "-1", "--save-freq", "-1", "--seed", "0",
           "--hyperparams", "n_envs:2" if algo == "ppo" else "n_envs:1"]
    if algo == "ppo":
        cmd += ["n_steps:128", "batch_size:64"]
    else:
        cmd += ["learning_starts:256", "batch_size:64"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    run = tmp_path / algo / f"{env_id}_1"
    assert (run / f"{env_id}.zip").is_file()
    assert (run / env_id / "vecnormalize.pkl").is_file()  # the file's normalize: was used
    saved = (run / env_id / "config.yml").read_text()  # the zoo's record of what it used
    assert "env_kwargs" in saved and "norm_obs" in saved and "MlpPolicy" in saved


def test_plain_sb3_reproduces_the_shipped_cycle_agents_return():
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import VecNormalize

    zip_path = PRETRAINED / "cycle_split_ppo.zip"
    card = json.loads(zip_path.with_suffix(".json").read_text())
    venv = VecNormalize.load(str(vecnormalize_path(zip_path)),
                             make_vec_env(card["env_id"], n_envs=1, env_kwargs=card["env_kwargs"]))
    venv.training, venv.norm_reward = False, False
    model = PPO.load(str(zip_path), device="cpu")
    plain, _ = evaluate_policy(model, venv, n_eval_episodes=1, deterministic=True)
    env = gym.make(card["env_id"], **card["env_kwargs"])
    row, _ = run_episode(env, load_model(zip_path, env), seed=0)
    assert np.isfinite(plain)
    # the same policy on the same env: the returns agree up to float32 observation rounding
    assert plain == pytest.approx(row["return"], rel=1e-4)


def test_the_documented_adapter_trains_sb3_on_the_batched_vector_env():
    from hev_gym.agents.training import BatchedVecEnv
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    v = gym.make_vec("HEVCycle-v0", num_envs=32, vectorization_mode="vector_entry_point",
                     autoreset_mode="SameStep", cycle="UDDS")
    venv = VecNormalize(VecMonitor(BatchedVecEnv(v, stagger=True)))
    assert venv.num_envs == 32
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=128, n_epochs=1, seed=0, device="cpu")
    model.learn(1024)
    assert model.num_timesteps >= 1024
