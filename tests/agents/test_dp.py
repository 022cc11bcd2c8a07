"""DP optimum on HEVCycle-v0: brute force, grid convergence, replay, baselines, ECMS tuning."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hev_gym.agents.aecms import AECMSPolicy
from hev_gym.agents.dp import (
    INFEASIBLE_COST_KG,
    TERMINAL_PENALTY_KG_PER_SOC,
    DPPolicy,
    record_exogenous,
    soc_grid_for,
    solve_dp,
    stage_transitions,
)
from hev_gym.agents.ecms import ECMSPolicy, tune_ecms
from hev_gym.agents.rule_based import RuleBasedPolicy

from hev_gym.envs.cycle import HEVCycleEnv
from hev_gym.envs.evaluate import run_episode

T_S = np.arange(0.0, 161.0)
"""A short urban-to-road cycle: launch, 50 km/h, 80 km/h, stop (160 s)."""
V_M_S = np.interp(T_S, [0, 5, 25, 60, 80, 110, 135, 150, 160], [0, 0, 14, 14, 22, 22, 0, 0, 0])
SHORT = {"cycle": (T_S, V_M_S)}
WINDOW = (0.59, 0.61)


def _interp_matrix(nodes: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Return the (x.size, nodes.size) matrix of linear interpolation weights (clamped)."""
    x = np.clip(np.asarray(x, dtype=float), nodes[0], nodes[-1])
    if nodes.size == 1:
        return np.ones((x.size, 1))
    j = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, nodes.size - 2)
    frac = (x - nodes[j]) / (nodes[j + 1] - nodes[j])
    a = np.zeros((x.size, nodes.size))
    rows = np.arange(x.size)
    a[rows, j] = 1.0 - frac
    a[rows, j + 1] += frac
    return a



@pytest.fixture(scope="module")
def short_dp():
    return solve_dp(SHORT, soc_points=201, split_points=41, soc_window=WINDOW, refine=1)


def _replay(result):
    env = HEVCycleEnv(**SHORT, control="split")
    row, _ = run_episode(env, DPPolicy(env, result))
    return row


def test_dp_equals_brute_force_on_a_tiny_cycle():
    t = np.arange(0.0, 7.0)
    kw = {"cycle": (t, np.interp(t, [0, 6], [12.0, 16.0]))}
    trace, env = record_exogenous(kw)
    splits = np.linspace(-1.0, 1.0, 3)
    r = solve_dp(kw, soc_points=9, split_points=3, soc_window=(0.5995, 0.6005),
                 transition_nodes=None, refine=0, trace=trace, zoom=False)
    grid = soc_grid_for(0.6, 9, (0.5995, 0.6005), env.vehicle.battery)
    tr = stage_transitions(env.vehicle, trace, grid, splits)
    best = np.inf
    for seq in itertools.product(range(3), repeat=trace.n_steps):
        soc, fuel = 0.6, 0.0
        for n, m in enumerate(seq):
            w = _interp_matrix(grid, np.array([soc]))[0]
            fuel += float(w @ tr.fuel_kg[n][:, m])
            soc += float(w @ tr.dsoc[n][:, m])
        if not grid[0] - 1e-9 <= soc <= grid[-1] + 1e-9:
            continue
        best = min(best, fuel + TERMINAL_PENALTY_KG_PER_SOC * abs(soc - 0.6))
    dp_cost = r.fuel_kg + TERMINAL_PENALTY_KG_PER_SOC * abs(r.soc_final - 0.6)
    assert np.all(np.isin(r.split_schedule, splits))
    assert dp_cost == pytest.approx(best, rel=1e-9, abs=1e-12)


def test_grid_refinement_converges():
    fuels = [
        solve_dp(SHORT, soc_points=n, split_points=21, soc_window=WINDOW, refine=0,
                 zoom=False).fuel_kg
        for n in (26, 51, 101, 201, 401)
    ]
    steps = np.abs(np.diff(fuels))
    assert steps[-1] < 0.1 * steps[0]
    assert steps[-1] < 0.005 * fuels[-1]
    assert fuels[-1] < fuels[0]  # a coarse grid cannot find the finer optimum


def test_replay_in_the_env_matches_dp_within_1_percent(short_dp):
    row = _replay(short_dp)
    assert row["completed"]
    assert row["fuel_g"] == pytest.approx(short_dp.fuel_kg * 1e3, rel=0.01)
    assert abs(row["soc_end"] - 0.6) < 1e-3
    assert abs(short_dp.soc_final - 0.6) < 1e-3


def test_cost_to_go_is_finite_and_schedule_shaped(short_dp):
    r = short_dp
    assert r.cost_to_go["finite"]
    assert r.cost_to_go["max_kg"] <= INFEASIBLE_COST_KG
    assert r.feasible and not r.touches_window
    assert r.split_schedule.shape == (T_S.size - 1,)
    assert r.soc_trajectory.shape == (T_S.size,)
    assert np.all(np.abs(r.split_schedule) <= 1.0)


def test_zoomed_grid_reaches_the_fine_grid_accuracy():
    kw = dict(split_points=21, soc_window=WINDOW, refine=0)
    coarse = solve_dp(SHORT, soc_points=51, zoom=False, **kw)
    zoomed = solve_dp(SHORT, soc_points=51, zoom=True, **kw)
    fine = solve_dp(SHORT, soc_points=801, zoom=False, **kw)
    assert zoomed.soc_grid[-1] - zoomed.soc_grid[0] < coarse.soc_grid[-1] - coarse.soc_grid[0]
    assert zoomed.fuel_kg <= coarse.fuel_kg
    assert abs(zoomed.fuel_kg - fine.fuel_kg) < abs(coarse.fuel_kg - fine.fuel_kg)


def test_inertia_coupling_is_part_of_the_stage_model(short_dp):
    """(90): where the car accelerates on the throttle, an engaged engine needs more axle
    torque; the trace carries that torque and the decoupled demand separately."""
    tr = short_dp.trace
    accelerating = T_S[:-1] < 20.0
    assert np.all(tr.coupling_Nm[accelerating & (tr.demand_Nm.max(axis=1) > 0)] >= 0.0)
    assert tr.coupling_Nm.max() > 10.0
    assert tr.coupling_Nm.min() < 0.0  # braking to the stop while on the throttle
    assert np.all(tr.coupling_Nm[tr.brake_pedal > 0.0] == 0.0)


def _baseline_rows():
    rows = []
    for make in (AECMSPolicy, RuleBasedPolicy, lambda e: ECMSPolicy(e, 2.5)):
        env = HEVCycleEnv(**SHORT, control="split")
        rows.append(run_episode(env, make(env))[0])
    return rows


def test_dp_is_the_lower_bound_at_every_baseline_final_soc(short_dp):
    """DP's least fuel ending at a baseline's own final SOC bounds that baseline — no SOC
    correction, to the grid accuracy."""
    for row in _baseline_rows():
        bound_kg = short_dp.fuel_at(row["soc_end"])
        assert bound_kg <= row["fuel_g"] / 1e3 * (1 + GRID_ACCURACY), row


GRID_ACCURACY = 0.01
"""DP's accuracy on the 160 s test cycle at 201 SOC points: the grid-refinement and zoom
tests show the optimum still moving by ~1 % (on WLTC, 401 zoomed points are within 0.03 %
of 6401)."""


def test_dp_beats_every_baseline_on_soc_corrected_fuel(short_dp):
    """Corrected at the DP's own marginal cost of charge λ (what `hev-gym compare` does)."""
    from hev_gym.analysis.compare import marginal_fuel_kg_per_soc

    lam = marginal_fuel_kg_per_soc(short_dp)
    assert 5.0 < lam < 50.0  # kg per unit SOC: η = E_pack/(λ·LHV) between 0.08 and 0.8
    dp = _replay(short_dp)
    dp_kg = dp["fuel_g"] / 1e3 + (dp["soc_start"] - dp["soc_end"]) * lam

    def make():
        return HEVCycleEnv(**SHORT, control="split")

    s, _ = tune_ecms(make, tol=0.002)  # a linear correction holds for small ΔSOC only
    rows = []
    for policy in (AECMSPolicy, RuleBasedPolicy, lambda e: ECMSPolicy(e, s)):
        env = make()
        rows.append(run_episode(env, policy(env))[0])
    for row in rows:
        corrected = row["fuel_g"] / 1e3 + (row["soc_start"] - row["soc_end"]) * lam
        assert dp_kg <= corrected * (1 + GRID_ACCURACY), row


def test_fuel_at_rejects_a_final_soc_outside_the_window(short_dp):
    with pytest.raises(ValueError, match="soc_final"):
        short_dp.fuel_at(0.9)
    with pytest.raises(ValueError, match="soc_final"):
        solve_dp(SHORT, soc_points=51, soc_window=WINDOW, soc_final=0.7)


def test_tuned_ecms_ends_charge_sustaining():
    def make():
        return HEVCycleEnv(**SHORT, control="split")

    s, dsoc = tune_ecms(make, low=0.5, high=8.0, tol=0.01)
    assert abs(dsoc) < 0.01
    env = make()
    row, _ = run_episode(env, ECMSPolicy(env, s))
    assert abs(row["soc_end"] - row["soc_start"]) < 0.01


def test_ecms_and_rule_split_on_the_cycle_env():
    env = HEVCycleEnv(**SHORT, control="split")
    env.reset(seed=0)
    for _ in range(40):  # up to speed, on the throttle
        env.step(np.array([1.0], dtype=np.float32))
    inp = env.split_inputs()
    assert set(inp) == {"gear", "wheel_speed_rad_s", "throttle_pedal", "soc", "dt_s"}
    cheap = ECMSPolicy(env, s=0.05).predict(None)[0][0]
    dear = ECMSPolicy(env, s=50.0).predict(None)[0][0]
    assert cheap > dear
    assert -1.0 <= RuleBasedPolicy(env).predict(None)[0][0] <= 1.0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"soc_points": 2}, "soc_points"),
        ({"split_points": 1}, "split_points"),
        ({"refine": -1}, "refine"),
        ({"transition_nodes": 1}, "transition_nodes"),
        ({"soc_window": (0.65, 0.7)}, "soc_window"),
    ],
)
def test_bad_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        solve_dp(SHORT, **kwargs)


def test_dp_policy_needs_split_control(short_dp):
    with pytest.raises(ValueError, match="split"):
        DPPolicy(HEVCycleEnv(**SHORT, control="driver"), short_dp)


def test_tune_ecms_without_a_bracket_raises_or_returns_the_closest_end():
    def make():
        return HEVCycleEnv(**SHORT, control="split")

    with pytest.raises(ValueError, match="bracket"):
        tune_ecms(make, low=0.05, high=0.1)  # electricity nearly free: both ends deplete
    s, dsoc = tune_ecms(make, low=0.05, high=0.1, strict=False)
    assert s in (0.05, 0.1) and dsoc < -0.01


def test_progress_goes_to_stderr_only_and_can_be_switched_off(capsys):
    tiny = {"cycle": (T_S[:31], V_M_S[:31])}
    kw = dict(soc_points=21, split_points=5, soc_window=WINDOW, refine=0)
    solve_dp(tiny, progress=None, **kw)  # stderr is not a terminal here: two lines
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 2 and "solving" in lines[0] and "done in" in lines[1]
    assert "30 stages" in lines[1] and "fuel" in lines[1]
    solve_dp(tiny, progress=True, **kw)  # the tqdm bar over the stages, then the summary
    out, err = capsys.readouterr()
    assert out == "" and "backward pass" in err and "stage" in err and "done in" in err
    solve_dp(tiny, progress=False, **kw)
    assert capsys.readouterr() == ("", "")
