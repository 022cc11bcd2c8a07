"""Rendering of the envs: the frames, and where a display exists, the window.

Frames (``rgb_array``, (H, W, 3) uint8, no display needed): HEVLap-v0 draws the track
scene of :mod:`hev_gym.sim.chassis.scene` from its ``chase`` or ``top`` camera where offscreen
OpenGL works (MuJoCo chassis), else a top-down image of the same track with the trace
coloured by speed and the car (Pillow), and the HUD of :mod:`hev_gym.envs.hud` over either;
HEVCycle-v0 draws the cycle's speed trace with the car on it.

``human`` shows the scene: MuJoCo's passive viewer for the MuJoCo chassis, a matplotlib
window of the frame otherwise. Without a usable display — on Linux no ``DISPLAY`` or
``WAYLAND_DISPLAY``; anywhere ``MUJOCO_GL`` set to ``egl`` or ``osmesa`` (offscreen only) —
or where the window cannot open, ``human`` falls back to drawing the ``rgb_array`` frames
offscreen and says so in one ``HeadlessRenderWarning`` per process. The viewer's GLFW
window is opened only after GLFW has been initialised from Python, since the viewer's own
failure to initialise it ends the process.
"""

from __future__ import annotations

import os
import sys
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from hev_gym.envs.lap import HEVLapEnv
    from hev_gym.sim.cycle import CycleBatch

WIDTH, HEIGHT = 480, 360
OFFSCREEN_GL = ("egl", "osmesa")
"""``MUJOCO_GL`` values that render offscreen only: no window can be opened."""
_NON_INTERACTIVE_BACKENDS = ("agg", "cairo", "pdf", "pgf", "ps", "svg", "template")


class HeadlessRenderWarning(UserWarning):
    """``render_mode="human"`` cannot show a window here: frames are drawn offscreen only."""


_warned_headless = False


def display_problem() -> str | None:
    """Return why no window can be shown here (None where a display seems usable).

    Reads the environment only (nothing is initialised): on Linux and the BSDs neither
    ``DISPLAY`` nor ``WAYLAND_DISPLAY``; anywhere ``MUJOCO_GL`` set to an offscreen backend.
    """
    x11_like = sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd"))
    if x11_like and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return "no display (DISPLAY and WAYLAND_DISPLAY are unset)"
    gl = os.environ.get("MUJOCO_GL", "").strip().lower()
    if gl in OFFSCREEN_GL:
        return f"MUJOCO_GL={gl} renders offscreen only"
    return None


def _windowed_gl(mujoco: Any) -> bool:
    """Return whether MuJoCo chose a windowed GL backend (GLFW) when it was imported: it
    reads ``MUJOCO_GL`` once, at import (``hev_gym`` sets ``egl`` there without a display)."""
    ctx = getattr(mujoco, "GLContext", None)
    return ctx is None or not str(getattr(ctx, "__module__", "")).endswith(("egl", "osmesa"))


def warn_headless(reason: str) -> None:
    """Warn, once per process, that human rendering falls back to offscreen frames."""
    global _warned_headless
    if _warned_headless:
        return
    _warned_headless = True
    warnings.warn(
        f"render_mode='human' cannot show a window: {reason}; drawing the rgb_array frames "
        "offscreen instead (use render_mode='rgb_array' to get them)",
        HeadlessRenderWarning,
        stacklevel=3,
    )


def show_human(env: Any, frame: np.ndarray) -> None:
    """Show the scene: MuJoCo's passive viewer (MuJoCo chassis) or a window of ``frame``.

    Never ends the process: without a usable display (:func:`display_problem`), or where
    the viewer or window fails to open, it warns once (:func:`warn_headless`) and shows
    nothing from then on.
    """
    if getattr(env, "_viewer", None) is False or env._window is False:
        return
    problem = display_problem()
    if problem is not None:
        env._window = False
        if hasattr(env, "_viewer"):
            env._viewer = False
        warn_headless(problem)
        return
    if getattr(env, "chassis_kind", None) == "mujoco":
        _show_viewer(env)
    else:
        _show_window(env, frame)


def _show_viewer(env: HEVLapEnv) -> None:
    try:
        if env._viewer is None:
            import glfw

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # glfw's own GLFWError warning
                usable = glfw.init()
            if not usable:
                raise RuntimeError("GLFW cannot be initialised (no usable display)")
            import mujoco.viewer

            env._viewer = mujoco.viewer.launch_passive(env.chassis.model, env.chassis.data)
        env._viewer.sync()
    except Exception as e:  # noqa: BLE001 - e.g. macOS without mjpython: offscreen only
        env._viewer = False
        warn_headless(f"the MuJoCo viewer did not open ({e})")


def _show_window(env: Any, frame: np.ndarray) -> None:
    try:
        import matplotlib.pyplot as plt

        if env._window is None:
            backend = str(plt.get_backend()).lower()
            if backend in _NON_INTERACTIVE_BACKENDS:
                raise RuntimeError(f"matplotlib's backend {backend!r} opens no windows")
            fig = plt.figure(figsize=(frame.shape[1] / 80, frame.shape[0] / 80), dpi=80)
            ax = fig.add_axes([0, 0, 1, 1])
            ax.axis("off")
            env._window = (fig, ax.imshow(frame))
            fig.show()
        fig, image = env._window
        image.set_data(frame)
        fig.canvas.draw_idle()
        fig.canvas.flush_events()
    except Exception as e:  # noqa: BLE001 - a window that cannot open: offscreen only
        env._window = False
        warn_headless(f"the window did not open ({e})")


def present(env: Any, frame: np.ndarray) -> np.ndarray | None:
    """Return ``frame`` in ``rgb_array`` mode; show it in ``human`` mode (and return None)."""
    if env.render_mode == "human":
        show_human(env, frame)
        return None
    return frame


CAMERAS = ("chase", "top")
"""HEVLap-v0's ``render_camera`` values: ``chase`` behind the car, ``top`` the whole track."""
DEFAULT_SIZE = (WIDTH, HEIGHT)


def check_render_size(size: Any) -> tuple[int, int]:
    """Return ``size`` as (width, height) ints, or raise ValueError naming it: two even
    whole numbers in [64, 1920] (video encoders need even sizes)."""
    try:
        w, h = (int(v) for v in size)
        ok = all(float(v) == int(v) for v in size) and len(tuple(size)) == 2
    except (TypeError, ValueError):
        ok = False
    if not ok or not (64 <= w <= 1920 and 64 <= h <= 1920) or w % 2 or h % 2:
        raise ValueError(f"render_size={size!r} must be (width, height): even whole numbers in [64, 1920] px")
    return w, h


def render_frame(env: HEVLapEnv) -> np.ndarray:
    """Return an (H, W, 3) uint8 frame of the env's current state, with the HUD if the env's
    ``hud`` is on: the MuJoCo scene where the chassis is MuJoCo's and OpenGL works, else
    the top-down image (:func:`top_down_frame`)."""
    frame = None
    if env.chassis_kind == "mujoco" and getattr(env, "_gl_failed", False) is False:
        frame = _mujoco_frame(env)
    if frame is None:
        frame = top_down_frame(env)
    if getattr(env, "hud", False):
        from hev_gym.envs.hud import draw_hud

        frame = draw_hud(frame, hud_values(env))
    return frame


def _size(env: Any) -> tuple[int, int]:
    return tuple(getattr(env, "render_size", DEFAULT_SIZE))


def _mujoco_frame(env) -> np.ndarray | None:
    chassis = env.chassis
    if getattr(chassis, "model", None) is None or getattr(chassis, "data", None) is None:
        env._gl_failed = True
        return None
    try:
        if env._renderer is None:
            import mujoco

            if _windowed_gl(mujoco) and display_problem() is not None:
                # a GLFW context without a display is a fatal C error in MuJoCo: never try
                env._gl_failed = True
                return None
            from hev_gym.sim.chassis.scene import TrackScene

            width, height = _size(env)
            env._renderer = TrackScene(chassis, env.track, width, height)
        return env._renderer.render(chassis.data.qpos, env.state.yaw_rad,
                                    getattr(env, "render_camera", "chase"))
    except Exception:  # noqa: BLE001 - no OpenGL here: fall back to the top-down image
        env._gl_failed = True
        if env._renderer is not None:
            try:
                env._renderer.close()
            except Exception:  # noqa: BLE001
                pass
        env._renderer = None
        return None


def hud_values(env: HEVLapEnv) -> Any:
    """Return the :class:`~hev_gym.envs.hud.HudValues` of the env's current state."""
    from hev_gym.core.constants import RAD_S_TO_RPM
    from hev_gym.envs.hud import HudValues

    scale = getattr(env, "_hud_scale", None)
    if scale is None:
        scale = (env.vehicle.ice.summary()["max_power_kW"], env.vehicle.etm.max_power_W / 1e3)
        env._hud_scale = scale
    info = env.sim.info_row()
    lap_len = env.track.length_m
    return HudValues(
        speed_kmh=float(info["speed_kmh"]),
        gear=int(info["gear"]),
        soc=float(info["soc"]),
        engine_kW=float(info["ice_torque_Nm"]) * float(info["ice_rpm"]) / RAD_S_TO_RPM / 1e3,
        motor_kW=float(info["etm_torque_Nm"]) * float(info["etm_rpm"]) / RAD_S_TO_RPM / 1e3,
        engine_max_kW=float(scale[0]),
        motor_max_kW=float(scale[1]),
        split=float(info["split"]),
        t_s=float(info["t_s"]),
        lap=int(info["distance_m"] // lap_len) + 1,
        laps=int(env.laps),
        distance_m=float(info["distance_m"]),
    )


# --------------------------------------------------------------------------- top-down image

GRASS = (78, 128, 70)
ASPHALT = (72, 74, 80)
PAINT = (240, 240, 240)
KERB_RED = (205, 35, 30)
CHASE_WINDOW_M = 110.0
"""Width of the ground the point chassis's ``chase`` view shows around the car [m]."""


class _TopDown:
    """The track's drawing (road quads, edge lines, kerbs, start line, posts) in world
    coordinates and the speed colour map, computed once per env."""

    def __init__(self, track: Any) -> None:
        from matplotlib import colormaps

        from hev_gym.sim.chassis.scene import KERB_CURVATURE_PER_M, KERB_WIDTH_M

        n = max(8, int(np.ceil(track.length_m / 2.0)))
        s = np.linspace(0.0, track.length_m, n + 1)
        x, y = track.position(s)
        h = track.heading_rad(s)
        k = track.curvature_per_m(s)
        half = track.width_m / 2.0
        nx, ny = -np.sin(h), np.cos(h)
        self.left = np.stack([x + half * nx, y + half * ny], -1)
        self.right = np.stack([x - half * nx, y - half * ny], -1)
        self.centre = np.stack([x, y], -1)
        self.kerbs = []  # (quad, colour)
        for i in range(n):
            if abs(k[i]) > KERB_CURVATURE_PER_M:
                sign = -1.0 if k[i] > 0 else 1.0  # the outside edge
                a, b = half * sign, (half + KERB_WIDTH_M) * sign
                q = [(x[i] + a * nx[i], y[i] + a * ny[i]), (x[i + 1] + a * nx[i + 1], y[i + 1] + a * ny[i + 1]),
                     (x[i + 1] + b * nx[i + 1], y[i + 1] + b * ny[i + 1]), (x[i] + b * nx[i], y[i] + b * ny[i])]
                self.kerbs.append((np.array(q), KERB_RED if i % 2 == 0 else PAINT))
        self.start = (self.left[0], self.right[0])
        self.heading0 = float(h[0])
        posts = np.arange(100.0, track.length_m - 1.0, 100.0)
        px, py = track.position(posts)
        ph = track.heading_rad(posts)
        self.posts = [(float(pp), float(xx - (half + 3.0) * np.sin(hh)), float(yy + (half + 3.0) * np.cos(hh)))
                      for pp, xx, yy, hh in zip(posts, px, py, ph, strict=True)]
        self.bounds = (float(x.min()), float(x.max()), float(y.min()), float(y.max()))
        self.lut = (np.asarray(colormaps["plasma"](np.linspace(0.0, 0.92, 256)))[:, :3] * 255).astype(np.uint8)
        self.background: Any = None


def _view(env: Any, td: _TopDown, width: int, height: int, camera: str) -> tuple[float, float, float]:
    """Return (centre x, centre y, px per m) of the image."""
    if camera == "chase":
        st = env.state
        return float(st.x_m), float(st.y_m), width / CHASE_WINDOW_M
    x0, x1, y0, y1 = td.bounds
    scale = min((width - 24) / max(x1 - x0, 1.0), (height * 0.78 - 24) / max(y1 - y0, 1.0))
    # the HUD panel covers the bottom: the track sits in the rest
    return 0.5 * (x0 + x1), 0.5 * (y0 + y1) - 0.08 * height / scale, scale


def top_down_frame(env: HEVLapEnv) -> np.ndarray:
    """Return a top-down image of the track — road, edge lines, kerbs, start/finish line,
    100 m posts and a 50 m scale — the trace coloured by speed and the car with its
    steered front wheels. ``render_camera`` ``top`` shows the whole track, ``chase`` the
    ground around the car."""
    from PIL import Image, ImageDraw

    from hev_gym.envs.hud import _font

    width, height = _size(env)
    camera = getattr(env, "render_camera", "top")
    td = getattr(env, "_top_down", None)
    if td is None:
        td = _TopDown(env.track)
        env._top_down = td
    cx, cy, scale = _view(env, td, width, height, camera)

    def px(p: np.ndarray) -> list[tuple[float, float]]:
        p = np.asarray(p, dtype=float).reshape(-1, 2)
        return list(zip((p[:, 0] - cx) * scale + width / 2.0, height / 2.0 - (p[:, 1] - cy) * scale, strict=True))

    fixed = camera != "chase"
    if fixed and td.background is not None and td.background.size == (width, height):
        img = td.background.copy()
    else:
        img = Image.new("RGB", (width, height), GRASS)
        d = ImageDraw.Draw(img)
        lw = max(1, int(round(0.25 * scale)))
        for i in range(len(td.left) - 1):
            d.polygon(px(np.array([td.left[i], td.left[i + 1], td.right[i + 1], td.right[i]])), fill=ASPHALT)
        for q, colour in td.kerbs:
            d.polygon(px(q), fill=colour)
        for edge in (td.left, td.right):
            d.line(px(edge), fill=PAINT, width=lw)
        a, b = td.start
        d.line(px(np.array([a, b])), fill=(20, 20, 20), width=max(2, int(round(1.2 * scale))))
        d.line(px(np.array([a, b])), fill=PAINT, width=max(1, int(round(0.5 * scale))))
        small = _font(max(8, int(11 * height / 360)))
        for dist, x, y in td.posts:
            (qx, qy), = px(np.array([x, y]))
            r = max(1.5, 0.8 * scale)
            d.ellipse((qx - r, qy - r, qx + r, qy + r), fill=(255, 140, 0) if dist % 500 == 0 else PAINT)
            if dist % 500 == 0 or scale > 2.0:
                d.text((qx + r + 1, qy - r - 1), f"{dist:.0f}", font=small, fill=PAINT)
        # the 50 m scale, top right
        bar = 50.0 * scale
        bx1, by = width - 10, 14
        d.rectangle((bx1 - bar, by, bx1, by + 4), fill=PAINT)
        for kk in range(1, 5, 2):
            d.rectangle((bx1 - bar + kk * bar / 5, by, bx1 - bar + (kk + 1) * bar / 5, by + 4), fill=(20, 20, 20))
        d.text((bx1 - bar, by + 6), "50 m", font=small, fill=PAINT)
        if fixed:
            td.background = img.copy()
    d = ImageDraw.Draw(img)
    # the trace, coloured by speed (from the car's positions, one per inner step)
    trace = np.asarray(env.sim.trace, dtype=float)
    if len(trace) > 2:
        step = max(1, int(round(0.1 / env.inner_dt)))
        pts = trace[::step]
        if len(pts) > 1:
            seg = np.hypot(*np.diff(pts, axis=0).T) / (step * env.inner_dt) * 3.6  # km/h
            top = max(float(seg.max()), 40.0)
            idx = np.clip((seg / top * 255).astype(int), 0, 255)
            lw = max(2, int(round(0.6 * scale)))
            ppx = px(pts)
            for i in range(len(seg)):
                d.line((ppx[i], ppx[i + 1]), fill=tuple(int(c) for c in td.lut[idx[i]]), width=lw)
    # the car: body and wheels, the front ones at their road-wheel angles
    st = env.state
    c, s = np.cos(st.yaw_rad), np.sin(st.yaw_rad)
    rot = np.array([[c, s], [-s, c]])
    mag = max(1.0, 3.0 / scale)  # never smaller than ~3 px wide on the whole-track view
    chassis = env.chassis.setup
    lh, wh = 0.5 * chassis.wheelbase_m + 0.85, 0.5 * chassis.track_front_m
    body = np.array([[lh, wh], [lh, -wh], [-lh, -wh], [-lh, wh]]) * mag
    steer = np.asarray(getattr(st, "steer_angle_rad", (0.0, 0.0)), dtype=float)
    r = chassis.wheel_radius_m
    wheel = np.array([[r, 0.14], [r, -0.14], [-r, -0.14], [-r, 0.14]])
    for i, (wx, wy) in enumerate(((0.5 * chassis.wheelbase_m, wh), (0.5 * chassis.wheelbase_m, -wh),
                                  (-0.5 * chassis.wheelbase_m, wh), (-0.5 * chassis.wheelbase_m, -wh))):
        a = float(steer[i]) if i < 2 and steer.size >= 2 else 0.0
        ca, sa = np.cos(a), np.sin(a)
        local = wheel @ np.array([[ca, sa], [-sa, ca]]) + [wx, wy]
        d.polygon(px((local * mag) @ rot + [st.x_m, st.y_m]), fill=(15, 15, 15))
    d.polygon(px(body @ rot + [st.x_m, st.y_m]), fill=(215, 30, 25), outline=(255, 255, 255))
    nose = np.array([[lh, 0.0], [lh - 1.0, 0.6], [lh - 1.0, -0.6]]) * mag
    d.polygon(px(nose @ rot + [st.x_m, st.y_m]), fill=PAINT)
    return np.asarray(img, dtype=np.uint8).copy()


def cycle_frame(batch: CycleBatch, i: int = 0) -> np.ndarray:
    """Return an (H, W, 3) uint8 image of car ``i`` of a cycle batch on its drive cycle: the
    cycle's speed trace (grey), the car's speed now (red dot) at its time (red line), and
    t, speed, SOC, gear and fuel in the corner."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    st = batch.state
    cycle = batch.cycle
    t_s = float(st["t_s"][i])
    speed_m_s = float(st["speed_m_s"][i])
    soc = float(st["soc"][i])
    gear = int(st["gear"][i])
    fuel_g = 1000.0 * float(st["fuel_used_kg"][i])
    fig = Figure(figsize=(WIDTH / 80, HEIGHT / 80), dpi=80)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes([0.11, 0.12, 0.86, 0.78])
    t = np.asarray(cycle.time_s, dtype=float)
    ax.plot(t, 3.6 * np.asarray(cycle.speed_m_s, dtype=float), color="0.55", lw=1)
    ax.axvline(t_s, color="tab:red", lw=0.8, alpha=0.6)
    ax.plot([t_s], [3.6 * speed_m_s], "o", color="tab:red", ms=6)
    ax.set_xlim(float(t[0]), float(t[-1]))
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("time [s]", fontsize=8)
    ax.set_ylabel("speed [km/h]", fontsize=8)
    ax.tick_params(labelsize=7)
    fig.text(0.02, 0.95, f"{cycle.name}  t {t_s:6.1f} s  v {3.6 * speed_m_s:5.1f} km/h  "
             f"SOC {soc:.3f}  gear {gear}  fuel {fuel_g:6.1f} g", fontsize=8)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def close_renderers(env: Any) -> None:
    """Close the offscreen renderer, the viewer and the window if open (idempotent)."""
    env.__dict__.pop("_top_down", None)
    r = getattr(env, "_renderer", None)
    if r is not None:
        try:
            r.close()
        except Exception:  # noqa: BLE001
            pass
        env._renderer = None
    v = getattr(env, "_viewer", None)
    if v is not None and v is not False:
        try:
            v.close()
        except Exception:  # noqa: BLE001
            pass
        env._viewer = None
    w = getattr(env, "_window", None)
    if w:
        try:
            import matplotlib.pyplot as plt

            plt.close(w[0])
        except Exception:  # noqa: BLE001
            pass
    env._window = None
