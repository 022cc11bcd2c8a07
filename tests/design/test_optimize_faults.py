"""The design loop under faults: a killed worker, SIGINT then resume, a corrupt checkpoint.

Every run is compared with one undisturbed run of the same settings. An evaluation is a
pure function of its arguments, so the histories must be equal exactly (bit identity is
the point), apart from the measured wall times.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import json
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hev_gym.design.evaluate import evaluate_candidate
from hev_gym.design.optimize import WorkerDiedError, optimize

PARAMS = ["gearbox.min_shift_rpm", "etm.wire_section_mm2"]
RUN = dict(alpha=1.0, params=PARAMS, popsize=3, seed=0, chassis="point", progress=False, figures=False)
"""The cheapest run that has a checkpoint to resume from: 2 generations × 3 candidates + the base."""
GENERATIONS = 2
JOBS = 1 + GENERATIONS * RUN["popsize"]
optimize_module = importlib.import_module("hev_gym.design.optimize")  # the package exports optimize()
KILLED_CALL = 5
"""The evaluation (counted over every process) whose worker is killed: mid-generation 2."""


def comparable(history):
    """Return the history without the wall times (the only entries that differ between runs)."""
    return [{k: v for k, v in row.items() if k != "wall_s"} for row in history]


def claim_call_number(claims: Path) -> int:
    """Return the number of this evaluation among all processes (an atomic file claim)."""
    n = 0
    while True:
        try:
            os.close(os.open(claims / f"call{n}", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
            return n
        except FileExistsError:
            n += 1


def killed_on_call(claims: str, kill_from: int, kill_to: int, **job):
    """evaluate_candidate, except that evaluations number kill_from..kill_to-1 SIGKILL their process."""
    n = claim_call_number(Path(claims))
    if kill_from <= n < kill_to:
        os.kill(os.getpid(), signal.SIGKILL)
    return evaluate_candidate(**job)


def calls(claims: Path) -> int:
    return len(list(claims.glob("call*")))


def file_bytes(folder: Path) -> dict[str, str]:
    """Return every file of ``folder`` by name with the SHA-256 of its bytes."""
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Return the undisturbed run, evaluated in this process."""
    return optimize(generations=GENERATIONS, workers=1, out=tmp_path_factory.mktemp("reference"), **RUN)


def test_the_reference_run_is_what_the_faults_are_compared_with(reference):
    assert len(reference.history) == JOBS and len(reference.generations) == GENERATIONS
    assert reference.history[0]["completed"]


def test_a_killed_pool_worker_is_replaced_and_the_history_is_unchanged(reference, tmp_path):
    claims = tmp_path / "claims"
    claims.mkdir()
    evaluate = functools.partial(killed_on_call, str(claims), KILLED_CALL, KILLED_CALL + 1)
    with pytest.warns(RuntimeWarning, match="worker process died"):
        result = optimize(generations=GENERATIONS, workers=2, out=tmp_path / "run", evaluate=evaluate, **RUN)
    # the killed evaluation (and any the other worker had in flight) ran again
    assert (claims / f"call{KILLED_CALL}").exists() and calls(claims) > JOBS
    assert comparable(result.history) == comparable(reference.history)
    assert result.generations == reference.generations and result.stop_reason == reference.stop_reason


def test_a_killed_ray_worker_is_retried_and_the_history_is_unchanged(reference, tmp_path):
    import ray

    claims = tmp_path / "claims"
    claims.mkdir()
    evaluate = functools.partial(killed_on_call, str(claims), KILLED_CALL, KILLED_CALL + 1)
    # Ray's workers cannot import this test file: its functions travel by value
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        result = optimize(generations=GENERATIONS, ray="auto", out=tmp_path / "run", evaluate=evaluate, **RUN)
    finally:
        ray.shutdown()
        ray.cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert (claims / f"call{KILLED_CALL}").exists() and calls(claims) > JOBS
    assert comparable(result.history) == comparable(reference.history)
    assert result.generations == reference.generations


def test_workers_that_keep_dying_are_a_clear_error_and_write_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(optimize_module, "MAX_WORKER_RESTARTS", 1)
    claims = tmp_path / "claims"
    claims.mkdir()
    evaluate = functools.partial(killed_on_call, str(claims), 0, 10**9)  # every evaluation dies
    out = tmp_path / "run"
    with pytest.warns(RuntimeWarning, match="worker process died"):
        with pytest.raises(WorkerDiedError, match="2 worker deaths in one generation while evaluating 4 cand"):
            optimize(generations=GENERATIONS, workers=2, out=out, evaluate=evaluate, **RUN)
    assert not (out / "checkpoint.pkl").exists() and not (out / "history.json").exists()


def test_sigint_then_resume_gives_the_same_history(reference, tmp_path):
    out = tmp_path / "run"
    argv = [sys.executable, "-m", "hev_gym.apps.cli", "optimize", "--alpha", "1", "--params", ",".join(PARAMS),
            "--popsize", "3", "--generations", str(GENERATIONS), "--seed", "0", "--workers", "2",
            "--out", str(out), "--quiet"]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    # a session of its own: SIGINT goes to its whole process group, as Ctrl-C does in a terminal
    proc = subprocess.Popen(argv, env=env, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (out / "checkpoint.pkl").exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, f"the run ended before its first checkpoint: {proc.communicate()}"
        os.killpg(proc.pid, signal.SIGINT)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode != 0, "SIGINT came too late: the run had finished"
    assert proc.returncode == 130 and "--resume" in stderr and "Traceback" not in stderr, stderr
    with open(out / "checkpoint.pkl", "rb") as f:
        assert pickle.load(f)["generation"] == 1  # generation 2 was interrupted

    resumed = optimize(generations=GENERATIONS, workers=1, out=out, resume=True, **RUN)
    assert comparable(resumed.history) == comparable(reference.history)
    assert resumed.generations == reference.generations and resumed.stop_reason == reference.stop_reason
    written = json.loads((out / "history.json").read_text())
    assert comparable(written["candidates"]) == comparable(json.loads(json.dumps(reference.history)))


@pytest.fixture(scope="module")
def finished_dir(reference):
    """Return the reference run's folder, its checkpoint's bytes and every file's digest."""
    return reference.out, (reference.out / "checkpoint.pkl").read_bytes()


def _resume_fails_and_changes_nothing(folder: Path, bad: bytes, match: str) -> None:
    ckpt = folder / "checkpoint.pkl"
    ckpt.write_bytes(bad)
    before = file_bytes(folder)
    with pytest.raises(ValueError, match=match) as e:
        optimize(generations=GENERATIONS + 1, workers=1, out=folder, resume=True, **RUN)
    assert str(ckpt) in str(e.value)
    assert file_bytes(folder) == before  # no byte of any file changed, no file added


@pytest.mark.parametrize("corrupt, match", [
    (lambda good: good[: len(good) // 2], "not a readable checkpoint"),
    (lambda good: b"", "not a readable checkpoint"),
    (lambda good: bytes(range(256)) * 4, "not a readable checkpoint"),
    (lambda good: good[:2] + b"\x00" * (len(good) - 2), "not a readable checkpoint"),
    (lambda good: pickle.dumps({"version": optimize_module.CHECKPOINT_VERSION}), "incomplete checkpoint"),
    (lambda good: pickle.dumps([1, 2, 3]), "not a checkpoint of this version"),
], ids=["half", "empty", "garbage", "zeroed", "incomplete", "not_a_dict"])
def test_a_corrupt_checkpoint_is_an_error_naming_the_file_and_nothing_is_overwritten(
        finished_dir, tmp_path, corrupt, match):
    src, good = finished_dir
    folder = tmp_path / "run"
    folder.mkdir()
    for p in src.iterdir():
        (folder / p.name).write_bytes(p.read_bytes())
    _resume_fails_and_changes_nothing(folder, corrupt(good), match)
    # a fresh run into the folder is refused too
    with pytest.raises(ValueError, match="already holds a checkpoint"):
        optimize(generations=GENERATIONS, workers=1, out=folder, **RUN)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(fraction=st.floats(0.0, 1.0, exclude_max=True))
def test_every_truncation_of_a_checkpoint_is_a_clear_error(finished_dir, tmp_path_factory, fraction):
    src, good = finished_dir
    folder = tmp_path_factory.mktemp("truncated")
    for p in src.iterdir():
        (folder / p.name).write_bytes(p.read_bytes())
    _resume_fails_and_changes_nothing(folder, good[: int(fraction * len(good))], "not a readable checkpoint")


def test_a_write_killed_midway_leaves_the_previous_checkpoint(finished_dir, tmp_path, monkeypatch):
    src, good = finished_dir
    ckpt = tmp_path / "checkpoint.pkl"
    ckpt.write_bytes(good)

    def dump_then_die(obj, f, protocol=None):
        f.write(pickle.dumps(obj, protocol=protocol)[:100])  # half-written when the kill comes
        raise KeyboardInterrupt

    monkeypatch.setattr(optimize_module.pickle, "dump", dump_then_die)
    with pytest.raises(KeyboardInterrupt):
        optimize_module._save_checkpoint(ckpt, {"version": optimize_module.CHECKPOINT_VERSION})
    assert ckpt.read_bytes() == good and [p.name for p in tmp_path.iterdir()] == ["checkpoint.pkl"]
    monkeypatch.undo()
    optimize_module._save_checkpoint(ckpt, {"new": 1})
    assert pickle.loads(ckpt.read_bytes()) == {"new": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["checkpoint.pkl"]  # no temporary file left
