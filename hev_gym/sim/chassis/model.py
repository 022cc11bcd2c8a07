"""The MJCF text of the MuJoCo chassis, built from a :class:`ChassisSetup` (SPEC §2.9).

Tree (ISO axes, x forward, y left, z up)::

    chassis            free joint; sprung mass, origin at the nominal CG of the car
      corner_XX        slide joint along the body z (suspension): spring (17), damper,
                       bump/rebound stops; carries the brake caliper (30) [+ hub, rear]
        knuckle_XX     front only: hinge about z (steering), position servo; hub mass
          wheel_XX     hinge about y (spin); rim + tyre, brake disc (31) and (rear) the
                       reflected driveline inertia (90) as the joint's armature

Every geom is visual only (contype = conaffinity = 0) and contacts are disabled: the
tyre forces are computed analytically by ``mujoco_chassis.py`` on a flat road. MuJoCo's
automatic reset on a bad state is disabled so that a failure is reported
(``health()``), never hidden by a teleport.

Static placement: at rest the car's CG is at height h, the front/rear split is c/L, each
corner's spring already carries its sprung load (``springref``) and each tyre is
compressed by its corner load / Kw,rad (18). ``reset`` therefore starts the car in
static equilibrium (a car left at rest does not move, ``tests/chassis/test_mujoco_chassis.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hev_gym.core.constants import GRAVITY_M_S2
from hev_gym.sim.chassis.base import WHEEL_ORDER, ChassisOptions, ChassisSetup

CORNER_NAMES = ("FL", "FR", "RL", "RR")
"""Suffixes of the corner bodies and joints, in ``WHEEL_ORDER``."""

assert len(CORNER_NAMES) == len(WHEEL_ORDER)


@dataclass(frozen=True)
class ModelLayout:
    """Static geometry and masses of the MJCF model (what ``reset`` and the forces need).

    Attributes:
        sprung_mass_kg: chassis body mass [kg] = m − Σ unsprung.
        unsprung_mass_kg: (4,) per corner [kg]: tyre + brake (30) + hub.
        sprung_inertia_kg_m2: (Ixx, Iyy, Izz) of the chassis body about its CoM.
        sprung_com_m: (x, z) of the chassis body's CoM from the body origin [m].
        attach_m: (4, 3) wheel-centre positions in the chassis frame at q = 0 [m].
        static_load_N: (4,) static tyre loads W/2 per corner [N] (4)(5) at rest.
        static_deflection_m: (4,) static tyre penetrations [m] (18).
        springref_m: (4,) MuJoCo spring reference positions of the slide joints [m].
    """

    sprung_mass_kg: float
    unsprung_mass_kg: tuple[float, ...]
    sprung_inertia_kg_m2: tuple[float, float, float]
    sprung_com_m: tuple[float, float]
    attach_m: tuple[tuple[float, float, float], ...]
    static_load_N: tuple[float, ...]
    static_deflection_m: tuple[float, ...]
    springref_m: tuple[float, ...]


def model_layout(setup: ChassisSetup, options: ChassisOptions) -> ModelLayout:
    """Return the masses, inertias and static positions of the MuJoCo model.

    Sprung inertia (the thesis gives none): Izz = m·kz² of the whole car less the
    unsprung corners' parallel-axis share; Iyy = ``pitch_to_yaw_inertia``·Izz; Ixx =
    m_s·(``roll_gyration_fraction``·mean track)² (NHTSA inertia data, see the options).
    """
    s = setup
    g = GRAVITY_M_S2
    unsprung = tuple(s.tire_mass_kg + s.brake_mass_kg[i] + options.hub_mass_kg for i in range(4))
    m_s = s.total_mass_kg - sum(unsprung)
    if m_s <= 0.2 * s.total_mass_kg:
        raise ValueError(
            f"chassis sprung mass {m_s:.1f} kg is not positive enough: total mass "
            f"{s.total_mass_kg:.1f} kg, unsprung {sum(unsprung):.1f} kg"
        )
    wf, wr = s.static_axle_loads_N
    static_load = (0.5 * wf, 0.5 * wf, 0.5 * wr, 0.5 * wr)  # (4)(5) at rest
    deflection = tuple(w / s.radial_stiffness_N_m for w in static_load)  # (18) static
    pos = s.wheel_positions_m
    attach = tuple(
        (float(pos[i, 0]), float(pos[i, 1]), s.wheel_radius_m - deflection[i] - s.cg_height_m)
        for i in range(4)
    )
    # the chassis body's CoM so that the whole car's CG sits at the body origin
    x_s = -sum(unsprung[i] * attach[i][0] for i in range(4)) / m_s
    z_s = -sum(unsprung[i] * attach[i][2] for i in range(4)) / m_s
    izz_corners = sum(unsprung[i] * (attach[i][0] ** 2 + attach[i][1] ** 2) for i in range(4))
    izz = max(s.yaw_inertia_kg_m2 - izz_corners - m_s * x_s**2, 0.3 * s.yaw_inertia_kg_m2)
    iyy = options.pitch_to_yaw_inertia * izz
    mean_track = 0.5 * (s.track_front_m + s.track_rear_m)
    ixx = m_s * (options.roll_gyration_fraction * mean_track) ** 2
    # spring force on the corner at q = 0 must push it down by its sprung load
    springref = tuple(
        -(static_load[i] - unsprung[i] * g) / s.suspension_stiffness_N_m[i] for i in range(4)
    )
    return ModelLayout(
        sprung_mass_kg=m_s,
        unsprung_mass_kg=unsprung,
        sprung_inertia_kg_m2=(ixx, iyy, izz),
        sprung_com_m=(x_s, z_s),
        attach_m=attach,
        static_load_N=static_load,
        static_deflection_m=deflection,
        springref_m=springref,
    )


def _f(v: float) -> str:
    return repr(float(v))


@dataclass(frozen=True)
class SceneParts:
    """Visual-only MJCF fragments that replace the plain floor and car of the physics model.

    The rendering model (``hev_gym.sim.chassis.scene``) is the physics model with these parts:
    the same bodies, joints, inertials and actuators in the same order, so that a physics
    state (``qpos``) places it exactly; every geom here is visual only (contype =
    conaffinity = 0, the inertials are explicit). The physics model itself never carries
    them, so that simulating costs nothing more when no frame is drawn.

    Attributes:
        head: ``<visual>`` / ``<statistic>`` elements (lighting, offscreen buffer size).
        assets: ``<asset>`` content (textures, materials, the track's meshes).
        world: ``<worldbody>`` content before the car (ground, road, lights, cameras).
        body: geoms of the chassis body (the car's bodywork).
        wheel: geoms of each wheel body, its spin axis along y (tyre, rim, spokes).
    """

    head: str = ""
    assets: str = ""
    world: str = ""
    body: str = ""
    wheel: str = ""


def build_mjcf(setup: ChassisSetup, options: ChassisOptions, physics_dt_s: float,
               scene: SceneParts | None = None) -> str:
    """Return the MJCF XML string of the chassis (see the module docstring); with ``scene``
    that of the rendering model (same bodies and joints, the scene's visual geoms)."""
    s = setup
    lay = model_layout(setup, options)
    travel = options.suspension_travel_m
    radius = s.wheel_radius_m
    max_steer = math.atan(math.tan(s.steering_ratio_rad_per_m * s.rack_limit_m) * 2.0) + 0.2
    wheel_j = s.rim_tire_inertia_kg_m2
    corners = []
    for i, name in enumerate(CORNER_NAMES):
        x, y, z = lay.attach_m[i]
        front = i < 2
        brake = s.brake_mass_kg[i]
        hub = options.hub_mass_kg
        # brake disc (31) and driveline (90) turn with the wheel: the joint's armature
        armature = s.wheel_inertia_kg_m2[i] - wheel_j
        wheel = (
            f'<body name="wheel_{name}">'
            f'<joint name="spin_{name}" type="hinge" axis="0 1 0" armature="{_f(armature)}"/>'
            f'<inertial pos="0 0 0" mass="{_f(s.tire_mass_kg)}" '
            f'diaginertia="{_f(0.5 * wheel_j)} {_f(wheel_j)} {_f(0.5 * wheel_j)}"/>'
            + (scene.wheel if scene is not None else
               f'<geom type="cylinder" size="{_f(radius)} 0.12" zaxis="0 1 0" '
               f'contype="0" conaffinity="0" rgba="0.1 0.1 0.1 1"/>')
            + "</body>"
        )
        if front:
            inner = (
                f'<body name="knuckle_{name}">'
                f'<joint name="steer_{name}" type="hinge" axis="0 0 1" '
                f'range="{_f(-max_steer)} {_f(max_steer)}"/>'
                f'<inertial pos="0 0 0" mass="{_f(max(hub, 1.0))}" '
                f'diaginertia="0.05 0.05 0.05"/>'
                f"{wheel}</body>"
            )
            carrier_mass = brake
        else:
            inner = wheel
            carrier_mass = brake + hub
        corners.append(
            f'<body name="corner_{name}" pos="{_f(x)} {_f(y)} {_f(z)}">'
            f'<joint name="susp_{name}" type="slide" axis="0 0 1" '
            f'stiffness="{_f(s.suspension_stiffness_N_m[i])}" '
            f'damping="{_f(s.suspension_damping_N_s_m[i])}" '
            f'springref="{_f(lay.springref_m[i])}" range="{_f(-travel)} {_f(travel)}"/>'
            f'<inertial pos="0 0 0" mass="{_f(max(carrier_mass, 1.0))}" '
            f'diaginertia="0.1 0.1 0.1"/>'
            f"{inner}</body>"
        )
    ixx, iyy, izz = lay.sprung_inertia_kg_m2
    x_s, z_s = lay.sprung_com_m
    length = s.wheelbase_m + 2.0 * 0.9
    actuators = "".join(
        f'<position name="steer_{n}" joint="steer_{n}" kp="{_f(options.steer_stiffness_Nm_rad)}" '
        f'kv="{_f(options.steer_damping_Nm_s_rad)}"/>'
        for n in CORNER_NAMES[:2]
    )
    if scene is None:
        # visual only (contacts are disabled): a chequered road plane, sky and a sun
        head = ""
        assets = (
            '<texture name="grid" type="2d" builtin="checker" rgb1="0.32 0.34 0.36" '
            'rgb2="0.42 0.44 0.46" width="512" height="512"/>'
            '<texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.9 0.95 1" '
            'width="256" height="256"/>'
            '<material name="road" texture="grid" texrepeat="200 200"/>'
        )
        world = (
            '<light name="sun" directional="true" pos="0 0 50" dir="-0.3 -0.3 -1" diffuse="0.9 0.9 0.9"/>'
            '<geom name="floor" type="plane" size="2000 2000 0.1" material="road" contype="0" '
            'conaffinity="0" group="1"/>'
        )
        body = (
            f'<geom type="box" size="{_f(0.5 * length)} {_f(0.5 * s.track_front_m + 0.1)} 0.35" '
            f'pos="0 0 0.1" contype="0" conaffinity="0" rgba="0.2 0.3 0.7 0.6"/>'
        )
    else:
        head, assets, world, body = scene.head, scene.assets, scene.world, scene.body
    return (
        '<mujoco model="hev_gym_chassis">'
        '<compiler angle="radian" inertiafromgeom="false"/>'
        f'<option timestep="{_f(physics_dt_s)}" integrator="implicitfast" '
        f'gravity="0 0 {_f(-GRAVITY_M_S2)}">'
        '<flag contact="disable" autoreset="disable"/></option>'
        + head
        + f"<asset>{assets}</asset>"
        + "<worldbody>"
        + world
        + f'<body name="chassis" pos="0 0 {_f(s.cg_height_m)}">'
        '<freejoint name="root"/>'
        f'<inertial pos="{_f(x_s)} 0 {_f(z_s)}" mass="{_f(lay.sprung_mass_kg)}" '
        f'diaginertia="{_f(ixx)} {_f(iyy)} {_f(izz)}"/>'
        + body
        + "".join(corners)
        + "</body></worldbody>"
        f"<actuator>{actuators}</actuator>"
        "</mujoco>"
    )
