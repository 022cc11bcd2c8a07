"""The soak of ``benchmarks/soak.py`` in short (SPEC §9): a few hundred env steps of random and
of bang-bang actions on every env and control mode, with the benchmark's own checks.

Every case must stay finite, raise no MuJoCo warning and end no episode in instability;
every ended episode's energy audit must close within 0.2 %.
The episodes are short (a 60 s cycle, a 12 s lap time limit) so that each case resets
several times. The full soak (1e6 steps a case) is ``python benchmarks/soak.py``.
"""

from __future__ import annotations

import functools
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("hev_gym_soak_benchmark", ROOT / "benchmarks" / "soak.py")
soak_module = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = soak_module
_spec.loader.exec_module(soak_module)

T_S = np.arange(0.0, 61.0)
V_M_S = np.interp(T_S, [0, 3, 15, 30, 42, 52, 60], [0, 0, 14, 14, 25, 0, 0])
"""A 60 s cycle: launch, 50 km/h, 90 km/h, a hard stop."""
STEPS = {"lap_point": 300, "lap_mujoco": 300, "cycle": 200, "cycle_vector": 240}
"""Env steps per case (the vector env's 4 cars share theirs)."""
CASES = [(e, c, a) for e in soak_module.ENVS for c in soak_module.CONTROLS for a in soak_module.ACTIONS]


def _id(case):
    return "-".join(case)


@functools.cache
def run(env: str, control: str, actions: str) -> dict:
    """Return the soak row of one case (each case runs once for both tests)."""
    kwargs = {"max_time_s": 12.0} if env.startswith("lap_") else {}
    return soak_module.soak(env, control, actions, STEPS[env], seed=0, track="random:5:400",
                            cycle=(T_S, V_M_S), num_envs=4, **kwargs)


@pytest.mark.parametrize("case", CASES, ids=_id)
def test_a_short_soak_stays_finite_and_warning_free(case):
    row = run(*case)
    assert row["steps"] >= STEPS[case[0]]
    assert row["nonfinite"] == 0, row
    assert row["mujoco_warnings"] == 0, row
    assert not row["failures"].get("instability"), row
    assert row["episodes"] >= 2, row  # the episodes ended and were reset


@pytest.mark.parametrize("case", [pytest.param(c, id=_id(c)) for c in CASES])
def test_a_short_soak_closes_every_energy_audit(case):
    row = run(*case)
    assert row["audits_open"] == 0 and row["max_audit_error"] < soak_module.AUDIT_TOLERANCE, row


def test_the_checks_see_a_bad_number():
    assert soak_module.bad_numbers({"a": 1.0, "b": {"c": np.array([0.0, np.nan, np.inf])}, "d": None}) == 2
    assert soak_module.bad_numbers({"failure": "lane_departure", "gear": 3, "ok": True}) == 0
    row = {"nonfinite": 0, "mujoco_warnings": 0, "audits_open": 0, "failures": {"too_slow": 2}}
    assert soak_module.is_clean(row)
    assert not soak_module.is_clean({**row, "failures": {"instability": 1}})
    assert not soak_module.is_clean({**row, "mujoco_warnings": 1})


def test_the_command_line_prints_a_table_and_json(capsys):
    argv = ["--steps", "20", "--envs", "cycle", "--controls", "split", "--actions", "bang"]
    assert soak_module.main(argv) == 0
    table = capsys.readouterr().out
    assert "| cycle | split | bang | 20 |" in table and "clean: 1 cases of 20 env steps each" in table
    assert soak_module.main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["clean"] and out["steps_per_case"] == 20 and len(out["cases"]) == 1
    assert out["cases"][0]["steps_per_s"] > 0
    with pytest.raises(SystemExit, match="choose from"):
        soak_module.main(["--envs", "lap"])
