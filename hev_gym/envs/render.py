"""Rendering for HEVLap-v0: a MuJoCo offscreen chase camera where OpenGL works, else a
top-down image of the track, the car and its trace (no GPU or display needed)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from hev_gym.envs.lap import HEVLapEnv

WIDTH, HEIGHT = 480, 360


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
    import matplotlib

    matplotlib.use("Agg")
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


def show_human(env: HEVLapEnv, frame: np.ndarray) -> None:
    """Show the scene in ``mujoco.viewer`` where available (passive viewer)."""
    if env.chassis_kind != "mujoco":
        return
    try:
        import mujoco.viewer

        if env._viewer is None:
            env._viewer = mujoco.viewer.launch_passive(env.chassis.model, env.chassis.data)
        env._viewer.sync()
    except Exception:  # noqa: BLE001 - no display: human mode degrades to nothing shown
        env._viewer = None


def close_renderers(env: HEVLapEnv) -> None:
    """Close the offscreen renderer and the viewer if open."""
    r = getattr(env, "_renderer", None)
    if r is not None:
        try:
            r.close()
        except Exception:  # noqa: BLE001
            pass
        env._renderer = None
    v = getattr(env, "_viewer", None)
    if v is not None:
        try:
            v.close()
        except Exception:  # noqa: BLE001
            pass
        env._viewer = None
