"""SPEC §9 energy audit for every baseline on (the opening of) every standard cycle.

Fuel + battery electrochemical energy = kinetic-energy change + named losses within 0.2 %
at the end of each episode, whatever the policy. The full cycles are run by
``hev-gym compare`` (issue note); here each cycle's first 200 s keep the suite fast.
"""

from __future__ import annotations

import numpy as np
import pytest
from hev_gym.agents.aecms import AECMSPolicy
from hev_gym.agents.dp import DPPolicy, solve_dp
from hev_gym.agents.ecms import ECMSPolicy
from hev_gym.agents.rule_based import RuleBasedPolicy

from hev_gym.envs.cycle import HEVCycleEnv
from hev_gym.sim.cycles import load_cycle

OPENING_S = 200.0
LOSSES = ("loss_friction_brakes_J", "loss_rolling_J", "loss_drag_J", "loss_ice_J", "loss_etm_J")


def _opening(name: str) -> tuple[np.ndarray, np.ndarray]:
    c = load_cycle(name)
    keep = c.time_s <= OPENING_S
    return c.time_s[keep], c.speed_m_s[keep]


def _policies(env):
    yield "aecms", AECMSPolicy(env)
    yield "ecms", ECMSPolicy(env, 2.5)
    yield "rule", RuleBasedPolicy(env)
    result = solve_dp(env, soc_points=101, split_points=21, soc_window=(0.58, 0.62), refine=0)
    yield "dp", DPPolicy(env, result)


@pytest.mark.parametrize("cycle", ["WLTC", "UDDS", "HWFET", "NEDC"])
def test_every_baseline_closes_the_energy_audit(cycle):
    env = HEVCycleEnv(cycle=_opening(cycle), control="split")
    for name, policy in _policies(env):
        obs, info = env.reset(seed=0)
        while True:
            action, _ = policy.predict(obs)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        audit = info["energy_audit"]
        assert abs(audit["relative_error"]) < 2e-3, (cycle, name, audit["relative_error"])
        lhs = audit["fuel_J"] + audit["electrochemical_J"]
        rhs = audit["kinetic_change_J"] + audit["losses_J"]
        assert lhs == pytest.approx(rhs, rel=2e-3), (cycle, name)
        for k in LOSSES:
            assert audit[k] >= 0.0, (cycle, name, k)
        for k in ("loss_rolling_J", "loss_drag_J", "loss_etm_J"):  # always at work
            assert audit[k] > 0.0, (cycle, name, k)
        assert (audit["loss_ice_J"] > 0.0) == (audit["fuel_J"] > 0.0), (cycle, name)
        assert info["failure"] is None, (cycle, name)
