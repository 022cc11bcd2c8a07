"""Soak: N env steps of random and of bang-bang actions on every env and control mode (SPEC §9).

Each case is one env × one control mode × one kind of action:

* envs: ``lap_point`` and ``lap_mujoco`` (HEVLap-v0 on the point and the MuJoCo chassis),
  ``cycle`` (HEVCycle-v0) and ``cycle_vector`` (its vector env, ``--num-envs`` cars,
  next-step autoreset; a vector step of n cars counts n env steps);
* controls: ``split``, ``driver``, ``full``;
* actions: ``random`` (each entry uniform in [-1, 1] every step) and ``bang`` (each entry
  −1 or +1 at random every step: bang-bang).

A case steps until N env steps, resetting each episode at its end, and counts:

* ``nonfinite``: steps whose observation, reward or any number in ``info`` is NaN or inf;
* ``mujoco_warnings``: increments of MuJoCo's ``data.warning`` counters (MuJoCo chassis);
* ``episodes`` ended, and of them ``audits_open``: energy audits whose |relative error|
  reaches 0.2 % (SPEC §9); ``max_audit_error`` is the largest |relative error| of an ended
  episode; ``running_audit_error`` the largest of the episodes still running at the end
  (their audit so far, for information: early in an episode the energies it is relative
  to are small). The lap env's audit is its powertrain's (fuel + electrochemical = wheel
  work + named losses); the cycle envs' is the whole car's (``info["energy_audit"]``:
  + kinetic change, brakes, rolling, drag);
* ``failures`` by name. ``lane_departure``, ``too_slow``, ``rack_limit``, ``etm_overtemp`` and
  ``fuel_empty`` are what bad driving earns; ``instability`` (NaN or a MuJoCo warning
  caught by the chassis) is a fault;
* ``steps_per_s``: env steps per wall second after the first step (which also compiles the
  numba kernels the process has not compiled yet); ``wall_s`` is the whole case's stepping.

Run: ``.venv/bin/python benchmarks/soak.py [--steps N] [--envs ...] [--controls ...]
[--actions ...] [--json]``. The exit status is 1 when any case has a non-finite value, a
MuJoCo warning, an open audit or an instability, else 0.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections import Counter
from typing import Any

import numpy as np

ENVS = ("lap_point", "lap_mujoco", "cycle", "cycle_vector")
CONTROLS = ("split", "driver", "full")
ACTIONS = ("random", "bang")
AUDIT_TOLERANCE = 2e-3
"""SPEC §9: every episode's energy audit closes within 0.2 %."""
FAULT_FAILURES = ("instability",)
"""Failures that are faults of the simulation, not outcomes of the driving."""


def bad_numbers(tree: Any) -> int:
    """Return how many numbers of a nested dict / array / scalar are NaN or inf."""
    if isinstance(tree, dict):
        return sum(bad_numbers(v) for v in tree.values())
    if tree is None or isinstance(tree, (bool, np.bool_, str)):
        return 0
    if isinstance(tree, (int, float, np.number, np.ndarray)):
        a = np.asarray(tree)
        if a.dtype.kind in "fc":
            return int(a.size - np.count_nonzero(np.isfinite(a)))
    return 0


def make_env(env: str, control: str, *, track: Any = "reference", cycle: Any = "WLTC", num_envs: int = 64,
             **kwargs: Any):
    """Return the env of a case (unwrapped: the soak reads the physics below the wrappers).

    ``kwargs`` go to the env's constructor (e.g. ``max_time_s`` of the lap env).
    """
    import gymnasium as gym

    import hev_gym  # noqa: F401 - registers the env ids

    if env in ("lap_point", "lap_mujoco"):
        return gym.make("HEVLap-v0", chassis=env.removeprefix("lap_"), control=control, track=track,
                        **kwargs).unwrapped
    if env == "cycle":
        return gym.make("HEVCycle-v0", cycle=cycle, control=control, **kwargs).unwrapped
    if env == "cycle_vector":
        from hev_gym.envs.vector import HEVCycleVectorEnv

        return HEVCycleVectorEnv(num_envs=num_envs, cycle=cycle, control=control, **kwargs)
    raise ValueError(f"env {env!r} is not one of {', '.join(ENVS)}")


class _Tally:
    def __init__(self) -> None:
        self.nonfinite = 0
        self.mujoco_warnings = 0
        self.episodes = 0
        self.audits_open = 0
        self.max_audit_error = 0.0
        self.failures: Counter[str] = Counter()

    def audit(self, relative_error: float) -> None:
        err = abs(float(relative_error))
        if not math.isfinite(err):
            err = math.inf
        self.episodes += 1
        self.audits_open += int(not err < AUDIT_TOLERANCE)
        self.max_audit_error = max(self.max_audit_error, err)


def _warnings(env) -> int:
    """Return the sum of MuJoCo's warning counters of a lap env (0 without a MuJoCo chassis)."""
    data = getattr(getattr(env, "chassis", None), "data", None)
    return int(np.sum(data.warning.number)) if data is not None else 0


def _actions(kind: str, rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    if kind == "random":
        return rng.uniform(-1.0, 1.0, shape)
    if kind == "bang":
        return rng.choice(np.array([-1.0, 1.0]), size=shape)
    raise ValueError(f"actions {kind!r} is not one of {', '.join(ACTIONS)}")


def soak(env: str, control: str, actions: str, steps: int, *, seed: int = 0, track: Any = "reference",
         cycle: Any = "WLTC", num_envs: int = 64, **env_kwargs: Any) -> dict[str, Any]:
    """Return the counts of one case (see the module docstring) after ``steps`` env steps."""
    e = make_env(env, control, track=track, cycle=cycle, num_envs=num_envs, **env_kwargs)
    rng = np.random.default_rng(seed)
    tally = _Tally()
    vector = env == "cycle_vector"
    done_steps = 0
    t0 = time.perf_counter()
    obs, info = e.reset(seed=seed)
    tally.nonfinite += int(bad_numbers(obs) + bad_numbers(info) > 0)
    warnings0 = 0 if vector else _warnings(e)
    t_first, first_steps = None, 0
    while done_steps < steps:
        obs, reward, terminated, truncated, info = e.step(_actions(actions, rng, e.action_space.shape))
        done_steps += e.num_envs if vector else 1
        if t_first is None:
            t_first, first_steps = time.perf_counter(), done_steps
        if vector:
            bad = np.zeros(e.num_envs, dtype=bool)
            bad |= ~np.all(np.isfinite(obs), axis=1) | ~np.isfinite(reward)
            tally.nonfinite += int(np.count_nonzero(bad)) + int(bad_numbers(info) > 0)
            if "_energy_audit" in info:
                ended = info["_energy_audit"]
                for err in info["energy_audit"]["relative_error"][ended]:
                    tally.audit(err)
                for f in info["failure"][ended]:
                    if f is not None:
                        tally.failures[f] += 1
            continue
        tally.nonfinite += int(bad_numbers(obs) + bad_numbers(reward) + bad_numbers(info) > 0)
        w = _warnings(e)
        tally.mujoco_warnings += max(w - warnings0, 0)
        warnings0 = w
        if terminated or truncated:
            audit = info["energy_audit"] if "energy_audit" in info else e.powertrain.audit()
            tally.audit(audit["relative_error"])
            if info.get("failure"):
                tally.failures[info["failure"]] += 1
            elif truncated:
                tally.failures["time_limit"] += 1
            obs, info = e.reset()
            tally.nonfinite += int(bad_numbers(obs) + bad_numbers(info) > 0)
            warnings0 = _warnings(e)
    t_end = time.perf_counter()
    wall = t_end - t0
    timed = done_steps - first_steps
    steps_per_s = timed / (t_end - t_first) if timed and t_end > t_first else done_steps / wall
    running = e.energy_audit() if hasattr(e, "energy_audit") else e.powertrain.audit()
    e.close()
    return {
        "env": env, "control": control, "actions": actions, "steps": int(done_steps),
        "wall_s": wall, "steps_per_s": steps_per_s,
        "nonfinite": tally.nonfinite, "mujoco_warnings": tally.mujoco_warnings,
        "episodes": tally.episodes, "audits_open": tally.audits_open, "max_audit_error": tally.max_audit_error,
        "running_audit_error": float(np.max(np.abs(np.atleast_1d(running["relative_error"])))),
        "failures": dict(sorted(tally.failures.items())),
    }


def is_clean(row: dict[str, Any]) -> bool:
    """Return True when a case has no non-finite value, warning, open audit or instability."""
    return (row["nonfinite"] == 0 and row["mujoco_warnings"] == 0 and row["audits_open"] == 0
            and not any(row["failures"].get(f) for f in FAULT_FAILURES))


def format_table(rows: list[dict[str, Any]]) -> str:
    """Return the rows as a markdown table."""
    head = ("| env | control | actions | steps | steps/s | non-finite | MuJoCo warnings | episodes | "
            "open audits | max audit error | running audit error | failures |")
    lines = [head, "|---" * (head.count("|") - 1) + "|"]
    for r in rows:
        fails = ", ".join(f"{k} {v}" for k, v in r["failures"].items()) or "-"
        lines.append(
            f"| {r['env']} | {r['control']} | {r['actions']} | {r['steps']} | {r['steps_per_s']:.0f} | "
            f"{r['nonfinite']} | {r['mujoco_warnings']} | {r['episodes']} | {r['audits_open']} | "
            f"{r['max_audit_error']:.1e} | {r['running_audit_error']:.1e} | {fails} |"
        )
    return "\n".join(lines)


def _names(text: str, allowed: tuple[str, ...], what: str) -> list[str]:
    names = [s.strip() for s in text.split(",") if s.strip()]
    bad = [n for n in names if n not in allowed]
    if bad or not names:
        raise SystemExit(f"soak.py: --{what} {text!r}: choose from {', '.join(allowed)}")
    return names


def main(argv: list[str] | None = None) -> int:
    """Run the soak cases; print a table (or JSON with --json); return the exit status."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=float, default=1e6, help="env steps per case (default 1e6)")
    p.add_argument("--envs", default=",".join(ENVS), help=f"comma-separated, of {', '.join(ENVS)}")
    p.add_argument("--controls", default=",".join(CONTROLS), help="comma-separated control modes")
    p.add_argument("--actions", default=",".join(ACTIONS), help="random, bang or both")
    p.add_argument("--num-envs", type=int, default=64, help="cars of the vector env (default 64)")
    p.add_argument("--track", default="reference", help="track of the lap envs (default reference)")
    p.add_argument("--cycle", default="WLTC", help="cycle of the cycle envs (default WLTC)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    a = p.parse_args(argv)
    if not (a.steps >= 1 and float(a.steps).is_integer()):
        raise SystemExit(f"soak.py: --steps {a.steps:g} must be a whole number >= 1")
    rows = []
    for env in _names(a.envs, ENVS, "envs"):
        for control in _names(a.controls, CONTROLS, "controls"):
            for kind in _names(a.actions, ACTIONS, "actions"):
                row = soak(env, control, kind, int(a.steps), seed=a.seed, track=a.track, cycle=a.cycle,
                           num_envs=a.num_envs)
                rows.append(row)
                print(f"{env} {control} {kind}: {row['steps']} steps, {row['steps_per_s']:.0f} steps/s, "
                      f"{'clean' if is_clean(row) else 'NOT CLEAN'}", file=sys.stderr, flush=True)
    clean = all(is_clean(r) for r in rows)
    if a.json:
        print(json.dumps({"steps_per_case": int(a.steps), "clean": clean, "cases": rows}, indent=1))
    else:
        print(format_table(rows))
        print(f"\n{'clean' if clean else 'NOT CLEAN'}: {len(rows)} cases of {int(a.steps)} env steps each")
    return 0 if clean else 1


if __name__ == "__main__":
    sys.exit(main())
