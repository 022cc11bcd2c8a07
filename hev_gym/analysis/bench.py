"""`hev-gym bench`: every benchmark of benchmarks/ in one run, keyed as SPEC §10.

Each figure is measured in this run, beside its peer where one exists (bare ``mj_step`` of
the same MuJoCo model; FASTSim 3's 2016 Prius on the same UDDS). The measurements live in
the scripts of ``benchmarks/`` (one per concern); this module loads them from the source
checkout, so `hev-gym bench` needs a clone of the repository, not just the installed wheel.

Where a figure is a peak memory (``*_peak_MiB``), its workload runs in a subprocess of its
own and reports that process's peak resident set size (:func:`peak_rss_MiB`), so nothing else
this run allocated counts; the peak includes the interpreter with numpy, gymnasium, numba
and hev_gym, whose own peak before the workload is reported beside it (``*_baseline_MiB``). ``kernel_compile_s`` also runs in fresh subprocesses
(``benchmarks/compile.py`` says exactly what it measures). The design loop
(``optimize_wall_s``, about a minute on two cores) runs only with ``--optimize``;
without it the key is ``null``.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.util
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

BENCH_DIR = Path(__file__).resolve().parents[2] / "benchmarks"

GOALS = {
    "lap_mujoco_realtime_factor": ">= 200",
    "mujoco_floor_realtime_factor": "peer: bare mj_step, same model",
    "lap_mujoco_over_floor": ">= 0.5",
    "lap_point_realtime_factor": ">= 2000",
    "cycle_udds_wall_s": "A-ECMS episode (peer below)",
    "fastsim_udds_wall_s": "peer: FASTSim 3, 2016 Prius",
    "cycle_vs_fastsim_ratio": "<= 1.0 (then 0.5)",
    "vector_steps_per_s": ">= 1e6 (N = 1024)",
    "vector_peak_MiB": "<= 300 MiB",
    "vector_baseline_MiB": "(the same process before the env: interpreter + imports)",
    "vector_steps_per_s_n1": "(N = 1, gym.make)",
    "dp_wltc_wall_s": "<= 0.5 s (401 SOC x 41 splits)",
    "dp_wltc_fine_wall_s": "<= 5 s (1601 x 81)",
    "dp_wltc_fine_peak_MiB": "<= 1536 MiB (1.5 GiB)",
    "dp_wltc_fine_baseline_MiB": "(the same process before the DP)",
    "maps_build_wall_s": "<= 0.5 s",
    "kernel_compile_s": "(once per machine: numba's cache)",
    "optimize_wall_s": "<= 30 s (popsize 12 x 10, point, 2 workers)",
}
"""The SPEC §10 goal of each key (or what it is, where the SPEC sets no goal)."""

BENCHMARKS = (
    "maps build (benchmarks/maps.py)",
    "HEVLap-v0 realtime factors, MuJoCo, bare mj_step and point chassis (benchmarks/lap.py)",
    "vector env steps/s and peak RSS, N = 1024, in a subprocess (benchmarks/vector.py)",
    "single env steps/s, N = 1 (benchmarks/vector.py)",
    "HEVCycle-v0 UDDS wall time (benchmarks/vector.py)",
    "FASTSim 3 UDDS wall time (benchmarks/vector.py)",
    "DP on WLTC, 401 SOC x 41 splits (agents/dp.py)",
    "DP on WLTC, 1601 SOC x 81 splits, and peak RSS, in a subprocess (benchmarks/dp.py)",
    "kernel compile time, in fresh subprocesses (benchmarks/compile.py)",
    "design loop, popsize 12 x 10 generations, in a subprocess (benchmarks/optimize.py)",
)
"""What :func:`run_bench` measures, in order (its progress lines name them); the last one
only with ``optimize=True``."""


def peak_rss_MiB() -> float:
    """Return this process's peak resident set size so far [MiB].

    On Linux the high-water mark of the process's own memory (``VmHWM`` of
    ``/proc/self/status``): ``ru_maxrss`` would not do there, as a process started from a
    bigger one inherits its parent's peak across fork and exec. Elsewhere ``ru_maxrss``.
    """
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0  # kB
    except OSError:
        pass
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 1024.0  # bytes on macOS, KiB


def machine() -> dict[str, Any]:
    """Return what the figures depend on: date, CPUs, load, versions, numba's threads."""
    import numba

    try:
        load = round(os.getloadavg()[0], 2)
    except OSError:
        load = None
    return {
        "date": datetime.date.today().isoformat(),
        "cpus": os.cpu_count(),
        "load_average_1min": load,
        "python": platform.python_version(),
        "numba": numba.__version__,
        "numba_threads": numba.config.NUMBA_NUM_THREADS,
    }


def _load(name: str):
    path = BENCH_DIR / f"{name}.py"
    if not path.exists():
        raise ImportError(f"{path} not found: `hev-gym bench` runs from a source checkout of hev-gym")
    spec = importlib.util.spec_from_file_location(f"hev_gym_bench_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def run_script(name: str, *args: str, timeout_s: float = 1800.0) -> dict[str, Any]:
    """Return the JSON object ``benchmarks/<name>.py *args`` prints, run in a new process."""
    path = BENCH_DIR / f"{name}.py"
    if not path.exists():
        raise ImportError(f"{path} not found: `hev-gym bench` runs from a source checkout of hev-gym")
    env = dict(os.environ, MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, str(path), *args], env=env, capture_output=True,
                          text=True, timeout=timeout_s)
    if done.returncode != 0 or "{" not in done.stdout:
        raise RuntimeError(f"benchmarks/{name}.py {' '.join(args)} failed "
                           f"(exit {done.returncode}):\n{done.stderr[-3000:]}")
    return json.loads(done.stdout[done.stdout.index("{"):])


def run_bench(
    vehicle: str = "thesis_neutral", vector_steps: int = 20, progress: bool = False,
    optimize: bool = False,
) -> dict[str, Any]:
    """Return the SPEC §10 benchmark object, every figure measured now.

    ``progress``: print to stderr which benchmark runs (one line as each starts) and the
    total wall time at the end. ``optimize``: also run the design loop (else
    ``optimize_wall_s`` is None). A benchmark that fails leaves its keys None and its
    error under ``errors`` (and on stderr with ``progress``); the others still run.
    """
    t_all = time.perf_counter()
    todo = BENCHMARKS if optimize else BENCHMARKS[:-1]
    out: dict[str, Any] = {"machine": machine()}
    errors: dict[str, str] = {}

    def lap() -> dict[str, Any]:
        r = _load("lap").measure(vehicle)
        return {k: r[k] for k in ("lap_mujoco_realtime_factor", "mujoco_floor_realtime_factor",
                                  "lap_mujoco_over_floor", "lap_point_realtime_factor")}

    def vector() -> dict[str, Any]:
        r = run_script("vector", "--vector-only", "--json", "--num-envs", "1024",
                       "--steps", str(vector_steps))
        return {"vector_steps_per_s": r["vector_steps_per_s"], "vector_peak_MiB": r["vector_peak_MiB"],
                "vector_baseline_MiB": r["vector_peak_before_env_MiB"]}

    def udds() -> dict[str, Any]:
        wall, _ = _load("vector").single_udds_wall_s()
        return {"cycle_udds_wall_s": wall}

    def fastsim() -> dict[str, Any]:
        fsim = _load("vector").fastsim_udds_wall_s()
        wall = out.get("cycle_udds_wall_s")
        return {"fastsim_udds_wall_s": fsim,
                "cycle_vs_fastsim_ratio": wall / fsim if fsim and wall else None}

    def dp() -> dict[str, Any]:
        from hev_gym.agents.dp import solve_dp

        t0 = time.perf_counter()
        r = solve_dp({"vehicle": vehicle, "cycle": "WLTC"}, soc_points=401, split_points=41,
                     progress=False)
        return {"dp_wltc_wall_s": r.wall_s,
                "dp_wltc_total_with_rollouts_s": time.perf_counter() - t0}

    def dp_fine() -> dict[str, Any]:
        r = run_script("dp", "--soc-points", "1601", "--split-points", "81", "--no-replay",
                       "--no-progress")
        return {"dp_wltc_fine_wall_s": r["dp_wltc_wall_s"], "dp_wltc_fine_peak_MiB": r["peak_rss_MiB"],
                "dp_wltc_fine_baseline_MiB": r["peak_rss_before_dp_MiB"]}

    steps = [
        (("maps_build_wall_s",), lambda: {"maps_build_wall_s": _load("maps").measure()["maps_build_wall_s"]}),
        (("lap_mujoco_realtime_factor", "mujoco_floor_realtime_factor", "lap_mujoco_over_floor",
          "lap_point_realtime_factor"), lap),
        (("vector_steps_per_s", "vector_peak_MiB", "vector_baseline_MiB"), vector),
        (("vector_steps_per_s_n1",),
         lambda: {"vector_steps_per_s_n1": _load("vector").single_env_steps_per_s()}),
        (("cycle_udds_wall_s",), udds),
        (("fastsim_udds_wall_s", "cycle_vs_fastsim_ratio"), fastsim),
        (("dp_wltc_wall_s", "dp_wltc_total_with_rollouts_s"), dp),
        (("dp_wltc_fine_wall_s", "dp_wltc_fine_peak_MiB", "dp_wltc_fine_baseline_MiB"), dp_fine),
        (("kernel_compile_s",),
         lambda: {"kernel_compile_s": _load("compile").measure()["kernel_compile_s"]}),
        (("optimize_wall_s",),
         lambda: {"optimize_wall_s": run_script("optimize", "--json")["optimize_wall_s"]}),
    ]
    for i, (what, (keys, fn)) in enumerate(zip(todo, steps, strict=False), start=1):
        if progress:
            print(f"bench: [{i}/{len(todo)}] {what} ...", file=sys.stderr, flush=True)
        try:
            out.update(fn())
        except Exception as exc:  # reported; the other benchmarks still run
            out.update(dict.fromkeys(keys))
            errors[keys[0]] = f"{type(exc).__name__}: {str(exc).strip()[-2000:]}"
            if progress:
                print(f"bench: [{i}/{len(todo)}] failed: {errors[keys[0]]}", file=sys.stderr, flush=True)
    out.setdefault("optimize_wall_s", None)
    if errors:
        out["errors"] = errors
    if progress:
        print(f"bench: done in {time.perf_counter() - t_all:.1f} s", file=sys.stderr, flush=True)
    return out


def markdown_table(result: dict[str, Any]) -> str:
    """Return the benchmark object as a markdown table with the goals (the machine above)."""
    lines = []
    if isinstance(result.get("machine"), dict):
        lines += [", ".join(f"{k} {v}" for k, v in result["machine"].items()), ""]
    lines += ["| figure | measured | goal |", "|---|---|---|"]
    for k, v in result.items():
        if k in ("machine", "errors"):
            continue
        vs = f"{v:.4g}" if isinstance(v, float) else ("not run" if v is None else str(v))
        lines.append(f"| `{k}` | {vs} | {GOALS.get(k, '')} |")
    for k, err in (result.get("errors") or {}).items():
        lines += ["", f"`{k}` failed: {err.splitlines()[-1] if err else ''}"]
    return "\n".join(lines)


def add_bench_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hev-gym bench [--json] [--optimize]``."""
    p = subparsers.add_parser("bench", help="run every benchmark (SPEC §10) and print the figures")
    p.add_argument("--json", action="store_true", help="print the SPEC §10 JSON object")
    p.add_argument("--vehicle", default="thesis_neutral")
    p.add_argument("--optimize", action="store_true",
                   help="also time the design loop (optimize_wall_s; about a minute on two cores)")
    p.add_argument("--no-progress", dest="progress", action="store_false",
                   help="print nothing on stderr (by default: which benchmark runs)")
    p.set_defaults(func=cmd_bench)


def cmd_bench(args: argparse.Namespace) -> int:
    """Run the benchmarks (progress on stderr); print JSON or a markdown table on stdout.

    Exit status 1 when a benchmark failed (its keys are null, its error under ``errors``)."""
    r = run_bench(args.vehicle, progress=getattr(args, "progress", True),
                  optimize=getattr(args, "optimize", False))
    print(json.dumps(r, indent=2) if args.json else markdown_table(r))
    return 1 if r.get("errors") else 0
