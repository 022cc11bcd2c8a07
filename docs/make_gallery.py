"""Regenerate the README gallery's rendered frames, lap GIF and report screenshot.

    .venv/bin/python docs/make_gallery.py      # or: make gallery

Writes to docs/gallery/:

* ``chase_hud.png``: HEVLap-v0's MuJoCo chase camera with the HUD, A-ECMS on the reference
  track (thesis task), 15 s into the lap;
* ``top_view.png``: the MuJoCo top camera at the same moment;
* ``top_down.png``: the point chassis's top-down image (the fallback) after 45 s, the trace
  coloured by speed;
* ``lap.gif``: 6 s of the chase view with the HUD (every second 0.1 s step, 320×240);
* ``report.png``: the top of ``hev-gym report`` in headless Chromium, for two laps and a
  comparison on the reference track (point chassis).

Needs OpenGL offscreen (EGL or OSMesa; MuJoCo frames) and Chromium (``apt-get install -y
chromium``).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
OUT = ROOT / "docs" / "gallery"


def _env(chassis: str, camera: str, size=(480, 360)):
    import gymnasium as gym
    from hev_gym.agents.registry import make_policy

    import hev_gym  # noqa: F401 - registers the env ids

    env = gym.make("HEVLap-v0", chassis=chassis, objective="thesis", render_mode="rgb_array",
                   render_camera=camera, render_size=size)
    return env, make_policy("aecms", env)


def _run(env, policy, seconds: float, every: int = 0) -> list[np.ndarray]:
    obs, info = env.reset(seed=0)
    frames, state, k = [], None, 0
    while info["t_s"] < seconds - 1e-9:
        action, state = policy.predict(obs, state=state)
        obs, _, term, trunc, info = env.step(action)
        k += 1
        if every and k % every == 0:
            frames.append(env.render())
        if term or trunc:
            break
    return frames


def frames() -> list[Path]:
    """Write the three still frames; return their paths."""
    from PIL import Image

    paths = []
    for chassis, camera, seconds, name in (("mujoco", "chase", 15.0, "chase_hud.png"),
                                           ("mujoco", "top", 15.0, "top_view.png"),
                                           ("point", "top", 45.0, "top_down.png")):
        env, pol = _env(chassis, camera)
        _run(env, pol, seconds)
        if chassis == "mujoco":
            assert getattr(env.unwrapped, "_gl_failed", False) is False, "no offscreen OpenGL here"
        path = OUT / name
        Image.fromarray(env.render()).save(path, optimize=True)
        env.close()
        paths.append(path)
    return paths


def gif() -> Path:
    """Write the lap GIF; return its path."""
    from PIL import Image

    env, pol = _env("mujoco", "chase", size=(320, 240))
    shots = _run(env, pol, 14.0, every=2)[-30:]  # the 6 s before 14 s: the first corner
    env.close()
    images = [Image.fromarray(f).quantize(colors=96, method=Image.Quantize.MEDIANCUT) for f in shots]
    path = OUT / "lap.gif"
    images[0].save(path, save_all=True, append_images=images[1:], duration=200, loop=0, optimize=True)
    return path


def report_screenshot() -> Path:
    """Write the report's screenshot; return its path."""
    from PIL import Image

    from hev_gym.analysis.report import build_report
    from hev_gym.apps.browser import Page
    from hev_gym.apps.cli import main

    with tempfile.TemporaryDirectory() as tmp:
        for policy in ("aecms", "const:1"):
            assert main(["lap", "--chassis", "point", "--policy", policy, "--plots", tmp]) == 0
        assert main(["compare", "--track", "reference", "--chassis", "point", "--objective", "thesis",
                     "--policies", "rule,const:0", "--plots", tmp, "--no-progress"]) == 0
        page_path = build_report(tmp, title="hev-gym report: thesis_neutral on the reference track")
        with Page(page_path.as_uri(), width=1200, height=1500) as page:
            shot = page.screenshot(Path(tmp) / "shot.png", full_page=False)
            assert not page.console_errors and not page.exceptions, (page.console_errors, page.exceptions)
        img = Image.open(shot).convert("RGB")
        img = img.resize((img.width * 3 // 5, img.height * 3 // 5), Image.Resampling.LANCZOS)
        path = OUT / "report.png"
        img.quantize(colors=128, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)
    return path


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    for p in [*frames(), gif(), report_screenshot()]:
        print(f"{p.relative_to(ROOT)}  {p.stat().st_size / 1024:.0f} KiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
