"""``hev-gym video``: an MP4 of a lap of HEVLap-v0, one frame per decision step.

Frames are the env's ``rgb_array`` frames (the MuJoCo scene or the top-down image, with the
HUD unless ``--no-hud``), written with imageio's ffmpeg writer (H.264, yuv420p; the
``imageio-ffmpeg`` package brings its own ffmpeg). The policy runs through the same loop as
``hev-gym lap``; a tqdm bar shows the distance covered.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from hev_gym.agents.registry import policy_names
from hev_gym.envs.render import CAMERAS, check_render_size


def parse_size(text: str) -> tuple[int, int]:
    """Return (width, height) from ``WxH`` (e.g. ``480x360``), or raise ValueError."""
    parts = str(text).lower().split("x")
    try:
        size = tuple(int(p) for p in parts)
    except ValueError:
        size = ()
    if len(size) != 2:
        raise ValueError(f"--size {text!r} must be WIDTHxHEIGHT, e.g. 480x360")
    return check_render_size(size)


def record_lap(
    out: str | Path,
    vehicle: str = "thesis_neutral",
    track: str = "reference",
    policy: str = "aecms",
    chassis: str = "mujoco",
    objective: str = "thesis",
    laps: int | None = None,
    camera: str = "chase",
    hud: bool = True,
    size: tuple[int, int] = (480, 360),
    fps: float = 10.0,
    max_seconds: float | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Write an MP4 of an episode of HEVLap-v0 and return a summary of what was written.

    Args:
        out: the MP4 file.
        vehicle, track, policy, chassis, objective, laps: as ``hev-gym lap``.
        camera: ``chase`` or ``top``.
        hud: draw the HUD.
        size: (width, height) [px].
        fps: playback frame rate; one frame per 0.1 s decision step, so 10 is real time.
        max_seconds: stop after this much simulated time (None: the whole episode).
        progress: show a progress bar on stderr.

    Returns:
        dict with ``path``, ``frames``, ``sim_s``, ``wall_s``, ``completed`` and ``fps``.
    """
    import gymnasium as gym
    import imageio.v2 as imageio
    from tqdm import tqdm

    import hev_gym  # noqa: F401 - registers the env ids
    from hev_gym.apps.cli import _vehicle, make_policy

    if camera not in CAMERAS:
        raise ValueError(f"--camera {camera!r} is not a camera; allowed: {', '.join(CAMERAS)}")
    if not (isinstance(fps, (int, float)) and 1.0 <= fps <= 120.0):
        raise ValueError(f"--fps {fps!r} is out of range; allowed [1, 120]")
    if max_seconds is not None and not (max_seconds > 0.0):
        raise ValueError(f"--max-seconds {max_seconds!r} must be > 0")
    out = Path(out)
    if out.suffix.lower() != ".mp4":
        raise ValueError(f"--out {str(out)!r} must be an .mp4 file")
    size = check_render_size(size)
    design = _vehicle(vehicle)
    env = gym.make("HEVLap-v0", vehicle=design, track=track, chassis=chassis, control="split",
                   objective=objective, laps=laps, render_mode="rgb_array", render_camera=camera,
                   hud=hud, render_size=size)
    pol = make_policy(policy, env)
    u = env.unwrapped
    out.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    frames = 0
    obs, info = env.reset(seed=0)
    writer = imageio.get_writer(str(out), fps=float(fps), codec="libx264", quality=6,
                                pixelformat="yuv420p", macro_block_size=2)
    bar = tqdm(total=round(u.total_distance_m), unit="m", desc=f"video {Path(out).name}",
               disable=not progress, dynamic_ncols=True, file=sys.stderr)
    state, start, done = None, True, False
    try:
        writer.append_data(env.render())
        frames += 1
        while not done:
            action, state = pol.predict(obs, state=state, episode_start=np.array([start]), deterministic=True)
            start = False
            obs, _, terminated, truncated, info = env.step(action)
            writer.append_data(env.render())
            frames += 1
            bar.update(max(0, round(info["distance_m"]) - bar.n))
            done = terminated or truncated or (max_seconds is not None and info["t_s"] >= max_seconds)
    finally:
        bar.close()
        writer.close()
        env.close()
    return {"path": str(out), "frames": frames, "sim_s": float(info["t_s"]),
            "wall_s": time.perf_counter() - t0, "completed": "lap_time_s" in info and info["failure"] is None,
            "fps": float(fps)}


def add_video_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``video`` sub-command to ``subparsers`` and return its parser."""
    p = subparsers.add_parser("video", help="write an MP4 of a lap of HEVLap-v0 (scene, HUD)")
    p.add_argument("--vehicle", default="thesis_neutral", help="bundled name or TOML path")
    p.add_argument("--track", default="reference", help="bundled name, JSON path or random:SEED")
    p.add_argument("--policy", default="aecms",
                   help=f"{', '.join(policy_names())} or a saved SB3 model (.zip)")
    p.add_argument("--chassis", default="mujoco", choices=["mujoco", "point"])
    p.add_argument("--objective", default="thesis", choices=["thesis", "endurance", "charge_sustaining"])
    p.add_argument("--laps", type=int, default=None, help="laps (default: the task's)")
    p.add_argument("--camera", default="chase", help=f"one of {', '.join(CAMERAS)} (default chase)")
    p.add_argument("--no-hud", action="store_true", help="frames without the HUD")
    p.add_argument("--size", default="480x360", metavar="WxH", help="frame size in px (default 480x360)")
    p.add_argument("--fps", type=float, default=10.0,
                   help="playback frame rate; one frame per 0.1 s step, so 10 is real time (default)")
    p.add_argument("--max-seconds", type=float, default=None, metavar="S",
                   help="stop after S simulated seconds (default: the whole episode)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", required=True, metavar="FILE.mp4", help="the MP4 file to write")
    p.set_defaults(func=cmd_video)
    return p


def cmd_video(args: argparse.Namespace) -> int:
    """Run ``hev-gym video``; print what was written; return the exit code."""
    summary = record_lap(
        args.out, vehicle=args.vehicle, track=args.track, policy=args.policy, chassis=args.chassis,
        objective=args.objective, laps=args.laps, camera=args.camera, hud=not args.no_hud,
        size=parse_size(args.size), fps=args.fps, max_seconds=args.max_seconds, progress=not args.quiet,
    )
    print(f"wrote {summary['path']}: {summary['frames']} frames, {summary['sim_s']:.1f} s simulated "
          f"in {summary['wall_s']:.1f} s")
    return 0
