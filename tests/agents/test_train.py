"""train.py / agents.training: smoke trainings, determinism, the VecEnv adapter, load_model,
evaluate_policy_seeds and the bad-argument errors (SPEC §4, issue #5)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from hev_gym.agents.aecms import AECMSPolicy
from hev_gym.agents.sb3 import NormalizedPolicy, load_model
from hev_gym.agents.training import (
    BatchedVecEnv,
    TrainingError,
    main,
    parse_env_kwargs,
    train,
)

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.envs.evaluate import evaluate_policy_seeds, run_episode
from hev_gym.envs.vector import HEVCycleVectorEnv

T_S = np.arange(0.0, 21.0)
V_M_S = np.clip(np.minimum(T_S, 20.0 - T_S), 0.0, None) * 1.2
SHORT_CYCLE = (T_S, V_M_S)
"""A 20 s triangle: 0 -> 12 m/s -> 0 (a tiny cycle for fast tests)."""

LAP_KW = {"chassis": "point", "track": "random:5:400", "objective": "charge_sustaining"}
CYCLE_KW = {"cycle": SHORT_CYCLE, "preview_s": 3.0}
SMALL_HP = {
    "ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 2},
    "sac": {"learning_starts": 16, "batch_size": 16, "buffer_size": 1000},
}


def _train(tmp_path, env_id, algo, seed=0, n_envs=None, name=None):
    kw = LAP_KW if env_id == "HEVLap-v0" else CYCLE_KW
    n = n_envs or (1 if env_id == "HEVLap-v0" else 2)
    return train(env_id, algo, timesteps=64, n_envs=n, seed=seed, out=tmp_path, env_kwargs=kw,
                 eval_freq=0, progress=False, name=name, hyperparameters=SMALL_HP[algo])


@pytest.mark.parametrize("env_id", ["HEVLap-v0", "HEVCycle-v0"])
@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_64_step_smoke_training_writes_model_and_card(tmp_path, env_id, algo):
    card = _train(tmp_path, env_id, algo)
    name = card["name"]
    assert (tmp_path / f"{name}.zip").is_file()
    on_disk = json.loads((tmp_path / f"{name}.json").read_text())
    for key in ("env_id", "env_kwargs", "algorithm", "hyperparameters", "timesteps", "seed",
                "training_wall_time_s", "evaluation", "vec_normalize", "versions"):
        assert key in on_disk, key
    assert on_disk["env_id"] == env_id and on_disk["algorithm"] == algo.upper()
    assert on_disk["timesteps"] >= 64
    n_obs = len(on_disk["obs_names"])
    assert len(on_disk["vec_normalize"]["obs_mean"]) == n_obs
    assert on_disk["evaluation"]["aecms"]["soc_corrected_fuel_L_per_100km"] > 0
    # the saved model + card load and drive the env it was trained on
    env = gym.make(env_id, control="split", **(LAP_KW if env_id == "HEVLap-v0" else CYCLE_KW))
    policy = load_model(tmp_path / f"{name}.zip", env)
    assert isinstance(policy, NormalizedPolicy)
    row, _ = run_episode(env, policy, seed=0)
    assert row["distance_m"] > 0


@pytest.mark.parametrize(("env_id", "algo"), [("HEVCycle-v0", "ppo"), ("HEVLap-v0", "sac")])
def test_same_seed_gives_identical_parameters(tmp_path, env_id, algo):
    import torch

    params = []
    for run in ("a", "b"):
        card = _train(tmp_path / run, env_id, algo, seed=3)
        model = load_model(tmp_path / run / f"{card['name']}.zip").model
        params.append({k: v.clone() for k, v in model.policy.state_dict().items()})
        stats = card["vec_normalize"]["obs_mean"]
        params[-1]["_obs_mean"] = torch.tensor(stats)
    assert params[0].keys() == params[1].keys()
    for k in params[0]:
        assert torch.equal(params[0][k], params[1][k]), k
    if env_id != "HEVCycle-v0":
        return
    other = _train(tmp_path / "c", env_id, algo, seed=4)
    model = load_model(tmp_path / "c" / f"{other['name']}.zip").model
    diff = [not torch.equal(v, params[0][k]) for k, v in model.policy.state_dict().items()]
    assert any(diff)


def test_batched_adapter_matches_the_vector_env_and_hands_terminal_obs():
    n = 3
    ref = HEVCycleVectorEnv(num_envs=n, autoreset_mode="SameStep", **CYCLE_KW)
    adapter = BatchedVecEnv(HEVCycleVectorEnv(num_envs=n, autoreset_mode="SameStep", **CYCLE_KW))
    o_ref, _ = ref.reset(seed=0)
    adapter.seed(0)
    o = adapter.reset()
    np.testing.assert_array_equal(o, o_ref)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(25):
        a = rng.uniform(-1, 1, (n, 1)).astype(np.float32)
        o_ref, r_ref, term, trunc, info = ref.step(a)
        o, r, dones, infos = adapter.step(a)
        np.testing.assert_array_equal(o, o_ref)
        np.testing.assert_allclose(r, r_ref.astype(np.float32))
        np.testing.assert_array_equal(dones, term | trunc)
        assert len(infos) == n
        for i in np.flatnonzero(dones):
            ended += 1
            np.testing.assert_array_equal(infos[i]["terminal_observation"], info["final_obs"][i])
            assert infos[i]["TimeLimit.truncated"] is False
    assert ended == n  # every car finished the 20 s cycle once


def test_normalized_policy_applies_the_card_statistics():
    class Echo:
        observation_space = action_space = None

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return obs, state

    stats = {"obs_mean": [1.0, -2.0], "obs_var": [4.0, 0.25], "clip_obs": 1.5, "epsilon": 0.0}
    out, _ = NormalizedPolicy(Echo(), stats).predict(np.array([3.0, 10.0]))
    np.testing.assert_allclose(out, [1.0, 1.5])  # (3-1)/2 = 1; (10+2)/0.5 = 24 -> clip 1.5
    out, _ = NormalizedPolicy(Echo(), None).predict(np.array([3.0, 10.0]))
    np.testing.assert_allclose(out, [3.0, 10.0])


def test_load_model_errors_name_the_file(tmp_path):
    with pytest.raises(ValueError, match="missing.zip"):
        load_model(tmp_path / "missing.zip")
    junk = tmp_path / "junk.zip"
    junk.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="junk.zip"):
        load_model(junk)
    card = _train(tmp_path, "HEVCycle-v0", "ppo", name="tiny")
    wrong = gym.make("HEVCycle-v0", cycle=SHORT_CYCLE, preview_s=0.0)
    # the card names the entries the model reads: the env lacks the preview's
    with pytest.raises(ValueError, match=r"tiny\.zip: the model reads .*target_speed_m_s_in_1s"
                                         r".*which the env does not observe"):
        load_model(tmp_path / f"{card['name']}.zip", wrong)
    (tmp_path / "tiny.json").unlink()  # without a card, the shapes must match
    with pytest.raises(ValueError, match=r"tiny\.zip.*observation shape"):
        load_model(tmp_path / f"{card['name']}.zip", wrong)


def test_evaluate_policy_seeds_mean_std_and_training_seed_spread():
    def make():
        return gym.make("HEVCycle-v0", control="split", **CYCLE_KW)

    env = make()
    row = evaluate_policy_seeds(make, AECMSPolicy(env), [0, 1])
    single, _ = run_episode(make(), AECMSPolicy(make()), seed=0)
    assert row["n_seeds"] == 2
    assert row["completed"] is True
    # the env is deterministic whatever the seed: the spread over evaluation seeds is 0
    # (up to rounding: the std of identical floats need not be exactly 0)
    for key in ("soc_corrected_fuel_L_per_100km", "fuel_g", "FO", "soc_end"):
        assert abs(row[f"{key}_std"]) <= 1e-9 * max(abs(row[key]), 1.0), key
    assert row["soc_corrected_fuel_L_per_100km"] == pytest.approx(
        single["soc_corrected_fuel_L_per_100km"], rel=1e-12)

    class Constant:
        def __init__(self, u):
            self.u = u

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.array([self.u], dtype=np.float32), state

    two = evaluate_policy_seeds(make, [Constant(0.0), Constant(1.0)], [0])
    assert two["n_policies"] == 2 and two["n_seeds"] == 1
    a, b = two["per_policy"]
    assert a != b
    assert two["soc_corrected_fuel_L_per_100km"] == pytest.approx(0.5 * (a + b))
    assert two["soc_corrected_fuel_L_per_100km_std_over_policies"] == pytest.approx(abs(a - b) / 2)
    with pytest.raises(ValueError, match="seed"):
        evaluate_policy_seeds(make, Constant(0.0), [])


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--env", "HEVFoo-v0", "--algo", "ppo"], "unknown env 'HEVFoo-v0'"),
        (["--env", "HEVLap-v0", "--algo", "dqn"], "unknown algorithm 'dqn'"),
        (["--env", "HEVLap-v0", "--algo", "ppo", "--timesteps", "0"], "--timesteps=0"),
        (["--env", "HEVLap-v0", "--algo", "ppo", "--timesteps", "-5"], "--timesteps=-5"),
        (["--env", "HEVLap-v0", "--algo", "ppo", "--n-envs", "0"], "--n-envs=0"),
        (["--env", "HEVLap-v0", "--algo", "ppo", "--env-kwargs", "trak=reference"],
         "did you mean 'track'"),
        (["--env", "HEVCycle-v0", "--algo", "sac", "--env-kwargs", "cycle"], "not key=value"),
        (["--env", "HEVLap-v0", "--algo", "ppo", "--timesteps", "many"], "invalid int value"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(capsys, argv, needle):
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own errors (types, missing options)
        code = e.code
    err = capsys.readouterr().err
    assert code == 2
    assert needle in err
    assert len(err.strip().splitlines()) == 1, err


def test_env_kwargs_are_parsed_as_literals():
    kw = parse_env_kwargs("HEVLap-v0", ["laps=2", "alpha=0.5", "track=random:7", "max_time_s=None"])
    assert kw == {"laps": 2, "alpha": 0.5, "track": "random:7", "max_time_s": None}
    with pytest.raises(TrainingError, match="preview_s"):
        parse_env_kwargs("HEVLap-v0", ["preview_s=5"])


def test_staggered_adapter_spreads_the_cars_over_the_cycle():
    n = 4
    venv = HEVCycleVectorEnv(num_envs=n, autoreset_mode="SameStep", **CYCLE_KW)
    adapter = BatchedVecEnv(venv, stagger=True)
    adapter.reset()
    first_end = np.full(n, -1)
    for k in range(1, 41):
        _, _, dones, infos = adapter.step(np.zeros((n, 1), dtype=np.float32))
        for i in np.flatnonzero(dones):
            if first_end[i] < 0:
                first_end[i] = k
                assert "terminal_observation" in infos[i]
                assert infos[i]["TimeLimit.truncated"] is bool(i < n - 1)
    np.testing.assert_array_equal(first_end, [5, 10, 15, 20])  # (i+1)/4 of 20 steps
    t = venv.batch.state["t_s"]
    assert len(set(np.round(t, 6))) == n  # the cars stay spread over the cycle


def test_soc_potential_shaping_leaves_the_undiscounted_return_unchanged():
    from hev_gym.agents.training import SOCPotentialShaping, soc_potential_weight_g

    env = gym.make("HEVCycle-v0", **CYCLE_KW)
    names = env.unwrapped.obs_names
    k = soc_potential_weight_g(env)
    assert k == pytest.approx(10.0 * env.unwrapped.design.battery.energy_J / 43.0e6 * 1000, rel=0.05)
    n = 2

    def adapter():
        return BatchedVecEnv(HEVCycleVectorEnv(num_envs=n, autoreset_mode="SameStep", **CYCLE_KW))

    plain = adapter()
    shaped = SOCPotentialShaping(adapter(), names.index("soc"), 0.6, k, gamma=1.0)
    plain.reset()
    shaped.reset()
    a = np.array([[-1.0], [1.0]], dtype=np.float32)  # one car charges, one drains
    tot_plain = np.zeros(n)
    tot_shaped = np.zeros(n)
    step_diff = 0.0
    for _ in range(20):
        _, r0, d0, _ = plain.step(a)
        _, r1, d1, _ = shaped.step(a)
        tot_plain += r0
        tot_shaped += r1
        step_diff = max(step_diff, float(np.max(np.abs(r1 - r0))))
    assert np.all(d0) and np.all(d1)  # the 20 s cycle ended in the last step
    np.testing.assert_allclose(tot_shaped, tot_plain, rtol=1e-5, atol=1e-3)
    assert step_diff > 1e-3  # it does change the per-step rewards


def test_an_action_scale_is_folded_into_the_saved_policy(tmp_path):
    """``action_scale=k``: the env gets clip(k·a); the saved PPO has k folded into its mean
    layer and σ, so the loaded model acts as the scaled policy the training evaluated (the
    card's evaluation is reproduced by plain loading), and the live folding is exact."""
    from hev_gym.agents.training import fold_action_scale
    from stable_baselines3 import PPO

    card = train("HEVCycle-v0", "ppo", timesteps=64, n_envs=2, seed=0, out=tmp_path,
                 env_kwargs=CYCLE_KW, progress=False, name="scaled", hyperparameters=SMALL_HP["ppo"],
                 action_scale=2.0)
    assert card["action_scale"] == {"k": 2.0, "folded_into_policy": True}
    env = gym.make("HEVCycle-v0", control="split", **CYCLE_KW)
    row, _ = run_episode(env, load_model(tmp_path / "scaled.zip", env), seed=0)
    assert row["return"] == pytest.approx(card["evaluation"]["policy"]["return"], rel=1e-9)
    model = PPO.load(str(tmp_path / "scaled.zip"), device="cpu")
    obs = np.random.default_rng(0).uniform(-2, 2, size=(64, env.observation_space.shape[0]))
    obs = obs.astype(np.float32)

    def mean_action(m):
        dist = m.policy.get_distribution(m.policy.obs_to_tensor(obs)[0]).distribution
        return dist.mean.detach().numpy(), dist.stddev.detach().numpy()

    mean, std = mean_action(model)
    fold_action_scale(model, 3.0)
    mean3, std3 = mean_action(model)
    assert np.allclose(mean3, 3.0 * mean, rtol=1e-5, atol=1e-6)
    assert np.allclose(std3, 3.0 * std, rtol=1e-5)
    folded, _ = model.predict(obs, deterministic=True)
    assert np.allclose(folded, np.clip(3.0 * mean, -1.0, 1.0), atol=1e-5)
    with pytest.raises(TrainingError, match="needs --algo ppo"):
        train("HEVCycle-v0", "sac", timesteps=64, out=tmp_path, env_kwargs=CYCLE_KW, action_scale=2.0)
    with pytest.raises(TrainingError, match="must be a finite number >= 1"):
        train("HEVCycle-v0", "ppo", timesteps=64, out=tmp_path, env_kwargs=CYCLE_KW, action_scale=0.5)


@pytest.mark.parametrize("fade,plan", [(False, 0.0), (True, 0.0), (False, 40.0)])
def test_the_endurance_shaping_values_the_charge_above_the_floor(fade, plan):
    """On the endurance stint the potential is k·(SOC − floor) (× (1 − p) with ``fade``;
    − w·(SOC − plan(p))² with a plan price K, w = K·E/(2·LHV)), k the charge priced at S
    less the task's 2.5: each step pays k·ΔSOC more, and a finished stint hands the charge
    left back (Φ = 0 after it), so the undiscounted return is unchanged up to −Φ(s₀)."""
    from hev_gym.agents.training import SOCPotentialShaping, margin_potential_weight_g
    from stable_baselines3.common.vec_env import DummyVecEnv

    kw = {"chassis": "point", "track": "random:5:400", "laps": 1}
    env = gym.make("HEVLap-v0", **kw)
    u = env.unwrapped
    k = margin_potential_weight_g(env, 3.5)
    assert k == pytest.approx(1.0 * u.design.battery.energy_J / 43.0e6 * 1000, rel=0.05)
    soc_i = u.obs_names.index("soc")
    plain = DummyVecEnv([lambda: gym.make("HEVLap-v0", **kw)])
    p_i = u.obs_names.index("lap_progress") if fade or plan else None
    w = 0.5 * plan * k  # k is 1.0 × E/LHV here
    shaped = SOCPotentialShaping(DummyVecEnv([lambda: gym.make("HEVLap-v0", **kw)]), soc_i,
                                 u.soc_init, k, gamma=1.0, floor=u.soc_floor, progress_index=p_i,
                                 plan_weight_g=w, plan_end_margin=0.005)
    obs0 = plain.reset()
    shaped.reset()
    a = np.array([[1.0]], dtype=np.float32)  # pure electric: the charge falls
    tot = np.zeros(2)
    first = None
    for _ in range(5000):
        _, r0, d0, _ = plain.step(a)
        _, r1, d1, _ = shaped.step(a)
        tot += (r0[0], r1[0])
        if first is None:
            first = r1[0] - r0[0]
        if d0[0]:
            break
    assert d0[0] and d1[0]
    assert first < 0.0  # discharging is dearer in training than the task's price
    phi0 = k * (obs0[0, soc_i] - u.soc_floor) * (1.0 - obs0[0, p_i] if fade else 1.0)
    if plan:  # at the start the SOC is on the plan (p = 0): the square adds nothing
        assert obs0[0, p_i] == pytest.approx(0.0, abs=1e-6)
    assert phi0 > 0.0
    assert tot[1] == pytest.approx(tot[0] - phi0, abs=1e-2)


def test_lap_training_tracks_go_one_per_sub_env(tmp_path):
    from hev_gym.agents.training import make_training_vec_env, parse_tracks

    assert parse_tracks("reference, random:3-5") == ["reference", "random:3", "random:4",
                                                     "random:5"]
    with pytest.raises(TrainingError, match="random:5-3"):
        parse_tracks("random:5-3")
    venv = make_training_vec_env("HEVLap-v0", {"chassis": "point"}, 3, 0,
                                 tracks=["random:1:300", "random:2:300"])
    assert type(venv).__name__ == "DummyVecEnv"
    names = [e.unwrapped.track.name for e in venv.envs]
    assert names[0] == names[2] != names[1]
    card = train("HEVLap-v0", "ppo", timesteps=64, n_envs=2, seed=0, out=tmp_path,
                 env_kwargs={**LAP_KW, "objective": "endurance", "laps": 1}, progress=False,
                 hyperparameters=SMALL_HP["ppo"], soc_shaping=True, shaping_price=3.5,
                 tracks=["random:1:300", "random:2:300"])
    assert card["training_tracks"] == ["random:1:300", "random:2:300"]
    assert card["reward"]["soc_potential_shaping"]["price_s"] == 3.5  # stored as given
    with pytest.raises(TrainingError, match="shaping-price"):
        train("HEVLap-v0", "ppo", timesteps=64, out=tmp_path, progress=False,
              env_kwargs={**LAP_KW, "objective": "endurance"}, soc_shaping=True)
    with pytest.raises(TrainingError, match="--tracks 'nowhere'"):
        train("HEVLap-v0", "ppo", timesteps=64, out=tmp_path, progress=False,
              env_kwargs=LAP_KW, tracks=["nowhere"])


def test_a_model_trained_without_a_term_loads_and_reads_the_rest_by_name(tmp_path):
    """``drop_obs``: the agent never sees the term, the card lists what it does see, and
    ``load_model`` takes those entries from the full env's observation by name."""
    card = train("HEVCycle-v0", "ppo", timesteps=64, n_envs=2, seed=0, out=tmp_path,
                 env_kwargs=CYCLE_KW, progress=False, name="nopedal",
                 hyperparameters=SMALL_HP["ppo"], drop_obs=["follower_pedal"])
    env = gym.make("HEVCycle-v0", **CYCLE_KW)
    names = list(env.unwrapped.obs_names)
    assert card["dropped_obs"] == ["follower_pedal"]
    assert card["obs_names"] == [n for n in names if n != "follower_pedal"]
    assert not (tmp_path / "nopedal_vecnormalize.pkl").exists()
    policy = load_model(tmp_path / "nopedal.zip", env)
    assert list(policy.obs_index) == [names.index(n) for n in card["obs_names"]]
    obs, _ = env.reset(seed=0)
    moved = obs.copy()
    moved[names.index("follower_pedal")] += 5.0  # a term it does not read changes nothing
    np.testing.assert_array_equal(policy.predict(obs)[0], policy.predict(moved)[0])
    row, _ = run_episode(env, policy, seed=0)
    assert row["distance_m"] > 0
    with pytest.raises(TrainingError, match="'pedal'"):
        train("HEVCycle-v0", "ppo", timesteps=64, n_envs=2, out=tmp_path, progress=False,
              env_kwargs=CYCLE_KW, drop_obs=["pedal"])
    card["obs_names"] = [*card["obs_names"], "no_such_term"]
    (tmp_path / "nopedal.json").write_text(json.dumps(card))
    with pytest.raises(ValueError, match="no_such_term"):
        load_model(tmp_path / "nopedal.zip", env)


def test_an_equivalence_model_drives_a_split_env_through_the_ecms(tmp_path):
    """A model trained in HEVLap-v0's ``equivalence`` control loads for a ``split`` env (as
    ``hev-gym compare`` builds it) as an EquivalencePolicy: its s through the env's ECMS
    gives the episode of the equivalence env (bit-identity is the point: the same split)."""
    from hev_gym.agents.sb3 import EquivalencePolicy

    card = train("HEVLap-v0", "ppo", timesteps=64, n_envs=2, seed=0, out=tmp_path,
                 env_kwargs=LAP_KW, progress=False, hyperparameters=SMALL_HP["ppo"],
                 control="equivalence")
    assert card["env_kwargs"]["control"] == "equivalence"
    assert card["evaluation"]["aecms"]["completed"]  # A-ECMS ran on the split env
    path = tmp_path / "lap_equivalence_ppo.zip"
    rows = {}
    for control in ("equivalence", "split"):
        env = gym.make("HEVLap-v0", control=control, **LAP_KW)
        policy = load_model(path, env)
        assert isinstance(policy, EquivalencePolicy) == (control == "split")
        rows[control], _ = run_episode(env, policy, seed=0)
    assert rows["split"]["return"] == rows["equivalence"]["return"]
    assert rows["split"]["soc_end"] == rows["equivalence"]["soc_end"]
    with pytest.raises(ValueError, match="equivalence control drives an HEVLap-v0"):
        load_model(path, gym.make("HEVLap-v0", control="driver", **LAP_KW))


@pytest.mark.parametrize("head", ["grid", "mean"])
def test_dagger_distils_a_teacher_into_a_split_policy(tmp_path, head, capsys):
    """``hev_gym.agents.distil``: the student, a split-control PPO policy (either head),
    reproduces its teacher's splits (an equivalence-control model through the ECMS) on the
    states the teacher visits, and loads like any trained model."""
    from hev_gym.agents.distil import _stints, distil
    from hev_gym.agents.sb3 import GridSplitPolicy, read_card, vecnormalize_path

    train("HEVLap-v0", "ppo", timesteps=64, n_envs=2, seed=0, out=tmp_path / "t",
          env_kwargs=LAP_KW, progress=False, hyperparameters=SMALL_HP["ppo"],
          control="equivalence", name="teacher")
    teacher = tmp_path / "t" / "teacher.zip"
    tracks = ["random:5:400", "random:6:400"]
    card = distil(teacher, tracks=tracks, env_kwargs=LAP_KW, out=tmp_path, name="student",
                  iterations=2, gradient_steps=400, progress=False, head=head)
    assert card["distillation"]["iterations"] == 2
    assert card["distillation"]["head"] == head
    assert card["env_kwargs"]["control"] == "split"
    assert card["training_wall_time_s"] > read_card(teacher)["training_wall_time_s"]
    assert vecnormalize_path(tmp_path / "student.zip").is_file()
    envs = [gym.make("HEVLap-v0", **{**LAP_KW, "track": t}) for t in tracks]
    teachers = [load_model(teacher, e) for e in envs]
    student = load_model(tmp_path / "student.zip", envs[0])
    assert isinstance(student, NormalizedPolicy)
    assert isinstance(student.model.policy, GridSplitPolicy) == (head == "grid")
    x, u_teacher = _stints(envs, teachers, lambda o, u_t: u_t)
    u_student = np.clip(student.model.predict(student.normalize(x), deterministic=True)[0][:, 0],
                        -1, 1)
    assert np.mean((u_student - u_teacher) ** 2) < 0.25 * np.var(u_teacher)
    with pytest.raises(TrainingError, match="no model with a card"):
        distil(tmp_path / "nothing.zip", tracks=tracks, env_kwargs=LAP_KW, out=tmp_path)
    with pytest.raises(TrainingError, match="head='argmax'; choose one of"):
        distil(teacher, tracks=tracks, env_kwargs=LAP_KW, out=tmp_path, head="argmax")
    assert main(["--env", "HEVLap-v0", "--algo", "ppo", "--distil", str(teacher)]) == 2
    capsys.readouterr()
    assert main(["--env", "HEVLap-v0", "--algo", "ppo", "--distil", str(teacher), "--tracks",
                 "reference", "--distil-net-arch", "0,8"]) == 2
    assert "--distil-net-arch '0,8': give comma-separated layer widths" in capsys.readouterr().err


def test_the_grid_split_policy_is_an_sb3_policy_whose_mean_follows_its_softmax(tmp_path):
    """``GridSplitPolicy``: the deterministic action is the expected split under
    softmax(logits / temperature), inside the grid's range; PPO trains it, and plain
    ``PPO.load`` restores it with its grid and temperature; bad arguments raise."""
    import torch
    from hev_gym.agents.sb3 import GridSplitPolicy
    from stable_baselines3 import PPO

    env = gym.make("HEVLap-v0", **LAP_KW)
    grid = [-1.0, -0.5, 0.0, 0.5, 1.0]
    model = PPO(GridSplitPolicy, env, seed=0, device="cpu", n_steps=32, batch_size=32,
                n_epochs=2, policy_kwargs={"split_grid": grid, "temperature": 0.5,
                                           "net_arch": [16, 16]})
    model.learn(64)
    pol = model.policy
    obs = np.stack([env.reset(seed=k)[0] for k in range(4)])
    x = torch.as_tensor(obs)
    with torch.no_grad():
        logits = pol.action_net.logits(pol.mlp_extractor.forward_actor(pol.extract_features(x)))
    mean = (torch.softmax(logits / 0.5, dim=-1) @ torch.as_tensor(grid)).numpy()
    action = model.predict(obs, deterministic=True)[0][:, 0]
    np.testing.assert_allclose(action, np.clip(mean, -1, 1), rtol=1e-5, atol=1e-6)
    assert np.all((action >= -1.0) & (action <= 1.0))
    model.save(tmp_path / "grid.zip")
    loaded = PPO.load(tmp_path / "grid.zip", device="cpu")
    assert isinstance(loaded.policy, GridSplitPolicy)
    assert loaded.policy.split_grid == grid
    assert loaded.policy.temperature == 0.5  # a stored constructor argument, not a derived float
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0][:, 0], action,
                               rtol=1e-6)
    for bad, match in (({"split_grid": [0.0]}, "give two or more splits"),
                       ({"split_grid": grid, "temperature": 0.0}, "temperature=0.0 must be > 0")):
        with pytest.raises(ValueError, match=match):
            PPO(GridSplitPolicy, env, device="cpu", policy_kwargs=bad)
