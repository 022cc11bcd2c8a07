"""One policy interface and one registry (SPEC §4, §11): every baseline reads only what the
env offers publicly, and ``make_policy(name, env)`` builds every policy for every caller."""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hev_gym.agents import registry
from hev_gym.agents.aecms import AECMSPolicy
from hev_gym.agents.constant import ConstantSplitPolicy
from hev_gym.agents.dp import DPPolicy
from hev_gym.agents.ecms import ECMSPolicy
from hev_gym.agents.registry import check_policy_name, make_policy, policy_names, register_policy
from hev_gym.agents.rule_based import RuleBasedPolicy

import hev_gym  # noqa: F401 - registers the env ids
from hev_gym.envs.evaluate import run_episode
from hev_gym.envs.vector import HEVCycleVectorEnv

ROOT = Path(__file__).resolve().parents[2]

PUBLIC = frozenset({
    # the controller's interface of HEVLap-v0 and HEVCycle-v0 (and the vector env)
    "env_id", "control", "objective", "vehicle", "design", "dt", "soc_init", "soc_floor",
    "kwargs", "split_inputs", "driver_pedal", "aecms_split", "t_s",
    # Gymnasium's own public attributes
    "action_space", "observation_space", "num_envs",
})
"""What a policy may read of ``env.unwrapped``."""


class PrivateRead(Exception):
    """A policy read something outside the public interface (deliberately not an
    AttributeError, so that ``hasattr``/``getattr(..., default)`` cannot swallow it)."""


class PublicOnly:
    """``env.unwrapped`` behind a screen that lets through only :data:`PUBLIC`."""

    def __init__(self, env):
        object.__setattr__(self, "_inner", env.unwrapped)

    def __getattribute__(self, name):
        if name.startswith("__") and name.endswith("__"):
            return object.__getattribute__(self, name)
        if name == "unwrapped":
            return self
        if name not in PUBLIC:
            raise PrivateRead(f"a policy read env.{name}, which is not in the public interface")
        return getattr(object.__getattribute__(self, "_inner"), name)

    def __setattr__(self, name, value):
        raise PrivateRead(f"a policy wrote env.{name}")


T_S = np.arange(0.0, 61.0)
SHORT = (T_S, np.interp(T_S, [0, 5, 25, 45, 60], [0, 0, 14, 14, 0]))
"""A 60 s cycle: launch to 50 km/h, cruise, stop."""
DP_OPTIONS = {"cycle": dict(soc_points=51, split_points=11, soc_window=(0.59, 0.61), refine=0,
                            progress=False),
              "lap": dict(soc_points=201, split_points=11)}

ENVS = {
    "lap_split": ("HEVLap-v0", dict(chassis="point", objective="thesis", control="split")),
    "lap_full": ("HEVLap-v0", dict(chassis="point", objective="thesis", control="full")),
    "stint_split": ("HEVLap-v0", dict(chassis="point", control="split", laps=1)),
    "cycle_split": ("HEVCycle-v0", dict(cycle=SHORT, control="split")),
    "cycle_full": ("HEVCycle-v0", dict(cycle=SHORT, control="full")),
}
CASES = [(e, p) for e in ENVS for p in ("aecms", "ecms", "rule", "const:0.3", "dp")
         if not (p in ("const:0.3", "dp") and ENVS[e][1]["control"] == "full")]


def _options(name: str, env_id: str) -> dict:
    if name != "dp":
        return {}
    return DP_OPTIONS["cycle" if env_id == "HEVCycle-v0" else "lap"]


def _actions(env, policy, steps: int = 40) -> np.ndarray:
    obs, _ = env.reset(seed=0)
    out = []
    for _ in range(steps):
        a, _ = policy.predict(obs)
        out.append(np.array(a, dtype=np.float64))
        obs, _, term, trunc, _ = env.step(a)
        if np.any(term) or np.any(trunc):
            break
    return np.array(out)


@pytest.mark.parametrize("env_name,name", CASES)
def test_each_baseline_acts_the_same_through_the_public_interface_only(env_name, name):
    env_id, kw = ENVS[env_name]
    plain, screened = gym.make(env_id, **kw), gym.make(env_id, **kw)
    options = _options(name, env_id)
    a = _actions(plain, make_policy(name, plain, **options))
    b = _actions(screened, make_policy(name, PublicOnly(screened), **options))
    assert a.shape[0] == 40
    np.testing.assert_array_equal(a, b)  # bit for bit


@pytest.mark.parametrize("control,name", [("split", "aecms"), ("full", "aecms"), ("split", "const:0.3")])
def test_the_vector_baselines_act_the_same_through_the_public_interface_only(control, name):
    plain = HEVCycleVectorEnv(3, cycle=SHORT, control=control)
    screened = HEVCycleVectorEnv(3, cycle=SHORT, control=control)
    a = _actions(plain, make_policy(name, plain), steps=20)
    b = _actions(screened, make_policy(name, PublicOnly(screened)), steps=20)
    assert a.shape[1:] == plain.action_space.shape
    np.testing.assert_array_equal(a, b)


class _Peeking:
    """A deliberately bad policy: it reads the powertrain's state."""

    def __init__(self, env):
        self.env = env.unwrapped

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.array([self.env.powertrain.state.soc - 0.6], dtype=np.float32), state


def test_the_screen_catches_a_policy_that_reads_a_private_attribute():
    env = gym.make("HEVLap-v0", chassis="point", objective="thesis")
    obs, _ = env.reset(seed=0)
    _Peeking(env).predict(obs)  # fine on the plain env
    with pytest.raises(PrivateRead, match="powertrain"):
        _Peeking(PublicOnly(env)).predict(obs)
    screened = PublicOnly(env)
    for guess in (lambda: hasattr(screened, "batch"), lambda: getattr(screened, "_lap", None),
                  lambda: screened.pedal):
        with pytest.raises(PrivateRead):
            guess()


def test_make_policy_builds_every_registered_name():
    lap = gym.make("HEVLap-v0", chassis="point", objective="thesis")
    cycle = gym.make("HEVCycle-v0", cycle=SHORT)
    expected = {"aecms": AECMSPolicy, "ecms": ECMSPolicy, "rule": RuleBasedPolicy,
                "dp": DPPolicy, "const:U": ConstantSplitPolicy}
    assert set(expected) <= set(policy_names())
    assert policy_names()[:5] == ("aecms", "ecms", "rule", "dp", "const:U")
    for env in (lap, cycle):
        for name, cls in expected.items():
            member = "const:0.3" if name == "const:U" else name
            pol = make_policy(member, env, **_options(name, env.unwrapped.env_id))
            assert isinstance(pol, cls) and callable(pol.predict), name
    # exact: each option is stored as given (bit-identity is the point)
    assert make_policy("ecms", cycle).s == 2.5  # exact: the CLI's default, stored as given
    assert make_policy("ecms", cycle, s=3.0).s == 3.0  # exact: stored as given
    assert make_policy("const:-0.5", cycle).u == -0.5  # exact: parsed from the name
    assert make_policy("rule", cycle, soc_low=0.4).soc_low == 0.4  # exact: stored as given
    for name in ("aecms", "ecms", "rule", "dp", "const:0", "anything.zip"):
        assert check_policy_name(name) == name  # names only, no env, nothing built


def test_dp_replays_a_given_result_and_refuses_solver_options_with_it():
    env = gym.make("HEVCycle-v0", cycle=SHORT)
    solved = make_policy("dp", env, **DP_OPTIONS["cycle"])
    again = make_policy("dp", env, result=solved.result)
    assert again.result is solved.result
    np.testing.assert_array_equal(_actions(env, solved, 20), _actions(env, again, 20))
    with pytest.raises(ValueError, match="soc_points"):
        make_policy("dp", env, result=solved.result, soc_points=11)


def test_a_saved_model_loads_through_the_registry():
    env = gym.make("HEVCycle-v0", cycle=SHORT)
    pol = make_policy(str(ROOT / "agents" / "pretrained" / "cycle_split_ppo.zip"), env)
    obs, _ = env.reset(seed=0)
    a, _ = pol.predict(obs)
    assert np.shape(a) == env.action_space.shape
    with pytest.raises(ValueError, match="not found"):
        make_policy("no_such_model.zip", env)
    with pytest.raises(ValueError, match="no options"):
        make_policy(str(ROOT / "agents" / "pretrained" / "cycle_split_ppo.zip"), env, s=2.0)


@pytest.mark.parametrize("bad,nearest", [("aecm", "aecms"), ("rules", "rule"), ("greedy", None)])
def test_an_unknown_name_is_named_with_the_allowed_and_the_nearest(bad, nearest):
    env = gym.make("HEVCycle-v0", cycle=SHORT)
    for call in (lambda: make_policy(bad, env), lambda: check_policy_name(bad)):
        with pytest.raises(ValueError) as e:
            call()
        msg = str(e.value)
        assert repr(bad) in msg and ".zip" in msg and "\n" not in msg
        assert all(n in msg for n in policy_names())
        assert (f"did you mean {nearest!r}" in msg) if nearest else "did you mean" not in msg


def test_a_constant_out_of_range_names_its_value():
    for bad, fragment in (("const:2", "out of range"), ("const:x", "not a number")):
        with pytest.raises(ValueError, match=fragment):
            check_policy_name(bad)


@pytest.fixture
def own_registry(monkeypatch):
    """A copy of the registry that the test may add to."""
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))


def test_register_policy_refuses_duplicates_and_odd_names(own_registry):
    with pytest.raises(ValueError, match="already registered"):
        register_policy("aecms", AECMSPolicy, "again")
    for bad in ("", "two words", "model.zip", "a:b:c", ":x", "x:"):
        with pytest.raises(ValueError, match="policy name"):
            register_policy(bad, AECMSPolicy, "odd")


BASELINE_MODULE = '''
"""A baseline for the test: all electric above SOC_init, half electric below."""

import numpy as np


class HalfSplitPolicy:
    def __init__(self, env, high=1.0, low=0.5):
        self.env = env.unwrapped
        self.high, self.low = high, low

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        soc = self.env.split_inputs()["soc"]
        u = self.high if soc > self.env.soc_init else self.low
        return np.array([u], dtype=np.float32), state
'''


def test_adding_a_baseline_is_one_file_and_one_line(own_registry, tmp_path, monkeypatch):
    """The recipe of :mod:`hev_gym.agents.registry`: a module with the policy class, then one
    ``register_policy`` line; every caller (here ``compare`` and ``run_episode``) runs it."""
    from hev_gym.analysis.compare import compare

    (tmp_path / "my_baseline.py").write_text(textwrap.dedent(BASELINE_MODULE))
    monkeypatch.syspath_prepend(str(tmp_path))

    register_policy("half", "my_baseline:HalfSplitPolicy", "electric above SOC_init, else u = 0.5")

    assert "half" in policy_names()
    assert registry.policy_doc("half").startswith("electric above")
    rows = compare("thesis_neutral", cycle=SHORT, policies=("half", "const:0.5"))
    assert [r["policy"] for r in rows] == ["half", "const:0.5"]
    half, const = rows
    assert half["completed"] and half["fuel_g"] > 0.0
    # at or below SOC_init the new baseline splits like const:0.5, and on this cycle the SOC
    # never climbs above SOC_init, so the two rows are the same run
    assert half["soc_end"] < half["soc_start"]
    assert (half["fuel_g"], half["soc_end"]) == (const["fuel_g"], const["soc_end"])
    env = gym.make("HEVCycle-v0", cycle=SHORT)
    row, _ = run_episode(env, make_policy("half", env, low=0.0), seed=0)
    assert row["completed"]


BASELINE_CLASSES = ("AECMSPolicy", "ECMSPolicy", "RuleBasedPolicy", "ConstantSplitPolicy", "DPPolicy")


def _class_constructions(source: str) -> list[tuple[int, str]]:
    """Return (line, class) of every call that builds a baseline class directly."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
            if name in BASELINE_CLASSES:
                out.append((node.lineno, name))
    return out


def test_only_the_registry_builds_a_baseline_by_class():
    assert _class_constructions("p = AECMSPolicy(env)\nq = agents.DPPolicy(env, r)\n") == [
        (1, "AECMSPolicy"), (2, "DPPolicy")]  # the scan finds what it looks for
    files = [*sorted((ROOT / "hev_gym").rglob("*.py")), ROOT / "train.py",
             *sorted((ROOT / "benchmarks").glob("*.py"))]
    assert len(files) > 40
    offenders = [f"{p.relative_to(ROOT)}:{line}: {cls}("
                 for p in files for line, cls in _class_constructions(p.read_text())]
    assert not offenders, "build baselines with hev_gym.agents.registry.make_policy: " + ", ".join(offenders)


def test_importing_a_baseline_or_the_registry_loads_no_sb3_or_torch():
    code = ("import sys, hev_gym.agents.aecms, hev_gym.agents.registry, hev_gym.agents as a; "
            "a.make_policy, a.AECMSPolicy, a.ECMSPolicy, a.RuleBasedPolicy, a.ConstantSplitPolicy; "
            "print(sorted(m for m in ('stable_baselines3', 'torch') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    import hev_gym.agents as agents

    assert agents.make_policy is make_policy and agents.DPPolicy is DPPolicy
    assert set(agents.__all__) <= set(dir(agents))
    with pytest.raises(AttributeError, match="no attribute"):
        _ = agents.NoSuchPolicy


def test_every_caller_lists_registered_names():
    from hev_gym.analysis import compare as compare_module
    from hev_gym.apps import cli
    from hev_gym.design import evaluate as design_evaluate

    assert cli.LAP_POLICIES == policy_names()
    assert set(cli.CYCLE_POLICIES) == {n for n in policy_names() if ":" not in n}
    for name in (*design_evaluate.POLICIES, *compare_module.BASELINES, *compare_module.TRACK_BASELINES):
        assert check_policy_name(name) == name
