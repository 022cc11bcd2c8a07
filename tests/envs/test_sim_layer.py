"""The gym-free simulator layer both envs wrap (hev_gym.sim): the step-length kwarg, the
observation registry, the reward terms of every objective and the absence of gymnasium."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.core.constants import GASOLINE_LHV_J_KG
from hev_gym.envs.cycle import HEVCycleEnv
from hev_gym.envs.lap import HEVLapEnv
from hev_gym.sim import observations
from hev_gym.sim.lap import LapSim

ROOT = Path(__file__).resolve().parents[2]
T_30 = np.arange(0.0, 31.0)
SHORT = (T_30, np.interp(T_30, [0, 2, 12, 22, 30], [0.0, 0.0, 14.0, 14.0, 0.0]))
"""A 30-s cycle (m/s): stand, accelerate to 50 km/h, cruise, stop."""
G_PER_J = 1000.0 / GASOLINE_LHV_J_KG


def lap(**kw):
    kw.setdefault("chassis", "point")
    return gym.make("HEVLap-v0", **kw)


def episode(env, action):
    """Return the (info) of every step of an episode with a constant action."""
    env.reset(seed=0)
    infos = []
    while True:
        _, r, terminated, truncated, info = env.step(np.asarray(action, dtype=np.float32))
        assert r == pytest.approx(sum(info["reward_terms"].values()), abs=1e-12)
        infos.append(info)
        if terminated or truncated:
            return infos


# -- the step length --------------------------------------------------------------------------


def test_dt_is_the_step_length_of_both_envs():
    lap_env = lap(objective="thesis", dt=0.2)
    cyc = gym.make("HEVCycle-v0", cycle=SHORT, dt=2.0)
    assert lap_env.unwrapped.dt == 0.2 and lap_env.unwrapped.decision_dt == 0.2  # exact: the step length is stored as given
    assert cyc.unwrapped.dt == 2.0  # exact: as given
    _, info0 = lap_env.reset(seed=0)
    lap_env.step(np.zeros(1, dtype=np.float32))
    assert lap_env.unwrapped.t_s == pytest.approx(0.2, abs=1e-12)
    cyc.reset(seed=0)
    *_, info = cyc.step(np.zeros(1, dtype=np.float32))
    assert info["t_s"] == pytest.approx(2.0, abs=1e-12)
    for cls in (HEVLapEnv, HEVCycleEnv):
        assert "| `dt` |" in cls.__doc__


def test_decision_dt_warns_naming_dt_and_gives_the_same_episode():
    with pytest.warns(DeprecationWarning, match=r"\bdt\b"):
        old = lap(objective="thesis", decision_dt=0.2, max_time_s=4.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        new = lap(objective="thesis", dt=0.2, max_time_s=4.0)
    assert old.unwrapped.decision_dt == new.unwrapped.dt == 0.2  # exact: as given
    a = episode(old, [0.3])
    b = episode(new, [0.3])
    assert len(a) == len(b) == 20
    for x, y in zip(a, b, strict=True):
        assert x["reward_terms"] == y["reward_terms"] and x["soc"] == y["soc"] and x["t_s"] == y["t_s"]
    # the kwargs build the same env again, under the current name
    for env in (old, new):
        assert env.unwrapped.kwargs["dt"] == 0.2 and "decision_dt" not in env.unwrapped.kwargs


def test_dt_and_decision_dt_together_are_an_error():
    with pytest.raises(ValueError, match="dt=0.1 and decision_dt=0.2"):
        HEVLapEnv(chassis="point", dt=0.1, decision_dt=0.2)


@pytest.mark.parametrize("make", [lambda **kw: HEVLapEnv(chassis="point", **kw),
                                  lambda **kw: HEVCycleEnv(cycle=SHORT, **kw)])
@pytest.mark.parametrize("kwargs, fragment", [
    ({"dt": 0.03, "inner_dt": 0.02}, "dt=0.03"),
    ({"alpha": -1.0}, "alpha=-1.0"),
    ({"soc_init": 1.5}, "soc_init=1.5"),
    ({"control": "steer"}, "'steer'"),
    ({"render_mode": "ansi"}, "render_mode 'ansi'"),
])
def test_the_shared_kwargs_are_validated_alike(make, kwargs, fragment):
    with pytest.raises(ValueError, match=fragment):
        make(**kwargs)


# -- the observation registry -----------------------------------------------------------------


@pytest.mark.parametrize("env_id, registry, kw", [
    ("HEVLap-v0", observations.LAP, {"chassis": "point"}),
    ("HEVCycle-v0", observations.CYCLE, {"cycle": SHORT, "preview_s": 3.0}),
])
def test_the_registry_generates_names_space_and_scales(env_id, registry, kw):
    env = gym.make(env_id, **kw)
    u = env.unwrapped
    sim = getattr(u, "sim", None) or u.batch
    layout = registry.layout(sim)
    assert u.obs_names == list(layout.names)
    assert env.observation_space.shape == (layout.size,)
    assert env.observation_space.dtype == np.float32
    assert np.all(env.observation_space.low == -10.0) and np.all(env.observation_space.high == 10.0)
    np.testing.assert_array_equal(sim.observation.scale, layout.scale)
    names = [t.name for t in registry.terms]
    assert len(set(names)) == len(names)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (layout.size,) and obs.dtype == np.float32


def test_the_registry_names_the_series_by_their_points():
    u = lap().unwrapped
    assert u.obs_names[12:15] == ["curvature_10m", "curvature_30m", "curvature_60m"]
    c = gym.make("HEVCycle-v0", cycle=SHORT, preview_s=3.0).unwrapped
    assert c.obs_names[-3:] == ["target_speed_m_s_in_1s", "target_speed_m_s_in_2s",
                                "target_speed_m_s_in_3s"]


def test_env_docstrings_and_envs_md_hold_the_registry_tables():
    text = (ROOT / "docs" / "envs.md").read_text()
    stale = "docs/envs.md is out of date: run docs/make_component_docs.py"
    for cls, registry in ((HEVLapEnv, observations.LAP), (HEVCycleEnv, observations.CYCLE)):
        assert observations.TABLE_MARKER not in cls.__doc__
        for row in registry.table():
            assert row in cls.__doc__, row
            assert row in text, f"{stale}: {row}"
    for sim in (lap().unwrapped.sim, gym.make("HEVCycle-v0", cycle=SHORT).unwrapped.batch):
        for row in sim.observation.table():
            assert row in text, f"{stale}: {row}"


def _speed_kmh(sim):
    """A Python reader: the car's speed [km/h] (one value per car for the cycle batch)."""
    if isinstance(sim, LapSim):
        return float(sim.state.speed_m_s) * 3.6
    return sim.state["speed_m_s"] * 3.6


@pytest.mark.parametrize("env_id, registry, kw", [
    ("HEVLap-v0", observations.LAP, {"chassis": "point"}),
    ("HEVCycle-v0", observations.CYCLE, {"cycle": SHORT}),
])
def test_adding_an_observation_is_one_registry_entry(env_id, registry, kw):
    term = observations.Term("speed_kmh", "km/h", 1 / 100, "the car's speed in km/h",
                             reader=_speed_kmh)
    before = gym.make(env_id, **kw).observation_space.shape[0]
    registry.register(term)
    try:
        env = gym.make(env_id, **kw)
        u = env.unwrapped
        sim = getattr(u, "sim", None) or u.batch
        assert u.obs_names[-1] == "speed_kmh"
        assert env.observation_space.shape == (before + 1,)
        assert "| `speed_kmh` | km/h | 0.01 | the car's speed in km/h |" in registry.table()
        assert any("`speed_kmh`" in row for row in sim.observation.table())
        env.reset(seed=0)
        for _ in range(12):
            obs, *_ = env.step(np.full(env.action_space.shape, 0.5, dtype=np.float32))
        speed = obs[u.obs_names.index("speed_m_s")] * 50.0
        assert speed > 1.0
        assert obs[-1] == pytest.approx(speed * 3.6 / 100.0, rel=1e-5)
    finally:
        registry.unregister("speed_kmh")
    assert gym.make(env_id, **kw).observation_space.shape[0] == before


def test_a_term_needs_exactly_one_reader():
    with pytest.raises(ValueError, match="exactly one reader"):
        observations.Term("x", "-", 1.0, "neither")
    with pytest.raises(ValueError, match="already observes 'soc'"):
        observations.LAP.register(observations.Term("soc", "-", 1.0, "twice", slot=0))
    with pytest.raises(ValueError, match="observes no 'nothing'"):
        observations.LAP.unregister("nothing")


# -- the reward terms of every objective, weights written out here -----------------------------


def _check_energy_terms(infos, electric_weight):
    """fuel = −ΔEt/LHV and electric_equivalent = −s·ΔEe/LHV [g] every step."""
    et0 = ee0 = 0.0
    for info in infos:
        terms = info["reward_terms"]
        assert terms["fuel"] == pytest.approx(-(info["Et_J"] - et0) * G_PER_J, rel=1e-9, abs=1e-12)
        assert terms["electric_equivalent"] == pytest.approx(
            -electric_weight * (info["Ee_J"] - ee0) * G_PER_J, rel=1e-9, abs=1e-12)
        et0, ee0 = info["Et_J"], info["Ee_J"]
    assert any(abs(i["reward_terms"]["electric_equivalent"]) > 1e-3 for i in infos)


def test_lap_charge_sustaining_terms():
    env = lap(objective="charge_sustaining", max_time_s=6.0)
    infos = episode(env, [1.0])  # electric: the SOC falls
    u = env.unwrapped
    _check_energy_terms(infos, 2.5)
    last = infos[-1]
    assert set(last["reward_terms"]) == {"fuel", "electric_equivalent", "soc_terminal", "failure"}
    assert all(set(i["reward_terms"]) == {"fuel", "electric_equivalent"} for i in infos[:-1])
    dsoc = last["soc"] - u.soc_init
    assert dsoc < -1e-4
    pack_J = u.design.battery.energy_J
    assert last["reward_terms"]["soc_terminal"] == pytest.approx(
        -10.0 * abs(dsoc) * pack_J / GASOLINE_LHV_J_KG * 1000.0, rel=1e-9)
    assert last["reward_terms"]["failure"] == pytest.approx(
        -1000.0 * (1.0 - last["distance_m"] / u.total_distance_m), rel=1e-9)


def test_lap_endurance_terms():
    env = lap(objective="endurance", max_time_s=5.0)
    infos = episode(env, [0.5])
    u = env.unwrapped
    _check_energy_terms(infos, 2.5)
    last = infos[-1]
    assert set(last["reward_terms"]) == {"fuel", "electric_equivalent", "failure"}
    assert last["reward_terms"]["failure"] == pytest.approx(
        -2000.0 * (1.0 - last["distance_m"] / u.total_distance_m), rel=1e-9)


def test_lap_thesis_terms_return_minus_fo():
    env = lap(objective="thesis", max_time_s=4.0)
    infos = episode(env, [0.0])
    u = env.unwrapped
    alpha, s_fo = 1.0, 1.8e-2
    e_prev = 0.0
    for info in infos[:-1]:
        e = info["Et_J"] + info["Ee_J"]
        assert info["reward_terms"]["time"] == pytest.approx(-0.1, abs=1e-12)
        assert info["reward_terms"]["energy"] == pytest.approx(
            -alpha * s_fo * (np.sqrt(max(e, 0.0)) - np.sqrt(max(e_prev, 0.0))), rel=1e-9, abs=1e-12)
        e_prev = e
    ret = sum(sum(i["reward_terms"].values()) for i in infos)
    cap = u.energy_cap_J
    fo_fail = (4.0 + alpha * s_fo * np.sqrt(cap)) * u.total_distance_m / max(infos[-1]["distance_m"], 1.0)
    assert ret == pytest.approx(-fo_fail, rel=1e-9) and infos[-1]["FO"] == pytest.approx(fo_fail, rel=1e-9)


def _sq_error(info):
    """∫(v − v*)² dt so far [m²/s] from the info's RMSE [km/h] and clock."""
    return (info["speed_rmse_kmh"] / 3.6) ** 2 * info["t_s"]


@pytest.mark.parametrize("objective, electric_weight, terminal_weight", [
    ("charge_sustaining", 2.5, 10.0),
    ("soc_corrected", 1.0 / 0.26, 0.0),
])
def test_cycle_grams_objectives_terms(objective, electric_weight, terminal_weight):
    env = gym.make("HEVCycle-v0", cycle=SHORT, objective=objective)
    infos = episode(env, [1.0])
    u = env.unwrapped
    _check_energy_terms(infos, electric_weight)
    sq0 = 0.0
    for info in infos:
        assert set(info["reward_terms"]) == {"fuel", "electric_equivalent", "tracking",
                                             "soc_terminal", "failure"}
        assert info["reward_terms"]["tracking"] == pytest.approx(
            -1.0 * (_sq_error(info) - sq0), rel=1e-6, abs=1e-9)
        sq0 = _sq_error(info)
    assert all(i["reward_terms"]["soc_terminal"] == 0.0 for i in infos[:-1])
    dsoc = infos[-1]["soc"] - u.soc_init
    assert abs(dsoc) > 1e-4
    assert infos[-1]["reward_terms"]["soc_terminal"] == pytest.approx(
        -terminal_weight * abs(dsoc) * u.design.battery.energy_J / GASOLINE_LHV_J_KG * 1000.0,
        rel=1e-9, abs=1e-12)


def test_cycle_thesis_tracking_weight():
    env = gym.make("HEVCycle-v0", cycle=SHORT, objective="thesis")
    infos = episode(env, [0.0])
    sq0 = 0.0
    for info in infos:
        assert info["reward_terms"]["time"] == pytest.approx(-1.0, abs=1e-12)
        assert info["reward_terms"]["tracking"] == pytest.approx(
            -0.1 * (_sq_error(info) - sq0), rel=1e-6, abs=1e-9)
        sq0 = _sq_error(info)


# -- gym-free ---------------------------------------------------------------------------------


def test_the_simulators_load_no_gymnasium():
    code = """
import sys
sys.modules["gymnasium"] = None  # any import of gymnasium now fails
import numpy as np
import hev_gym.sim.cycle
import hev_gym.sim.lap
from hev_gym.components.vehicle import load_vehicle
from hev_gym.sim.cycles import load_cycle

sim = hev_gym.sim.lap.LapSim(chassis="point", objective="thesis")
sim.reset()
sim.step(None, 0.0)
assert sim.observe().shape == (len(sim.obs_names),) and sim.t_s > 0.0
t = np.arange(0.0, 11.0)
batch = hev_gym.sim.cycle.CycleBatch(load_vehicle("thesis_neutral").build(),
                                     load_cycle((t, np.minimum(t, 5.0))), 2, 1.0, 0.1, 0.6)
batch.step(None, None)
assert batch.observe().shape == (2, len(batch.obs_names))
print(sorted(m for m, v in sys.modules.items() if v is not None and m.split(".")[0] == "gymnasium"))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip().splitlines()[-1] == "[]"
