"""Distil a teacher into a split-control PPO policy by DAgger (HEVLap-v0).

The split u is the action that matters on the endurance stint, but a policy that outputs it
directly must learn two things at once: the ECMS trade of (22) at every step and the SOC
plan over 20 km. An ``equivalence``-control agent learns only the plan (its action sets s;
the env's ECMS minimisation splits), and learns it quickly. :func:`distil` copies such a
teacher into a student that outputs u from the observation alone, with DAgger (Ross,
Gordon and Bagnell 2011, "A reduction of imitation learning and structured prediction to
no-regret online learning"):

1. the teacher drives one stint on each training track; every step's observation is stored
   with the teacher's split for it (for an ``equivalence`` model: the ECMS split at the s
   its model sets, :class:`hev_gym.agents.sb3.EquivalencePolicy`);
2. the student is fitted to the stored splits: by default (``head="grid"``) a
   :class:`hev_gym.agents.sb3.GridSplitPolicy`, whose logits over the vehicle's ECMS split
   grid are fitted by cross entropy to the teacher's grid point (the argmin jumps between
   pure electric and charging, and a least-squares mean would average the two sides);
   with ``head="mean"`` an ``MlpPolicy``'s mean, by least squares;
3. the student drives the next stints, and the teacher labels the states it visits (so the
   student learns to recover from its own mistakes); the data accumulate; back to 2.

The student is an SB3 ``PPO`` policy saved with a card like :func:`train`'s: the
observation statistics of the first stints (as VecNormalize's), one evaluation per
iteration on the env's own track, the best completed one kept. ``load_model`` and plain
``PPO.load`` read it like any trained model. The card's training time adds the teacher's.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np
from hev_gym.agents.training import (
    TrainingError,
    _eval_row_summary,
    _jsonable,
    _versions,
    make_single_env,
)

ENV_ID = "HEVLap-v0"
DEFAULT_NET_ARCH = (256, 256)
"""The student's MLP: wider than the RL agents' 64×64, for the kinks of the ECMS's argmin."""
HEADS = ("grid", "mean")
"""The student's action head (:func:`distil`'s ``head``)."""
GRID_TEMPERATURE = 0.25
"""The grid head's softmax temperature at run time: the mean stays near the most likely
split except where two splits are nearly as likely."""
CLIP_OBS = 10.0
EPSILON = 1e-8
"""The observation normalisation of the card (VecNormalize's defaults)."""


def _teacher_split(teachers: list[Any], obs: np.ndarray) -> np.ndarray:
    """Return the teachers' splits for their envs' observations (one row each); an
    ``equivalence`` model's policy runs once on the whole batch."""
    from hev_gym.agents.sb3 import EquivalencePolicy

    if all(isinstance(t, EquivalencePolicy) for t in teachers):
        a, _ = teachers[0].policy.predict(obs, deterministic=True)
        a = np.asarray(a, dtype=np.float64).reshape(len(teachers), -1)[:, 0]
        return np.array([t.split(float(x)) for t, x in zip(teachers, a, strict=True)])
    return np.array([float(np.asarray(t.predict(o, deterministic=True)[0]).reshape(-1)[0])
                     for t, o in zip(teachers, obs, strict=True)])


def _stints(envs: list[Any], teachers: list[Any], act: Any) -> tuple[np.ndarray, np.ndarray]:
    """Run one stint on every env at once; return (observations, the teachers' splits).

    ``act(obs, teacher_u)`` returns the splits the envs are driven by.
    """
    obs = np.stack([e.reset(seed=0)[0] for e in envs])
    live = list(range(len(envs)))
    xs, ys = [], []
    while live:
        o = obs[live]
        u_t = _teacher_split([teachers[i] for i in live], o)
        u = act(o, u_t)
        xs.append(o)
        ys.append(u_t)
        still = []
        for j, i in enumerate(live):
            obs[i], _, term, trunc, _ = envs[i].step(np.array([u[j]], dtype=np.float64))
            if not (term or trunc):
                still.append(i)
        live = still
    return np.concatenate(xs), np.concatenate(ys)


def distil(
    teacher: str | Path,
    *,
    tracks: list[str],
    env_kwargs: dict[str, Any] | None = None,
    out: str | Path = "runs",
    name: str | None = None,
    seed: int = 0,
    iterations: int = 4,
    gradient_steps: int = 4000,
    batch_size: int = 2048,
    learning_rate: float = 1e-3,
    net_arch: tuple[int, ...] = DEFAULT_NET_ARCH,
    head: str = "grid",
    temperature: float = GRID_TEMPERATURE,
    max_wall_s: float | None = None,
    progress: bool = True,
    notes: str | None = None,
) -> dict[str, Any]:
    """Distil ``teacher`` (a model path; an ``equivalence``-control model splits through the
    env's ECMS) into a split-control PPO policy on HEVLap-v0; write ``NAME.zip`` and
    ``NAME.json`` (the card) into ``out`` and return the card.

    Args:
        teacher: the teacher model (``NAME.zip`` with its card).
        tracks: the training tracks, one stint each per iteration.
        env_kwargs: HEVLap-v0 kwargs (the evaluation runs on their track); ``control`` is
            ``split``.
        iterations: DAgger iterations (the first driven by the teacher).
        gradient_steps, batch_size, learning_rate: the regression per iteration (Adam).
        net_arch: the student's MLP.
        head: ``"grid"`` (default): the mean is the expected split under a softmax over the
            vehicle's ECMS split grid (:class:`hev_gym.agents.sb3.GridSplitPolicy`), fitted
            by cross entropy to the teacher's split; ``"mean"``: an MLP mean fitted by
            least squares.
        temperature: the grid head's softmax temperature at run time.
        max_wall_s: stop after the iteration that passes this many seconds.

    Raises:
        TrainingError: a bad argument (one-line message).
    """
    import torch
    from hev_gym.agents.registry import make_policy
    from hev_gym.agents.sb3 import NormalizedPolicy, load_model, read_card
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import DummyVecEnv

    from hev_gym.envs.evaluate import run_episode

    if iterations < 1 or gradient_steps < 1 or batch_size < 1:
        raise TrainingError(f"iterations={iterations}, gradient_steps={gradient_steps} and "
                            f"batch_size={batch_size} must be >= 1")
    if not tracks:
        raise TrainingError("distil: give one or more training tracks")
    if head not in HEADS:
        raise TrainingError(f"distil: head={head!r}; choose one of {list(HEADS)}")
    teacher = Path(teacher)
    teacher_card = read_card(teacher) if teacher.is_file() else None
    if teacher_card is None:
        raise TrainingError(f"distil: {teacher}: no model with a card (NAME.zip + NAME.json)")
    kwargs = {**(env_kwargs or {}), "control": "split"}
    torch.set_num_threads(1)
    set_random_seed(seed)
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    name = name or f"lap_split_distil_s{seed}"
    t0 = time.perf_counter()
    try:
        envs = [make_single_env(ENV_ID, {**kwargs, "track": t}) for t in tracks]
        eval_env = make_single_env(ENV_ID, kwargs)
    except ValueError as e:
        raise TrainingError(f"{ENV_ID} {kwargs}: {e}") from None
    teachers = [load_model(teacher, e) for e in envs]
    ref, _ = run_episode(eval_env, make_policy("aecms", eval_env), seed=0)
    aecms = _eval_row_summary(ref)
    hp: dict[str, Any] = {"net_arch": list(net_arch), "log_std_init": -2.0}
    policy_class: Any = "MlpPolicy"
    grid = np.asarray(eval_env.unwrapped.sim.powertrain.tables.split_grid, dtype=np.float64)
    if head == "grid":
        from hev_gym.agents.sb3 import GridSplitPolicy

        policy_class = GridSplitPolicy
        hp.update(split_grid=grid.tolist(), temperature=float(temperature))
    model = PPO(policy_class, DummyVecEnv([lambda: make_single_env(ENV_ID, kwargs)]), seed=seed,
                device="cpu", policy_kwargs=dict(hp))
    pol = model.policy
    actor = [*pol.mlp_extractor.policy_net.parameters(), *pol.action_net.parameters()]
    optim = torch.optim.Adam(actor, lr=learning_rate)
    gen = torch.Generator().manual_seed(seed)
    stats: dict[str, Any] | None = None
    xs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    history: list[dict[str, Any]] = []
    best: dict[str, Any] | None = None
    best_path = out_dir / f"{name}_best.zip"
    bar = _bar(iterations, progress)

    def normalise(o: np.ndarray) -> np.ndarray:
        assert stats is not None
        return np.clip((o - np.asarray(stats["obs_mean"])) / np.sqrt(np.asarray(stats["obs_var"])
                       + EPSILON), -CLIP_OBS, CLIP_OBS).astype(np.float32)

    def student(o: np.ndarray, u_t: np.ndarray) -> np.ndarray:
        a, _ = model.predict(normalise(o), deterministic=True)
        return np.asarray(a, dtype=np.float64).reshape(-1)

    for k in range(iterations):
        x, y = _stints(envs, teachers, (lambda o, u_t: u_t) if k == 0 else student)
        xs.append(x)
        ys.append(y)
        if stats is None:
            stats = {"obs_mean": x.mean(axis=0).tolist(), "obs_var": x.var(axis=0).tolist(),
                     "clip_obs": CLIP_OBS, "epsilon": EPSILON, "norm_reward": False}
        X = torch.as_tensor(normalise(np.concatenate(xs)))
        y = np.concatenate(ys)
        Y = torch.as_tensor(y, dtype=torch.float32)[:, None]
        label = torch.as_tensor(np.abs(y[:, None] - grid[None, :]).argmin(axis=1))
        pol.set_training_mode(True)
        for _ in range(gradient_steps):
            idx = torch.randint(0, X.shape[0], (min(batch_size, X.shape[0]),), generator=gen)
            latent = pol.mlp_extractor.forward_actor(pol.extract_features(X[idx]))
            if head == "grid":
                loss = torch.nn.functional.cross_entropy(pol.action_net.logits(latent), label[idx])
            else:
                loss = torch.mean((pol.action_net(latent) - Y[idx]) ** 2)
            optim.zero_grad()
            loss.backward()
            optim.step()
        pol.set_training_mode(False)
        row, _ = run_episode(eval_env, NormalizedPolicy(model, stats), seed=0)
        s = _eval_row_summary(row)
        with torch.no_grad():  # the fitted mean's error on (up to) 65536 of the samples
            idx = torch.randperm(X.shape[0], generator=gen)[:65536]
            fit = float(torch.mean((pol.action_net(pol.mlp_extractor.forward_actor(
                pol.extract_features(X[idx]))) - Y[idx]) ** 2))
        ref_fuel, fuel = aecms["soc_corrected_fuel_L_per_100km"], s["soc_corrected_fuel_L_per_100km"]
        s["gap_to_aecms_pct"] = 100.0 * (fuel / ref_fuel - 1.0) if s["completed"] else None
        s.update(iteration=k, timesteps=int(sum(len(v) for v in xs)),
                 wall_s=time.perf_counter() - t0, fit_loss=float(loss.detach()), fit_mse=fit)
        history.append(s)
        if s["completed"] and (best is None or s["return"] > best["return"]):
            best = s
            model.save(str(best_path))
        bar(k, s)
        if max_wall_s is not None and time.perf_counter() - t0 >= max_wall_s:
            break
    wall = time.perf_counter() - t0
    final = history[-1]
    if best is not None and best is not final:
        chosen, result = f"best evaluation (iteration {best['iteration']})", best
        best_path.replace(out_dir / f"{name}.zip")
    else:
        chosen, result = "final", final
        model.save(str(out_dir / f"{name}.zip"))
        best_path.unlink(missing_ok=True)
    teacher_wall = float(teacher_card.get("training_wall_time_s") or 0.0)
    obs_names = list(eval_env.unwrapped.obs_names)
    card = {
        "name": name,
        "env_id": ENV_ID,
        "env_kwargs": kwargs,
        "obs_names": obs_names,
        "dropped_obs": [],
        "algorithm": "PPO",
        "policy": "GridSplitPolicy" if head == "grid" else "MlpPolicy",
        "hyperparameters": {"policy_kwargs": hp, "learning_rate": learning_rate,
                            "batch_size": batch_size, "gradient_steps": gradient_steps},
        "reward": {"env_objective": eval_env.unwrapped.objective,
                   "soc_potential_shaping": teacher_card.get("reward", {}).get(
                       "soc_potential_shaping")},
        "action_scale": {"k": 1.0, "folded_into_policy": False},
        "timesteps": int(teacher_card.get("timesteps", 0)) + final["timesteps"],
        "n_envs": len(envs),
        "vec_env": "lock-step single envs (DAgger rollouts)",
        "training_tracks": list(tracks),
        "seed": int(seed),
        "max_wall_s": max_wall_s,
        "training_wall_time_s": teacher_wall + wall,
        "saved_model": chosen,
        "distillation": {
            "method": "DAgger: iteration 0 driven by the teacher, later ones by the student; "
                      "every visited state labelled with the teacher's split; "
                      + ("cross entropy of the grid head's logits (the teacher's split's "
                         "grid point)" if head == "grid" else "MSE on the policy's mean action"),
            "head": head,
            "teacher": str(teacher), "teacher_name": teacher_card.get("name"),
            "teacher_control": teacher_card.get("env_kwargs", {}).get("control"),
            "teacher_timesteps": int(teacher_card.get("timesteps", 0)),
            "teacher_training_wall_time_s": teacher_wall, "distillation_wall_time_s": wall,
            "iterations": len(history), "samples": final["timesteps"],
        },
        "evaluation": {
            "episode": "one deterministic episode on the training env (seed 0)",
            "policy": result, "aecms": aecms,
            "gap_to_aecms_pct": result.get("gap_to_aecms_pct"), "history": history,
        },
        "vec_normalize": stats,
        "versions": _versions(),
        "notes": notes or "",
    }
    card = _jsonable(card)
    (out_dir / f"{name}.json").write_text(json.dumps(card, indent=2) + "\n")
    from hev_gym.agents.sb3 import vecnormalize_path, write_vecnormalize

    write_vecnormalize(card, vecnormalize_path(out_dir / f"{name}.zip"))
    for e in envs + [eval_env]:
        e.close()
    return card


def _bar(total: int, progress: bool) -> Any:
    """Return ``tick(k, summary)``: a tqdm bar over the iterations (or silent)."""
    if not progress:
        return lambda k, s: None
    from tqdm.auto import tqdm

    bar = tqdm(total=total, desc="DAgger", unit="iteration")

    def tick(k: int, s: dict[str, Any]) -> None:
        bar.update(1)
        bar.set_postfix(ret=f"{s['return']:.1f}", soc=f"{s['soc_end']:.4f}")
        if k + 1 == total:
            bar.close()

    return tick
