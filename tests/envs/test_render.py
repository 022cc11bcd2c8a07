"""HEVLap-v0's frames: the MuJoCo track scene and its cameras, the top-down image, the HUD,
the render kwargs' validation, and a simulation that rendering does not change."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.envs.hud import HudValues, draw_hud
from hev_gym.envs.render import top_down_frame

SIZE = (240, 180)


def make(**kw):
    kw.setdefault("objective", "thesis")
    return gym.make("HEVLap-v0", **kw)


def drive(env, steps=40, u=0.5):
    env.reset(seed=0)
    info = {}
    for _ in range(steps):
        _, _, _, _, info = env.step(np.array([u], dtype=np.float32))
    return info


@pytest.mark.parametrize("kwargs, match", [
    ({"render_camera": "overhead"}, r"unknown render_camera 'overhead'.*chase, top"),
    ({"render_camera": 3}, r"unknown render_camera '3'"),
    ({"hud": "yes"}, r"hud='yes' must be True or False"),
    ({"render_size": (241, 180)}, r"render_size=\(241, 180\) must be .*even"),
    ({"render_size": (32, 32)}, r"render_size=\(32, 32\)"),
    ({"render_size": "480x360"}, r"render_size='480x360'"),
])
def test_bad_render_kwargs_raise_a_value_error_naming_them(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make(render_mode="rgb_array", **kwargs)


@pytest.mark.parametrize("chassis", ["mujoco", "point"])
def test_the_hud_changes_the_frame_and_hud_false_leaves_it_bare(chassis):
    with_hud = make(chassis=chassis, render_mode="rgb_array", render_size=SIZE)
    bare = make(chassis=chassis, render_mode="rgb_array", render_size=SIZE, hud=False)
    drive(with_hud)
    drive(bare)
    a, b = with_hud.render(), bare.render()
    assert a.shape == b.shape == (SIZE[1], SIZE[0], 3)
    changed = np.any(a != b, axis=2)
    assert changed[-int(0.2 * SIZE[1]):].mean() > 0.5  # the bottom panel
    assert changed[: int(0.5 * SIZE[1]), SIZE[0] // 2:].mean() < 0.05  # the view itself is untouched
    np.testing.assert_array_equal(bare.unwrapped.render(), b)  # the bare frame has no overlay
    with_hud.close()
    bare.close()


def test_the_hud_shows_its_values():
    frame = np.full((180, 240, 3), 90, dtype=np.uint8)
    base = HudValues(speed_kmh=50.0, gear=3, soc=0.6, engine_kW=20.0, motor_kW=10.0, engine_max_kW=100.0,
                     motor_max_kW=150.0, split=0.0, t_s=12.0, lap=1, laps=1, distance_m=200.0)
    a = draw_hud(frame, base)
    assert a.shape == frame.shape and a.dtype == np.uint8
    np.testing.assert_array_equal(frame, 90)  # the input is not drawn on
    for change in ({"engine_kW": 90.0}, {"motor_kW": -100.0}, {"split": -1.0}, {"soc": 0.1},
                   {"speed_kmh": 120.0}, {"t_s": 75.0}):
        b = draw_hud(frame, HudValues(**{**base.__dict__, **change}))
        assert np.any(a != b), change


def test_mujoco_cameras_differ_and_show_the_road():
    frames = {}
    for cam in ("chase", "top"):
        env = make(chassis="mujoco", render_mode="rgb_array", render_camera=cam, hud=False, render_size=SIZE)
        drive(env)
        frames[cam] = env.render()
        assert getattr(env.unwrapped, "_gl_failed", False) is False  # drawn by MuJoCo, not the fallback
        env.close()
    assert np.abs(frames["chase"].astype(int) - frames["top"].astype(int)).mean() > 10
    chase = frames["chase"].astype(int)
    # asphalt: grey pixels (r ≈ g ≈ b, dark) below the horizon
    lower = chase[SIZE[1] // 2:]
    grey = (np.ptp(lower, axis=2) < 12) & (lower.mean(axis=2) < 110) & (lower.mean(axis=2) > 40)
    assert grey.mean() > 0.05


def test_the_chase_view_follows_the_car():
    env = make(chassis="mujoco", render_mode="rgb_array", hud=False, render_size=SIZE)
    drive(env, 10)
    a = env.render()
    for _ in range(60):
        env.step(np.array([0.5], dtype=np.float32))
    b = env.render()
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 2
    env.close()


def test_the_top_down_image_draws_the_road_the_trace_by_speed_and_the_car():
    env = make(chassis="point", render_mode="rgb_array", render_camera="top", hud=False, render_size=SIZE)
    env.reset(seed=0)
    empty = env.render()
    drive(env, 150)
    img = env.render()
    assert img.shape == (SIZE[1], SIZE[0], 3)
    diff = np.any(img != empty, axis=2)
    assert 0.001 < diff.mean() < 0.2  # the trace and the car moved, the track stayed
    grass = np.array([78, 128, 70])
    assert (np.abs(img.astype(int) - grass).sum(axis=2) < 10).mean() > 0.3
    # several trace colours: coloured by speed, not one colour
    changed = img[diff].astype(int)
    assert len({tuple(c // 16) for c in changed}) > 4
    chase = make(chassis="point", render_mode="rgb_array", render_camera="chase", hud=False, render_size=SIZE)
    drive(chase, 150)
    assert np.abs(chase.render().astype(int) - img.astype(int)).mean() > 5  # a closer view
    np.testing.assert_array_equal(top_down_frame(env.unwrapped), img)
    env.close()
    chase.close()


def test_rendering_every_step_changes_no_result():
    plain = make(chassis="mujoco")
    shown = make(chassis="mujoco", render_mode="rgb_array", render_size=SIZE)
    plain.reset(seed=0)
    shown.reset(seed=0)
    assert plain.unwrapped.chassis.xml == shown.unwrapped.chassis.xml
    for _ in range(30):
        a = np.array([0.3], dtype=np.float32)
        o1, r1, *_, i1 = plain.step(a)
        o2, r2, *_, i2 = shown.step(a)
        shown.render()
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2
        for k in ("t_s", "distance_m", "speed_kmh", "soc", "fuel_g", "x_m", "y_m"):
            assert i1[k] == i2[k], k
    np.testing.assert_array_equal(plain.unwrapped.chassis.data.qpos, shown.unwrapped.chassis.data.qpos)
    assert plain.unwrapped._renderer is None  # nothing is built without a render mode
    shown.close()
