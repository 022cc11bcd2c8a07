"""Helpers for stable-baselines3 models: load a saved model (and its card) for any hev_gym env.

A shipped or trained model is ``NAME.zip`` (the SB3 model) with ``NAME.json`` beside it (the
card written by :mod:`hev_gym.agents.training`), which holds the VecNormalize observation statistics
the model was trained with. :func:`load_model` returns a policy with the SB3 ``predict``
signature that normalises observations exactly as VecNormalize did.

For plain SB3 the same statistics ship as ``NAME_vecnormalize.pkl`` (:func:`write_vecnormalize`),
which ``VecNormalize.load`` reads::

    venv = VecNormalize.load("NAME_vecnormalize.pkl", make_vec_env(env_id, env_kwargs=...))
    venv.training, venv.norm_reward = False, False
    model = PPO.load("NAME.zip")
    evaluate_policy(model, venv, n_eval_episodes=1)
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np


class NormalizedPolicy:
    """An SB3 model behind the observation normalisation of VecNormalize.

    ``predict`` maps obs to clip((obs − mean)/√(var + ε), ±clip) and calls the model's
    ``predict``; with no statistics it passes the obs through unchanged. With ``obs_index``
    it first takes those entries of the env's observation (a model trained on some of the
    env's terms, or before a term was added: :func:`load_model` matches them by name).

    Attributes:
        model: the SB3 model (PPO or SAC).
        card: the model's card (empty when none was found).
        obs_index: the env's observation entries the model reads, in its order (None: all).
    """

    def __init__(self, model: Any, stats: dict[str, Any] | None = None,
                 card: dict[str, Any] | None = None,
                 obs_index: list[int] | None = None) -> None:
        self.model = model
        self.card = dict(card or {})
        self.obs_index = None if obs_index is None else np.asarray(obs_index, dtype=np.intp)
        self.observation_space = model.observation_space
        self.action_space = model.action_space
        if stats:
            self.obs_mean = np.asarray(stats["obs_mean"], dtype=np.float64)
            self.obs_std = np.sqrt(np.asarray(stats["obs_var"], dtype=np.float64) + float(stats["epsilon"]))
            self.clip_obs = float(stats["clip_obs"])
        else:
            self.obs_mean = self.obs_std = None
            self.clip_obs = None

    def normalize(self, obs: Any) -> np.ndarray:
        """Return the observation as the model saw it during training (float32)."""
        o = np.asarray(obs, dtype=np.float64)
        if self.obs_index is not None:
            o = o[..., self.obs_index]
        if self.obs_mean is None:
            return o.astype(np.float32)
        return np.clip((o - self.obs_mean) / self.obs_std, -self.clip_obs, self.clip_obs).astype(np.float32)

    def predict(
        self,
        obs: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return (action, state) of the model for the (un-normalised) env observation."""
        return self.model.predict(self.normalize(obs), state=state, episode_start=episode_start,
                                  deterministic=deterministic)


class EquivalencePolicy:
    """A model trained in HEVLap-v0's ``equivalence`` control, driving a ``split`` env.

    The model's action a sets the equivalence factor s = 2.5·4^a
    (:func:`hev_gym.sim.config.equivalence_factor_from_action`, a clipped to [−1, 1] as
    the env clips it) and the env's ECMS minimisation (22) turns s into the split
    (``env.ecms_split``), exactly as the ``equivalence`` env does, so the agent runs in
    ``hev-gym compare`` beside the split baselines on the same env.

    Attributes:
        policy: the model's policy (a :class:`NormalizedPolicy`).
        env: the split-control HEVLap-v0 (unwrapped) it splits in.
    """

    def __init__(self, policy: Any, env: Any) -> None:
        self.policy = policy
        self.env = env.unwrapped
        self.card = getattr(policy, "card", {})
        self.observation_space = policy.observation_space
        self.action_space = env.action_space

    def predict(
        self,
        obs: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return ([u], state): the ECMS split at the s the model sets for ``obs``."""
        a, state = self.policy.predict(obs, state=state, episode_start=episode_start,
                                       deterministic=deterministic)
        return np.array([self.split(float(np.asarray(a, dtype=np.float64).reshape(-1)[0]))]), state

    def split(self, a: float) -> float:
        """Return the env's ECMS split at the s that the model's action ``a`` sets."""
        from hev_gym.sim.config import equivalence_factor_from_action

        return self.env.ecms_split(equivalence_factor_from_action(min(max(a, -1.0), 1.0)))


def read_card(path: str | Path) -> dict[str, Any] | None:
    """Return the card ``NAME.json`` beside ``NAME.zip`` (None when there is none)."""
    card_path = Path(path).with_suffix(".json")
    if not card_path.is_file():
        return None
    try:
        return json.loads(card_path.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{card_path}: not a valid model card ({e})") from None


def load_model(path: str | Path, env: Any = None) -> Any:
    """Return a policy for the SB3 model saved at ``path`` (PPO or SAC).

    With a card (``NAME.json``) beside the file, the result is a :class:`NormalizedPolicy`
    that applies the stored observation normalisation; without one, the bare SB3 model.
    If ``env`` is given, its observation and action shapes must match the model's; where
    the card's ``obs_names`` differ from the env's (a model trained without some of the
    env's terms, ``train.py --drop-obs``, or before a term was added) the policy reads the
    card's entries from the env's observation by name.

    Raises:
        ValueError: naming the file, when it is missing, not an SB3 PPO/SAC model, or does
            not fit ``env``.
    """
    from stable_baselines3 import PPO, SAC

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: model file not found")
    card = read_card(path)
    algos = {"PPO": PPO, "SAC": SAC}
    order = [PPO, SAC]
    if card and str(card.get("algorithm", "")).upper() in algos:
        order = [algos[str(card["algorithm"]).upper()]]
    errors = []
    model = None
    for algo in order:
        try:
            model = algo.load(str(path), env=None, device="cpu")
            break
        except Exception as e:  # noqa: BLE001 - try the next algorithm, report all
            errors.append(f"{algo.__name__}: {e}")
    if model is None:
        raise ValueError(f"{path}: not a loadable PPO/SAC model ({'; '.join(errors)})")
    obs_index = None
    env_names = list(getattr(getattr(env, "unwrapped", env), "obs_names", None) or [])
    card_names = list(card.get("obs_names") or []) if card else []
    if env is not None and card_names and env_names and card_names != env_names:
        missing = [n for n in card_names if n not in env_names]
        if missing:
            raise ValueError(f"{path}: the model reads {missing}, which the env does not "
                             f"observe (it observes {env_names})")
        obs_index = [env_names.index(n) for n in card_names]
    if env is not None:
        for what, mine, theirs in (
            ("observation", model.observation_space.shape,
             (len(obs_index),) if obs_index is not None else env.observation_space.shape),
            ("action", model.action_space.shape, env.action_space.shape),
        ):
            if tuple(mine) != tuple(theirs):
                trained = f" (trained on {card['env_id']} {card.get('env_kwargs', {})})" if card else ""
                raise ValueError(
                    f"{path}: the model's {what} shape {tuple(mine)} does not match the env's "
                    f"{tuple(theirs)}{trained}"
                )
    if card is None:
        return model
    policy = NormalizedPolicy(model, card.get("vec_normalize"), card, obs_index)
    trained_control = card.get("env_kwargs", {}).get("control")
    env_control = getattr(getattr(env, "unwrapped", env), "control", None)
    if env is not None and trained_control == "equivalence" and env_control != "equivalence":
        if env_control != "split" or not hasattr(env.unwrapped, "ecms_split"):
            raise ValueError(f"{path}: a model trained in equivalence control drives an "
                             f"HEVLap-v0 in 'split' or 'equivalence' control, not "
                             f"{getattr(env, 'spec', None) and env.spec.id} in {env_control!r}")
        return EquivalencePolicy(policy, env)
    return policy


def vecnormalize_path(model_path: str | Path) -> Path:
    """Return the ``NAME_vecnormalize.pkl`` beside ``NAME.zip``."""
    p = Path(model_path)
    return p.with_name(f"{p.stem}_vecnormalize.pkl")


def write_vecnormalize(card: dict[str, Any], path: str | Path) -> Path:
    """Write the card's observation statistics as an SB3 ``VecNormalize`` pickle at ``path``
    (observations normalised as in training, rewards not, ``training`` off), for
    ``VecNormalize.load``; return the path.

    Raises:
        ValueError: a card without ``vec_normalize`` statistics.
    """
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import hev_gym  # noqa: F401 - registers the env ids

    stats = card.get("vec_normalize")
    if not stats:
        raise ValueError(f"card {card.get('name')!r} has no vec_normalize statistics")
    env_id, kwargs = card["env_id"], dict(card.get("env_kwargs", {}))
    venv = DummyVecEnv([lambda: gym.make(env_id, **kwargs)])
    norm = VecNormalize(venv, norm_obs=True, norm_reward=False, clip_obs=float(stats["clip_obs"]),
                        epsilon=float(stats["epsilon"]))
    norm.obs_rms.mean = np.asarray(stats["obs_mean"], dtype=np.float64)
    norm.obs_rms.var = np.asarray(stats["obs_var"], dtype=np.float64)
    norm.training = False
    out = Path(path)
    norm.save(str(out))
    venv.close()
    return out


def _grid_policy_class():
    import torch
    from stable_baselines3.common.policies import ActorCriticPolicy
    from torch import nn

    class _GridHead(nn.Module):
        """logits over the split grid → the policy's mean: the expected split under
        softmax(logits / temperature)."""

        def __init__(self, latent_dim: int, grid: list[float], temperature: float) -> None:
            super().__init__()
            self.linear = nn.Linear(latent_dim, len(grid))
            self.register_buffer("grid", torch.as_tensor(grid, dtype=torch.float32))
            self.temperature = float(temperature)

        def logits(self, latent: torch.Tensor) -> torch.Tensor:
            return self.linear(latent)

        def forward(self, latent: torch.Tensor) -> torch.Tensor:
            p = torch.softmax(self.linear(latent) / self.temperature, dim=-1)
            return (p @ self.grid)[..., None]

    class GridSplitPolicy(ActorCriticPolicy):
        """SB3 actor-critic for a one-dimensional split action whose Gaussian mean is the
        expected split under a softmax over a grid of splits (the vehicle's ECMS grid).

        An MLP mean regressed onto a piecewise-constant target (the ECMS argmin jumps
        between pure electric and charging) averages the two sides of each jump into a
        split neither side would choose; a softmax over the grid learns the jump as a
        classification (:func:`hev_gym.agents.distil.distil` fits its logits by cross
        entropy) and its mean stays on one side except within the blurred boundary. Every
        other part (the log-std, the critic, ``predict``) is SB3's ``ActorCriticPolicy``,
        so ``PPO.load`` and PPO training use it as any policy.

        Args:
            split_grid: the grid of splits u ∈ [−1, 1] (ascending).
            temperature: the softmax temperature of the mean (< 1 sharpens it).
        """

        def __init__(self, *args: Any, split_grid: list[float] | None = None,
                     temperature: float = 1.0, **kwargs: Any) -> None:
            if not split_grid or len(split_grid) < 2:
                raise ValueError(f"split_grid={split_grid!r}: give two or more splits")
            if not (float(temperature) > 0.0):
                raise ValueError(f"temperature={temperature!r} must be > 0")
            self.split_grid = [float(u) for u in split_grid]
            self.temperature = float(temperature)
            super().__init__(*args, **kwargs)

        def _build(self, lr_schedule: Any) -> None:
            super()._build(lr_schedule)
            self.action_net = _GridHead(self.mlp_extractor.latent_dim_pi, self.split_grid,
                                        self.temperature)
            self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1),
                                                  **self.optimizer_kwargs)

        def _get_constructor_parameters(self) -> dict[str, Any]:
            data = super()._get_constructor_parameters()
            data.update(split_grid=self.split_grid, temperature=self.temperature)
            return data

    return GridSplitPolicy


def __getattr__(name: str) -> Any:
    """``GridSplitPolicy`` is built on first use (torch and SB3 load only then)."""
    if name == "GridSplitPolicy":
        cls = _grid_policy_class()
        cls.__module__ = __name__
        cls.__qualname__ = "GridSplitPolicy"
        globals()["GridSplitPolicy"] = cls
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
