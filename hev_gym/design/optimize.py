"""The global optimisation loop of Part II ch. 3: CMA-ES over normalised design parameters,
each candidate scored by a HEVLap-v0 rollout (data conditioner → simulator → evaluator).

CMA-ES (the ``cma`` package) works in [0, 1]^d of (114) with bounds [0, 1] and σ0 = 0.3,
starting from the base vehicle's own (normalised) parameters. The population is larger
than twice the dimension by default (§3.2). The loop stops on the rules of §3.2 — the
best FO of a generation changes by less than 1e-2 between generations, or the CMA mean
moves by less than 1e-2 (Euclidean norm in [0, 1]^d) — on one of cma's own termination
criteria, or when the generation budget is spent.

Every generation leaves a checkpoint (``checkpoint.pkl``: the pickled CMA-ES state, whose
random source travels with it, and the history), so that ``resume=True`` continues a run
bit for bit as if it had never stopped.

Faults lose nothing: the checkpoint and the history files are written to a temporary file
and moved into place (``os.replace``), so a kill during a write leaves the previous
generation's files whole; an interrupted run (SIGINT, a killed driver) resumes from its
last complete generation; a worker process or Ray worker that dies mid-generation is
replaced and its unfinished candidates are evaluated again, which gives the same results
because an evaluation is a pure function of its arguments. A checkpoint that cannot be
read is an error naming the file; nothing in the output directory is overwritten then.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import multiprocessing
import os
import pickle
import signal
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from hev_gym.components.vehicle import VehicleDesign, load_vehicle
from hev_gym.design.evaluate import (
    UNBUILDABLE,
    check_chassis,
    check_policy,
    evaluate_candidate,
    make_lap_env,
    make_policy,
)
from hev_gym.design.space import DesignSpace

SIGMA0 = 0.3
"""Initial CMA-ES step size σ0 in the normalised space [0, 1]^d."""
OBJECTIVE_TOL = 1e-2
"""§3.2: stop when the generation's FO spread and the change of its best are both below this."""
PARAMETER_TOL = 1e-2
"""§3.2: stop when the CMA mean p̃ moves by less than this (Euclidean norm) [-]."""
CHECKPOINT_NAME = "checkpoint.pkl"
CHECKPOINT_VERSION = 1
RAY_INSTALL_HINT = 'pip install "hev-gym[ray]"'
MAX_WORKER_RESTARTS = 3
"""Times the candidates of one generation are resubmitted after their worker died (a
process pool is rebuilt; Ray's ``max_retries``) before the loop gives up with an error."""

STOP_GENERATIONS = "generations"
STOP_OBJECTIVE = "objective_change"
STOP_PARAMETERS = "parameter_change"


def default_popsize(dimension: int) -> int:
    """Return the smallest population N > 2·size(p_optim) (§3.2): 2d + 1."""
    return 2 * int(dimension) + 1


class GaussianSampler:
    """The N(0, 1) source of CMA-ES (cma's ``randn`` option), seeded and picklable.

    cma draws from numpy's global generator by default, whose state a pickle of the
    strategy does not carry. This sampler lives inside the strategy, so a checkpoint
    holds the exact random state and a resumed run draws the same numbers.
    """

    def __init__(self, seed: int) -> None:
        self.rng = np.random.Generator(np.random.PCG64(int(seed)))

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


@dataclass
class OptimizeResult:
    """What :func:`optimize` found and wrote.

    Attributes:
        best_FO: the lowest FO (120) of every candidate evaluated (the base included).
        best_params: the best candidate's parameter values by name.
        best_row: its history row (FO, lap time, energy, failure, …).
        best_design: its conditioned VehicleDesign (None if no candidate could be built).
        base_FO: FO of the base vehicle itself (history generation 0).
        history: every candidate's row, generation by generation.
        generations: per-generation summary (best, median and best-so-far FO, CMA mean, σ).
        stop_reason: ``generations``, ``objective_change``, ``parameter_change`` or
            ``cma:<criteria>``.
        out: the output directory; files: the files written there by kind.
        wall_s: wall time of this call [s].
    """

    best_FO: float
    best_params: dict[str, float]
    best_row: dict[str, Any]
    best_design: VehicleDesign | None
    base_FO: float
    history: list[dict[str, Any]]
    generations: list[dict[str, Any]]
    stop_reason: str
    out: Path
    files: dict[str, Any] = field(default_factory=dict)
    wall_s: float = 0.0

    def summary(self) -> dict[str, Any]:
        """Return a JSON-friendly summary (no design object, no history)."""
        return {
            "best_FO": self.best_FO,
            "base_FO": self.base_FO,
            "best_params": self.best_params,
            "best": {k: self.best_row.get(k) for k in ("generation", "index", "FO", "lap_time_s", "energy_MJ",
                                                        "completed", "failure")},
            "generations_run": len(self.generations),
            "evaluations": len(self.history),
            "stop_reason": self.stop_reason,
            "out": str(self.out),
            "files": {k: [str(p) for p in v] if isinstance(v, list) else str(v) for k, v in self.files.items()},
            "wall_s": self.wall_s,
        }


# --------------------------------------------------------------------------- evaluators


class WorkerDiedError(RuntimeError):
    """Worker processes kept dying while a generation's candidates were evaluated."""


def _ignore_sigint() -> None:
    """Leave Ctrl-C to the driver: it stops the loop and shuts the workers down."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _call(evaluate: Callable[..., dict[str, Any]], job: Mapping[str, Any]) -> dict[str, Any]:
    """Return ``evaluate(**job)`` (the Ray task: the evaluator travels as an argument)."""
    return evaluate(**job)


class CandidateEvaluator:
    """Runs :func:`evaluate_candidate` jobs in this process, a process pool or on Ray.

    A worker that dies mid-generation (killed, out of memory, a crash in native code) costs
    only time: a broken process pool is rebuilt and its unfinished jobs are submitted
    again; a Ray task is retried by Ray (``max_retries``). After :data:`MAX_WORKER_RESTARTS`
    rebuilds within one :meth:`map` (on Ray: retries of one task) the next death raises
    :class:`WorkerDiedError`.

    Args:
        workers: local worker processes (1: in this process). With Ray and ``ray="local"``
            the number of CPUs of the local Ray instance.
        ray: None (local processes), ``"local"`` (start a local Ray instance), ``"auto"``
            or a cluster address (``host:port`` or ``ray://host:port``). An already
            initialised Ray session is used as it is.
        evaluate: the function that scores one job (keyword arguments of
            :func:`evaluate_candidate`); it must be a pure function of its arguments and
            picklable by reference (a module-level function or a ``functools.partial``
            of one) to run in worker processes or on Ray.

    Raises:
        ImportError: Ray is asked for but not installed (names ``pip install "hev-gym[ray]"``).
        ValueError: the Ray cluster cannot be reached.
    """

    def __init__(self, workers: int = 2, ray: str | None = None,
                 evaluate: Callable[..., dict[str, Any]] = evaluate_candidate) -> None:
        self.workers = int(workers)
        self.ray_address = ray
        self.evaluate = evaluate
        self.restarts = 0
        """Worker deaths survived so far (pool rebuilds; Ray retries are Ray's own)."""
        self._pool: ProcessPoolExecutor | None = None
        self._ray: Any = None
        self._remote: Any = None
        self._started_ray = False
        if ray is not None:
            self._ray = import_ray()
            if not self._ray.is_initialized():
                try:
                    if ray == "local":
                        self._ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False)
                    else:
                        self._ray.init(address=ray, log_to_driver=False)
                except (ConnectionError, RuntimeError, ValueError) as e:
                    raise ValueError(
                        f"--ray {ray}: cannot connect to a Ray cluster ({str(e).splitlines()[0]}); "
                        "start one with `ray start --head` or use --ray local"
                    ) from None
                self._started_ray = True
            self._remote = self._ray.remote(num_cpus=1, max_retries=MAX_WORKER_RESTARTS)(_call)
        elif self.workers > 1:
            self._pool = self._new_pool()

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_ignore_sigint)

    @property
    def kind(self) -> str:
        """Return ``ray``, ``processes`` or ``inline``."""
        return "ray" if self._ray is not None else ("processes" if self._pool is not None else "inline")

    def map(self, jobs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
        """Return the results of the jobs (keyword arguments of evaluate_candidate), in order.

        Raises:
            WorkerDiedError: a job's worker died more than MAX_WORKER_RESTARTS times.
        """
        if self._remote is not None:
            return self._map_ray(jobs)
        if self._pool is not None:
            return self._map_pool(jobs)
        return [self.evaluate(**job) for job in jobs]

    def _map_pool(self, jobs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
        results: list[dict[str, Any] | None] = [None] * len(jobs)
        todo = list(range(len(jobs)))
        for attempt in range(MAX_WORKER_RESTARTS + 1):
            if attempt:
                # a dead worker breaks the whole pool: every job it had not finished is lost
                warnings.warn(f"a worker process died; {len(todo)} of {len(jobs)} candidates are evaluated "
                              "again in a new process pool", RuntimeWarning, stacklevel=3)
                self._pool.shutdown(wait=True, cancel_futures=True)
                self._pool = self._new_pool()
                self.restarts += 1
            futures = {}
            with contextlib.suppress(BrokenProcessPool):  # a worker may die between generations too
                for i in todo:
                    futures[i] = self._pool.submit(self.evaluate, **jobs[i])
            lost = [i for i in todo if i not in futures]
            for i, f in futures.items():
                try:
                    results[i] = f.result()
                except BrokenProcessPool:
                    lost.append(i)
            if not lost:
                return results  # type: ignore[return-value]
            todo = sorted(lost)
        raise WorkerDiedError(self._gave_up(jobs, todo))

    def _map_ray(self, jobs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
        from ray.exceptions import WorkerCrashedError

        refs = [self._remote.remote(self.evaluate, dict(job)) for job in jobs]
        results = []
        for i, ref in enumerate(refs):
            try:
                results.append(self._ray.get(ref))
            except WorkerCrashedError:
                raise WorkerDiedError(self._gave_up(jobs, [i])) from None
        return results

    @staticmethod
    def _gave_up(jobs: Sequence[Mapping[str, Any]], lost: Sequence[int]) -> str:
        shown = "; ".join(f"{jobs[i].get('overrides') or 'the base vehicle'}" for i in lost[:3])
        return (f"{MAX_WORKER_RESTARTS + 1} worker deaths in one generation while evaluating "
                f"{len(lost)} candidate(s) ({shown}); --resume continues from the last checkpointed generation")

    def close(self) -> None:
        """Shut the pool (and a Ray instance this evaluator started) down."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._started_ray:
            self._ray.shutdown()
            self._started_ray = False

    def __enter__(self) -> CandidateEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def import_ray() -> ModuleType:
    """Return the ``ray`` module, or raise ImportError saying how to install it."""
    try:
        import ray
    except ImportError as e:
        raise ImportError(f"Ray is not installed ({e}); install it with: {RAY_INSTALL_HINT}") from None
    return ray


# --------------------------------------------------------------------------- the loop


def optimize(
    alpha: float,
    params: str | Sequence[str] | DesignSpace = "thesis125",
    generations: int = 30,
    popsize: int | None = None,
    seed: int = 0,
    workers: int = 2,
    ray: str | None = None,
    chassis: str = "point",
    out: str | Path = "optimize",
    resume: bool = False,
    base_vehicle: str | Path | VehicleDesign = "thesis_neutral",
    policy: str = "aecms",
    *,
    track: str = "reference",
    progress: bool = True,
    figures: bool = True,
    evaluate: Callable[..., dict[str, Any]] = evaluate_candidate,
) -> OptimizeResult:
    """Return the result of a CMA-ES design optimisation of FO (120) on HEVLap-v0 laps.

    Args:
        alpha: αFO of (120) (T13: 100 economical, 1 neutral, 0.01 sportive).
        params: the design space: names, presets (``thesis125``) or a DesignSpace.
        generations: generation budget (the §3.2 rules may stop earlier).
        popsize: candidates per generation; default 2d + 1 (> 2·d, §3.2).
        seed: seed of CMA-ES (and of every episode's ``reset``).
        workers: local worker processes (1: evaluate in this process).
        ray: None, ``"local"``, ``"auto"`` or a Ray cluster address (see CandidateEvaluator).
        chassis: ``point`` (fast) or ``mujoco``.
        out: output directory: checkpoint.pkl, history.csv/json (history.json with each
            candidate's lap), best.toml/json, convergence.png, the best design's lap figures
            (``best_*.png``) and record (``best_*.lap.json``) and, with ``figures``,
            report.html (:mod:`hev_gym.analysis.report`).
        resume: continue the run checkpointed in ``out`` (same settings; the generation
            budget, workers and Ray may change).
        base_vehicle: the vehicle whose other parameters the candidates keep.
        policy: ``aecms``, ``rule`` or a saved SB3 model path.
        track: the track of the laps.
        progress: show a tqdm progress bar (one step per generation, best FO so far).
        figures: rerun the best design's lap and write its figures (``best_*.png``) and
            the run's report.html.
        evaluate: the function that scores one candidate (see CandidateEvaluator); the
            default is :func:`evaluate_candidate`, a wrapper may add caching or logging.

    Raises:
        ValueError: bad settings, a bad design space, a checkpoint that does not match or
            cannot be read (the message names the file; nothing in ``out`` is written),
            a fresh run into a directory that holds a checkpoint.
        ImportError: ``ray`` given but Ray is not installed.
        WorkerDiedError: workers kept dying on one generation's candidates (the
            checkpoint holds every generation before it).
        KeyboardInterrupt: passed on; ``out`` holds the last complete generation, which
            ``resume=True`` continues exactly.

    Note:
        With ``workers > 1`` the candidates run in *spawned* processes: a script that calls
        ``optimize`` must do so under ``if __name__ == "__main__":``.
    """
    import cma
    from tqdm import tqdm

    t_start = time.perf_counter()
    _check_settings(alpha, generations, popsize, seed, workers, ray)
    check_chassis(chassis)
    check_policy(policy)
    space = params if isinstance(params, DesignSpace) else DesignSpace(params)
    base = load_vehicle(base_vehicle)
    space.check_ranges(base)
    lam = int(popsize) if popsize is not None else default_popsize(space.dimension)
    out = Path(out)
    ckpt_path = out / CHECKPOINT_NAME
    config = {
        "alpha": float(alpha), "space": space.describe(), "popsize": lam, "seed": int(seed),
        "chassis": chassis, "policy": policy, "track": str(track), "sigma0": SIGMA0,
        "base_vehicle": base.to_dict(),
    }
    job_base = {"base_name_or_path": base, "alpha": float(alpha), "chassis": chassis, "policy": policy,
                "track": str(track), "seed": int(seed)}

    if resume:
        state = _load_checkpoint(ckpt_path, config)
    else:
        if ckpt_path.exists():
            raise ValueError(
                f"{out} already holds a checkpoint of a run; pass --resume to continue it or choose "
                "another --out"
            )
        x0 = space.normalise(space.values_of(base))
        opts = {"bounds": [0.0, 1.0], "popsize": lam, "randn": GaussianSampler(seed), "seed": math.nan,
                "verbose": -9, "verb_log": 0, "verb_disp": 0}
        state = {"version": CHECKPOINT_VERSION, "config": config,
                 "es": cma.CMAEvolutionStrategy(x0.tolist(), SIGMA0, opts),
                 "generation": 0, "history": [], "generations": [], "stop_reason": None}
    out.mkdir(parents=True, exist_ok=True)
    es = state["es"]
    history: list[dict[str, Any]] = state["history"]
    gens: list[dict[str, Any]] = state["generations"]
    g = int(state["generation"])
    reason = state["stop_reason"]
    if reason == STOP_GENERATIONS and g < generations:
        reason = None  # a budget stop is continued with a larger budget

    bar = tqdm(total=max(generations, g), initial=g, desc=f"CMA-ES d={space.dimension} N={lam}",
               unit="gen", disable=not progress, dynamic_ncols=True)
    if gens:
        bar.set_postfix_str(f"best FO {gens[-1]['best_so_far_FO']:.4g}")
    try:
        # workers start only when there is something to evaluate
        runner = CandidateEvaluator(workers, ray, evaluate) if reason is None else contextlib.nullcontext()
        with runner as evaluator:
            while reason is None:
                if g >= generations:
                    reason = STOP_GENERATIONS
                    break
                g += 1
                X = es.ask()
                x01 = np.clip(np.asarray(X, dtype=float), 0.0, 1.0)
                cand_overrides = [space.overrides(x, base) for x in x01]
                jobs = [{**job_base, "overrides": ov} for ov in cand_overrides]
                with_base = not history
                if with_base:  # generation 0: the base vehicle itself, the reference
                    jobs.insert(0, {**job_base, "overrides": {}})
                results = evaluator.map(jobs)
                if with_base:
                    history.append(_row(0, 0, None, {}, results.pop(0), space, base))
                fitness = [float(r["FO"]) for r in results]
                es.tell(X, fitness)
                rows = [_row(g, i, x, ov, r, space, base)
                        for i, (x, ov, r) in enumerate(zip(x01, cand_overrides, results, strict=True))]
                history.extend(rows)
                gens.append(_generation_summary(g, rows, history, es))
                reason = _stop_reason(gens, es) or (STOP_GENERATIONS if g >= generations else None)
                state.update(generation=g, stop_reason=reason)
                _save_checkpoint(ckpt_path, state)
                _write_progress(space, history, gens, reason, out, alpha)
                bar.set_postfix_str(f"best FO {gens[-1]['best_so_far_FO']:.4g}", refresh=False)
                bar.update(1)
    finally:
        bar.close()

    result = _finish(space, base, history, gens, reason or STOP_GENERATIONS, out, alpha, chassis, policy, track,
                     seed, figures)
    result.files["checkpoint"] = ckpt_path
    result.wall_s = time.perf_counter() - t_start
    return result


# --------------------------------------------------------------------------- helpers


def _check_settings(alpha, generations, popsize, seed, workers, ray) -> None:
    if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or not math.isfinite(alpha) or alpha < 0:
        raise ValueError(f"alpha={alpha!r} must be a finite number >= 0 (αFO of (120))")

    def whole(name: str, v: Any, low: int) -> None:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
            raise ValueError(f"{name}={v!r} must be a whole number >= {low}")

    whole("generations", generations, 1)
    if popsize is not None:
        whole("popsize", popsize, 2)
    whole("seed", seed, 0)
    whole("workers", workers, 1)
    if ray is not None and (not isinstance(ray, str) or not ray.strip()):
        raise ValueError(f"ray={ray!r} must be 'local', 'auto' or a cluster address")


def _row(g: int, i: int, x01: np.ndarray | None, overrides: Mapping[str, Any], result: Mapping[str, Any],
         space: DesignSpace, base: VehicleDesign) -> dict[str, Any]:
    """Return one history row: the values actually simulated (after the conditioner)."""
    try:
        values = space.values_of(load_vehicle(base, **dict(overrides)).conditioned())
    except ValueError:  # unbuildable: the conditioner's values
        values = space.condition(space.denormalise(x01))
    if x01 is None:
        x01 = space.normalise(values)
    return {
        "generation": g,
        "index": i,
        "params": {p.name: int(v) if p.integer else float(v)
                   for p, v in zip(space.parameters, values, strict=True)},
        "x01": [float(v) for v in x01],
        "overrides": {k: list(v) if isinstance(v, tuple) else v for k, v in overrides.items()},
        **dict(result),
    }


def _generation_summary(g: int, rows: list[dict[str, Any]], history: list[dict[str, Any]], es) -> dict[str, Any]:
    fo = np.array([r["FO"] for r in rows])
    best = rows[int(np.argmin(fo))]
    return {
        "generation": g,
        "best_FO": float(fo.min()),
        "median_FO": float(np.median(fo)),
        "spread_FO": float(fo.max() - fo.min()),
        "best_so_far_FO": float(min(r["FO"] for r in history)),
        "best_completed": bool(best["completed"]),
        "n_completed": int(sum(bool(r["completed"]) for r in rows)),
        "mean_x01": [float(v) for v in np.asarray(es.result.xfavorite)],
        "sigma": float(es.sigma),
    }


def _stop_reason(gens: list[dict[str, Any]], es) -> str | None:
    """Return the §3.2 stopping rule (or cma's criterion) met after the last generation, or None."""
    if len(gens) >= 2:
        prev, cur = gens[-2], gens[-1]
        # "the evaluated objective function's variation lower than 1e-2" (§3.2), read as the
        # spread of FO over the generation and between its best and the previous best (the
        # sense of CMA-ES's tolfun): a chance tie of two bests alone does not stop the run
        spread = cur.get("spread_FO", float("inf"))
        if (prev["best_completed"] and cur["best_completed"]
                and abs(cur["best_FO"] - prev["best_FO"]) < OBJECTIVE_TOL and spread < OBJECTIVE_TOL):
            return STOP_OBJECTIVE
        move = float(np.linalg.norm(np.subtract(cur["mean_x01"], prev["mean_x01"])))
        if move < PARAMETER_TOL:
            return STOP_PARAMETERS
    stop = es.stop()
    if stop:
        return "cma:" + ",".join(sorted(stop))
    return None


def _atomic_write(path: Path, write: Callable[[Any], None], mode: str = "wb") -> Path:
    """Write ``path`` through ``write(file)`` into a temporary file, then move it into place.

    A kill (or an exception) during the write leaves the previous file as it was: readers
    see the old file or the new one, never a truncated one.
    """
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, mode, **({} if "b" in mode else {"newline": "", "encoding": "utf-8"})) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    return path


def _save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    _atomic_write(path, lambda f: pickle.dump(state, f, protocol=pickle.HIGHEST_PROTOCOL))


CHECKPOINT_KEYS = ("version", "config", "es", "generation", "history", "generations", "stop_reason")


def _load_checkpoint(path: Path, config: dict[str, Any]) -> dict[str, Any]:
    if not path.exists():
        raise ValueError(f"--resume: no checkpoint {path}; run without --resume to start a new optimisation")
    try:
        with open(path, "rb") as f:
            state = pickle.load(f)
    except Exception as e:  # a truncated or corrupt pickle fails in many ways
        raise ValueError(
            f"--resume: {path} is not a readable checkpoint ({type(e).__name__}: {e}); it is left as it is — "
            "restore it or start a new run with another --out"
        ) from None
    if not isinstance(state, dict) or state.get("version") != CHECKPOINT_VERSION:
        raise ValueError(f"--resume: {path} is not a checkpoint of this version of hev-gym")
    missing = [k for k in CHECKPOINT_KEYS if k not in state]
    if missing or not isinstance(state["config"], dict):
        raise ValueError(f"--resume: {path} is an incomplete checkpoint (missing {', '.join(missing) or 'config'})")
    old = state["config"]
    for key, value in config.items():
        if old.get(key) != value:
            shown = "the base vehicle's parameters" if key == "base_vehicle" else (
                "the design space (names or ranges)" if key == "space" else f"{old.get(key)!r}, not {value!r}")
            raise ValueError(f"--resume: the checkpoint in {path.parent} was made with a different {key}: {shown}")
    return state


def _finish(space, base, history, gens, reason, out: Path, alpha, chassis, policy, track, seed,
            figures: bool) -> OptimizeResult:
    files: dict[str, Any] = _write_progress(space, history, gens, reason, out, alpha)
    best_row = min(history, key=lambda r: r["FO"])
    best_design = None
    if best_row["failure"] != UNBUILDABLE:
        best_design = load_vehicle(base, **best_row["overrides"]).conditioned()
        best_design = best_design.replace(name=f"{base.name}_optimized")
        files["best_toml"] = best_design.save(out / "best.toml")
        if figures:
            files["lap_figures"] = _best_lap_figures(best_design, alpha, chassis, policy, track, seed, out)
    files["best_json"] = _write_json(out / "best.json", {
        "alpha": float(alpha), "stop_reason": reason, "generations_run": len(gens),
        "base_FO": history[0]["FO"], "best": best_row,
    })
    if figures:
        from hev_gym.analysis.report import build_report

        files["report"] = build_report(out, title=f"hev-gym design run: αFO = {alpha:g}")
    return OptimizeResult(
        best_FO=float(best_row["FO"]), best_params=dict(best_row["params"]), best_row=best_row,
        best_design=best_design, base_FO=float(history[0]["FO"]), history=history, generations=gens,
        stop_reason=reason, out=out, files=files,
    )


def _write_progress(space, history, gens, reason, out: Path, alpha) -> dict[str, Path]:
    """Write history.csv, history.json and convergence.png (every generation, for watching)."""
    return {
        "history_csv": write_history_csv(history, space.names, out / "history.csv"),
        "history_json": _write_json(out / "history.json", {
            "parameters": space.describe(), "generations": gens, "stop_reason": reason, "candidates": history,
        }),
        "convergence": convergence_plot(gens, history[0]["FO"] if history else None, out / "convergence.png",
                                        title=f"CMA-ES, αFO = {alpha:g}, {space.dimension} parameters"),
    }


def _best_lap_figures(design, alpha, chassis, policy, track, seed, out: Path) -> list[Path]:
    from hev_gym.analysis.plots import lap_figures
    from hev_gym.analysis.report import write_run_record
    from hev_gym.envs.evaluate import run_episode

    env = make_lap_env(design, alpha, chassis, track)
    try:
        row, trace = run_episode(env, make_policy(policy, env), seed=seed)
        row["policy"] = policy
        write_run_record(env, row, trace, out, "best")
        return lap_figures(env, trace, out, prefix="best")
    finally:
        env.close()


HISTORY_COLUMNS = ("FO", "lap_time_s", "energy_MJ", "completed", "failure", "distance_m", "wall_s", "error")


def write_history_csv(history: list[dict[str, Any]], names: Sequence[str], path: Path) -> Path:
    """Write every candidate (generation, index, parameters by name, results) as CSV; return the path."""

    def write(f) -> None:
        w = csv.writer(f)
        w.writerow(["generation", "index", *names, *HISTORY_COLUMNS])
        for r in history:
            w.writerow([r["generation"], r["index"], *(r["params"][n] for n in names),
                        *("" if r.get(k) is None else r.get(k) for k in HISTORY_COLUMNS)])

    return _atomic_write(path, write, "w")


def convergence_plot(gens: list[dict[str, Any]], base_FO: float | None, path: Path, title: str = "") -> Path:
    """Write best and median FO per generation (and the best so far) as PNG; return the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    g = [s["generation"] for s in gens]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(g, [s["best_FO"] for s in gens], "o-", color="tab:blue", label="best of generation")
    ax.plot(g, [s["median_FO"] for s in gens], "s--", color="tab:orange", label="median of generation")
    ax.step(g, [s["best_so_far_FO"] for s in gens], "-", where="post", color="k", lw=1.2, label="best so far")
    if base_FO is not None:
        ax.axhline(base_FO, color="0.5", ls=":", label="base vehicle")
    values = [v for s in gens for v in (s["best_FO"], s["median_FO"])] + ([base_FO] if base_FO else [])
    if values and min(values) > 0 and max(values) / min(values) > 10:
        ax.set_yscale("log")  # failure penalties dwarf finishers' FO
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("generation")
    ax.set_ylabel("FO (120) [s]")
    ax.set_title(title or "CMA-ES convergence")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _write_json(path: Path, data: Any) -> Path:
    text = json.dumps(data, indent=1, allow_nan=False)
    return _atomic_write(path, lambda f: f.write(text), "w")
