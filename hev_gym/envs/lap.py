"""HEVLap-v0: one or more laps of a track with the full thesis vehicle (SPEC §3.1).

:class:`HEVLapEnv` wraps the gym-free lap simulator :class:`hev_gym.sim.lap.LapSim` with
the spaces, the action checks, the reward (``hev_gym.sim.rewards``), the episode's end and
rendering.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from hev_gym.components.vehicle import VehicleDesign
from hev_gym.core.checks import unknown_name_error
from hev_gym.envs.lifecycle import STEP_AFTER_END, STEP_BEFORE_RESET, ResetNeeded, copyable_state
from hev_gym.envs.render import CAMERAS as RENDER_CAMERAS
from hev_gym.envs.render import check_render_size
from hev_gym.sim.config import (
    ACTION_SIZES,
    LAP_CONTROL_MODES,
    equivalence_factor_from_action,
    resolve_dt,
    validate_common,
)
from hev_gym.sim.lap import CHASSIS_KINDS, FAILURES, MAX_DT_S, MAX_INNER_DT_S, LapSim
from hev_gym.sim.observations import LAP
from hev_gym.sim.rewards import CHARGE_SUSTAINING_S, LAP_OBJECTIVES
from hev_gym.sim.tracks import Track

__all__ = [
    "CHARGE_SUSTAINING_S",
    "CHASSIS_KINDS",
    "CONTROL_MODES",
    "DEFAULT_DT_S",
    "FAILURES",
    "OBJECTIVES",
    "HEVLapEnv",
]

OBJECTIVES = LAP_OBJECTIVES
CONTROL_MODES = LAP_CONTROL_MODES
DEFAULT_DT_S = 0.1
"""The default env step [s]."""


def _from_sim(name: str) -> property:
    """Return a read-only property that reads the simulator's attribute ``name``."""

    def get(self: Any) -> Any:
        return getattr(self.sim, name)

    return property(get, doc=f"The simulator's ``{name}`` (:class:`~hev_gym.sim.lap.LapSim`).")


@LAP.document
class HEVLapEnv(gym.Env):
    """## Description

    Laps of a track with the thesis's parallel HEV (Part I) driven by the thesis's virtual
    driver (§4). The agent replaces the power-split device (``control="split"``), the
    driver's pedal (``"driver"``) or both (``"full"``), or sets the equivalence factor of
    the ECMS that splits (``"equivalence"``: a learned adaptation (24)). Steering is always the thesis
    steering law (10). Each step lasts ``dt`` seconds; inside it the driver, the
    powertrain and the chassis run at ``inner_dt``. The physics, the observation, the
    reward terms and the accounting are :class:`hev_gym.sim.lap.LapSim`'s (``env.sim``);
    the env adds the spaces, the action checks, the episode's end and rendering.

    ## Tasks (SPEC §3.1)

    | objective | episode | the agent minimises |
    |---|---|---|
    | `endurance` (default) | a 20-km stint (22 laps of `reference`) at a 50 km/h pace cap, kmax = 0.7; fails below SOC_init − 0.05 | fuel + 2.5·Ee/LHV [g] |
    | `thesis` | one lap, the vehicle's own driver | FO (120): lap time + αFO·sFO·√(Et + Ee) [s] |
    | `charge_sustaining` | one lap | fuel + 2.5·Ee/LHV + 10·abs(ΔSOC)·E_pack/LHV [g] |

    In the endurance stint the driver's speed trace does not depend on the split, the
    final SOC is priced and the window binds, so the split is the decision: the DP
    (``hev_gym.agents.dp.solve_lap_dp``) beats every constant split by about 10–15 % and A-ECMS beats them
    too (tested on four tracks). ``control="full"`` with ``objective="thesis"`` is time
    against energy: where to lift, coast, regenerate and deploy.

    ## Action Space

    | control | action | meaning |
    |---|---|---|
    | `split` | `[u]` | torque split (23), u ∈ [-1, 1]; u < 0: the engine charges the battery |
    | `driver` | `[pedal]` | > 0 throttle k, < 0 brake kb (A-ECMS splits) |
    | `full` | `[pedal, u]` | both |
    | `equivalence` | `[a]` | the ECMS split u* of (22) at s = 2.5·4^a ∈ [0.625, 10], held over the step (the agent replaces A-ECMS's (24)) |

    Values outside [-1, 1] are clipped; NaN/inf or a wrongly shaped action raises
    ``ValueError``.

    ## Observation Space

    ``Box(-10, 10, (19,), float32)``; ``env.unwrapped.obs_names`` names the entries, the
    terms of :data:`hev_gym.sim.observations.LAP` (value × scale, clipped to [-10, 10]).
    Nothing beyond the road ahead (which a driver sees) is observed:

    OBSERVATION_TABLE

    ## Rewards

    The objectives of ``hev_gym.sim.rewards`` (terms, units, weights and equations):
    ``objective="endurance"`` (default), in grams: r = −(fuel + 2.5·Ee/LHV) per step; a
    failed or truncated stint adds −2000 g·(1 − d/D), more than any whole stint costs.
    ``objective="thesis"``, in seconds: r = −(Δt + αFO·sFO·(√E(t+Δt) − √E(t))), so the
    undiscounted return of a finished lap is −FO of (120) exactly, and a failed lap's is
    −FO_fail (worse than any finisher, growing as the distance covered shrinks; Part II
    §3.5). ``objective="charge_sustaining"``, in grams: r = −(fuel + 2.5·Ee/LHV) per step,
    at the end −10·abs(ΔSOC)·E_pack/LHV, on a failure −1000 g·(1 − d/D). The reward always
    equals the sum of ``info["reward_terms"]``.

    ## Episode End

    ``terminated`` when the laps are done or on failure (``info["failure"]`` in
    lane_departure, rack_limit, etm_overtemp, too_slow, instability, fuel_empty, and on
    the endurance stint soc_floor);
    ``truncated`` at ``max_time_s``; an unfinished lap is scored like a failed one (the
    failure term of the reward), so standing still never beats finishing. At the end
    ``info["energy_audit"]`` holds fuel + electrochemical = kinetic change + named losses
    (powertrain, brakes, tyres, aero, suspension, ...) and its ``relative_error``
    (float rounding on the point chassis, < 1e-8 on MuJoCo).

    ## Info

    Every step (SPEC §3.1): ``t_s``, ``distance_m``, ``speed_kmh``, ``gear``, ``soc``,
    ``fuel_g``, ``Et_J``, ``Ee_J``, ``FO``, ``ice_torque_Nm``, ``ice_rpm``,
    ``etm_torque_Nm``, ``etm_rpm``, ``brake_torque_Nm``, ``regen_J``, ``winding_C``,
    ``magnet_C``, ``esp_active``, ``failure`` (None or its name), ``reward_terms``; also
    the car's position ``x_m``, ``y_m`` [m], ``accel_m_s2``, and the step's
    ``throttle_pedal``, ``brake_pedal`` and ``split``; the share of the time so far spent
    braking ``braking_time_fraction`` and the pedal's sign changes ``pedal_reversals``. On
    the step that finishes the laps, ``lap_time_s`` [s]. ``docs/envs.md`` lists each key with its type.

    On the step that ends the episode (terminated or truncated), ``energy_audit``: the
    energies since reset [J] (``env.unwrapped.energy_audit()`` returns them at any time,
    :meth:`hev_gym.sim.lap.LapSim.audit`),
    with HEVCycle-v0's keys and the lap's extra losses; a loss with no meaning on a
    chassis is 0.0 there. fuel_J + electrochemical_J = kinetic_change_J + losses_J, the
    sum of every ``loss_*_J``. The chassis books its side in its compiled physics steps,
    each force at the step's mean velocities, so that the work closes the change of the
    kinetic energy exactly:

    | key | energy |
    |---|---|
    | `fuel_J`, `electrochemical_J` | LHV·∫ṁφ dt and ∫P_ec dt (19), the powertrain's booking |
    | `wheel_J` | ∫Caxle·ω dt, the powertrain's output at each inner step's start speed |
    | `chassis_drive_J` | the drive torques' work on the chassis: Caxle × the axle's mean spin over each physics step |
    | `kinetic_change_J` | the change of what the chassis stores. Point: ½m(vx² + vy²) + ½Iz·r² + Σ½Jaxle·ω². MuJoCo: its kinetic energy (every body, the wheels' spin and the driveline armature) + potential energy (gravity, suspension springs) |
    | `loss_ice_J` … `loss_battery_J` | the powertrain's losses (as HEVCycle-v0's) |
    | `loss_friction_brakes_J` | the friction brakes, the ESP's single-wheel braking (32)(33) included |
    | `loss_rolling_J` | rolling resistance (9) |
    | `loss_drag_J` | aero (96)–(99): drag and side force (MuJoCo: with the lift and pitch moment) |
    | `loss_driveline_coupling_J` | 0.0 (HEVCycle-v0's driveline-inertia jumps; here the driveline inertia turns with the wheels) |
    | `loss_tyre_slip_longitudinal_J`, `loss_tyre_slip_lateral_J` | Fx and Fy × the slip velocity of the contact point (MuJoCo: the aligning moment's work with the lateral) |
    | `loss_tyre_radial_J` | MuJoCo: the work into the tyres' radial spring-dampers (18) (their damping and the change of their spring energy); point 0.0 |
    | `loss_suspension_J` | MuJoCo: the dampers, the anti-roll bars (the change of their spring energy) and the travel stops; point 0.0 |
    | `loss_steering_J` | MuJoCo: −the steering servos' work on the knuckles (their damping included); point 0.0 |
    | `loss_torque_split_J` | −the work of the left/right drive torque difference across the wheels' speed difference; < 0 with the vectoring differential (91)(92), which gives the faster wheel power no component pays for. Point: −the work of the yaw moment of the left/right force difference, the ESP's single-wheel braking's included |
    | `loss_integration_J` | point: the work of the Euler step's explicit rotating-frame terms (→ 0 with the physics step); MuJoCo 0.0 |
    | `loss_step_coupling_J` | `wheel_J` − `chassis_drive_J`: the powertrain is read at each inner step's start speed, the wheels turn faster (drive) or slower (regeneration) within it; not a physical loss, < 0, → 0 with `inner_dt` (−0.1 % of the input energy at 0.02 s) |
    | `losses_J` | the sum of the `loss_*_J` |
    | `relative_error` | (fuel + electrochemical − kinetic change − losses) / (abs(fuel) + abs(electrochemical)): float rounding on the point chassis, MuJoCo's integration error (its mass matrix and gravity moving within a step, ~2e-9) on MuJoCo |
    | `powertrain_relative_error` | (fuel + electrochemical − wheel − the powertrain's losses) / the same: float rounding |
    | `chassis_relative_error` | (chassis drive − kinetic change − the chassis's losses) / (abs(drive) + Σ abs(loss) + abs(kinetic change)) |

    ## Arguments

    | kwarg | default | |
    |---|---|---|
    | `vehicle` | `"thesis_neutral"` | bundled name, TOML path or VehicleDesign |
    | `track` | `"reference"` | bundled name, JSON path, `random:SEED` or a Track |
    | `control` | `"split"` | `split`, `driver`, `full`, `equivalence` |
    | `chassis` | `"mujoco"` | `mujoco`, `point` |
    | `objective` | `"endurance"` | `endurance`, `thesis`, `charge_sustaining` |
    | `alpha` | `1.0` | αFO of (120) |
    | `laps` | `None` | the task's: endurance the laps nearest 20 km, else 1 |
    | `dt` | `0.1` | s, env step (``decision_dt``: its deprecated name, accepted with a ``DeprecationWarning``) |
    | `inner_dt` | `0.02` | s, driver/powertrain/chassis step |
    | `soc_init` | `0.6` | |
    | `max_time_s` | `240·laps` | truncation |
    | `pace_kmh` | `None` | the driver's pace cap [km/h]; endurance 50, else none |
    | `render_mode` | `None` | `rgb_array`, `human` |
    | `render_camera` | `"chase"` | `chase` (behind the car), `top` (the whole track) |
    | `hud` | `True` | draw the HUD (speed, gear, SOC, engine and motor power, split u, lap clock) over `rgb_array` frames |
    | `render_size` | `(480, 360)` | (width, height) of the frames [px], even, 64–1920 |

    ``rgb_array`` frames: with the MuJoCo chassis, the track in MuJoCo (road mesh, edge
    lines, kerbs, start/finish line, 100 m posts, a 50 m scale) and the car with steered,
    spinning wheels, built when the first frame is drawn (the physics model is never
    changed: rendering does not alter a lap's results); with the point chassis, or where
    OpenGL does not work, a top-down image of the same track with the trace coloured by
    speed and the car. ``human`` shows MuJoCo's viewer (MuJoCo chassis) or a window of the
    ``rgb_array`` frame (point chassis); without a usable display it draws the frames
    offscreen and warns once (never ends the process).

    ## Version History

    * v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}
    env_id = "HEVLap-v0"

    def __init__(
        self,
        vehicle: str | VehicleDesign = "thesis_neutral",
        track: str | Track = "reference",
        control: str = "split",
        chassis: str = "mujoco",
        objective: str = "endurance",
        alpha: float = 1.0,
        laps: int | None = None,
        dt: float | None = None,
        inner_dt: float = 0.02,
        soc_init: float = 0.6,
        max_time_s: float | None = None,
        pace_kmh: float | None = None,
        render_mode: str | None = None,
        render_camera: str = "chase",
        hud: bool = True,
        render_size: tuple[int, int] = (480, 360),
        decision_dt: float | None = None,
    ) -> None:
        dt = resolve_dt(dt, decision_dt, DEFAULT_DT_S)
        self._init_kwargs = dict(
            vehicle=vehicle, track=track, control=control, chassis=chassis, objective=objective,
            alpha=alpha, laps=laps, dt=dt, inner_dt=inner_dt, soc_init=soc_init,
            max_time_s=max_time_s, pace_kmh=pace_kmh, render_mode=render_mode,
            render_camera=render_camera, hud=hud, render_size=render_size,
        )
        validate_common(
            control=control, objective=objective, objectives=OBJECTIVES, alpha=alpha,
            soc_init=soc_init, dt=dt, inner_dt=inner_dt, max_dt_s=MAX_DT_S,
            max_inner_dt_s=MAX_INNER_DT_S, render_mode=render_mode,
            render_modes=self.metadata["render_modes"], control_modes=CONTROL_MODES,
        )
        if not isinstance(render_camera, str) or render_camera not in RENDER_CAMERAS:
            raise unknown_name_error("render_camera", str(render_camera), RENDER_CAMERAS)
        if not isinstance(hud, (bool, np.bool_)):
            raise ValueError(f"hud={hud!r} must be True or False (draw the HUD over rgb_array frames)")
        self.sim = LapSim(
            vehicle=vehicle, track=track, chassis=chassis, objective=objective, alpha=alpha,
            laps=laps, dt=dt, inner_dt=inner_dt, soc_init=soc_init, max_time_s=max_time_s,
            pace_kmh=pace_kmh,
        )
        """The lap simulator (:class:`hev_gym.sim.lap.LapSim`)."""
        self.control = control
        self.render_mode = render_mode
        self.render_camera = render_camera
        self.hud = bool(hud)
        self.render_size = check_render_size(render_size)
        self.obs_names = list(self.sim.obs_names)
        self.action_space = spaces.Box(-1.0, 1.0, (ACTION_SIZES[control],), dtype=np.float32)
        self.observation_space = self.sim.observation.space()
        self._renderer = None
        self._camera = None
        self._viewer = None
        self._window = None
        self._has_reset = False
        self.done = False

    # -- gym API -----------------------------------------------------------------------
    def reset(
        self,
        *,
        seed: int | None = None,
        options: dict | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.sim.reset()
        self.done = False
        self._has_reset = True
        return self.sim.observe(), self._info({})

    def step(self, action: ArrayLike) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self._has_reset:
            raise ResetNeeded(STEP_BEFORE_RESET)
        if self.done:
            raise ResetNeeded(STEP_AFTER_END)
        a = self._check_action(action)
        pedal = split = None
        if self.control == "split":
            split = a[0]
        elif self.control == "equivalence":
            split = self.sim.ecms_split(equivalence_factor_from_action(a[0]))
        elif self.control == "driver":
            pedal = a[0]
        else:
            pedal, split = a
        sim = self.sim
        sim.step(pedal, split)
        failed = sim.failure is not None
        terminated = bool(failed or sim.finished)
        truncated = (not terminated) and sim.t_s >= sim.max_time_s - 1e-9
        # a lap cut by the time limit has not finished either: it scores like a failure
        terms = sim.rewards(ended=terminated or truncated, failed=failed or truncated)
        reward = float(sum(terms.values()))
        self.done = terminated or truncated
        info = self._info(terms)
        if self.done:
            info["energy_audit"] = sim.audit()
        if self.render_mode == "human":
            self.render()
        return sim.observe(), reward, terminated, truncated, info

    def _info(self, terms: dict[str, float]) -> dict[str, Any]:
        info = self.sim.info_row()
        info["reward_terms"] = dict(terms)
        return info

    def _check_action(self, action: ArrayLike) -> list[float]:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(
                f"action has shape {a.shape}; {self.control!r} control expects shape {self.action_space.shape}"
            )
        values = a.tolist()
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"action {values!r} contains NaN or inf; allowed values are in [-1, 1]")
        return [-1.0 if v < -1.0 else (1.0 if v > 1.0 else v) for v in values]

    # -- the public inputs of a controller ------------------------------------------------
    @property
    def dt(self) -> float:
        """Return the length of an env step [s] (the ``dt`` kwarg)."""
        return self.sim.dt_s

    @property
    def decision_dt(self) -> float:
        """Return the length of an env step [s]: :attr:`dt` under its former name."""
        return self.sim.dt_s

    @property
    def kwargs(self) -> dict[str, Any]:
        """Return a copy of the constructor's keyword arguments (to build the same env); the
        step length is there under the name it was given by (absent when defaulted)."""
        return dict(self._init_kwargs)

    vehicle = _from_sim("vehicle")
    design = _from_sim("design")
    objective = _from_sim("objective")
    alpha = _from_sim("alpha")
    soc_init = _from_sim("soc_init")
    soc_floor = _from_sim("soc_floor")
    track = _from_sim("track")
    laps = _from_sim("laps")
    inner_dt = _from_sim("inner_dt")
    n_inner = _from_sim("n_inner")
    max_time_s = _from_sim("max_time_s")
    total_distance_m = _from_sim("total_distance_m")
    energy_cap_J = _from_sim("energy_cap_J")
    chassis_kind = _from_sim("chassis_kind")
    chassis = _from_sim("chassis")
    powertrain = _from_sim("powertrain")
    pedal = _from_sim("pedal")
    steering = _from_sim("steering")
    state = _from_sim("state")
    geo = _from_sim("geo")
    record = _from_sim("record")
    failure = _from_sim("failure")
    fo = _from_sim("fo")
    t_s = _from_sim("t_s")
    s_m = _from_sim("s_m")
    distance_m = _from_sim("distance_m")

    def split_inputs(self) -> dict[str, Any]:
        """Return what a power-split controller reads for the coming env step
        (:meth:`hev_gym.sim.lap.LapSim.split_inputs`)."""
        return self.sim.split_inputs()

    def driver_pedal(self) -> float:
        """Return the thesis driver's signed pedal for the coming env step
        (:meth:`hev_gym.sim.lap.LapSim.driver_pedal`)."""
        if not self._has_reset:
            raise ResetNeeded(STEP_BEFORE_RESET)
        return self.sim.driver_pedal()

    def aecms_split(self, throttle_pedal: float | None = None) -> float:
        """Return the thesis A-ECMS split u* (22)-(24) for the coming env step
        (:meth:`hev_gym.sim.lap.LapSim.aecms_split`)."""
        return self.sim.aecms_split(throttle_pedal)

    def ecms_split(self, s: float) -> float:
        """Return the ECMS split u* (22) at the equivalence factor ``s`` for the coming env
        step (:meth:`hev_gym.sim.lap.LapSim.ecms_split`; ``equivalence`` control's split).

        Raises:
            ValueError: ``s`` not a finite number > 0.
        """
        if not (isinstance(s, (int, float, np.floating)) and math.isfinite(float(s)) and s > 0):
            raise ValueError(f"s={s!r} must be a finite equivalence factor > 0")
        return self.sim.ecms_split(float(s))

    def aecms_soc_ref(self) -> float:
        """Return the SOC that (24) pulls toward (:meth:`hev_gym.sim.lap.LapSim.aecms_soc_ref`)."""
        return self.sim.aecms_soc_ref()

    def wheel_speed_rad_s(self) -> float:
        """Return the driven wheels' mean speed [rad/s] the powertrain reads next."""
        return self.sim.wheel_speed_rad_s()

    def energy_audit(self) -> dict[str, float]:
        """Return the energy audit of the episode so far [J] (``info["energy_audit"]`` at its
        end; :meth:`hev_gym.sim.lap.LapSim.audit`, the keys in the Info section above)."""
        return self.sim.audit()

    # -- rendering ----------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        from hev_gym.envs.render import present, render_frame

        return present(self, render_frame(self))

    def close(self) -> None:
        from hev_gym.envs.render import close_renderers

        close_renderers(self)

    # -- copies ---------------------------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        """Return the whole episode state (``copy.deepcopy``, ``pickle``): the simulator
        with its chassis (the MuJoCo model and data), powertrain, driver and accounting, and
        ``np_random``, so a copy continues exactly as the original; not the renderer or
        viewer (a copy opens its own when it renders)."""
        return copyable_state(self)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

