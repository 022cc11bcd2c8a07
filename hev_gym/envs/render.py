"""Rendering of the envs: the frames, and where a display exists, the window.

Frames (``rgb_array``, (H, W, 3) uint8, no display needed): HEVLap-v0 draws a MuJoCo
offscreen chase camera where OpenGL works, else a top-down image of the track, the car and
its trace; HEVCycle-v0 draws the cycle's speed trace with the car on it.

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
    from hev_gym.envs.cycle import CycleBatch
    from hev_gym.envs.lap import HEVLapEnv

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


def render_frame(env: HEVLapEnv) -> np.ndarray:
    """Return an (H, W, 3) uint8 frame of the env's current state."""
    if env.chassis_kind == "mujoco" and getattr(env, "_gl_failed", False) is False:
        frame = _mujoco_frame(env)
        if frame is not None:
            return frame
    return top_down_frame(env)


def _mujoco_frame(env) -> np.ndarray | None:
    chassis = env.chassis
    model = getattr(chassis, "model", None)
    data = getattr(chassis, "data", None)
    if model is None or data is None:
        env._gl_failed = True
        return None
    try:
        import mujoco

        if env._renderer is None:
            if _windowed_gl(mujoco) and display_problem() is not None:
                # a GLFW context without a display is a fatal C error in MuJoCo: never try
                env._gl_failed = True
                return None
            env._renderer = mujoco.Renderer(model, HEIGHT, WIDTH)
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            cam.trackbodyid = 1
            cam.distance = 9.0
            cam.elevation = -20.0
            env._camera = cam
        env._camera.azimuth = float(np.degrees(env.state.yaw_rad)) + 180.0
        env._renderer.update_scene(data, camera=env._camera)
        return np.asarray(env._renderer.render(), dtype=np.uint8).copy()
    except Exception:  # noqa: BLE001 - no OpenGL here: fall back to the top-down image
        env._gl_failed = True
        env._renderer = None
        return None


def top_down_frame(env: HEVLapEnv) -> np.ndarray:
    """Return a top-down image: road edges (grey), trace (blue), car (red)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(WIDTH / 80, HEIGHT / 80), dpi=80)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes([0, 0, 1, 1])
    left, right = env.track.edges_m(spacing_m=2.0)
    for edge in (left, right):
        e = np.asarray(edge)
        ax.plot(e[:, 0], e[:, 1], color="0.5", lw=1)
    trace = np.asarray(env._trace)
    if len(trace) > 1:
        ax.plot(trace[:, 0], trace[:, 1], color="tab:blue", lw=1.5)
    st = env.state
    c, s = np.cos(st.yaw_rad), np.sin(st.yaw_rad)
    body = np.array([[2.4, 0.9], [2.4, -0.9], [-2.4, -0.9], [-2.4, 0.9], [2.4, 0.9]])
    pts = body @ np.array([[c, s], [-s, c]]) + [st.x_m, st.y_m]
    ax.fill(pts[:, 0], pts[:, 1], color="tab:red")
    ax.set_aspect("equal")
    ax.axis("off")
    ax.text(0.02, 0.95, f"t {env.t_s:5.1f} s  v {st.speed_m_s * 3.6:5.1f} km/h  SOC {env.powertrain.state.soc:.3f}",
            transform=ax.transAxes, fontsize=8)
    canvas.draw()
    img = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    return img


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
