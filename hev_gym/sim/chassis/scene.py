"""The rendering scene of a lap: the track in MuJoCo, the car with its wheels, two cameras.

The scene is a second MuJoCo model, built only when frames are drawn: the physics model of
:mod:`hev_gym.sim.chassis.model` with :class:`~hev_gym.sim.chassis.model.SceneParts` in place of its
plain floor and box. It has the same bodies and joints in the same order, so the physics
state (``qpos``) places the car, its suspension, its steered knuckles and its spinning
wheels exactly; the physics model is never touched, so a lap's results do not depend on
whether it is rendered.

What it shows:

* the road: a mesh strip built from the track's centreline and width, with white edge
  lines, a dashed centreline, red-and-white kerbs on the outside of corners, the
  chequered start/finish line with a gantry, posts every 100 m (orange every 500 m) and a
  50 m scale of black and white 10 m blocks beside the start;
* the car: bodywork and cabin on the chassis body; tyres, rims and spokes on the wheels,
  so that steering and spin are visible;
* cameras: ``chase`` (behind and above the car, turning with its heading) and ``top``
  (above the track's centre, the whole track in view).

Lighting is a headlight and a shadowless sun, which reads well in software rendering
(EGL on Mesa, OSMesa).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from hev_gym.sim.chassis.model import SceneParts, build_mjcf

if TYPE_CHECKING:
    from hev_gym.sim.chassis.mujoco_chassis import MujocoChassis
    from hev_gym.sim.tracks import Track

CAMERAS = ("chase", "top")
"""The scene's camera names (``render_camera`` of HEVLap-v0)."""

ROAD_SPACING_M = 2.0
"""Arc length between the road mesh's stations [m]."""
KERB_CURVATURE_PER_M = 1.0 / 80.0
"""|κ| above which a stretch of road gets kerbs on its outside edge [1/m]."""
KERB_WIDTH_M = 0.6
KERB_BLOCK_M = 2.0
EDGE_LINE_M = (0.12, 0.27)
"""Inner and outer offset of the white edge line from the road's edge [m]."""
POST_EVERY_M = 100.0
SCALE_BLOCK_M = 10.0
SCALE_BLOCKS = 5
TOP_MARKER_M = 7.0
"""Radius of the disc above the car that the top view shows [m]."""
CHASE_DISTANCE_M = 9.0
CHASE_ELEVATION_DEG = -18.0


def _f(v: float) -> str:
    return f"{float(v):.4f}"


def _slab(left: np.ndarray, right: np.ndarray, z0: float, z1: float,
          base: int = 0) -> tuple[list[np.ndarray], list[tuple[int, int, int]]]:
    """Return the vertices and outward-wound faces of a closed slab between two polylines.

    ``left`` and ``right``: (n, 2) stations along the strip (left of the direction of
    travel, right of it); the slab spans heights z0..z1. Each triangle is wound so that its
    normal points out of the slab (MuJoCo lights a face by its winding).
    """
    n = len(left)
    verts = []
    for k in range(n):
        for (x, y), z in ((left[k], z1), (right[k], z1), (left[k], z0), (right[k], z0)):
            verts.append(np.array([x, y, z]))
    faces: list[tuple[int, int, int]] = []

    def v(k: int, j: int) -> int:  # j: 0 left-top, 1 right-top, 2 left-bottom, 3 right-bottom
        return base + 4 * k + j

    def add(a: int, b: int, c: int, outward: np.ndarray) -> None:
        pa, pb, pc = verts[a - base], verts[b - base], verts[c - base]
        if float(np.dot(np.cross(pb - pa, pc - pa), outward)) < 0.0:
            b, c = c, b
        faces.append((a, b, c))

    for k in range(n - 1):
        t = np.append(0.5 * (left[k + 1] + right[k + 1] - left[k] - right[k]), 0.0)
        lat = np.append(0.5 * (left[k] + left[k + 1] - right[k] - right[k + 1]), 0.0)
        up = np.array([0.0, 0.0, 1.0])
        for (a, b, c, d), normal in (((0, 1, 1, 0), up), ((2, 3, 3, 2), -up),
                                     ((0, 2, 2, 0), lat), ((1, 3, 3, 1), -lat)):
            add(v(k, a), v(k, b), v(k + 1, c), normal)
            add(v(k, a), v(k + 1, c), v(k + 1, d), normal)
        if k == 0:
            add(v(0, 0), v(0, 1), v(0, 3), -t)
            add(v(0, 0), v(0, 3), v(0, 2), -t)
        if k == n - 2:
            add(v(n - 1, 0), v(n - 1, 1), v(n - 1, 3), t)
            add(v(n - 1, 0), v(n - 1, 3), v(n - 1, 2), t)
    return verts, faces


class _Mesh:
    """Slabs gathered into one MJCF mesh."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.verts: list[np.ndarray] = []
        self.faces: list[tuple[int, int, int]] = []

    def add(self, left: np.ndarray, right: np.ndarray, z0: float, z1: float) -> None:
        if len(left) < 2:
            return
        v, f = _slab(left, right, z0, z1, base=len(self.verts))
        self.verts.extend(v)
        self.faces.extend(f)

    def asset(self) -> str:
        vert = " ".join(f"{p[0]:.3f} {p[1]:.3f} {p[2]:.3f}" for p in self.verts)
        face = " ".join(f"{a} {b} {c}" for a, b, c in self.faces)
        return f'<mesh name="{self.name}" vertex="{vert}" face="{face}"/>'

    def geom(self, material: str) -> str:
        return (f'<geom name="{self.name}" type="mesh" mesh="{self.name}" material="{material}" '
                'contype="0" conaffinity="0" group="1"/>')


def _offset(x: np.ndarray, y: np.ndarray, h: np.ndarray, d: float) -> np.ndarray:
    """Return the (n, 2) points offset ``d`` to the left of the centreline (right if < 0)."""
    return np.stack([x - d * np.sin(h), y + d * np.cos(h)], axis=-1)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Return the [start, stop) index runs where ``mask`` is true."""
    runs, start = [], None
    for i, m in enumerate(mask):
        if m and start is None:
            start = i
        elif not m and start is not None:
            runs.append((start, i))
            start = None
    if start is not None:
        runs.append((start, len(mask)))
    return runs


def track_parts(track: Track) -> tuple[str, str, tuple[float, float, float, float]]:
    """Return the ``<asset>`` and ``<worldbody>`` MJCF of the track (road, lines, kerbs,
    start/finish, distance posts and scale, ground, the sun) and the track's (centre x, centre
    y, span x, span y) [m]."""
    n = max(8, int(math.ceil(track.length_m / ROAD_SPACING_M)))
    s = np.linspace(0.0, track.length_m, n + 1)
    x, y = track.position(s)
    h = track.heading_rad(s)
    kappa = track.curvature_per_m(s)
    half = track.width_m / 2.0
    road, lines, dash = _Mesh("road"), _Mesh("road_lines"), _Mesh("centre_dashes")
    kerb_red, kerb_white = _Mesh("kerbs_red"), _Mesh("kerbs_white")
    # the road in chunks: a mesh per chunk keeps each slab short
    chunk = 64
    for a in range(0, n, chunk):
        b = min(n, a + chunk) + 1
        road.add(_offset(x[a:b], y[a:b], h[a:b], half), _offset(x[a:b], y[a:b], h[a:b], -half),
                 -0.06, 0.0)
        for side in (1.0, -1.0):
            inner, outer = half - EDGE_LINE_M[1], half - EDGE_LINE_M[0]
            lo, hi = (outer, inner) if side > 0 else (-inner, -outer)
            lines.add(_offset(x[a:b], y[a:b], h[a:b], lo), _offset(x[a:b], y[a:b], h[a:b], hi),
                      0.0, 0.008)
    # dashed centreline: 3 m of paint every 9 m
    for s0 in np.arange(4.0, track.length_m - 3.0, 9.0):
        ss = np.array([s0, s0 + 1.5, s0 + 3.0])
        xs, ys = track.position(ss)
        hs = track.heading_rad(ss)
        dash.add(_offset(xs, ys, hs, 0.06), _offset(xs, ys, hs, -0.06), 0.0, 0.008)
    # kerbs on the outside of corners, in alternating red and white blocks
    block = max(1, int(round(KERB_BLOCK_M / ROAD_SPACING_M)))
    for sign in (1.0, -1.0):  # outside of a left turn (κ > 0) is the right edge
        mask = sign * kappa[:-1] < -KERB_CURVATURE_PER_M
        for a, b in _runs(mask):
            for k0 in range(a, b, block):
                k1 = min(b, k0 + block)
                sl = slice(k0, k1 + 1)
                off_in, off_out = sign * half, sign * (half + KERB_WIDTH_M)
                lo, hi = (off_out, off_in) if sign > 0 else (off_in, off_out)
                mesh = kerb_red if ((k0 - a) // block) % 2 == 0 else kerb_white
                mesh.add(_offset(x[sl], y[sl], h[sl], lo), _offset(x[sl], y[sl], h[sl], hi),
                         -0.04, 0.04)
    meshes = [m for m in (road, lines, dash, kerb_red, kerb_white) if m.faces]
    material = {"road": "asphalt", "road_lines": "paint", "centre_dashes": "paint",
                "kerbs_red": "kerb_red", "kerbs_white": "paint"}
    cx, cy = 0.5 * (x.max() + x.min()), 0.5 * (y.max() + y.min())
    span = max(x.max() - x.min(), y.max() - y.min()) + 60.0
    assets = (
        '<texture name="grass" type="2d" builtin="checker" rgb1="0.30 0.52 0.26" '
        'rgb2="0.34 0.57 0.29" width="256" height="256"/>'
        '<texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.72 0.92" '
        'rgb2="0.95 0.97 1" width="256" height="256"/>'
        f'<material name="grass" texture="grass" texrepeat="{_f(span / 10.0)} {_f(span / 10.0)}"/>'
        '<material name="asphalt" rgba="0.27 0.28 0.30 1" specular="0.05"/>'
        '<material name="paint" rgba="0.95 0.95 0.95 1" emission="0.2"/>'
        '<material name="kerb_red" rgba="0.82 0.12 0.10 1" emission="0.1"/>'
        '<material name="black" rgba="0.05 0.05 0.05 1"/>'
        '<material name="white" rgba="0.96 0.96 0.96 1" emission="0.2"/>'
        '<material name="post" rgba="0.9 0.9 0.9 1"/>'
        '<material name="post_500" rgba="1.0 0.55 0.0 1" emission="0.2"/>'
        + "".join(m.asset() for m in meshes)
    )
    world = [
        '<light name="sun" directional="true" castshadow="false" pos="0 0 100" '
        'dir="-0.35 -0.25 -1" diffuse="0.65 0.65 0.62" specular="0.1 0.1 0.1"/>',
        f'<geom name="ground" type="plane" pos="{_f(cx)} {_f(cy)} -0.07" '
        f'size="{_f(span)} {_f(span)} 0.1" material="grass" contype="0" conaffinity="0" group="1"/>',
        *(m.geom(material[m.name]) for m in meshes),
    ]
    # start/finish: a chequered band across the road and a gantry
    x0, y0, h0 = float(x[0]), float(y[0]), float(h[0])
    tx, ty, nx, ny = math.cos(h0), math.sin(h0), -math.sin(h0), math.cos(h0)
    squares = 8
    sq = track.width_m / squares
    for i in range(squares):
        for j in range(2):
            lat = -half + (i + 0.5) * sq
            lon = (j - 0.5) * sq
            px, py = x0 + lon * tx + lat * nx, y0 + lon * ty + lat * ny
            mat = "black" if (i + j) % 2 else "white"
            world.append(
                f'<geom type="box" size="{_f(sq / 2)} {_f(sq / 2)} 0.005" pos="{_f(px)} {_f(py)} 0.006" '
                f'euler="0 0 {_f(h0)}" material="{mat}" contype="0" conaffinity="0" group="1"/>'
            )
    for side in (1.0, -1.0):
        px, py = x0 + side * (half + 0.8) * nx, y0 + side * (half + 0.8) * ny
        world.append(f'<geom type="cylinder" size="0.12 2.4" pos="{_f(px)} {_f(py)} 2.4" '
                     'material="white" contype="0" conaffinity="0" group="1"/>')
    world.append(
        f'<geom type="box" size="0.25 {_f(half + 0.9)} 0.3" pos="{_f(x0)} {_f(y0)} 4.8" '
        f'euler="0 0 {_f(h0)}" material="black" contype="0" conaffinity="0" group="1"/>'
    )
    # distance posts every 100 m on the left, taller and orange every 500 m
    for sp in np.arange(POST_EVERY_M, track.length_m - 1.0, POST_EVERY_M):
        px, py = track.position(np.array([sp]))
        hp = float(track.heading_rad(np.array([sp]))[0])
        big = abs(sp / 500.0 - round(sp / 500.0)) < 1e-9
        height = 1.6 if big else 0.9
        d = half + 1.6
        world.append(
            f'<geom type="cylinder" size="0.15 {_f(height / 2)}" '
            f'pos="{_f(px[0] - d * math.sin(hp))} {_f(py[0] + d * math.cos(hp))} {_f(height / 2)}" '
            f'material="{"post_500" if big else "post"}" contype="0" conaffinity="0" group="1"/>'
        )
    # the 50 m scale beside the start: black and white 10 m blocks on the right
    for k in range(SCALE_BLOCKS):
        ss = np.linspace(k * SCALE_BLOCK_M, (k + 1) * SCALE_BLOCK_M, 6)
        xs, ys = track.position(ss)
        hs = track.heading_rad(ss)
        world.append(
            f'<geom name="scale_{k}" type="box" size="{_f(SCALE_BLOCK_M / 2)} 0.35 0.02" '
            f'pos="{_f(np.mean(xs) + (half + 1.6) * math.sin(float(np.mean(hs))))} '
            f'{_f(np.mean(ys) - (half + 1.6) * math.cos(float(np.mean(hs))))} 0.02" '
            f'euler="0 0 {_f(float(np.mean(hs)))}" material="{"black" if k % 2 else "white"}" '
            'contype="0" conaffinity="0" group="1"/>'
        )
    return assets, "".join(world), (cx, cy, x.max() - x.min(), y.max() - y.min())


def top_camera(cx: float, cy: float, span_x: float, span_y: float, width: int, height: int,
               fovy_deg: float = 45.0) -> str:
    """Return the MJCF of a camera above (cx, cy) looking down with the whole span in view."""
    aspect = width / height
    half_v = 0.5 * max(span_y, span_x / aspect) * 1.08 + 5.0
    z = half_v / math.tan(math.radians(fovy_deg) / 2.0)
    return (f'<camera name="top" pos="{_f(cx)} {_f(cy)} {_f(z)}" xyaxes="1 0 0 0 1 0" '
            f'fovy="{_f(fovy_deg)}"/>')


def car_parts(chassis: MujocoChassis) -> tuple[str, str]:
    """Return the chassis body's and each wheel's visual geoms (bodywork, cabin; tyre, rim,
    two crossed spokes that show the wheel's spin)."""
    s = chassis.setup
    r = s.wheel_radius_m
    half_len = 0.5 * s.wheelbase_m + 0.85
    half_w = 0.5 * max(s.track_front_m, s.track_rear_m) - 0.05
    z_axle = chassis.layout.attach_m[0][2]
    z_floor = z_axle - 0.1
    vis = 'contype="0" conaffinity="0" group="1"'
    body = (
        f'<geom name="bodywork" type="box" size="{_f(half_len)} {_f(half_w)} 0.2" '
        f'pos="0 0 {_f(z_floor + 0.2)}" rgba="0.80 0.10 0.08 1" {vis}/>'
        f'<geom name="cabin" type="box" size="{_f(0.32 * half_len)} {_f(0.82 * half_w)} 0.2" '
        f'pos="{_f(-0.12 * half_len)} 0 {_f(z_floor + 0.58)}" rgba="0.12 0.16 0.22 1" {vis}/>'
        f'<geom name="nose" type="box" size="0.12 {_f(0.9 * half_w)} 0.08" '
        f'pos="{_f(half_len + 0.05)} 0 {_f(z_floor + 0.1)}" rgba="0.95 0.95 0.95 1" {vis}/>'
        f'<geom name="wing" type="box" size="0.18 {_f(half_w)} 0.03" '
        f'pos="{_f(-half_len + 0.1)} 0 {_f(z_floor + 0.62)}" rgba="0.1 0.1 0.1 1" {vis}/>'
        # the top camera's marker (group 3, shown by the top view only): the car is a few
        # pixels long when the whole track is in view
        f'<geom name="top_marker" type="cylinder" size="{_f(TOP_MARKER_M)} 0.05" pos="0 0 3" '
        'rgba="1 0.85 0.1 0.9" contype="0" conaffinity="0" group="3"/>'
    )
    wheel = (
        f'<geom type="cylinder" size="{_f(r)} 0.11" zaxis="0 1 0" rgba="0.08 0.08 0.08 1" {vis}/>'
        f'<geom type="cylinder" size="{_f(0.62 * r)} 0.115" zaxis="0 1 0" rgba="0.55 0.56 0.58 1" {vis}/>'
        f'<geom type="box" size="{_f(0.9 * r)} 0.12 {_f(0.07 * r)}" rgba="0.98 0.82 0.1 1" {vis}/>'
        f'<geom type="box" size="{_f(0.07 * r)} 0.12 {_f(0.9 * r)}" rgba="0.98 0.82 0.1 1" {vis}/>'
    )
    return body, wheel


def scene_mjcf(chassis: MujocoChassis, track: Track, width: int, height: int) -> str:
    """Return the MJCF of the rendering model: the chassis's physics model with the track,
    the car's bodywork and wheels, lighting and the cameras (:data:`CAMERAS`)."""
    assets, world, (cx, cy, sx, sy) = track_parts(track)
    body, wheel = car_parts(chassis)
    # MuJoCo's clipping planes are relative to the model's extent: a stated extent keeps
    # the near plane at 0.1 m and the far one beyond the top camera
    extent = 0.5 * max(sx, sy) + 30.0
    head = (
        f'<statistic extent="{_f(extent)}" center="{_f(cx)} {_f(cy)} 0"/>'
        '<visual>'
        f'<global offwidth="{int(width)}" offheight="{int(height)}" fovy="45"/>'
        '<headlight ambient="0.42 0.42 0.42" diffuse="0.45 0.45 0.45" specular="0.05 0.05 0.05"/>'
        f'<map znear="{0.1 / extent:.6g}" zfar="8"/>'
        '<quality shadowsize="0"/>'
        '</visual>'
    )
    world += top_camera(cx, cy, sx, sy, width, height)
    parts = SceneParts(head=head, assets=assets, world=world, body=body, wheel=wheel)
    return build_mjcf(chassis.setup, chassis.options, chassis.physics_dt_s, scene=parts)


class TrackScene:
    """The rendering model of a MuJoCo chassis on a track and its offscreen renderer.

    Args:
        chassis: the env's MuJoCo chassis (its physics state places the scene's car).
        track: the track drawn.
        width, height: frame size [px].
    """

    def __init__(self, chassis: MujocoChassis, track: Track, width: int, height: int) -> None:
        self.xml = scene_mjcf(chassis, track, width, height)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        if self.model.nq != chassis.model.nq:  # the same joints, or qpos does not place it
            raise RuntimeError("the rendering model's joints differ from the physics model's")
        self.renderer = mujoco.Renderer(self.model, int(height), int(width))
        self.chase = mujoco.MjvCamera()
        self.chase.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.chase.trackbodyid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "chassis")
        self.chase.distance = CHASE_DISTANCE_M
        self.chase.elevation = CHASE_ELEVATION_DEG
        self._top = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, "top")
        self._top_option = mujoco.MjvOption()
        self._top_option.geomgroup[3] = 1

    def render(self, qpos: np.ndarray, yaw_rad: float, camera: str = "chase") -> np.ndarray:
        """Return the (H, W, 3) uint8 frame of the car at ``qpos`` seen from ``camera``."""
        if camera not in CAMERAS:
            raise ValueError(f"unknown camera {camera!r}; allowed: {', '.join(CAMERAS)}")
        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)
        if camera == "chase":
            self.chase.azimuth = math.degrees(yaw_rad)
            self.renderer.update_scene(self.data, camera=self.chase)
        else:
            self.renderer.update_scene(self.data, camera=self._top, scene_option=self._top_option)
        return np.asarray(self.renderer.render(), dtype=np.uint8).copy()

    def geom_names(self) -> list[str]:
        """Return the names of the scene's named geoms (road meshes, scale, car parts)."""
        out = []
        for i in range(self.model.ngeom):
            name = mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, i)
            if name:
                out.append(name)
        return out

    def close(self) -> None:
        """Release the renderer's OpenGL context (idempotent)."""
        r: Any = getattr(self, "renderer", None)
        if r is not None:
            r.close()
            self.renderer = None
