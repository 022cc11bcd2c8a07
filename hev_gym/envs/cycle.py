"""HEVCycle-v0: a drive cycle with the full thesis powertrain on a 1-D chassis (SPEC §3.2).

The physics of a whole batch of cars lives in :class:`hev_gym.sim.cycle.CycleBatch` (numpy
arrays of shape (N,), no Python loop over cars). :class:`HEVCycleEnv` is that batch with
N = 1 and ``hev_gym.envs.vector.HEVCycleVectorEnv`` the same batch with N cars, so the two
give the same trajectories by construction; the env adds the spaces, the action checks,
the reward (``hev_gym.sim.rewards``) and the episode's end.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from hev_gym.components.vehicle import VehicleDesign, load_vehicle
from hev_gym.core.checks import unknown_name_error
from hev_gym.envs.lifecycle import STEP_AFTER_END, STEP_BEFORE_RESET, ResetNeeded, copyable_state
from hev_gym.kernels import cycle as kc
from hev_gym.kernels.objective import fuel_L_per_100km, soc_corrected_fuel_kg
from hev_gym.sim.config import ACTION_SIZES, CONTROL_MODES, validate_common
from hev_gym.sim.cycle import FAILURES, CycleBatch
from hev_gym.sim.cycles import load_cycle
from hev_gym.sim.observations import CYCLE
from hev_gym.sim.rewards import CYCLE_OBJECTIVES

__all__ = [
    "CONTROL_MODES",
    "FAILURES",
    "KWARGS",
    "OBJECTIVES",
    "CycleBatch",
    "HEVCycleEnv",
    "check_action",
    "cycle_result_row",
    "split_action",
    "validate_kwargs",
]

OBJECTIVES = CYCLE_OBJECTIVES
KWARGS = (
    "vehicle",
    "cycle",
    "control",
    "objective",
    "alpha",
    "soc_init",
    "dt",
    "inner_dt",
    "preview_s",
    "render_mode",
)

RENDER_MODES = ("rgb_array", "human")
"""``rgb_array``: the speed trace with the car on it (:func:`hev_gym.envs.render.cycle_frame`);
``human``: the same in a window, offscreen only where no display is usable."""
MAX_DT_S = 60.0
"""The longest env step [s]."""
MAX_INNER_DT_S = 1.0
"""The longest sub-step [s] (the 1-D chassis is stable to 1 s)."""


def validate_kwargs(
    *,
    control: str,
    objective: str,
    alpha: float,
    soc_init: float,
    dt: float,
    inner_dt: float,
    preview_s: float,
    render_mode: str | None,
    unknown: dict[str, Any],
    render_modes: tuple[str, ...] = RENDER_MODES,
) -> int:
    """Return the number of physics sub-steps per env step; raise ``ValueError`` naming a
    bad or unknown kwarg (shared by the single and the vector env, whose ``render_modes``
    differ; the kwargs both envs share are :func:`hev_gym.sim.config.validate_common`'s)."""
    if unknown:
        name = sorted(unknown)[0]
        raise unknown_name_error("HEVCycle-v0 kwarg", name, KWARGS)
    n_inner = validate_common(
        control=control, objective=objective, objectives=OBJECTIVES, alpha=alpha,
        soc_init=soc_init, dt=dt, inner_dt=inner_dt, max_dt_s=MAX_DT_S,
        max_inner_dt_s=MAX_INNER_DT_S, render_mode=render_mode, render_modes=render_modes,
    )
    if isinstance(preview_s, bool) or not isinstance(preview_s, (int, float, np.floating, np.integer)):
        raise ValueError(f"preview_s={preview_s!r} must be a number")
    if not 0.0 <= preview_s <= 60.0:
        raise ValueError(f"preview_s={preview_s!r} is out of range; allowed [0, 60] s")
    return n_inner


@CYCLE.document
class HEVCycleEnv(gym.Env):
    """## Description

    A drive cycle (WLTC, NEDC, UDDS, HWFET, FTP-75 or any speed trace) driven by the
    thesis's parallel HEV (Part I) on a 1-D longitudinal chassis: me·dv/dt = F_axle −
    rolling resistance (9) − drag (96) − friction brakes, with the effective mass of (90)
    in the engaged gear. A feed-forward + PI follower (``hev_gym.sim.cycle_driver``) presses
    the pedal to follow the trace; the agent replaces the power-split device
    (``control="split"``), the pedal (``"driver"``) or both (``"full"``). Each env step
    lasts ``dt`` seconds; inside it the pedal, gearbox, powertrain and chassis run at
    ``inner_dt``. The physics is :class:`CycleBatch` with one car; the vector env
    (``gym.make_vec(..., vectorization_mode="vector_entry_point")``) is the same batch
    with N cars and gives the same trajectories.

    ## Action Space

    | control | action | meaning |
    |---|---|---|
    | `split` | `[u]` | torque split (23), u ∈ [-1, 1]; u < 0: the engine charges the battery; the follower drives |
    | `driver` | `[pedal]` | > 0 throttle k, < 0 brake kb, held over the step; A-ECMS splits |
    | `full` | `[pedal, u]` | both |

    Values outside [-1, 1] are clipped; NaN/inf or a wrongly shaped action raises
    ``ValueError`` (the state is untouched).

    ## Observation Space

    ``Box(-10, 10, (16 + n_preview,), float32)``; ``env.unwrapped.obs_names`` names the
    entries, the terms of :data:`hev_gym.sim.observations.CYCLE` (value × scale, clipped
    to [-10, 10]):

    OBSERVATION_TABLE

    ## Rewards

    The objectives of ``hev_gym.sim.rewards`` (terms, units, weights): ``objective=
    "charge_sustaining"`` (default, grams of fuel: fuel + 2.5·electrochemical energy/LHV,
    and at the end 10·abs(SOC_end − SOC_init)·E_pack/LHV), ``"soc_corrected"`` (grams:
    fuel + electrochemical energy/(0.26·LHV), no terminal term, so the return is minus the
    SOC-corrected fuel ``compare`` ranks cycles by) and ``"thesis"`` (seconds: the return
    is −FO of (120)); each with the tracking term −w·∫(v − v*)² dt (1 g·s/m², 0.1 s·s/m²)
    and a failure term on ``fuel_empty``. The reward always equals
    ``sum(info["reward_terms"].values())`` (every key is present every step).

    ## Episode End

    ``terminated`` when the cycle's last sample is reached (or on ``fuel_empty``,
    ``info["failure"]``); never ``truncated`` (the cycle is finite). At the end
    ``info["energy_audit"]`` holds fuel + electrochemical = kinetic change + named
    losses (powertrain, friction brakes, rolling, drag, driveline coupling) and its
    ``relative_error`` (< 0.2 %).

    ## Info

    Every step: ``t_s``, ``distance_m``, ``speed_kmh``, ``target_speed_kmh``,
    ``speed_error_kmh``, ``speed_rmse_kmh`` (so far), ``accel_m_s2``, ``gear``, ``soc``,
    ``fuel_g``, ``Et_J``, ``Ee_J``, ``FO``, ``ice_torque_Nm``, ``ice_rpm``,
    ``etm_torque_Nm``, ``etm_rpm``, ``brake_torque_Nm``, ``regen_J``, ``winding_C``,
    ``magnet_C``, ``esp_active`` (always False), ``x_m`` (= distance), ``y_m`` (0),
    ``throttle_pedal``, ``brake_pedal``, ``split``, ``equivalence_factor``, ``failure``,
    ``reward_terms``.

    ## Arguments

    | kwarg | default | |
    |---|---|---|
    | `vehicle` | `"thesis_neutral"` | bundled name, TOML path or VehicleDesign |
    | `cycle` | `"WLTC"` | name (WLTC, WLTC3a, NEDC, UDDS, HWFET, FTP75), CSV path (time_s, speed_kmh), (t [s], v [m/s]) arrays or a DriveCycle |
    | `control` | `"split"` | `split`, `driver`, `full` |
    | `objective` | `"charge_sustaining"` | `charge_sustaining`, `soc_corrected`, `thesis` |
    | `alpha` | `1.0` | αFO of (120) |
    | `soc_init` | `0.6` | |
    | `dt` | `1.0` | s, env step |
    | `inner_dt` | `0.1` | s, pedal/gearbox/powertrain/chassis step |
    | `preview_s` | `10.0` | s of trace ahead in the observation (0: none) |
    | `render_mode` | `None` | `rgb_array` (the speed trace with the car on it), `human` (the same in a window) |

    Unknown kwargs raise ``ValueError`` with the nearest valid name. Without a usable
    display, ``human`` draws its frames offscreen and warns once (never ends the process).

    ## Version History

    * v0: initial release.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 1}
    env_id = "HEVCycle-v0"
    soc_floor = -1.0
    """No SOC floor on a cycle (the charge-sustaining terminal term prices the SOC)."""

    def __init__(
        self,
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
        **unknown: Any,
    ) -> None:
        self._init_kwargs = dict(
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
            **unknown,
        )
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
        )
        self.design = load_vehicle(vehicle, **{"battery.soc_init": float(soc_init)})
        self.vehicle = self.design.build()
        self.cycle = load_cycle(cycle)
        self.control = control
        self.objective = objective
        self.alpha = float(alpha)
        self.soc_init = float(soc_init)
        self.inner_dt = float(inner_dt)
        self.preview_s = float(preview_s)
        self.render_mode = render_mode
        self.batch = CycleBatch(
            self.vehicle,
            self.cycle,
            1,
            float(dt),
            self.inner_dt,
            self.soc_init,
            self.preview_s,
        )
        self.obs_names = list(self.batch.obs_names)
        self.action_space = spaces.Box(-1.0, 1.0, (ACTION_SIZES[control],), dtype=np.float32)
        self.observation_space = self.batch.observation.space()
        self.done = False
        self._has_reset = False
        self._window = None

    @property
    def dt(self) -> float:
        """Return the env step [s] (``n_inner × inner_dt``)."""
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
        options: dict | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.batch.reset(np.ones(1, dtype=bool))
        self.done = False
        self._has_reset = True
        if self.render_mode == "human":
            self.render()
        return self.batch.observe()[0], self._info({}, terminated=False)

    def step(self, action: ArrayLike) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self._has_reset:
            raise ResetNeeded(STEP_BEFORE_RESET)
        if self.done:
            raise ResetNeeded(STEP_AFTER_END)
        pedal, split = split_action(
            self.control, check_action(action, self.action_space.shape, self.control)[None, :]
        )
        b = self.batch
        b.step(pedal, split)
        row = b.S[0]
        terminated = bool(row[kc.S_T] >= b.duration_s - 1e-9 or row[kc.S_FAILED] != 0.0)
        names, m = b.reward_matrix(self.objective, self.alpha, np.array([terminated]))
        terms = dict(zip(names, m[0].tolist(), strict=True))
        reward = float(sum(terms.values()))
        self.done = terminated
        if self.render_mode == "human":
            self.render()
        return b.observe()[0], reward, terminated, False, self._info(terms, terminated)

    # -- rendering ----------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        """Return the ``rgb_array`` frame (the speed trace with the car on it); show it in
        ``human`` mode (returns None); None without a render mode."""
        if self.render_mode is None:
            return None
        from hev_gym.envs.render import cycle_frame, present

        return present(self, cycle_frame(self.batch, 0))

    def close(self) -> None:
        """Close the window if one is open."""
        from hev_gym.envs.render import close_renderers

        close_renderers(self)

    def _info(self, terms: dict[str, float], terminated: bool) -> dict[str, Any]:
        b = self.batch
        info: dict[str, Any] = b.info_row(0)
        info["failure"] = "fuel_empty" if bool(b.state["failed"][0]) else None
        info["reward_terms"] = dict(terms)
        if terminated:
            info["energy_audit"] = {k: float(v[0]) for k, v in b.audit().items()}
        return info

    # -- baselines' hooks ----------------------------------------------------------------
    def aecms_split(self, throttle_pedal: float | None = None) -> float:
        """Return the thesis A-ECMS split u* (22) for the coming env step.

        The throttle is the given one, or the follower's for the coming step. s is the
        env's equivalence factor, adapted by (24) every Δt of simulated time.
        """
        k = None if throttle_pedal is None else np.array([float(throttle_pedal)])
        return float(self.batch.aecms_split(k)[0])

    @property
    def kwargs(self) -> dict[str, Any]:
        """Return a copy of the constructor's keyword arguments (to build the same env)."""
        return dict(self._init_kwargs)

    @property
    def t_s(self) -> float:
        """Return the cycle's clock [s] at the start of the coming env step."""
        return float(self.batch.state["t_s"][0])

    def driver_pedal(self) -> float:
        """Return the follower's pedal (> 0 throttle, < 0 brake) for the coming env step."""
        return float(self.batch.driver_pedal()[0])

    def split_inputs(self) -> dict[str, Any]:
        """Return what a power-split controller reads for the coming env step.

        The keyword arguments of :func:`hev_gym.sim.powertrain.aecms_split` (less ``s``): the
        engaged gear, the wheel speed the powertrain is read at, the follower's throttle
        for the coming step (0 when it brakes), the SOC and the sub-step length — the same
        inputs :meth:`aecms_split` uses.
        """
        b = self.batch
        return {
            "gear": int(b.state["gear"][0]),
            "wheel_speed_rad_s": float(b.powertrain_wheel_speed_rad_s()[0]),
            "throttle_pedal": max(self.driver_pedal(), 0.0),
            "soc": float(b.state["soc"][0]),
            "dt_s": b.inner_dt_s,
        }

    def energy_audit(self) -> dict[str, float]:
        """Return the energy audit of the episode so far (see :meth:`CycleBatch.audit`)."""
        return {k: float(v[0]) for k, v in self.batch.audit().items()}

    def result_row(
        self, info: dict[str, Any], wall_s: float, episode_return: float
    ) -> dict[str, Any]:
        """Return the ``cycle --json`` row of SPEC §6 from the last info."""
        return cycle_result_row(self, info, wall_s)

    # -- copies ---------------------------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        """Return the whole episode state (``copy.deepcopy``, ``pickle``): the batch's
        arrays, the episode flags and ``np_random``, so a copy continues exactly as the
        original; not the display window (a copy opens its own when it renders)."""
        return copyable_state(self)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)


def cycle_result_row(env: HEVCycleEnv, info: dict[str, Any], wall_s: float) -> dict[str, Any]:
    """Return the ``cycle --json`` row of SPEC §6 (``cycle``, ``speed_rmse_kmh``, no
    ``lap_time_s``) from a single cycle env and its last info."""
    b = env.batch
    e = b.energy_J
    fuel_kg = float(b.state["fuel_used_kg"][0])
    dist = float(info["distance_m"])
    soc1 = float(info["soc"])
    corrected = soc_corrected_fuel_kg(fuel_kg, env.soc_init, soc1, env.design.battery.energy_J)
    sim = float(info["t_s"])
    return {
        "policy": None,
        "vehicle": env.design.name,
        "cycle": env.cycle.name,
        "completed": bool(info["failure"] is None and sim >= env.cycle.duration_s - 1e-9),
        "failure": info["failure"],
        "distance_m": dist,
        "fuel_g": fuel_kg * 1000.0,
        "fuel_L_per_100km": fuel_L_per_100km(fuel_kg, dist),
        "Et_MJ": float(e["fuel"][0]) / 1e6,
        "Ee_MJ": float(e["electrochemical"][0]) / 1e6,
        "energy_MJ": float(e["fuel"][0] + e["electrochemical"][0]) / 1e6,
        "regen_MJ": float(e["regen"][0]) / 1e6,
        "soc_start": env.soc_init,
        "soc_end": soc1,
        "FO": float(info["FO"]),
        "alpha": env.alpha,
        "sim_s": sim,
        "wall_s": wall_s,
        "realtime_factor": sim / wall_s if wall_s > 0 else float("inf"),
        "speed_rmse_kmh": float(info["speed_rmse_kmh"]),
        "soc_corrected_fuel_L_per_100km": fuel_L_per_100km(corrected, dist),
        "wheel_positive_MJ": float(e["wheel_positive"][0]) / 1e6,
        "objective": env.objective,
    }


# -- action handling shared with the vector env -------------------------------------------
def check_action(action: ArrayLike, shape: tuple[int, ...], control: str) -> np.ndarray:
    """Return the action as float64, clipped to [-1, 1]; raise ``ValueError`` on a wrong
    shape or NaN/inf (naming the offending value)."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != tuple(shape):
        raise ValueError(
            f"action has shape {a.shape}; {control!r} control expects shape {tuple(shape)}"
        )
    if not np.all(np.isfinite(a)):
        raise ValueError(
            f"action {a.tolist()!r} contains NaN or inf; allowed values are in [-1, 1]"
        )
    return np.clip(a, -1.0, 1.0)


def split_action(control: str, a: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Return (pedal, split), each (N,) or None, from an (N, n_act) action batch."""
    if control == "split":
        return None, a[:, 0].copy()
    if control == "driver":
        return a[:, 0].copy(), None
    return a[:, 0].copy(), a[:, 1].copy()
