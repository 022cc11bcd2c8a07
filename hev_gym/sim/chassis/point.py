"""The point chassis: a fast single-track ("bicycle") model with the same tyres.

SPEC §2.9, §10. Body: rigid and planar — CG velocity (vx, vy) in the body frame and yaw
rate r, on a flat road (thesis §3.1 with α = 0):

    m·(v̇x − r·vy) = ΣFx,b − Daero,   m·(v̇y + r·vx) = ΣFy,b − Fy,aero,   Iz·ṙ = ΣMz,b

Two axles, the front one steered by the mean of the rack's Ackermann pair
(``base.ackermann_angles_rad``), each with one slip ratio (from its spin state) and one
slip angle (from the velocity of its centre). Axle loads are the thesis's 2-D
equilibrium (4)(5):

    Wf = m·g·c/L − m·ax·h/L − (Maero + Daero·h + Laero·c)/L
    Wr = m·g·b/L + m·ax·h/L + (Maero + Daero·h − Laero·b)/L

with ax the longitudinal acceleration of the previous physics step and Maero = −pitch
moment of ``Aero.forces`` (the thesis counts nose-up > 0). Each axle's force is twice
the Bakker combined-slip force of one tyre at Wi/2 (``tire.py``, evaluated by the tyre
kernel ``hev_gym.kernels.tire``): no roll and no lateral load transfer. The aligning
torque loads the steering rather than the body and is left out of the yaw balance (< 3 %
of the lateral forces' yaw moment); the pure-slip cap of ``Tire.combined_forces`` is left out too (it
changes the forces by < 2e-4, ``tire.py``). Aerodynamics (96)-(99) and rolling
resistance (9) as in the MuJoCo chassis.

The (4,) interface: drive and brake torques are summed per axle. Their left/right
difference (torque vectoring, ESP single-wheel braking) acts as a yaw moment
wv/2·(F_R − F_L) with F_R − F_L = (net torque right − net torque left)/Re of the rolling
wheels, bounded by what each tyre has left inside its friction ellipse; it is zero when
the axle stands still (each brake then holds its own wheel). The reported wheel speeds
are the axle's spin ∓ r·wv/2/Re (the kinematic turn difference); loads, slip ratios
and slip angles are the axle's.

Integration: semi-implicit (symplectic) Euler at ``physics_dt_s`` ≤ 5 ms: the body
velocities are updated from the forces of the current state, then the pose from the new
velocities. Wheel spin is stiff (slip stiffness on ~1 kg·m² of wheel) and is integrated
linearly implicitly: with k = ∂Fx/∂κ·Re/max(|vx,w|, v_reg) ≥ 0,

    (Jaxle + dt·Re·k)·Δω = dt·(Cdrive − Re·Fx(κ) + Cr),   Fx,applied = Fx(κ) + k·Δω

where Cr is a Coulomb friction torque (friction brakes + rolling resistance ϕ·Fz·Re,
(9)) of capacity ΣCb + ϕ·ΣFz·Re: it takes whatever value in [−cap, cap] stops the axle
this step (stick: it stays exactly at rest, never reverses) and otherwise ±cap against
the rotation.

The step loop is compiled (``hev_gym.kernels.chassis.point_step``, which other compiled
code may call directly); :class:`PointChassis` keeps its state in one flat array and
turns it into a ``ChassisState`` after each call.
"""

from __future__ import annotations

import math

import numpy as np

from hev_gym.core.constants import GRAVITY_M_S2
from hev_gym.kernels import chassis as kernel
from hev_gym.kernels.chassis import (
    P_DRIVE,
    P_FZF,
    P_FZR,
    P_SLIP,
    P_WF,
    P_WR,
    POINT_AUDIT,
    POINT_STATE,
    PointTables,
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

DEFAULT_PHYSICS_DT_S = 0.005
"""Point-chassis step [s] (SPEC §2.9: ≤ 5 ms)."""

_point_step = FixedTypes(kernel.point_step)

_ENERGY_NAMES = ("drive_J", "brake_J", "rolling_J", "aero_J", "tyre_slip_J")
"""``energy_J`` keys, in the order of the state's energy slots (P_DRIVE .. P_SLIP)."""


def point_tables(setup: ChassisSetup, physics_dt_s: float,
                 slip_speed_floor_m_s: float) -> PointTables:
    """Return the :class:`~hev_gym.kernels.chassis.PointTables` of a chassis setup."""
    s = setup
    wf, wr = s.static_axle_loads_N
    k = s.radial_stiffness_N_m
    aero = s.aero
    return PointTables(
        tire=s.tire.tables,
        physics_dt_s=float(physics_dt_s),
        gravity_m_s2=GRAVITY_M_S2,
        inv_wheelbase_per_m=1.0 / s.wheelbase_m,
        cg_to_front_m=s.cg_to_front_m,
        cg_to_rear_m=s.cg_to_rear_m,
        cg_height_m=s.cg_height_m,
        slip_speed_floor_m_s=float(slip_speed_floor_m_s),
        rolling_resistance=s.rolling_resistance,
        drag_N_s2_m2=float(aero.drag_N_s2_m2),  # (96) body + (99) add-on induced drag
        side_N_s2_m2=float(aero.side_N_s2_m2),  # (97)
        lift_N_s2_m2=float(aero.body_lift_N_s2_m2) + float(aero.addon_lift_N_s2_m2),  # (98)
        pitch_N_s2=-float(aero.design.lift_point_m) * float(aero.addon_lift_N_s2_m2),  # at xL
        # rolling radius Re = Rw − pw at the static load (18), per axle
        rolling_radius_front_m=s.wheel_radius_m - 0.5 * wf / k,
        rolling_radius_rear_m=s.wheel_radius_m - 0.5 * wr / k,
        axle_inertia_front_kg_m2=s.wheel_inertia_kg_m2[0] + s.wheel_inertia_kg_m2[1],
        axle_inertia_rear_kg_m2=s.wheel_inertia_kg_m2[2] + s.wheel_inertia_kg_m2[3],
        half_track_front_m=0.5 * s.track_front_m,
        half_track_rear_m=0.5 * s.track_rear_m,
        yaw_inertia_per_kg_m2=s.yaw_inertia_kg_m2 / s.total_mass_kg,
    )


class PointChassis(Chassis):
    """Single-track chassis with (4)(5) axle loads and the Bakker tyres (module docstring).

    Args:
        setup: the shared physical parameters (``ChassisSetup.from_vehicle``).
        options: numerical options; ``physics_dt_s`` defaults to 5 ms.

    Attributes:
        tables: the kernel's :class:`~hev_gym.kernels.chassis.PointTables`.
        flat_state: the kernel's state (``kernel.POINT_STATE`` names its entries).
    """

    kind = "point"

    def __init__(self, setup: ChassisSetup, options: ChassisOptions | None = None) -> None:
        options = options or ChassisOptions()
        super().__init__(setup, options)
        self.physics_dt_s = options.physics_dt_s or DEFAULT_PHYSICS_DT_S
        self.tables = point_tables(setup, self.physics_dt_s, options.slip_speed_floor_m_s)
        self.flat_state = np.zeros(len(POINT_STATE))
        self._rack = 0.0
        self._steer = (0.0, 0.0)
        self._reset_vars(0.0, 0.0, 0.0, 0.0)

    # ------------------------------------------------------------------ public API

    def reset(self, x_m: float = 0.0, y_m: float = 0.0, yaw_rad: float = 0.0,
              speed_m_s: float = 0.0) -> ChassisState:
        """Return the state of the car placed on its wheels, rolling straight at speed."""
        for name, v in (("x_m", x_m), ("y_m", y_m), ("yaw_rad", yaw_rad),
                        ("speed_m_s", speed_m_s)):
            if not math.isfinite(float(v)):
                raise ValueError(f"{name}={v!r} must be finite")
        if speed_m_s < 0.0:
            raise ValueError(f"speed_m_s={speed_m_s!r} must be >= 0")
        self._reset_vars(float(x_m), float(y_m), float(yaw_rad), float(speed_m_s))
        self._health = None
        self._state = self._make_state()
        return self._state

    def step(self, cmd: WheelCommand, dt_s: float) -> ChassisState:
        """Return the state after ``dt_s`` (a multiple of ``physics_dt_s``) under ``cmd``."""
        begun = self._begin_step(cmd, dt_s)
        if begun is None:
            return self._state
        n, self._steer = begun
        if not _point_step(self.tables, self.flat_state, cmd.drive_torque_Nm,
                           cmd.brake_torque_Nm, self._steer[0], self._steer[1],
                           float(self._mass_kg), n):
            self._health = "nan"
        self._state = self._make_state()
        return self._state

    @property
    def energy_J(self) -> dict[str, float]:
        """Return the energies since ``reset`` [J] and the kinetic energy now.

        ``drive_J`` work of the drive torques; ``brake_J``, ``rolling_J``, ``aero_J``,
        ``tyre_slip_J`` dissipated; ``kinetic_J`` = ½m(vx²+vy²) + ½Iz·r² + Σ½Jaxle·ωaxle².
        drive_J − Σ dissipated − Δkinetic_J is the integration error.
        """
        st = self.flat_state.tolist()
        out = dict(zip(_ENERGY_NAMES, st[P_DRIVE:P_SLIP + 1], strict=True))
        x, y, yaw, vx, vy, r, w_f, w_r = st[:8]
        pt = self.tables
        out["kinetic_J"] = (
            0.5 * self._mass_kg * (vx**2 + vy**2)
            + 0.5 * pt.yaw_inertia_per_kg_m2 * self._mass_kg * r**2
            + 0.5 * pt.axle_inertia_front_kg_m2 * w_f**2
            + 0.5 * pt.axle_inertia_rear_kg_m2 * w_r**2
        )
        return out

    @property
    def audit_J(self) -> dict[str, float]:
        """Return the energy audit's chassis side since ``reset`` [J], booked at each physics
        step's mean velocities (``kernels.chassis.point_step``), and ``stored_J``, the
        kinetic energy now (:meth:`stored_energy_J`).

        ``drive_J`` (the drive torques' work) = the change of ``stored_J`` + ``brake_J`` +
        ``rolling_J`` + ``slip_longitudinal_J`` + ``slip_lateral_J`` + ``aero_J`` +
        ``torque_split_J`` + ``frame_J``, to float rounding.
        """
        names = POINT_STATE[POINT_AUDIT]
        out = {k[len("audit_"):]: v for k, v in
               zip(names, self.flat_state[POINT_AUDIT].tolist(), strict=True)}
        out["stored_J"] = self.stored_energy_J()
        return out

    def stored_energy_J(self) -> float:
        """Return the kinetic energy now [J]: ½m(vx² + vy²) + ½Iz·r² + Σ½Jaxle·ωaxle²."""
        return self.energy_J["kinetic_J"]

    # ------------------------------------------------------------------ internals

    def _reset_vars(self, x: float, y: float, yaw: float, speed: float) -> None:
        st = self.flat_state
        st[:] = 0.0
        st[:6] = (x, y, yaw, speed, 0.0, 0.0)
        st[P_WF] = speed / self.tables.rolling_radius_front_m
        st[P_WR] = speed / self.tables.rolling_radius_rear_m
        wf, wr = self.setup.static_axle_loads_N
        st[P_FZF], st[P_FZR] = 0.5 * wf, 0.5 * wr
        self._rack = 0.0
        self._steer = (0.0, 0.0)

    def adopt(self, steer_left_rad: float, steer_right_rad: float, rack_m: float,
              healthy: bool) -> None:
        """Take over the state a compiled loop stepped in :attr:`flat_state` itself
        (``kernels.lap.point_steps``): the loop's last steer angles and rack (clipped to
        the rack limit), and whether the state stayed finite; :attr:`state` is built
        from it when read."""
        self._steer = (float(steer_left_rad), float(steer_right_rad))
        self._rack = self._clip_rack(float(rack_m))
        if not healthy:
            self._health = "nan"
        self._stale = True  # built when read: a loop that reads its own readout never asks

    @property
    def state(self) -> ChassisState:
        """Return the current state (``reset`` must have been called)."""
        if getattr(self, "_stale", False):
            self._stale = False
            self._state = self._make_state()
        return super().state

    def _set_mass(self, mass_kg: float) -> None:
        self._mass_kg = mass_kg  # Iz follows as m·kz² (kz fixed)

    def _make_state(self) -> ChassisState:
        (x, y, yaw, vx, vy, r, w_f, w_r, _, ax_mean, time_s, fzf, fzr, kap_f, kap_r, alp_f,
         alp_r) = self.flat_state[:P_DRIVE].tolist()
        pt = self.tables
        hf, hr = pt.half_track_front_m, pt.half_track_rear_m
        re_f, re_r = pt.rolling_radius_front_m, pt.rolling_radius_rear_m
        # per-wheel speeds: the axle's plus the kinematic turn difference (±r·wv/2/Re)
        cd = math.cos(0.5 * (self._steer[0] + self._steer[1]))
        wheel_speed, load, slip, angle, steer = wheel_arrays([
            w_f - r * hf * cd / re_f, w_f + r * hf * cd / re_f,
            w_r - r * hr / re_r, w_r + r * hr / re_r,
            fzf, fzf, fzr, fzr,
            kap_f, kap_f, kap_r, kap_r,
            alp_f, alp_f, alp_r, alp_r,
            self._steer[0], self._steer[1],
        ])
        return ChassisState(
            x_m=x,
            y_m=y,
            yaw_rad=yaw,
            vx_m_s=vx,
            vy_m_s=vy,
            yaw_rate_rad_s=r,
            ax_m_s2=ax_mean,
            speed_m_s=math.hypot(vx, vy),
            wheel_speed_rad_s=wheel_speed,
            wheel_load_N=load,
            slip_ratio=slip,
            slip_angle_rad=angle,
            steer_angle_rad=steer,
            rack_m=self._rack,
            time_s=time_s,
        )
