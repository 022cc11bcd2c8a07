"""Headless machines: no render mode ends the process (SPEC §9).

Each check runs in a subprocess with ``DISPLAY``, ``WAYLAND_DISPLAY`` and ``MUJOCO_GL``
removed from its environment, as on a server: a fatal C error (GLFW's "could not
initialize GLFW" ends Python without an exception) shows up as a failing return code,
not as a crashed test run.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.envs.render import display_problem

ROOT = Path(__file__).resolve().parents[2]
CYCLE_CSV = "time_s,speed_kmh\n" + "\n".join(
    f"{t},{v}" for t, v in zip(range(21), np.interp(range(21), [0, 2, 12, 20], [0, 0, 40, 0]), strict=True)
)
"""A 20-s cycle (km/h), written to a CSV so that a subprocess can name it."""


def headless_env() -> dict[str, str]:
    """Return os.environ without a display or a chosen OpenGL backend."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


def run_headless(args: list[str], cwd: Path, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """Run ``python args...`` headless; return the finished process (text output)."""
    return subprocess.run(
        [sys.executable, *args], cwd=cwd, env=headless_env(), capture_output=True, text=True,
        timeout=timeout,
    )


def run_script(code: str, tmp_path: Path, timeout: float = 300.0) -> subprocess.CompletedProcess:
    (tmp_path / "cycle.csv").write_text(CYCLE_CSV)
    script = tmp_path / "script.py"
    script.write_text(textwrap.dedent(code))
    return run_headless([str(script)], tmp_path, timeout)


def _explain(p: subprocess.CompletedProcess) -> str:
    return f"rc={p.returncode}\nstdout:\n{p.stdout[-3000:]}\nstderr:\n{p.stderr[-3000:]}"


def test_display_problem_reads_the_environment(monkeypatch):
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    assert "no display" in display_problem()
    monkeypatch.setenv("DISPLAY", ":0")
    assert display_problem() is None
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert "MUJOCO_GL=osmesa" in display_problem()
    monkeypatch.setenv("MUJOCO_GL", "glfw")
    assert display_problem() is None


@pytest.mark.parametrize(
    "make",
    [
        'gym.make("HEVLap-v0", chassis="mujoco", render_mode="human")',
        'gym.make("HEVLap-v0", chassis="point", render_mode="human")',
        'gym.make("HEVCycle-v0", cycle="cycle.csv", render_mode="human")',
    ],
    ids=["lap_mujoco", "lap_point", "cycle"],
)
def test_human_rendering_headless_steps_and_renders_with_one_warning(make, tmp_path):
    p = run_script(
        f"""
        import warnings
        import gymnasium as gym
        import hev_gym
        from hev_gym.envs.render import HeadlessRenderWarning

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            env = {make}
            env.reset(seed=0)
            for _ in range(3):
                env.step(env.action_space.sample())
            assert env.render() is None
            env.close()
            again = {make}  # a second env in the same process: no second warning
            again.reset(seed=0)
            again.step(again.action_space.sample())
            again.close()
        headless = [w for w in caught if issubclass(w.category, HeadlessRenderWarning)]
        assert len(headless) == 1, [str(w.message) for w in caught]
        assert "no display" in str(headless[0].message)
        print("HEADLESS-OK")
        """,
        tmp_path,
    )
    assert p.returncode == 0 and "HEADLESS-OK" in p.stdout, _explain(p)


def test_check_env_with_default_arguments_passes_on_every_env_and_control(tmp_path):
    p = run_script(
        """
        import warnings
        import gymnasium as gym
        import hev_gym
        from gymnasium.utils.env_checker import check_env
        from hev_gym.envs.render import HeadlessRenderWarning

        cases = [("HEVLap-v0", {"chassis": c}) for c in ("mujoco", "point")]
        cases.append(("HEVCycle-v0", {"cycle": "cycle.csv"}))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            for env_id, kw in cases:
                for control in ("split", "driver", "full"):
                    check_env(gym.make(env_id, control=control, **kw).unwrapped)
                    print("checked", env_id, kw, control)
        others = [str(w.message) for w in caught if not issubclass(w.category, HeadlessRenderWarning)]
        assert not others, others
        print("CHECK-ENV-OK")
        """,
        tmp_path,
        timeout=600.0,
    )
    assert p.returncode == 0 and "CHECK-ENV-OK" in p.stdout, _explain(p)


def test_sb3_make_vec_env_works_on_every_env(tmp_path):
    p = run_script(
        """
        import numpy as np
        import hev_gym
        from stable_baselines3.common.env_util import make_vec_env

        cases = [("HEVLap-v0", {"chassis": "mujoco"}), ("HEVLap-v0", {"chassis": "point"}),
                 ("HEVCycle-v0", {"cycle": "cycle.csv"})]
        for env_id, kwargs in cases:
            venv = make_vec_env(env_id, n_envs=2, env_kwargs=kwargs)
            assert venv.render_mode == "rgb_array"  # what make_vec_env asks for by default
            venv.reset()
            obs, rewards, dones, infos = venv.step(np.stack([venv.action_space.sample()] * 2))
            assert obs.shape == (2, *venv.observation_space.shape) and np.all(np.isfinite(rewards))
            frames = venv.get_images()
            assert len(frames) == 2 and all(f.ndim == 3 and f.dtype == np.uint8 for f in frames)
            venv.close()
            print("made", env_id, kwargs)
        print("MAKE-VEC-ENV-OK")
        """,
        tmp_path,
    )
    assert p.returncode == 0 and "MAKE-VEC-ENV-OK" in p.stdout, _explain(p)


def test_the_vector_env_renders_one_frame_per_sub_env(tmp_path):
    (tmp_path / "cycle.csv").write_text(CYCLE_CSV)
    venv = gym.make_vec("HEVCycle-v0", num_envs=3, vectorization_mode="vector_entry_point",
                        cycle=str(tmp_path / "cycle.csv"), render_mode="rgb_array")
    venv.reset(seed=0)
    frames = venv.render()
    assert len(frames) == 3 and all(f.shape == frames[0].shape and f.dtype == np.uint8 for f in frames)
    with pytest.raises(ValueError, match="render_mode"):
        gym.make_vec("HEVCycle-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     render_mode="human")


def test_rl_zoo3_enjoy_runs_headless_with_its_default_human_rendering(tmp_path):
    from stable_baselines3 import PPO

    log = tmp_path / "logs" / "ppo" / "HEVLap-v0_1"
    log.mkdir(parents=True)
    model = PPO("MlpPolicy", gym.make("HEVLap-v0", chassis="mujoco"), n_steps=16, batch_size=16,
                n_epochs=1, seed=0, device="cpu")
    model.learn(16)
    model.save(log / "HEVLap-v0.zip")  # where enjoy looks: FOLDER/ALGO/ENV_EXPID/ENV.zip
    p = run_headless(
        ["-m", "rl_zoo3.enjoy", "--algo", "ppo", "--env", "HEVLap-v0", "-f", str(tmp_path / "logs"),
         "--exp-id", "1", "-n", "8", "--gym-packages", "hev_gym", "--device", "cpu"],
        tmp_path,
    )
    assert p.returncode == 0, _explain(p)
    assert "HeadlessRenderWarning" in p.stderr, _explain(p)
