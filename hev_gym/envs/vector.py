"""HEVCycle-v0 as a numpy-batched Gymnasium vector env (SPEC §3.2, §10).

``gym.make_vec("HEVCycle-v0", num_envs=N, vectorization_mode="vector_entry_point")``
builds :class:`HEVCycleVectorEnv`: one :class:`~hev_gym.sim.cycle.CycleBatch` of N cars,
stepped with array operations (no Python loop over the envs). Each sub-env follows the
same physics as ``HEVCycleEnv`` — which is that batch with one car — so N single envs and
one N-env give equal trajectories.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike

from hev_gym.components.vehicle import VehicleDesign, load_vehicle
from hev_gym.envs.cycle import check_action, split_action, validate_kwargs
from hev_gym.envs.lifecycle import STEP_BEFORE_RESET, ResetNeeded, copyable_state
from hev_gym.sim.config import ACTION_SIZES
from hev_gym.sim.cycle import CycleBatch
from hev_gym.sim.rewards import objective as get_objective

__all__ = ["HEVCycleVectorEnv"]

VECTOR_RENDER_MODES = ("rgb_array",)
"""``rgb_array``: a list of one frame per sub-env (as Gymnasium's numpy-batched vector envs)."""


class HEVCycleVectorEnv(VectorEnv):
    """N ``HEVCycle-v0`` envs in one numpy batch.

    Arguments are those of :class:`hev_gym.envs.cycle.HEVCycleEnv` (one value for every
    sub-env) plus ``num_envs`` and ``autoreset_mode`` (Gymnasium 1.x semantics,
    https://farama.org/Vector-Autoreset-Mode):

    * ``"NextStep"`` (default): a sub-env that ended is reset by the NEXT ``step`` call,
      which ignores its action and returns its reset observation with reward 0,
      ``terminated = truncated = False`` and its reset info;
    * ``"SameStep"``: it is reset in the step it ends; ``info["final_obs"]`` (object
      array) and ``info["final_info"]`` hold the last observation and info;
    * ``"Disabled"``: the caller resets with ``reset(options={"reset_mask": mask})``;
      stepping an ended sub-env raises ``RuntimeError``.

    Observations (N, n_obs) float32 and actions (N, n_act) in [-1, 1], the single env's
    spaces batched. ``info`` is a dict of arrays (N,), each key with its ``_key`` mask;
    ``info["energy_audit"]`` is present with its mask ``_energy_audit`` True where a
    sub-env ended this step. The env is deterministic: its state never depends on the
    seed (the seed only seeds ``np_random``). With ``render_mode="rgb_array"``, ``render()``
    returns a list of one frame per sub-env.
    """

    env_id = "HEVCycle-v0"
    soc_floor = -1.0
    """No SOC floor on a cycle (as :class:`~hev_gym.envs.cycle.HEVCycleEnv`)."""
    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"],
                "render_fps": 1}

    def __init__(
        self,
        num_envs: int = 1,
        vehicle: str | VehicleDesign = "thesis_neutral",
        cycle: Any = "WLTC",
        control: str = "split",
        objective: str = "charge_sustaining",
        alpha: float = 1.0,
        soc_init: float = 0.6,
        dt: float = 1.0,
        inner_dt: float = 0.1,
        preview_s: float = 10.0,
        render_mode: str | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        **unknown: Any,
    ) -> None:
        self._init_kwargs = dict(
            num_envs=num_envs,
            vehicle=vehicle,
            cycle=cycle,
            control=control,
            objective=objective,
            alpha=alpha,
            soc_init=soc_init,
            dt=dt,
            inner_dt=inner_dt,
            preview_s=preview_s,
            render_mode=render_mode,
            autoreset_mode=autoreset_mode,
            **unknown,
        )
        if (
            isinstance(num_envs, bool)
            or not isinstance(num_envs, (int, np.integer))
            or not 1 <= num_envs <= 10**6
        ):
            raise ValueError(f"num_envs={num_envs!r} must be a whole number in [1, 1000000]")
        validate_kwargs(
            control=control,
            objective=objective,
            alpha=alpha,
            soc_init=soc_init,
            dt=dt,
            inner_dt=inner_dt,
            preview_s=preview_s,
            render_mode=render_mode,
            unknown=unknown,
            render_modes=VECTOR_RENDER_MODES,
        )
        try:
            mode = (
                autoreset_mode
                if isinstance(autoreset_mode, AutoresetMode)
                else AutoresetMode(autoreset_mode)
            )
        except ValueError:
            allowed = ", ".join(m.value for m in AutoresetMode)
            raise ValueError(f"autoreset_mode={autoreset_mode!r} is not one of {allowed}") from None
        from hev_gym.sim.cycles import load_cycle

        self.num_envs = int(num_envs)
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.render_mode = render_mode
        self.design = load_vehicle(vehicle, **{"battery.soc_init": float(soc_init)})
        self.vehicle = self.design.build()
        self.cycle = load_cycle(cycle)
        self.control = control
        self.objective = objective
        self.alpha = float(alpha)
        self.soc_init = float(soc_init)
        self.inner_dt = float(inner_dt)
        self.preview_s = float(preview_s)
        self.batch = CycleBatch(
            self.vehicle,
            self.cycle,
            self.num_envs,
            float(dt),
            self.inner_dt,
            self.soc_init,
            self.preview_s,
        )
        self.obs_names = list(self.batch.obs_names)
        self.single_action_space = spaces.Box(
            -1.0, 1.0, (ACTION_SIZES[control],), dtype=np.float32
        )
        self.single_observation_space = self.batch.observation.space()
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._has_reset = False

    @property
    def dt(self) -> float:
        """Return the env step [s]."""
        return self.batch.n_inner * self.inner_dt

    @property
    def decision_dt(self) -> float:
        """Return the env step [s] as given (the ``dt`` kwarg; the name HEVLap-v0 had)."""
        return self.batch.dt_s

    # -- gym API -----------------------------------------------------------------------
    def reset(
        self,
        *,
        seed: int | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-env (or those of ``options["reset_mask"]``); return (obs, info)."""
        super().reset(seed=seed)
        mask = np.ones(self.num_envs, dtype=bool)
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"], dtype=bool)
            if mask.shape != (self.num_envs,):
                raise ValueError(f"reset_mask has shape {mask.shape}; expected ({self.num_envs},)")
        self.batch.reset(mask)
        self._ended = self._ended & ~mask
        self._has_reset = True
        zeros = self._zero_terms()
        return self.batch.observe(), self._info(zeros, np.zeros(self.num_envs, dtype=bool))

    def step(
        self,
        actions: ArrayLike,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every sub-env; return batched (obs, rewards, terminated, truncated, info)."""
        if not self._has_reset:
            raise ResetNeeded(STEP_BEFORE_RESET)
        n = self.num_envs
        a = check_action(actions, (n, *self.single_action_space.shape), self.control)
        if self.autoreset_mode == AutoresetMode.DISABLED and np.any(self._ended):
            raise RuntimeError(
                f"sub-envs {np.flatnonzero(self._ended).tolist()} ended; with autoreset_mode "
                "'Disabled' reset them with reset(options={'reset_mask': mask}) before stepping"
            )
        restart = self._ended.copy() if self.autoreset_mode == AutoresetMode.NEXT_STEP else None
        b = self.batch
        pedal, split = split_action(self.control, a)
        b.step(pedal, split)
        terminated = b.finished | b.state["failed"]
        terms = b.rewards(self.objective, self.alpha, terminated)
        audit = b.audit()
        if restart is not None and np.any(restart):
            # next-step autoreset: these sub-envs start over and their actions are ignored
            b.reset(restart)
            terminated = terminated & ~restart
            terms = {k: np.where(restart, 0.0, v) for k, v in terms.items()}
        rewards = np.sum(np.stack(list(terms.values())), axis=0) if terms else np.zeros(n)
        truncated = np.zeros(n, dtype=bool)
        info = self._info(terms, terminated, audit)
        obs = b.observe()
        if self.autoreset_mode == AutoresetMode.SAME_STEP and np.any(terminated):
            final_obs = np.full(n, None, dtype=object)
            for i in np.flatnonzero(terminated):  # object array of the ended sub-envs only
                final_obs[i] = obs[i]
            info["final_obs"] = final_obs
            info["_final_obs"] = terminated.copy()
            info["final_info"] = info.copy()
            info["_final_info"] = terminated.copy()
            b.reset(terminated)
            obs = b.observe()
            fresh = self._info(self._zero_terms(), np.zeros(n, dtype=bool))
            for k, v in fresh.items():
                if k in ("energy_audit", "_energy_audit"):
                    continue
                if isinstance(v, np.ndarray) and not k.startswith("_"):
                    info[k] = (
                        np.where(terminated, v, info[k])
                        if v.dtype != object
                        else _pick(terminated, v, info[k])
                    )
            terminated = terminated.copy()
        self._ended = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            self._ended[:] = False
        return obs, rewards, terminated, truncated, info

    def _zero_terms(self) -> dict[str, np.ndarray]:
        return {k: np.zeros(self.num_envs)
                for k in get_objective(self.objective).names(tracking=True)}

    def _info(
        self,
        terms: dict[str, np.ndarray],
        terminated: np.ndarray,
        audit: dict[str, np.ndarray] | None = None,
    ) -> dict[str, Any]:
        b = self.batch
        every = np.ones(self.num_envs, dtype=bool)
        info: dict[str, Any] = {}
        for k, v in b.info_arrays().items():
            info[k] = v
            info[f"_{k}"] = every
        failure = np.full(self.num_envs, None, dtype=object)
        failure[b.state["failed"]] = "fuel_empty"
        info["failure"] = failure
        info["_failure"] = every
        info["reward_terms"] = {**terms, **{f"_{k}": every for k in terms}}
        info["_reward_terms"] = every
        if audit is not None and np.any(terminated):
            info["energy_audit"] = {**audit, **{f"_{k}": terminated for k in audit}}
            info["_energy_audit"] = terminated.copy()
        return info

    # -- baselines' hooks ----------------------------------------------------------------
    def aecms_split(self, throttle_pedal: np.ndarray | None = None) -> np.ndarray:
        """Return the A-ECMS split u* (22) of every sub-env for the coming step, (N,)."""
        return self.batch.aecms_split(throttle_pedal)

    @property
    def kwargs(self) -> dict[str, Any]:
        """Return a copy of the constructor's keyword arguments (to build the same env)."""
        return dict(self._init_kwargs)

    def driver_pedal(self) -> np.ndarray:
        """Return the follower's pedal of every sub-env for the coming step, (N,)."""
        return self.batch.driver_pedal()

    def energy_audit(self) -> dict[str, np.ndarray]:
        """Return the energy audit of every sub-env's episode so far, each (N,)."""
        return self.batch.audit()

    def render(self) -> list[np.ndarray] | None:
        """Return one ``rgb_array`` frame per sub-env (the speed trace with its car on it,
        as the single env draws it); None without a render mode."""
        if self.render_mode is None:
            return None
        from hev_gym.envs.render import cycle_frame

        return [cycle_frame(self.batch, i) for i in range(self.num_envs)]

    # -- copies ---------------------------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        """Return the whole state of every sub-env (``copy.deepcopy``, ``pickle``): the
        batch's arrays, which sub-envs ended, ``np_random``, so a copy continues exactly as
        the original."""
        return copyable_state(self)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)


def _pick(mask: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return an object array with ``a`` where ``mask`` else ``b``."""
    out = b.copy()
    out[mask] = a[mask]
    return out
