"""Train stable-baselines3 agents (PPO, SAC) on the hev_gym envs (SPEC §4, issue #5).

``train.py`` at the repository root is argument parsing around :func:`main`; the logic lives
here so tests can import it. One run writes into ``OUT``:

* ``NAME.zip`` — the SB3 model (the best one the evaluation callback saw, else the last);
* ``NAME.json`` — its card: env id and kwargs, algorithm, hyperparameters, timesteps, seed,
  training wall time, evaluation results (the policy's and A-ECMS's SOC-corrected fuel on
  the same env), the VecNormalize observation statistics (mean, var, clip, epsilon — so
  :func:`hev_gym.agents.sb3.load_model` needs no third file) and the package versions;
* ``tb/`` — TensorBoard logs (when the ``tensorboard`` package is installed);
* ``checkpoints/`` — periodic checkpoints of the model and its VecNormalize statistics.

Vectorisation: ``HEVCycle-v0`` trains on the numpy-batched
:class:`hev_gym.envs.vector.HEVCycleVectorEnv` through :class:`BatchedVecEnv` (an SB3
``VecEnv`` adapter; the physics of the N cars is one array step), ``HEVLap-v0`` on a
``DummyVecEnv`` of ``Monitor``-wrapped single envs (``--subproc``: a ``SubprocVecEnv``), each
on its own training track with ``--tracks``.
"""

from __future__ import annotations

import argparse
import ast
import inspect
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

ENV_IDS = ("HEVLap-v0", "HEVCycle-v0")
ALGOS = ("ppo", "sac")

DEFAULT_HYPERPARAMETERS: dict[str, dict[str, dict[str, Any]]] = {
    # Lap: 543 decisions of 0.1 s; the charge-sustaining terminal SOC term arrives at the
    # end, so the discount horizon 1/(1-γ) = 200 steps covers a good part of the lap.
    "HEVLap-v0": {
        "ppo": dict(
            learning_rate=3e-4, n_steps=1024, batch_size=256, n_epochs=10, gamma=0.995,
            gae_lambda=0.95, clip_range=0.2, ent_coef=0.0, policy_kwargs=dict(
                net_arch=[64, 64], log_std_init=-1.0)
        ),
        "sac": dict(
            learning_rate=3e-4, buffer_size=200_000, batch_size=256, gamma=0.995, tau=0.005,
            learning_starts=1000, train_freq=1, gradient_steps=1,
            policy_kwargs=dict(net_arch=[64, 64]),
        ),
    },
    # Cycle: 1 s decisions (1801 on WLTC), a wide batch of cars on one trace. With
    # objective="soc_corrected" every step is priced as the score is, so a short horizon
    # (γ = 0.9, ~10 s) suffices and learns fastest (docs/rl.md).
    "HEVCycle-v0": {
        "ppo": dict(
            learning_rate=3e-4, n_steps=128, batch_size=2048, n_epochs=10, gamma=0.9,
            gae_lambda=0.95, clip_range=0.2, ent_coef=0.0, policy_kwargs=dict(
                net_arch=[64, 64], log_std_init=-1.0)
        ),
        "sac": dict(
            learning_rate=3e-4, buffer_size=300_000, batch_size=256, gamma=0.9, tau=0.005,
            learning_starts=2000, train_freq=1, gradient_steps=2,
            policy_kwargs=dict(net_arch=[64, 64]),
        ),
    },
}
"""Per env and algorithm; a small 64×64 MLP keeps each model far below 5 MB."""

SMALL_BATCH_NOTE = "n_steps·n_envs smaller than batch_size: batch_size set to n_steps·n_envs"


class TrainingError(ValueError):
    """A bad training argument; its message is the one line ``train.py`` prints."""


# -- arguments -----------------------------------------------------------------------------
def env_kwarg_names(env_id: str) -> tuple[str, ...]:
    """Return the constructor kwargs an env id accepts."""
    if env_id == "HEVCycle-v0":
        from hev_gym.envs.cycle import KWARGS

        return tuple(KWARGS)
    if env_id == "HEVLap-v0":
        from hev_gym.envs.lap import HEVLapEnv

        return tuple(p for p in inspect.signature(HEVLapEnv.__init__).parameters if p != "self")
    raise TrainingError(f"unknown env {env_id!r}; allowed: {', '.join(ENV_IDS)}")


def _parse_value(text: str) -> Any:
    """Return a Python literal (number, bool, None, list) or the text itself."""
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null"):
        return None
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def parse_env_kwargs(env_id: str, items: Sequence[str] | None) -> dict[str, Any]:
    """Return the env kwargs of ``key=value`` items; raise TrainingError on a bad item or an
    unknown key (naming the nearest valid one)."""
    import difflib

    names = env_kwarg_names(env_id)
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = str(item).partition("=")
        key = key.strip()
        if not sep or not key:
            raise TrainingError(f"--env-kwargs item {item!r} is not key=value")
        if key not in names:
            near = difflib.get_close_matches(key, names, n=1, cutoff=0.0)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise TrainingError(
                f"unknown {env_id} kwarg {key!r}{hint}; allowed: {', '.join(names)}"
            )
        out[key] = _parse_value(value)
    return out


def check_arguments(env_id: str, algo: str, timesteps: int, n_envs: int, eval_freq: int) -> None:
    """Raise TrainingError (one line) on an unknown env or algorithm or a non-positive count."""
    if env_id not in ENV_IDS:
        raise TrainingError(f"unknown env {env_id!r}; allowed: {', '.join(ENV_IDS)}")
    if algo not in ALGOS:
        raise TrainingError(f"unknown algorithm {algo!r}; allowed: {', '.join(ALGOS)}")
    for name, value in (("--timesteps", timesteps), ("--n-envs", n_envs)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
            raise TrainingError(f"{name}={value!r} must be a positive whole number")
    if isinstance(eval_freq, bool) or not isinstance(eval_freq, (int, np.integer)) or eval_freq < 0:
        raise TrainingError(f"--eval-freq={eval_freq!r} must be a whole number >= 0 (0: no evaluation)")


# -- environments --------------------------------------------------------------------------
def make_single_env(env_id: str, env_kwargs: dict[str, Any]) -> Any:
    """Return one ``gym.make`` env (registers the ids on first use)."""
    import gymnasium as gym

    import hev_gym  # noqa: F401 - registers the env ids

    return gym.make(env_id, **env_kwargs)


def _lap_factory(env_kwargs: dict[str, Any], seed: int, rank: int) -> Callable[[], Any]:
    def make():
        import torch
        from stable_baselines3.common.monitor import Monitor

        torch.set_num_threads(1)  # every process, SubprocVecEnv workers included
        env = Monitor(make_single_env("HEVLap-v0", env_kwargs))
        env.reset(seed=seed + rank)
        env.action_space.seed(seed + rank)
        return env

    return make


def make_batched_vec_env(env_kwargs: dict[str, Any], n_envs: int) -> Any:
    """Return the SB3 VecEnv (staggered :class:`BatchedVecEnv` under ``VecMonitor``) of N
    cycle cars."""
    from stable_baselines3.common.vec_env import VecMonitor

    from hev_gym.envs.vector import HEVCycleVectorEnv

    inner = HEVCycleVectorEnv(num_envs=n_envs, autoreset_mode="SameStep", **env_kwargs)
    return VecMonitor(BatchedVecEnv(inner, stagger=True))


def make_training_vec_env(
    env_id: str, env_kwargs: dict[str, Any], n_envs: int, seed: int,
    tracks: Sequence[str] | None = None, subproc: bool = False,
) -> Any:
    """Return the SB3 VecEnv for training: batched cars (cycle), or for the lap a
    ``DummyVecEnv`` (``SubprocVecEnv`` with ``subproc``) of single envs, sub-env i on
    ``tracks[i % len(tracks)]`` when ``tracks`` are given (else ``env_kwargs``'s track)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    if env_id == "HEVCycle-v0":
        venv = make_batched_vec_env(env_kwargs, n_envs)
        venv.seed(seed)
        return venv
    fns = [_lap_factory({**env_kwargs, **({"track": tracks[i % len(tracks)]} if tracks else {})},
                        seed, i) for i in range(n_envs)]
    if n_envs == 1 or not subproc:
        return DummyVecEnv(fns)
    return SubprocVecEnv(fns)


def _batched_vec_env_class():
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    class _BatchedVecEnv(VecEnv):
        """SB3 ``VecEnv`` over a Gymnasium numpy-batched vector env (``SameStep`` autoreset).

        The physics of every sub-env is one array step of the wrapped env; the only Python
        loop is over the ended sub-envs, to hand SB3 its ``terminal_observation`` entries,
        and over the info list SB3 expects (bookkeeping, no physics).
        """

        def __init__(self, venv: Any, stagger: bool = False) -> None:
            if str(getattr(venv.autoreset_mode, "value", venv.autoreset_mode)) != "SameStep":
                raise ValueError("BatchedVecEnv needs a vector env with autoreset_mode='SameStep'")
            self.venv = venv
            super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
            self._actions: np.ndarray | None = None
            self.stagger = bool(stagger)
            n = venv.num_envs
            self._steps = np.zeros(n, dtype=np.int64)
            self._first_len = np.full(n, np.iinfo(np.int64).max)
            if self.stagger and n > 1:
                # first episode of car i cut (truncated) after (i+1)/N of the cycle: after
                # that the cars stay spread over the cycle, so every rollout sees all of it
                steps = int(math.ceil(venv.cycle.duration_s / venv.dt - 1e-9))
                self._first_len = np.maximum(((np.arange(n) + 1) * steps) // n, 1)
                self._first_len[-1] = np.iinfo(np.int64).max

        def reset(self):
            seed = self._seeds[0] if self._seeds else None
            obs, _ = self.venv.reset(seed=seed)
            self._reset_seeds()
            self._reset_options()
            self._steps[:] = 0
            self._first = np.ones(self.num_envs, dtype=bool)
            return np.asarray(obs, dtype=np.float32)

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = np.asarray(actions, dtype=np.float32).reshape(
                self.num_envs, *self.action_space.shape
            )

        def step_wait(self):
            obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
            obs = np.array(obs, dtype=np.float32)
            dones = np.asarray(terminated | truncated, dtype=bool)
            self._steps += 1
            infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
            if np.any(dones):
                final = info["final_obs"]
                for i in np.flatnonzero(dones):
                    infos[i]["terminal_observation"] = np.asarray(final[i], dtype=np.float32)
                    infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            cut = self._first & ~dones & (self._steps >= self._first_len)
            if np.any(cut):
                for i in np.flatnonzero(cut):
                    infos[i]["terminal_observation"] = obs[i].copy()
                    infos[i]["TimeLimit.truncated"] = True
                fresh, _ = self.venv.reset(options={"reset_mask": cut})
                obs[cut] = fresh[cut]
                dones = dones | cut
            self._first &= ~dones
            self._steps[dones] = 0
            return (
                obs,
                np.asarray(rewards, dtype=np.float32),
                dones,
                infos,
            )

        def close(self) -> None:
            self.venv.close()

        def get_attr(self, attr_name: str, indices=None) -> list[Any]:
            return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

        def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
            setattr(self.venv, attr_name, value)

        def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
            fn = getattr(self.venv, method_name)
            return [fn(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

        def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
            return [False for _ in self._get_indices(indices)]

    return _BatchedVecEnv


def BatchedVecEnv(venv: Any, stagger: bool = False) -> Any:  # noqa: N802 - SB3 is imported lazily
    """Return an SB3 ``VecEnv`` adapter over a numpy-batched Gymnasium vector env.

    With ``stagger`` the first episode of car i (of N) is truncated after (i + 1)/N of the
    cycle (``TimeLimit.truncated``, so PPO/SAC bootstrap it): all cars drive the same trace
    from t = 0, and without this they would stay in lock-step, each rollout seeing only one
    window of the cycle. The physics is untouched; no future information is added.
    """
    return _batched_vec_env_class()(venv, stagger)


SOC_PENALTY_WEIGHT = 10.0
"""The envs' terminal SOC penalty: 10 × the fuel of the pack energy moved (both envs)."""


def soc_potential_weight_g(env: Any) -> float:
    """Return k [g per unit SOC] of the envs' terminal penalty −k·|SOC − SOC_init|."""
    from hev_gym.core.constants import GASOLINE_LHV_J_KG

    u = env.unwrapped
    return SOC_PENALTY_WEIGHT * u.design.battery.energy_J / GASOLINE_LHV_J_KG * 1000.0


def _soc_shaping_class():
    from stable_baselines3.common.vec_env.base_vec_env import VecEnvWrapper

    class _SOCPotentialShaping(VecEnvWrapper):
        """Potential-based shaping (Ng, Harada & Russell 1999) of the charge-sustaining reward.

        Φ(s) = −k·|SOC − SOC_init|: the env's own terminal SOC penalty, as if the episode
        ended now; or, with a ``floor`` (HEVLap-v0's endurance stint), Φ(s) = k·(SOC − floor):
        the charge above the floor, valued at a price the task's per-step price leaves out
        (the floor binds, so the charge is dearer than 2.5·Ee/LHV says); with a
        ``progress_index`` as well, Φ(s) = k·(SOC − floor)·(1 − p), p the stint's progress:
        the value fades to 0 at the end, where a charge left over is worth nothing, and the
        training price of the charge falls from s to 2.5 over the stint; with a
        ``plan_weight_g`` (and the ``progress_index``) instead, Φ(s) = k·(SOC − floor) −
        w·(SOC − plan(p))², plan(p) = SOC_init + (floor + ``plan_end_margin`` − SOC_init)·p:
        the charge's training price rises to s + K·(plan − SOC) behind a plan that falls
        linearly to just above the floor (w = K·E_pack/(2·LHV)), the SOC feedback of
        A-ECMS's (24) within the horizon a discounting agent sees. Each step adds γs·Φ(s′) − Φ(s) (Φ = 0 after a terminal state; a truncated
        step uses its terminal observation), so the undiscounted return changes by −Φ(s₀) = 0
        and the undiscounted optimum is that of the env's reward; the penalty that the env
        pays once at the end is spread over the episode, where PPO can assign it. Reads the
        raw SOC from the observation (scale 1 in both envs) — nothing beyond what the agent
        sees.

        γs is 1 in training, not the agent's γ: with γs = γ the shaping is invariant for the
        *discounted* problem, whose optimum on a 1801-step WLTC depletes the pack (the
        terminal penalty is discounted by 0.999¹⁸⁰⁰ ≈ 0.17, and −(1−γ)Φ pays the agent
        for being away from SOC_init every step). Tried: SOC fell to 0.45 in 1.5 M steps.
        """

        def __init__(
            self, venv: Any, soc_index: int, soc_init: float, weight_g: float, gamma: float,
            floor: float | None = None, progress_index: int | None = None,
            plan_weight_g: float = 0.0, plan_end_margin: float = 0.0,
        ) -> None:
            super().__init__(venv)
            self.plan_weight_g = float(plan_weight_g)
            self.plan_end_margin = float(plan_end_margin)
            self.floor = None if floor is None else float(floor)
            self.progress_index = progress_index
            self.soc_index = int(soc_index)
            self.soc_init = float(soc_init)
            self.weight_g = float(weight_g)
            self.gamma = float(gamma)
            self._phi = np.zeros(self.num_envs)

        def _potential(self, obs: np.ndarray) -> np.ndarray:
            soc = np.asarray(obs)[..., self.soc_index]
            if self.floor is not None:
                phi = self.weight_g * (soc - self.floor)
                if self.plan_weight_g:
                    p = np.clip(np.asarray(obs)[..., self.progress_index], 0.0, 1.0)
                    plan = self.soc_init + (self.floor + self.plan_end_margin - self.soc_init) * p
                    return phi - self.plan_weight_g * (soc - plan) ** 2
                if self.progress_index is not None:
                    p = np.clip(np.asarray(obs)[..., self.progress_index], 0.0, 1.0)
                    phi = phi * (1.0 - p)
                return phi
            return -self.weight_g * np.abs(soc - self.soc_init)

        def reset(self):
            obs = self.venv.reset()
            self._phi = self._potential(obs)
            return obs

        def step_wait(self):
            obs, rewards, dones, infos = self.venv.step_wait()
            phi_next = self._potential(obs)
            target = phi_next.copy()
            for i in np.flatnonzero(dones):  # bookkeeping over the ended sub-envs only
                truncated = infos[i].get("TimeLimit.truncated", False)
                target[i] = self._potential(infos[i]["terminal_observation"]) if truncated else 0.0
            shaped = rewards + (self.gamma * target - self._phi).astype(np.float32)
            self._phi = phi_next
            return obs, shaped, dones, infos

    return _SOCPotentialShaping


def SOCPotentialShaping(  # noqa: N802
    venv: Any, soc_index: int, soc_init: float, weight_g: float, gamma: float,
    floor: float | None = None, progress_index: int | None = None,
    plan_weight_g: float = 0.0, plan_end_margin: float = 0.0,
) -> Any:
    """Return ``venv`` with the potential-based SOC shaping of :func:`_soc_shaping_class`."""
    return _soc_shaping_class()(venv, soc_index, soc_init, weight_g, gamma, floor,
                                progress_index, plan_weight_g, plan_end_margin)


PLAN_END_MARGIN = 0.005
"""``--shaping-plan``'s plan ends this far [-] above the SOC floor (as the DP's grid,
``hev_gym.agents.dp.LAP_FLOOR_MARGIN``)."""


def margin_potential_weight_g(env: Any, price_s: float) -> float:
    """Return k [g per unit SOC] of the endurance shaping Φ = k·(SOC − floor): the charge
    priced at ``price_s`` less the task's own 2.5 (the fuel energy per joule of pack energy)."""
    from hev_gym.core.constants import GASOLINE_LHV_J_KG
    from hev_gym.sim.rewards import CHARGE_SUSTAINING_S

    u = env.unwrapped
    return (float(price_s) - CHARGE_SUSTAINING_S) * u.design.battery.energy_J / GASOLINE_LHV_J_KG * 1000.0


def _obs_select_class():
    from gymnasium import spaces
    from stable_baselines3.common.vec_env.base_vec_env import VecEnvWrapper

    class _ObsSelect(VecEnvWrapper):
        """Hands the agent only the observation entries ``index`` (an ablation that drops
        terms; the terminal observations of ended sub-envs too)."""

        def __init__(self, venv: Any, index: Sequence[int]) -> None:
            self.index = np.asarray(index, dtype=np.intp)
            box = venv.observation_space
            space = spaces.Box(box.low[self.index], box.high[self.index], dtype=box.dtype)
            super().__init__(venv, observation_space=space)

        def reset(self):
            return self.venv.reset()[:, self.index]

        def step_wait(self):
            obs, rewards, dones, infos = self.venv.step_wait()
            for i in np.flatnonzero(dones):
                if "terminal_observation" in infos[i]:
                    infos[i]["terminal_observation"] = infos[i]["terminal_observation"][self.index]
            return obs[:, self.index], rewards, dones, infos

    return _ObsSelect


def ObsSelect(venv: Any, index: Sequence[int]) -> Any:  # noqa: N802 - SB3 is imported lazily
    """Return ``venv`` handing the agent only the observation entries ``index``."""
    return _obs_select_class()(venv, index)


def _action_scale_class():
    from stable_baselines3.common.vec_env.base_vec_env import VecEnvWrapper

    class _ActionScale(VecEnvWrapper):
        """Hand the env clip(k·a, low, high): a policy's action a ∈ [low, high] reaches the
        ends of the env's box on a whole interval (|a| ≥ 1/k for a [−1, 1] box) instead of at
        one point. The split's ends are where its optimum mostly sits (docs/rl.md)."""

        def __init__(self, venv: Any, k: float) -> None:
            super().__init__(venv)
            self.k = float(k)

        def reset(self):
            return self.venv.reset()

        def step_async(self, actions: np.ndarray) -> None:
            box = self.action_space
            self.venv.step_async(np.clip(self.k * np.asarray(actions), box.low, box.high))

        def step_wait(self):
            return self.venv.step_wait()

    return _ActionScale


def ActionScale(venv: Any, k: float) -> Any:  # noqa: N802 - SB3 is imported lazily
    """Return ``venv`` behind the action scale of :func:`_action_scale_class`."""
    return _action_scale_class()(venv, k)


def fold_action_scale(model: Any, k: float) -> None:
    """Fold an action scale k into a PPO Gaussian policy, in place: the mean layer's weights
    and bias and σ are multiplied by k, so the policy's actions are k·a in distribution and
    SB3's ``predict`` (which clips to the box) gives exactly what :func:`ActionScale` handed
    the env. A plain ``PPO.load`` of the saved model then acts as trained.

    Raises:
        TrainingError: a policy without a Gaussian mean layer (SAC squashes with tanh).
    """
    import torch

    pol = model.policy
    if not (hasattr(pol, "action_net") and hasattr(pol, "log_std")):
        raise TrainingError("an action scale can be folded into a PPO (Gaussian) policy only")
    with torch.no_grad():
        pol.action_net.weight.mul_(k)
        pol.action_net.bias.mul_(k)
        pol.log_std.add_(float(np.log(k)))


def _save_folded(model: Any, path: Path, k: float) -> None:
    """Save ``model`` with the action scale k folded in; the live model is left as it was."""
    if k == 1.0:
        model.save(str(path))
        return
    pol = model.policy
    kept = [t.detach().clone() for t in (pol.action_net.weight, pol.action_net.bias, pol.log_std)]
    fold_action_scale(model, k)
    model.save(str(path))
    import torch

    with torch.no_grad():
        for t, v in zip((pol.action_net.weight, pol.action_net.bias, pol.log_std), kept, strict=True):
            t.copy_(v)


class _ScaledPolicy:
    """A policy's actions behind the action scale (the training callback's evaluation)."""

    def __init__(self, policy: Any, k: float) -> None:
        self.policy, self.k = policy, float(k)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        a, state = self.policy.predict(obs, state, episode_start, deterministic)
        return np.clip(self.k * np.asarray(a), -1.0, 1.0).astype(np.float32), state


# -- evaluation callback -------------------------------------------------------------------
def _normalizer_stats(vecnorm) -> dict[str, Any]:
    """Return the card's observation-normalisation block of a VecNormalize."""
    return {
        "obs_mean": np.asarray(vecnorm.obs_rms.mean, dtype=float).tolist(),
        "obs_var": np.asarray(vecnorm.obs_rms.var, dtype=float).tolist(),
        "clip_obs": float(vecnorm.clip_obs),
        "epsilon": float(vecnorm.epsilon),
        "norm_reward": bool(vecnorm.norm_reward),
    }


def _eval_row_summary(row: dict[str, Any]) -> dict[str, Any]:
    keys = ("completed", "failure", "return", "fuel_g", "soc_end", "soc_corrected_fuel_L_per_100km",
            "FO", "lap_time_s", "speed_rmse_kmh")
    return {k: row[k] for k in keys if k in row}


def _make_eval_callback(env_id, env_kwargs, eval_freq, out_dir: Path, name: str, verbose: int,
                        action_scale: float = 1.0, obs_index: list[int] | None = None):
    from hev_gym.agents.registry import make_policy
    from hev_gym.agents.sb3 import NormalizedPolicy
    from stable_baselines3.common.callbacks import BaseCallback

    from hev_gym.envs.evaluate import run_episode

    class AECMSEvalCallback(BaseCallback):
        """Every ``eval_freq`` env steps: one deterministic episode of the current policy on a
        fresh single env, logged next to A-ECMS's (computed once) on the same env, with the
        training wall time so far; keeps the best model (the highest env return among
        completed episodes: the objective the agent is trained on)."""

        def __init__(self) -> None:
            super().__init__(verbose)
            self.env = make_single_env(env_id, env_kwargs)
            # A-ECMS splits: in equivalence control (the agent sets the ECMS's s) it runs on
            # the same env in split control
            ref_env = self.env if env_kwargs.get("control") != "equivalence" else \
                make_single_env(env_id, {**env_kwargs, "control": "split"})
            row, _ = run_episode(ref_env, make_policy("aecms", ref_env), seed=0)
            self.aecms = _eval_row_summary(row)
            self.history: list[dict[str, Any]] = []
            self.best: dict[str, Any] | None = None
            self.best_stats: dict[str, Any] | None = None
            self._last = 0
            self._t0 = time.perf_counter()

        def _on_training_start(self) -> None:
            self._t0 = time.perf_counter()

        def _on_step(self) -> bool:
            if self.num_timesteps - self._last >= eval_freq:
                self._last = self.num_timesteps
                self.evaluate()
            return True

        def evaluate(self) -> dict[str, Any]:
            vecnorm = self.model.get_vec_normalize_env()
            stats = _normalizer_stats(vecnorm) if vecnorm is not None else None
            policy = NormalizedPolicy(self.model, stats, obs_index=obs_index)
            if action_scale != 1.0:
                policy = _ScaledPolicy(policy, action_scale)
            row, _ = run_episode(self.env, policy, seed=0)
            s = _eval_row_summary(row)
            s["timesteps"] = int(self.num_timesteps)
            s["wall_s"] = time.perf_counter() - self._t0  # training wall time so far
            ref = self.aecms["soc_corrected_fuel_L_per_100km"]
            fuel = s["soc_corrected_fuel_L_per_100km"]
            s["gap_to_aecms_pct"] = 100.0 * (fuel / ref - 1.0) if s["completed"] else None
            self.history.append(s)
            self.logger.record("eval/soc_corrected_fuel_L_per_100km", fuel)
            self.logger.record("eval/aecms_soc_corrected_fuel_L_per_100km", ref)
            self.logger.record("eval/soc_end", s["soc_end"])
            self.logger.record("eval/return", s["return"])
            self.logger.record("eval/completed", float(s["completed"]))
            if s["gap_to_aecms_pct"] is not None:
                self.logger.record("eval/gap_to_aecms_pct", s["gap_to_aecms_pct"])
            if s["completed"] and (self.best is None or s["return"] > self.best["return"]):
                self.best = s
                self.best_stats = stats
                _save_folded(self.model, out_dir / f"{name}_best.zip", action_scale)
            if self.verbose:
                print(f"eval @ {self.num_timesteps}: {fuel:.4f} L/100km corrected "
                      f"(A-ECMS {ref:.4f}), SOC end {s['soc_end']:.4f}, completed {s['completed']}",
                      flush=True)
            return s

    return AECMSEvalCallback()


def _wall_clock_callback(t0: float, max_wall_s: float):
    from stable_baselines3.common.callbacks import BaseCallback

    class WallClockCallback(BaseCallback):
        """Stops training once ``max_wall_s`` wall seconds have passed since ``t0``."""

        def _on_step(self) -> bool:
            return time.perf_counter() - t0 < max_wall_s

    return WallClockCallback()


# -- training ------------------------------------------------------------------------------
def _tensorboard_dir(out_dir: Path) -> str | None:
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        print("train.py: note: the tensorboard package is not installed, so no TensorBoard "
              "logs are written (pip install 'hev-gym[rl]' or pip install tensorboard)",
              file=sys.stderr)
        return None
    return str(out_dir / "tb")


def _versions() -> dict[str, str]:
    import gymnasium
    import stable_baselines3
    import torch

    try:
        from importlib.metadata import version

        hev = version("hev-gym")
    except Exception:  # noqa: BLE001 - a source checkout that is not installed
        hev = "unknown"
    return {"stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__,
            "gymnasium": gymnasium.__version__, "hev_gym": hev, "numpy": np.__version__}


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, (str, int, float, bool)) or x is None:
        return x
    return repr(x)


def train(
    env_id: str,
    algo: str,
    *,
    control: str = "split",
    timesteps: int = 100_000,
    n_envs: int = 1,
    seed: int = 0,
    out: str | Path = "runs",
    env_kwargs: dict[str, Any] | None = None,
    eval_freq: int = 0,
    progress: bool = True,
    name: str | None = None,
    hyperparameters: dict[str, Any] | None = None,
    notes: str | None = None,
    checkpoint_freq: int | None = None,
    max_wall_s: float | None = None,
    soc_shaping: bool = False,
    action_scale: float = 1.0,
    shaping_price: float | None = None,
    shaping_fade: bool = False,
    shaping_plan: float | None = None,
    tracks: Sequence[str] | None = None,
    subproc: bool = False,
    drop_obs: Sequence[str] | None = None,
    verbose: int = 0,
) -> dict[str, Any]:
    """Return the card of a finished training run (also written to ``OUT/NAME.json``).

    Args:
        env_id: ``HEVLap-v0`` or ``HEVCycle-v0``.
        algo: ``ppo`` or ``sac``.
        control: the env's control mode (``split``, ``driver``, ``full``; HEVLap-v0 also
            ``equivalence``).
        timesteps: total env steps (all sub-envs together).
        n_envs: parallel envs (cars of the batch for a cycle, processes for a lap).
        seed: seeds torch, numpy, Python and the envs; the same seed trains the same model.
        out: output folder.
        env_kwargs: further env kwargs (checked against the env's names).
        eval_freq: env steps between evaluation episodes (0: evaluate only at the end).
        progress: show SB3's progress bar (tqdm + rich).
        name: base name of the outputs (default ``{env}_{control}_{algo}``).
        hyperparameters: overrides of :data:`DEFAULT_HYPERPARAMETERS`.
        notes: free text stored in the card.
        checkpoint_freq: env steps between checkpoints (default: eval_freq or timesteps/4).
        max_wall_s: stop training after this many wall seconds (None: run all timesteps);
            the card records the steps actually done.
        soc_shaping: add the potential-based SOC shaping (:func:`SOCPotentialShaping`;
            ``objective="charge_sustaining"`` only) to the training reward; evaluation
            always uses the env's own reward and the SOC-corrected fuel.
        action_scale: k ≥ 1; the env gets clip(k·a) (:func:`ActionScale`), and every saved
            model has k folded into its policy (:func:`fold_action_scale`; PPO only), so it
            loads and acts with plain ``PPO.load``. The checkpoints are saved unfolded.
        shaping_price: with ``soc_shaping`` on the lap's ``endurance`` stint: the price s
            (> 2.5) at which the shaping values the charge above the floor
            (:func:`margin_potential_weight_g`).
        shaping_fade: with ``shaping_price``: the value fades with the stint's progress
            (Φ = k·(SOC − floor)·(1 − p)).
        shaping_plan: with ``shaping_price``: K > 0, the charge's price rises by K per unit
            of SOC behind a plan falling linearly from SOC_init to :data:`PLAN_END_MARGIN`
            above the floor (Φ = k·(SOC − floor) − w·(SOC − plan(p))²).
        tracks: the lap's training tracks, one per sub-env in turn (the evaluation runs on
            ``env_kwargs``'s track); None: ``env_kwargs``'s for all.
        subproc: the lap's sub-envs in a ``SubprocVecEnv`` (default ``DummyVecEnv``: on a
            few cores the single env is faster than the pipes to a process).
        drop_obs: observation terms the agent does not see (an ablation, :func:`ObsSelect`);
            the card's ``obs_names`` lists the ones it does, and
            :func:`hev_gym.agents.sb3.load_model` reads them from the env by name.

    Raises:
        TrainingError: a bad argument (one-line message).
    """
    check_arguments(env_id, algo, timesteps, n_envs, eval_freq)
    if not (np.isfinite(action_scale) and action_scale >= 1.0):
        raise TrainingError(f"action_scale={action_scale!r} must be a finite number >= 1")
    if action_scale != 1.0 and algo != "ppo":
        raise TrainingError(f"action_scale={action_scale:g} needs --algo ppo (SAC squashes its "
                            "actions with tanh; the scale cannot be folded into it)")
    kwargs = dict(env_kwargs or {})
    unknown = set(kwargs) - set(env_kwarg_names(env_id))
    if unknown:
        parse_env_kwargs(env_id, [f"{k}=" for k in sorted(unknown)])  # raises, with a hint
    kwargs["control"] = control
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    set_random_seed(seed)
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    short = "lap" if env_id == "HEVLap-v0" else "cycle"
    name = name or f"{short}_{control}_{algo}"
    hp = json.loads(json.dumps(DEFAULT_HYPERPARAMETERS[env_id][algo]))  # deep copy
    for k, v in (hyperparameters or {}).items():
        hp[k] = v
    try:
        probe = make_single_env(env_id, kwargs)
    except ValueError as e:
        raise TrainingError(f"{env_id} {kwargs}: {e}") from None
    obs_names = list(probe.unwrapped.obs_names)
    dropped = list(dict.fromkeys(drop_obs or ()))
    for term in dropped:
        if term not in obs_names:
            raise TrainingError(f"--drop-obs {term!r}: not an observation of {env_id} "
                                f"(it has {', '.join(obs_names)})")
    kept = [i for i, n in enumerate(obs_names) if n not in dropped]
    if not kept:
        raise TrainingError("--drop-obs drops every observation")
    objective = probe.unwrapped.objective
    if tracks is not None and env_id != "HEVLap-v0":
        raise TrainingError("--tracks is for HEVLap-v0")
    if tracks is not None:
        tracks = list(tracks)
        if not tracks:
            raise TrainingError("--tracks: give one or more track names")
        for t in dict.fromkeys(tracks):
            try:
                make_single_env(env_id, {**kwargs, "track": t}).close()
            except ValueError as e:
                raise TrainingError(f"--tracks {t!r}: {e}") from None
    if (shaping_price is not None or shaping_fade or shaping_plan is not None) and not (
            soc_shaping and objective == "endurance"):
        raise TrainingError("--shaping-price, --shaping-fade and --shaping-plan need "
                            "--soc-shaping on objective=endurance")
    if shaping_plan is not None and (shaping_fade or not (np.isfinite(shaping_plan)
                                                          and shaping_plan > 0)):
        raise TrainingError(f"--shaping-plan K must be a number > 0, without --shaping-fade; "
                            f"got {shaping_plan!r}")
    venv = make_training_vec_env(env_id, kwargs, n_envs, seed, tracks, subproc)
    shaping = None
    if soc_shaping:
        if objective == "endurance":
            if shaping_price is None or not (np.isfinite(shaping_price) and shaping_price > 2.5):
                raise TrainingError(f"--soc-shaping on objective=endurance needs --shaping-price "
                                    f"S > 2.5 (the task's own price); got {shaping_price!r}")
            floor = float(probe.unwrapped.soc_floor)
            fade = obs_names.index("lap_progress") if shaping_fade or shaping_plan else None
            # w = K·E_pack/(2·LHV) [g per SOC²]: the price K per unit SOC behind the plan
            plan_w = 0.0 if not shaping_plan else 0.5 * float(shaping_plan) * (
                margin_potential_weight_g(probe, shaping_price) / (shaping_price - 2.5))
            shaping = {"potential": "k*(SOC - soc_floor)" + (
                           "*(1 - lap_progress)" if shaping_fade else
                           " - w*(SOC - plan(lap_progress))**2" if shaping_plan else ""),
                       "price_s": float(shaping_price),
                       "k_g_per_soc": margin_potential_weight_g(probe, shaping_price),
                       "soc_floor": floor, "gamma": 1.0}
            if shaping_plan:
                shaping.update(plan_price_per_soc=float(shaping_plan), w_g_per_soc2=plan_w,
                               plan_end_margin=PLAN_END_MARGIN)
        elif objective == "charge_sustaining":
            floor = fade = None
            plan_w = 0.0
            shaping = {"potential": "-k*|SOC - SOC_init|",
                       "k_g_per_soc": soc_potential_weight_g(probe),
                       "soc_init": float(probe.unwrapped.soc_init), "gamma": 1.0}
        else:
            raise TrainingError("--soc-shaping needs objective=charge_sustaining or endurance "
                                f"(got {objective!r})")
        venv = SOCPotentialShaping(venv, obs_names.index("soc"), float(probe.unwrapped.soc_init),
                                   shaping["k_g_per_soc"], shaping["gamma"], floor, fade,
                                   plan_w, PLAN_END_MARGIN)
    probe.close()
    obs_index = None
    if dropped:
        obs_index = kept
        venv = ObsSelect(venv, kept)
    if action_scale != 1.0:
        venv = ActionScale(venv, action_scale)
    venv = VecNormalize(venv, norm_obs=True, norm_reward=True, clip_obs=10.0,
                        gamma=float(hp.get("gamma", 0.99)))
    algo_cls = PPO if algo == "ppo" else SAC
    if algo == "ppo" and hp["n_steps"] * n_envs < hp["batch_size"]:
        hp["batch_size"] = hp["n_steps"] * n_envs
    model = algo_cls("MlpPolicy", venv, seed=seed, device="cpu", verbose=verbose,
                     tensorboard_log=_tensorboard_dir(out_dir), **hp)
    ckpt_every = checkpoint_freq or eval_freq or max(timesteps // 4, 1)
    callbacks = [CheckpointCallback(save_freq=max(ckpt_every // n_envs, 1),
                                    save_path=str(out_dir / "checkpoints"), name_prefix=name,
                                    save_vecnormalize=True)]
    evaluator = _make_eval_callback(env_id, kwargs, eval_freq if eval_freq > 0 else 10**18,
                                    out_dir, name, verbose, action_scale, obs_index)
    callbacks.append(evaluator)
    t0 = time.perf_counter()
    if max_wall_s is not None:
        callbacks.append(_wall_clock_callback(t0, float(max_wall_s)))
    model.learn(total_timesteps=int(timesteps), callback=CallbackList(callbacks),
                progress_bar=progress, tb_log_name=name)
    wall = time.perf_counter() - t0
    last = evaluator.history[-1] if evaluator.history else None
    # the callback may just have evaluated this very model: do not run (and log) it twice
    final = last if last and last["timesteps"] == model.num_timesteps else evaluator.evaluate()
    final_stats = _normalizer_stats(venv)
    best_path = out_dir / f"{name}_best.zip"
    chosen = "final"
    stats = final_stats
    result = final
    if evaluator.best is not None and evaluator.best is not final and (
        not final["completed"]
        or evaluator.best["return"] > final["return"]
    ):
        chosen = f"best evaluation (at {evaluator.best['timesteps']} steps)"
        stats = evaluator.best_stats
        result = evaluator.best
        best_path.replace(out_dir / f"{name}.zip")
    else:
        _save_folded(model, out_dir / f"{name}.zip", action_scale)
        best_path.unlink(missing_ok=True)
    venv.close()
    card = {
        "name": name,
        "env_id": env_id,
        "env_kwargs": kwargs,
        "obs_names": [obs_names[i] for i in kept],
        "dropped_obs": dropped,
        "algorithm": algo.upper(),
        "policy": "MlpPolicy",
        "hyperparameters": hp,
        "reward": {"env_objective": objective, "soc_potential_shaping": shaping},
        "action_scale": {"k": float(action_scale), "folded_into_policy": action_scale != 1.0},
        "timesteps": int(model.num_timesteps),
        "n_envs": int(n_envs),
        "vec_env": "HEVCycleVectorEnv via BatchedVecEnv" if env_id == "HEVCycle-v0" else (
            "SubprocVecEnv" if subproc and n_envs > 1 else "DummyVecEnv"),
        "training_tracks": list(tracks) if tracks else None,
        "seed": int(seed),
        "timesteps_requested": int(timesteps),
        "max_wall_s": max_wall_s,
        "training_wall_time_s": wall,
        "saved_model": chosen,
        "evaluation": {
            "episode": "one deterministic episode on the training env (seed 0)",
            "policy": result,
            "aecms": evaluator.aecms,
            "gap_to_aecms_pct": result.get("gap_to_aecms_pct"),
            "history": evaluator.history,
        },
        "vec_normalize": stats,
        "versions": _versions(),
        "notes": notes or "",
    }
    card = _jsonable(card)
    (out_dir / f"{name}.json").write_text(json.dumps(card, indent=2) + "\n")
    if stats and not dropped:  # the same statistics for plain SB3's VecNormalize.load
        # (a model that reads some of the env's terms loads through load_model only)
        from hev_gym.agents.sb3 import vecnormalize_path, write_vecnormalize

        write_vecnormalize(card, vecnormalize_path(out_dir / f"{name}.zip"))
    return card


# -- command line --------------------------------------------------------------------------
def parse_tracks(text: str) -> list[str]:
    """Return the track names of ``--tracks``: comma-separated, ``random:A-B`` expanding to
    ``random:A`` … ``random:B``."""
    names: list[str] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        head, _, rng = part.partition(":")
        if head == "random" and "-" in rng:
            a, _, b = rng.partition("-")
            if not (a.isdigit() and b.isdigit() and int(a) <= int(b)):
                raise TrainingError(f"--tracks: {part!r} is not random:A-B with A <= B")
            names.extend(f"random:{i}" for i in range(int(a), int(b) + 1))
        else:
            names.append(part)
    if not names:
        raise TrainingError(f"--tracks {text!r} names no track")
    return names


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit code 2
        self.exit(2, f"train.py: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """Return the ``train.py`` argument parser."""
    p = _Parser(prog="train.py", description="Train an SB3 agent (PPO/SAC) on a hev_gym env.")
    p.add_argument("--env", required=True, help=f"one of {', '.join(ENV_IDS)}")
    p.add_argument("--algo", required=True, help=f"one of {', '.join(ALGOS)}")
    p.add_argument("--control", default="split",
                   help="split, driver or full (default split); HEVLap-v0 also equivalence")
    p.add_argument("--timesteps", type=int, default=100_000, help="total env steps")
    p.add_argument("--n-envs", type=int, default=1, help="parallel envs (cars for a cycle)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="runs", help="output folder (NAME.zip, NAME.json, tb/)")
    p.add_argument("--name", default=None, help="base name of the outputs")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="env kwargs, e.g. track=reference objective=charge_sustaining")
    p.add_argument("--eval-freq", type=int, default=0,
                   help="env steps between evaluation episodes vs A-ECMS (0: at the end only)")
    p.add_argument("--hyperparameters", default=None,
                   help="JSON object overriding the algorithm's defaults")
    p.add_argument("--notes", default=None, help="free text stored in the card")
    p.add_argument("--max-wall-s", type=float, default=None,
                   help="stop training after this many wall seconds")
    p.add_argument("--action-scale", type=float, default=1.0, metavar="K",
                   help="hand the env clip(K·a) (K >= 1, PPO; folded into the saved policy)")
    p.add_argument("--soc-shaping", action="store_true",
                   help="potential-based SOC shaping (charge_sustaining: its terminal penalty; "
                        "endurance: the charge above the floor at --shaping-price)")
    p.add_argument("--shaping-price", type=float, default=None, metavar="S",
                   help="endurance shaping: the price s > 2.5 of the charge above the floor")
    p.add_argument("--shaping-fade", action="store_true",
                   help="endurance shaping: the charge's value fades to 0 over the stint")
    p.add_argument("--shaping-plan", type=float, default=None, metavar="K",
                   help="endurance shaping: the charge's price rises by K per unit SOC behind "
                        "a plan falling linearly to 0.005 above the floor")
    p.add_argument("--tracks", default=None,
                   help="HEVLap-v0: comma-separated training tracks, one per sub-env in turn "
                        "(random:A-B for a range); the evaluation runs on the env's track")
    p.add_argument("--drop-obs", default=None, metavar="TERMS",
                   help="comma-separated observation terms the agent does not see (ablation)")
    p.add_argument("--distil", default=None, metavar="TEACHER",
                   help="HEVLap-v0, --algo ppo: instead of RL, distil the model TEACHER (e.g. "
                        "an equivalence-control agent) into a split policy by DAgger "
                        "(hev_gym.agents.distil) on --tracks")
    p.add_argument("--dagger-iterations", type=int, default=4, metavar="N",
                   help="with --distil: DAgger iterations (default 4)")
    p.add_argument("--distil-net-arch", default=None, metavar="N,N",
                   help="with --distil: the student's MLP layer widths (default 256,256)")
    p.add_argument("--distil-head", default="grid", choices=("grid", "mean"),
                   help="with --distil: the student's action head, a softmax over the split "
                        "grid fitted by cross entropy (default) or an MLP mean fitted by "
                        "least squares")
    p.add_argument("--subproc", action="store_true",
                   help="HEVLap-v0: sub-envs in processes (SubprocVecEnv) instead of DummyVecEnv")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--verbose", type=int, default=0)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``train.py``; return the exit code (2 and one stderr line on a bad argument)."""
    args = build_parser().parse_args(argv)
    try:
        check_arguments(args.env, args.algo, args.timesteps, args.n_envs, args.eval_freq)
        kwargs = parse_env_kwargs(args.env, args.env_kwargs)
        if "control" in kwargs:
            raise TrainingError("give the control mode with --control, not --env-kwargs")
        hp = None
        if args.hyperparameters:
            try:
                hp = json.loads(args.hyperparameters)
            except json.JSONDecodeError as e:
                raise TrainingError(f"--hyperparameters is not a JSON object: {e}") from None
            if not isinstance(hp, dict):
                raise TrainingError("--hyperparameters must be a JSON object")
        if args.distil:
            if args.env != "HEVLap-v0" or args.algo != "ppo" or args.control != "split":
                raise TrainingError("--distil makes a split-control PPO policy for HEVLap-v0: "
                                    "give --env HEVLap-v0 --algo ppo")
            if not args.tracks:
                raise TrainingError("--distil needs --tracks (the stints it learns on)")
            from hev_gym.agents.distil import DEFAULT_NET_ARCH, distil

            net_arch = DEFAULT_NET_ARCH
            if args.distil_net_arch:
                try:
                    net_arch = tuple(int(w) for w in args.distil_net_arch.split(","))
                except ValueError:
                    net_arch = ()
                if not net_arch or min(net_arch) < 1:
                    raise TrainingError(f"--distil-net-arch {args.distil_net_arch!r}: give "
                                        "comma-separated layer widths >= 1, e.g. 256,256")

            card = distil(args.distil, tracks=parse_tracks(args.tracks), env_kwargs=kwargs,
                          out=args.out, name=args.name, seed=args.seed,
                          iterations=args.dagger_iterations, head=args.distil_head,
                          net_arch=net_arch,
                          max_wall_s=args.max_wall_s,
                          progress=not args.no_progress, notes=args.notes)
            print(json.dumps({"model": str(Path(args.out) / f"{card['name']}.zip"),
                              "training_wall_time_s": card["training_wall_time_s"],
                              "policy": card["evaluation"]["policy"],
                              "aecms": card["evaluation"]["aecms"]}, indent=2))
            return 0
        card = train(args.env, args.algo, control=args.control, timesteps=args.timesteps,
                     n_envs=args.n_envs, seed=args.seed, out=args.out, env_kwargs=kwargs,
                     eval_freq=args.eval_freq, progress=not args.no_progress, name=args.name,
                     hyperparameters=hp, notes=args.notes, max_wall_s=args.max_wall_s,
                     soc_shaping=args.soc_shaping, action_scale=args.action_scale,
                     shaping_price=args.shaping_price, shaping_fade=args.shaping_fade,
                     shaping_plan=args.shaping_plan,
                     tracks=parse_tracks(args.tracks) if args.tracks else None,
                     subproc=args.subproc,
                     drop_obs=[t.strip() for t in args.drop_obs.split(",") if t.strip()]
                     if args.drop_obs else None, verbose=args.verbose)
    except TrainingError as e:
        print(f"train.py: error: {e}", file=sys.stderr)
        return 2
    ev = card["evaluation"]
    print(json.dumps({"model": str(Path(args.out) / f"{card['name']}.zip"),
                      "training_wall_time_s": card["training_wall_time_s"],
                      "policy": ev["policy"], "aecms": ev["aecms"]}, indent=2))
    return 0
