"""The MuJoCo chassis: multibody car with analytic tyres on a flat road (SPEC §2.9, §9).

The thesis ran its chassis in Robotran (§5); here the sprung body, four slide-joint
suspensions, two steered knuckles and four spinning wheels are a MuJoCo model
(``model.py``). MuJoCo computes no tyre contact: before every physics step this module
computes, for each wheel, from the joint state,

* the vertical force (18) from the wheel-centre height Re against the tyre radius Rw
  (penetration pw = Rw − Re and its rate);
* the slip ratio κ = (ω·Re − vx,w)/max(|vx,w|, v_reg) and slip angle
  α = −atan(vy,w/max(|vx,w|, v_reg)) of the wheel-centre velocity in the wheel's ground
  axes (the low-speed floor v_reg is ``ChassisOptions.slip_speed_floor_m_s``);
* the Bakker combined-slip forces Fx, Fy and aligning torque Mz of ``tire.py`` (evaluated
  by the tyre kernel ``hev_gym.kernels.tire``), applied at the contact point below the
  wheel centre (Fx, Fy, Fz on the wheel; Mz on the body, since the rack holds the
  steering);
* the rolling resistance (9) as a torque ϕ·Fz·Re opposing the wheel's rotation;

plus the aerodynamic drag, side force and lift (96)-(99) at the CG with the add-on's pitch
moment, and the anti-roll bars' moments as generalized forces from the left/right
suspension travel difference. Steering follows the rack through Ackermann geometry
(``base.ackermann_angles_rad``) by position servos on the knuckles.

Wheel spin is stiff: a tyre's slip stiffness on a 1.2 kg·m² wheel has a time constant
far below a 2 ms step at low speed. Each wheel's spin update is therefore made
linearly implicit (as the point chassis, ``point.py``): the longitudinal force applied is
Fx(κ) + ∂Fx/∂ω·Δω with Δω the wheel's own implicit Euler increment, and the friction
brake plus the rolling resistance act as a Coulomb friction torque of capacity
Cb + ϕ·Fz·Re that can stop the wheel but never reverse it. A wheel that the friction
holds at rest (stick) is kept at exactly zero speed.

The physics-step loop is compiled (``hev_gym.kernels.chassis.mujoco_substeps``): it
computes these forces from ``qpos``/``qvel``, writes them into ``xfrc_applied`` and
``qfrc_applied`` and calls MuJoCo's C ``mj_step`` through a ctypes pointer into the
library that the ``mujoco`` package ships, so no Python runs between physics steps.

Reliability (SPEC §9): MuJoCo's automatic reset is disabled in the model; after every
step the warning counters, the finiteness of qpos/qvel and the continuity of time and
position are checked; ``health()`` reports "nan", "mujoco warning <name>" or
"mujoco reset", and the chassis stops integrating until ``reset``.
"""

from __future__ import annotations

import ctypes
import glob
import math
import os
import time

import mujoco
import numpy as np

from hev_gym.kernels import chassis as kernel
from hev_gym.kernels.chassis import (
    M_AX,
    M_MOVED,
    MUJOCO_AUDIT,
    MUJOCO_AUDIT_NAMES,
    MUJOCO_OUT,
    MUJOCO_OUT_SIZE,
    MUJOCO_STATE_SIZE,
    MujocoTables,
)
from hev_gym.kernels.jit import FixedTypes
from hev_gym.sim.chassis.base import (
    Chassis,
    ChassisOptions,
    ChassisSetup,
    ChassisState,
    WheelCommand,
    wheel_arrays,
)
from hev_gym.sim.chassis.model import CORNER_NAMES, build_mjcf, model_layout

DEFAULT_PHYSICS_DT_S = 0.002
"""MuJoCo step [s] (SPEC §2.9 suggests 2 ms)."""

_WARNING_NAMES = tuple(
    name for name, value in sorted(mujoco.mjtWarning.__members__.items(), key=lambda kv: int(kv[1]))
    if name != "mjNWARNING"
)
"""MuJoCo's warning names by index of ``data.warning`` (e.g. "mjWARN_BADQACC")."""

_WARNING_PRIORITY = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC", "mjWARN_BADCTRL")
"""Warnings that name the cause when several fire in one physics step (the state checks
run first in ``mj_step``; the others follow from the bad state)."""



def _load_mj_step():
    """Return MuJoCo's C ``mj_step(const mjModel*, mjData*)`` as a ctypes function.

    The library is the one the ``mujoco`` package ships next to its bindings (already
    loaded by them, so this opens the same copy); the compiled loop calls it with the
    addresses of the model and data structs (``MjModel._address``).
    """
    here = os.path.dirname(mujoco.__file__)
    names = sorted(glob.glob(os.path.join(here, "libmujoco.so*"))
                   + glob.glob(os.path.join(here, "libmujoco*.dylib"))
                   + glob.glob(os.path.join(here, "mujoco.dll")))
    if not names:
        raise ImportError(f"no MuJoCo shared library next to the bindings in {here}")
    fn = ctypes.CDLL(names[0]).mj_step
    fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    fn.restype = None
    return fn


_MJ_STEP = _load_mj_step()
"""The C ``mj_step`` the compiled physics loop calls (a module global: not pickled)."""

_N_ENERGY = 5
"""The first entries of the kernel accumulator are the energies (``MUJOCO_OUT``)."""

_measure_kernel = FixedTypes(kernel.mujoco_measure)
_substeps_kernel = FixedTypes(kernel.mujoco_substeps)
_readout_kernel = FixedTypes(kernel.mujoco_readout)


class MujocoChassis(Chassis):
    """Multibody chassis in MuJoCo with analytic Bakker tyres (module docstring).

    Args:
        setup: the shared physical parameters (``ChassisSetup.from_vehicle``).
        options: numerical options; ``physics_dt_s`` defaults to 2 ms.

    Attributes:
        model, data: the MuJoCo model and data (read them, do not step them).
        layout: masses, inertias and static positions of the model.
    """

    kind = "mujoco"

    def __init__(self, setup: ChassisSetup, options: ChassisOptions | None = None) -> None:
        options = options or ChassisOptions()
        super().__init__(setup, options)
        self.physics_dt_s = options.physics_dt_s or DEFAULT_PHYSICS_DT_S
        self.layout = model_layout(setup, options)
        self.xml = build_mjcf(setup, options, self.physics_dt_s)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model

        def jid(name: str) -> int:
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)

        def bid(name: str) -> int:
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)

        self._chassis_body = bid("chassis")
        self._wheel_body = [bid(f"wheel_{n}") for n in CORNER_NAMES]
        self._susp_q = [int(m.jnt_qposadr[jid(f"susp_{n}")]) for n in CORNER_NAMES]
        self._susp_v = [int(m.jnt_dofadr[jid(f"susp_{n}")]) for n in CORNER_NAMES]
        self._spin_v = [int(m.jnt_dofadr[jid(f"spin_{n}")]) for n in CORNER_NAMES]
        self._steer_q = [int(m.jnt_qposadr[jid(f"steer_{n}")]) for n in CORNER_NAMES[:2]]
        self._steer_v = [int(m.jnt_dofadr[jid(f"steer_{n}")]) for n in CORNER_NAMES[:2]]
        self._unsprung_total_kg = float(sum(self.layout.unsprung_mass_kg))
        self._sprung_inertia0 = np.array(m.body_inertia[self._chassis_body])
        self._sprung_mass0 = float(m.body_mass[self._chassis_body])
        aero = setup.aero
        self.tables = MujocoTables(
            tire=setup.tire.tables,
            physics_dt_s=float(self.physics_dt_s),
            wheel_radius_m=float(setup.wheel_radius_m),
            slip_speed_floor_m_s=float(options.slip_speed_floor_m_s),
            rolling_resistance=float(setup.rolling_resistance),
            wheel_inertia_kg_m2=np.array(setup.wheel_inertia_kg_m2, dtype=float),
            drag_N_s2_m2=float(aero.drag_N_s2_m2),  # (96) body + (99) add-on induced drag
            side_N_s2_m2=float(aero.side_N_s2_m2),  # (97)
            lift_N_s2_m2=float(aero.body_lift_N_s2_m2) + float(aero.addon_lift_N_s2_m2),  # (98)
            pitch_N_s2=-float(aero.design.lift_point_m) * float(aero.addon_lift_N_s2_m2),  # xL
            antiroll_front_N_m=setup.antiroll_front_Nm_rad / setup.track_front_m**2,
            antiroll_rear_N_m=setup.antiroll_rear_Nm_rad / setup.track_rear_m**2,
            attach_m=np.array(self.layout.attach_m, dtype=float).reshape(4, 3),
            spin_dof=np.array(self._spin_v, dtype=np.int64),
            susp_qpos=np.array(self._susp_q, dtype=np.int64),
            susp_dof=np.array(self._susp_v, dtype=np.int64),
            steer_qpos=np.array(self._steer_q, dtype=np.int64),
            wheel_body=np.array(self._wheel_body, dtype=np.int64),
            chassis_body=int(self._chassis_body),
            chassis_com_m=np.array(m.body_ipos[self._chassis_body], dtype=float),
            steer_dof=np.array(self._steer_v, dtype=np.int64),
            susp_damping_N_s_m=np.array(m.dof_damping[self._susp_v], dtype=float),
            steer_damping_Nm_s_rad=float(options.steer_damping_Nm_s_rad),
        )
        """The kernel's :class:`~hev_gym.kernels.chassis.MujocoTables`."""
        self._acc = np.zeros(MUJOCO_OUT_SIZE)  # energies, then loads and slips per wheel
        self._readout = np.zeros(MUJOCO_STATE_SIZE)
        self._warnings0 = self.data.warning.number.copy()
        self._yaw_ref = 0.0
        self._rack = 0.0

    # ------------------------------------------------------------------ public API

    def reset(self, x_m: float = 0.0, y_m: float = 0.0, yaw_rad: float = 0.0,
              speed_m_s: float = 0.0) -> ChassisState:
        """Return the state of the car placed in static equilibrium, rolling at speed.

        The body is at its static height and attitude, each wheel spins at
        speed/Re for its static rolling radius, the steering is straight.
        """
        for name, v in (("x_m", x_m), ("y_m", y_m), ("yaw_rad", yaw_rad),
                        ("speed_m_s", speed_m_s)):
            if not math.isfinite(float(v)):
                raise ValueError(f"{name}={v!r} must be finite")
        if speed_m_s < 0.0:
            raise ValueError(f"speed_m_s={speed_m_s!r} must be >= 0")
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        d.qpos[0:3] = (x_m, y_m, self.setup.cg_height_m)
        d.qpos[3:7] = (math.cos(0.5 * yaw_rad), 0.0, 0.0, math.sin(0.5 * yaw_rad))
        d.qvel[0:3] = (speed_m_s * c, speed_m_s * s, 0.0)
        for i in range(4):
            re = self.setup.wheel_radius_m - self.layout.static_deflection_m[i]
            d.qvel[self._spin_v[i]] = speed_m_s / re
        d.ctrl[:] = 0.0
        mujoco.mj_forward(m, d)
        self._warnings0 = d.warning.number.copy()
        self._health = None
        self._rack = 0.0
        self._acc[:] = 0.0
        self._measure()
        self._yaw_ref = float(yaw_rad)
        self._state = self._make_state(0.0)
        return self._state

    def step(self, cmd: WheelCommand, dt_s: float) -> ChassisState:
        """Return the state after ``dt_s`` (a multiple of ``physics_dt_s``) under ``cmd``."""
        begun = self._begin_step(cmd, dt_s)
        if begun is None:
            return self._state
        n, steer = begun
        d = self.data
        d.ctrl[0] = steer[0]
        d.ctrl[1] = steer[1]
        t0 = d.time
        code = self._integrate(n, cmd.drive_torque_Nm, cmd.brake_torque_Nm)
        self._check_health(t0, n, code)
        # mean acceleration of the CG over the step, along the body's heading
        self._state = self._make_state(float(self._acc[M_AX]), read=False)
        return self._state

    @property
    def readout(self) -> np.ndarray:
        """Return the state readout row (``kernels.chassis.MUJOCO_STATE``) the kernels write."""
        return self._readout

    def loop_arguments(self) -> tuple:
        """Return what a compiled loop passes to :func:`hev_gym.kernels.chassis.mujoco_substeps`
        for this chassis: (mj_step, model and data addresses, qpos, qvel, ctrl,
        xfrc_applied, qfrc_applied, the warning counters and their last values, the
        energy and measurement row, qfrc_actuator, qfrc_constraint)."""
        m, d = self.model, self.data
        return (_MJ_STEP, m._address, d._address, d.qpos, d.qvel, d.ctrl, d.xfrc_applied,
                d.qfrc_applied, d.warning.number, self._warnings0, self._acc,
                d.qfrc_actuator, d.qfrc_constraint)

    def adopt(self, rack_m: float, code: int, t0_s: float, physics_steps: int) -> None:
        """Take over the state a compiled loop stepped in the mjData itself: the rack it
        applied, the chassis code of its last step (0 sound, 1 not finite, 2 a MuJoCo
        warning, 3 moved impossibly far), from MuJoCo time ``t0_s`` over
        ``physics_steps`` physics steps; :attr:`state` is built when read."""
        self._rack = float(rack_m)
        if code == 3:
            self._health = "mujoco reset"
        else:
            self._check_health(t0_s, physics_steps, code)
        yaw = float(self._readout[2])
        if math.isfinite(yaw):
            self._yaw_ref = yaw
        self._stale = True

    @property
    def state(self) -> ChassisState:
        """Return the current state (``reset`` must have been called)."""
        if getattr(self, "_stale", False):
            self._stale = False
            self._state = self._make_state(float(self._acc[M_AX]), read=False)
        return super().state

    def floor_realtime_factor(self, seconds: float = 2.0) -> float:
        """Return simulated s per wall s of bare ``mj_step`` on this model, no tyre forces.

        The steps are called from compiled code through the same C entry as the chassis's
        own loop (no Python between steps), on a copy of the data, so the chassis state is
        untouched (SPEC §10 ``mujoco_floor_realtime_factor``).
        """
        d = mujoco.MjData(self.model)
        mujoco.mj_resetData(self.model, d)
        n = max(1, int(round(seconds / self.physics_dt_s)))
        kernel.mujoco_bare_steps(_MJ_STEP, self.model._address, d._address, 1)  # compiled
        t0 = time.perf_counter()
        kernel.mujoco_bare_steps(_MJ_STEP, self.model._address, d._address, n)
        wall = time.perf_counter() - t0
        return n * self.physics_dt_s / wall

    # ------------------------------------------------------------------ internals

    def _set_mass(self, mass_kg: float) -> None:
        sprung = mass_kg - self._unsprung_total_kg
        ratio = sprung / self._sprung_mass0
        b = self._chassis_body
        self.model.body_mass[b] = sprung
        self.model.body_inertia[b] = self._sprung_inertia0 * ratio

    def _measure(self) -> None:
        """Compute the wheel loads and slips of the current state (for reset)."""
        _measure_kernel(self.tables, self.data.qpos, self.data.qvel, self._acc)

    def _integrate(self, n: int, drive: np.ndarray, brake: np.ndarray) -> int:
        """Advance n physics steps with the tyre, aero and anti-roll forces (compiled).

        Returns the kernel's code: 0, 1 (state not finite), 2 (a MuJoCo warning).
        """
        m, d = self.model, self.data
        return _substeps_kernel(_MJ_STEP, m._address, d._address, self.tables, d.qpos, d.qvel,
                                d.xfrc_applied, d.qfrc_applied, d.warning.number,
                                self._warnings0, drive, brake, n, self._acc, self._yaw_ref,
                                self._readout, d.qfrc_actuator, d.qfrc_constraint)

    def _check_health(self, t0: float, n: int, code: int) -> None:
        d = self.data
        if code == 2:
            counts = d.warning.number.tolist()
            new = [k for k, (now, before) in
                   enumerate(zip(counts, self._warnings0.tolist(), strict=True)) if now > before]
            # several may fire in the step that failed; the state checks come first
            first = min(new, key=lambda k: _WARNING_PRIORITY.index(_WARNING_NAMES[k])
                        if _WARNING_NAMES[k] in _WARNING_PRIORITY else len(_WARNING_PRIORITY))
            self._health = f"mujoco warning {_WARNING_NAMES[first]}"
            self._warnings0 = d.warning.number.copy()
        elif code == 1:
            self._health = "nan"
        else:
            # MuJoCo's reset would rewind time and move the car: check neither happened
            expected = t0 + n * self.physics_dt_s
            moved = float(self._acc[M_MOVED])
            if abs(d.time - expected) > 1e-6 or moved > 200.0 * n * self.physics_dt_s + 1.0:
                self._health = "mujoco reset"

    def _make_state(self, ax: float, read: bool = True) -> ChassisState:
        """Return the state of the data (``read=False``: ``_integrate`` just read it)."""
        d = self.data
        if read:
            _readout_kernel(self.tables, d.qpos, d.qvel, self._yaw_ref, self._readout)
        x, y, yaw, vx, vy, yaw_rate, speed, *wheels = self._readout.tolist()
        if math.isfinite(yaw):
            self._yaw_ref = yaw  # unwrapped against the previous heading (reset's at first)
        wheel_speed, load, slip, angle, steer = wheel_arrays(
            wheels[:4] + self._acc[_N_ENERGY:M_AX].tolist() + wheels[4:6])
        return ChassisState(
            x_m=x,
            y_m=y,
            yaw_rad=yaw,
            vx_m_s=vx,
            vy_m_s=vy,
            yaw_rate_rad_s=yaw_rate,
            ax_m_s2=ax,
            speed_m_s=speed,
            wheel_speed_rad_s=wheel_speed,
            wheel_load_N=load,
            slip_ratio=slip,
            slip_angle_rad=angle,
            steer_angle_rad=steer,
            rack_m=self._rack,
            time_s=float(d.time),
        )

    @property
    def energy_J(self) -> dict[str, float]:
        """Return the energies since ``reset`` [J] and the mechanical energy now.

        ``drive_J`` work of the drive torques on the wheels; ``brake_J``, ``rolling_J``,
        ``aero_J``, ``tyre_slip_J`` dissipated by friction brakes, rolling resistance (9),
        aerodynamics and tyre slip; ``kinetic_J`` and ``potential_J`` (gravity + springs)
        of the current state (MuJoCo's energy). Suspension/tyre damping is the residual.
        """
        out = dict(zip(MUJOCO_OUT[:_N_ENERGY], self._acc[:_N_ENERGY].tolist(), strict=True))
        mujoco.mj_energyPos(self.model, self.data)
        mujoco.mj_energyVel(self.model, self.data)
        out["potential_J"] = float(self.data.energy[0])
        out["kinetic_J"] = float(self.data.energy[1])
        return out

    def __getstate__(self) -> dict[str, object]:
        """Return the chassis's state for copies and pickles: everything but the scratch
        mjData of :meth:`stored_energy_J` (a copy makes its own)."""
        state = dict(self.__dict__)
        state.pop("_energy_data", None)
        return state

    @property
    def audit_J(self) -> dict[str, float]:
        """Return the energy audit's chassis side since ``reset`` [J], booked at each physics
        step's mean velocities (``kernels.chassis.mujoco_audit_power``), and ``stored_J``,
        the model's mechanical energy now (:meth:`stored_energy_J`).

        ``drive_J`` (the drive torques' work) = the change of ``stored_J`` + every other
        entry, up to MuJoCo's integration error (its mass matrix and gravity moving with
        the configuration within a step; < 1e-8 of the drive work over a lap).
        """
        out = {k[len("audit_"):]: v for k, v in
               zip(MUJOCO_AUDIT_NAMES, self._acc[MUJOCO_AUDIT].tolist(), strict=True)}
        out["stored_J"] = self.stored_energy_J()
        return out

    def stored_energy_J(self) -> float:
        """Return the model's mechanical energy now [J]: MuJoCo's kinetic energy ½vᵀM(q)v
        (every body, the wheels' spin and their armature included) + its potential energy
        (gravity and the suspension springs), evaluated on a scratch copy of the state so
        that the chassis's own mjData is untouched."""
        m = self.model
        d = self.__dict__.get("_energy_data")
        if d is None:
            d = self._energy_data = mujoco.MjData(m)
        d.qpos[:] = self.data.qpos
        d.qvel[:] = self.data.qvel
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_energyPos(m, d)
        mujoco.mj_energyVel(m, d)
        return float(d.energy[0] + d.energy[1])
