"""HEVLap-v0's whole-lap energy audit: HEVCycle-v0's keys plus the lap's losses, closure on
both chassis and two tracks, each side alone, the loss terms' signs, and an audit that
reads the episode without changing it."""

from __future__ import annotations

import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
from hev_gym.agents.aecms import AECMSPolicy

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.components.vehicle import load_vehicle
from hev_gym.sim.chassis import WheelCommand, make_chassis
from hev_gym.sim.lap import AUDIT_EXTRA_LOSSES, CHASSIS_LOSSES, CHASSIS_SIDE_LOSSES
from hev_gym.sim.powertrain import LOSS_NAMES

AUDIT_BOUND = 5e-4
"""relative_error of a full lap (over |fuel| + |electrochemical|): 0.05 %."""
ROUNDING = 1e-12
"""A side that closes to float rounding (a lap's sums stay within ~1e-15 of the inputs)."""
MUJOCO_INTEGRATION = 1e-6
"""MuJoCo's integration error over a lap (~2e-9 measured): the mass matrix and gravity
move with the configuration within a physics step."""

_T = np.arange(41.0)
SHORT_TRACE = (_T, np.interp(_T, [0, 10, 30, 40], [0.0, 12.0, 12.0, 0.0]))

_LAPS: dict[tuple, dict] = {}


def _lap(chassis: str, track: str = "reference", u: float | str = 0.0, **kw):
    """Return (the final info, the infos of the steps before it, the env) of one episode with
    a constant split ``u`` or A-ECMS's (``u="aecms"``), cached per arguments."""
    kw.setdefault("objective", "thesis")  # one lap; the endurance stint has its own test
    key = (chassis, track, u, tuple(sorted(kw.items())))
    if key not in _LAPS:
        env = gym.make("HEVLap-v0", chassis=chassis, track=track, **kw)
        obs, _ = env.reset(seed=0)
        policy = AECMSPolicy(env) if u == "aecms" else None
        infos = []
        while True:
            a = policy.predict(obs)[0] if policy else np.array([u], dtype=np.float32)
            obs, _, terminated, truncated, info = env.step(a)
            infos.append(info)
            if terminated or truncated:
                break
        _LAPS[key] = {"final": infos[-1], "before": infos[:-1], "env": env.unwrapped}
    return _LAPS[key]


def _scale(audit: dict[str, float]) -> float:
    return abs(audit["fuel_J"]) + abs(audit["electrochemical_J"])


def _loss_keys(audit: dict[str, float]) -> list[str]:
    return [k for k in audit if k.startswith("loss_")]


def _closure(audit: dict[str, float], losses: float) -> float:
    return (audit["fuel_J"] + audit["electrochemical_J"] - audit["kinetic_change_J"]
            - losses) / _scale(audit)


def test_keys_are_the_cycle_audits_plus_the_laps_losses():
    cycle = gym.make("HEVCycle-v0", cycle=SHORT_TRACE)
    cycle.reset(seed=0)
    while True:
        *_, terminated, truncated, info = cycle.step(np.zeros(1, dtype=np.float32))
        if terminated or truncated:
            break
    cycle_keys = set(info["energy_audit"])
    extra = {f"loss_{k}_J" for k in AUDIT_EXTRA_LOSSES}
    assert not extra & cycle_keys
    assert {f"loss_{k}_J" for k in LOSS_NAMES + CHASSIS_LOSSES} <= cycle_keys
    for chassis in ("point", "mujoco"):
        audit = _lap(chassis)["final"]["energy_audit"]
        assert set(audit) == cycle_keys | extra, chassis
        assert all(isinstance(v, float) for v in audit.values())


@pytest.mark.parametrize("u", [0.0, 1.0])
@pytest.mark.parametrize("track", ["reference", "random:1001"])
@pytest.mark.parametrize("chassis", ["point", "mujoco"])
def test_a_full_lap_closes(chassis, track, u):
    lap = _lap(chassis, track, u)
    final = lap["final"]
    assert final["failure"] is None and "lap_time_s" in final
    audit = final["energy_audit"]
    inner = ROUNDING if chassis == "point" else MUJOCO_INTEGRATION
    assert abs(audit["relative_error"]) < min(AUDIT_BOUND, inner)
    # the powertrain side alone: kernels.powertrain.account's booking, to float rounding
    assert abs(audit["powertrain_relative_error"]) < ROUNDING
    # the chassis side alone: exact on the point chassis, MuJoCo's integration error on MuJoCo
    assert abs(audit["chassis_relative_error"]) < inner
    # the reported error is what the keys leave
    assert audit["losses_J"] == pytest.approx(sum(audit[k] for k in _loss_keys(audit)),
                                              rel=1e-12)
    assert _closure(audit, audit["losses_J"]) == pytest.approx(audit["relative_error"],
                                                               abs=1e-12)
    assert audit["fuel_J"] == pytest.approx(final["Et_J"], rel=1e-15)
    assert audit["electrochemical_J"] == pytest.approx(final["Ee_J"], rel=1e-15)


@pytest.mark.parametrize("chassis", ["point", "mujoco"])
def test_each_loss_has_its_sign_and_the_chassis_its_zeros(chassis):
    audit = _lap(chassis)["final"]["energy_audit"]
    scale = _scale(audit)
    dissipative = [f"loss_{k}_J" for k in LOSS_NAMES] + [
        "loss_friction_brakes_J", "loss_rolling_J", "loss_drag_J",
        "loss_tyre_slip_longitudinal_J", "loss_tyre_slip_lateral_J",
    ]
    if chassis == "mujoco":
        dissipative += ["loss_tyre_radial_J", "loss_suspension_J"]
    for k in dissipative:
        assert audit[k] >= 0.0, k
    for k in ("loss_friction_brakes_J", "loss_rolling_J", "loss_drag_J",
              "loss_tyre_slip_longitudinal_J", "loss_tyre_slip_lateral_J"):
        assert audit[k] > 1e-3 * scale, k
    # the vectoring differential (91) gives the outer, faster wheel power nothing pays for
    assert audit["loss_torque_split_J"] < 0.0
    # the powertrain is read at each inner step's start speed: the chassis gets more
    assert audit["loss_step_coupling_J"] < 0.0
    assert audit["loss_step_coupling_J"] == pytest.approx(
        audit["wheel_J"] - audit["chassis_drive_J"], rel=1e-12)
    # terms without meaning on a chassis are zero by construction
    zero = ["loss_driveline_coupling_J"] + (
        ["loss_tyre_radial_J", "loss_suspension_J", "loss_steering_J"] if chassis == "point"
        else ["loss_integration_J"])
    for k in zero:
        assert audit[k] == 0.0, k  # exactly: no term books into these keys on this chassis


@pytest.mark.parametrize("chassis", ["point", "mujoco"])
def test_dropping_a_loss_breaks_the_closure(chassis):
    audit = _lap(chassis)["final"]["energy_audit"]
    keys = _loss_keys(audit)
    chassis_keys = [f"loss_{k}_J" for k in CHASSIS_SIDE_LOSSES]
    largest = max(chassis_keys, key=lambda k: abs(audit[k]))
    assert largest == "loss_friction_brakes_J"
    total = sum(audit[k] for k in keys)
    assert abs(_closure(audit, total)) < AUDIT_BOUND
    assert abs(_closure(audit, total - audit[largest])) > 100.0 * AUDIT_BOUND
    # every term above the bound is needed, the named coupling of the two sides included
    needed = [k for k in keys if abs(audit[k]) > AUDIT_BOUND * _scale(audit)]
    assert {"loss_ice_J", "loss_battery_J", "loss_tyre_slip_lateral_J",
            "loss_step_coupling_J"} <= set(needed)
    for k in needed:
        assert abs(_closure(audit, total - audit[k])) > AUDIT_BOUND, k


def test_the_step_coupling_halves_with_the_inner_step():
    coarse = _lap("point")["final"]["energy_audit"]
    fine = _lap("point", inner_dt=0.01)["final"]["energy_audit"]
    ratio = coarse["loss_step_coupling_J"] / fine["loss_step_coupling_J"]
    assert ratio == pytest.approx(2.0, rel=0.05)
    assert abs(coarse["loss_step_coupling_J"]) < 2e-3 * _scale(coarse)
    assert abs(fine["relative_error"]) < ROUNDING


def test_only_the_last_step_carries_the_audit():
    point = _lap("point")
    mujoco = _lap("mujoco", u="aecms")
    assert abs(mujoco["final"]["energy_audit"]["relative_error"]) < AUDIT_BOUND
    for lap in (point, mujoco):
        assert lap["before"] and all("energy_audit" not in info for info in lap["before"])
        assert set(lap["final"]) == set(lap["before"][-1]) | {"lap_time_s", "energy_audit"}


def test_the_endurance_stint_closes():
    stint = _lap("point", u="aecms", objective="endurance")
    audit = stint["final"]["energy_audit"]
    assert stint["final"]["failure"] is None
    assert abs(audit["relative_error"]) < AUDIT_BOUND
    assert abs(audit["powertrain_relative_error"]) < ROUNDING


@pytest.mark.parametrize("chassis", ["point", "mujoco"])
def test_reading_the_audit_changes_nothing(chassis):
    def episode(read: bool) -> list:
        env = gym.make("HEVLap-v0", chassis=chassis, max_time_s=3.0)
        env.reset(seed=0)
        rows = []
        while True:
            if read:
                env.unwrapped.energy_audit()
            obs, reward, terminated, truncated, info = env.step(np.array([0.3], np.float32))
            rows.append((obs.tolist(), reward, info["soc"], info["fuel_g"], info["x_m"]))
            if terminated or truncated:
                return rows, info

    plain, info_plain = episode(False)
    read, info_read = episode(True)
    assert plain == read  # bit identity: reading the audit must not touch the state
    assert info_read["energy_audit"] == info_plain["energy_audit"]


@pytest.mark.parametrize("chassis", ["point", "mujoco"])
def test_a_truncated_episode_and_a_copy_carry_the_audit(chassis):
    env = gym.make("HEVLap-v0", chassis=chassis, max_time_s=4.0).unwrapped
    env.reset(seed=0)
    for _ in range(15):
        env.step(np.array([0.0], np.float32))
    clone = pickle.loads(pickle.dumps(env))
    for e in (env, clone):
        while True:
            *_, terminated, truncated, info = e.step(np.array([0.0], np.float32))
            if terminated or truncated:
                break
        assert truncated and not terminated
        assert abs(info["energy_audit"]["relative_error"]) < AUDIT_BOUND
        assert info["energy_audit"]["kinetic_change_J"] > 0.0
    assert clone.energy_audit() == env.energy_audit()  # a copy continues bit for bit


@pytest.mark.parametrize("kind", ["point", "mujoco"])
def test_the_chassis_closes_through_braking_to_a_stop(kind):
    """Launch, single-wheel and split braking, a torque-split turn, locked wheels to a stop
    (the MuJoCo wheels the friction holds at rest)."""
    chassis = make_chassis(kind, load_vehicle("thesis_neutral").build())
    chassis.reset(speed_m_s=12.0)
    start = chassis.stored_energy_J()
    phases = [  # (s, drive FL FR RL RR, brakes FL FR RL RR [N·m], rack [m])
        (1.0, (0, 0, 1200, 1080), (0, 0, 0, 0), 0.0),
        (0.5, (0, 0, 0, 0), (1400, 1400, 700, 700), 0.004),
        (1.0, (0, 0, 300, 270), (0, 0, 0, 0), -0.012),
        (0.5, (0, 0, 800, 720), (200, 0, 0, 300), 0.002),
        (3.5, (0, 0, 0, 0), (3000, 3000, 2500, 2500), 0.0),
    ]
    for seconds, drive, brake, rack in phases:
        cmd = WheelCommand(np.array(drive, float), np.array(brake, float), rack)
        for _ in range(int(round(seconds / 0.02))):
            state = chassis.step(cmd, 0.02)
    assert state.speed_m_s < 0.01
    booked = chassis.audit_J
    losses = {k: v for k, v in booked.items() if k not in ("drive_J", "stored_J")}
    for k in ("brake_J", "rolling_J", "slip_longitudinal_J", "slip_lateral_J", "aero_J"):
        assert losses[k] > 0.0, k
    kinetic = booked["stored_J"] - start
    residual = booked["drive_J"] - kinetic - sum(losses.values())
    scale = abs(booked["drive_J"]) + abs(kinetic) + sum(abs(v) for v in losses.values())
    assert abs(residual) < (ROUNDING if kind == "point" else MUJOCO_INTEGRATION) * scale
    assert math.isfinite(residual)
