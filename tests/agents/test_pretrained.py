"""Shipped agents (agents/pretrained/): each loads through load_model with its card and drives
a full episode (issue #5)."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hev_gym.agents.sb3 import NormalizedPolicy, load_model

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.envs.evaluate import run_episode

PRETRAINED = Path(__file__).resolve().parents[2] / "agents" / "pretrained"
SHIPPED = ("lap_split_dagger", "cycle_split_ppo")
CARD_KEYS = ("env_id", "env_kwargs", "algorithm", "hyperparameters", "timesteps", "seed",
             "training_wall_time_s", "evaluation", "vec_normalize", "versions", "notes")
T_S = np.arange(0.0, 31.0)
SHORT_CYCLE = (T_S, np.clip(np.minimum(T_S, 30.0 - T_S), 0.0, None) * 0.9)


def test_the_issue_agents_are_shipped():
    names = {p.stem for p in PRETRAINED.glob("*.zip")}
    assert set(SHIPPED) <= names


@pytest.mark.parametrize("path", sorted(PRETRAINED.glob("*.zip")), ids=lambda p: p.stem)
def test_shipped_model_loads_with_its_card_and_runs_an_episode(path):
    assert path.stat().st_size < 5 * 1024 * 1024
    card = json.loads(path.with_suffix(".json").read_text())
    for key in CARD_KEYS:
        assert key in card, key
    kw = dict(card["env_kwargs"])
    if card["env_id"] == "HEVCycle-v0":
        kw["cycle"] = SHORT_CYCLE  # same observation layout (preview_s kept), a short trace
    env = gym.make(card["env_id"], **kw)
    assert list(env.unwrapped.obs_names) == card["obs_names"]
    policy = load_model(path, env)
    assert isinstance(policy, NormalizedPolicy)
    assert len(policy.obs_mean) == env.observation_space.shape[0]
    row, trace = run_episode(env, policy, seed=0)
    assert row["completed"], row["failure"]
    assert np.all(np.abs(trace["split"]) <= 1.0)
    assert row["soc_corrected_fuel_L_per_100km"] > 0


@pytest.mark.parametrize("name", SHIPPED)
def test_card_records_the_evaluation_against_aecms(name):
    card = json.loads((PRETRAINED / f"{name}.json").read_text())
    ev = card["evaluation"]
    assert ev["policy"]["completed"] and ev["aecms"]["completed"]
    ref = ev["aecms"]["soc_corrected_fuel_L_per_100km"]
    assert ev["gap_to_aecms_pct"] == pytest.approx(
        100.0 * (ev["policy"]["soc_corrected_fuel_L_per_100km"] / ref - 1.0))
    assert card["training_wall_time_s"] <= 25 * 60 + 120  # the budget (plus the final save)


def test_compare_gives_learned_rows_mean_and_std_over_seeds():
    from hev_gym.analysis.compare import compare

    zip_path = str(PRETRAINED / "cycle_split_ppo.zip")
    rows = compare("thesis_neutral", cycle=SHORT_CYCLE, policies=["aecms", zip_path])
    learned = rows[1]
    assert learned["policy"] == zip_path
    assert learned["n_seeds"] == 3
    # deterministic env: the seeds give the same episode, so the spread is rounding only
    mean = learned["soc_corrected_fuel_L_per_100km"]
    assert abs(learned["soc_corrected_fuel_L_per_100km_std"]) <= 1e-9 * abs(mean)
    assert "n_seeds" not in rows[0]


def test_compare_gives_one_row_of_several_training_seeds(tmp_path):
    """``A.zip+B.zip``: one row, each SOC-corrected fuel and return averaged over the models,
    with their population std; the members' own values are kept."""
    import shutil

    from hev_gym.analysis.compare import compare

    a = PRETRAINED / "cycle_split_ppo.zip"
    b = tmp_path / "other_seed.zip"
    shutil.copy(a, b)
    card = json.loads(a.with_suffix(".json").read_text())
    # another "seed": the same net sees the follower's pedal shifted (one std of its statistics)
    card["vec_normalize"]["obs_mean"][card["obs_names"].index("follower_pedal")] += 1.0
    b.with_suffix(".json").write_text(json.dumps(card))
    group = f"{a}+{b}"
    rows = compare("thesis_neutral", cycle=SHORT_CYCLE, policies=["aecms", str(a), str(b), group])
    single = {r["policy"]: r for r in rows}
    row = single[group]
    fa, fb = (single[str(p)]["soc_corrected_fuel_L_per_100km"] for p in (a, b))
    assert fa != pytest.approx(fb, rel=1e-6)  # the two members drive differently
    assert row["n_training_seeds"] == 2
    assert row["soc_corrected_fuel_L_per_100km"] == pytest.approx((fa + fb) / 2, rel=1e-12)
    assert row["soc_corrected_fuel_L_per_100km_std"] == pytest.approx(abs(fa - fb) / 2, rel=1e-9)
    ra, rb = (single[str(p)]["return"] for p in (a, b))
    assert row["return"] == pytest.approx((ra + rb) / 2, rel=1e-12)
    assert row["return_std"] == pytest.approx(abs(ra - rb) / 2, rel=1e-9)
    assert [m["policy"] for m in row["training_seeds"]] == [str(a), str(b)]
    with pytest.raises(ValueError, match="not found"):
        compare("thesis_neutral", cycle=SHORT_CYCLE, policies=[f"{a}+{tmp_path / 'none.zip'}"])
