"""`hev-gym bench` plumbing (the benchmarks themselves are not timed tests, SPEC §10)."""

from __future__ import annotations

import argparse
import json
import sys
import types

import pytest

import hev_gym.analysis.bench as bench

SPEC_KEYS = [
    "lap_mujoco_realtime_factor", "mujoco_floor_realtime_factor", "lap_point_realtime_factor",
    "cycle_udds_wall_s", "fastsim_udds_wall_s", "cycle_vs_fastsim_ratio", "vector_steps_per_s",
    "vector_steps_per_s_n1", "dp_wltc_wall_s", "dp_wltc_fine_wall_s", "maps_build_wall_s",
    "kernel_compile_s", "optimize_wall_s", "dp_wltc_fine_peak_MiB", "vector_peak_MiB",
]
"""Every key SPEC §10 names (figures, goals and memory)."""


def test_every_benchmark_script_loads_and_has_its_entry_point():
    assert callable(bench._load("maps").measure)
    assert callable(bench._load("lap").measure)
    assert callable(bench._load("compile").measure)
    vec = bench._load("vector")
    assert callable(vec.vector_steps_per_s) and callable(vec.single_udds_wall_s)
    assert callable(vec.fastsim_udds_wall_s) and callable(vec.single_env_steps_per_s)
    for name in ("dp", "optimize", "powertrain", "chassis"):
        assert (bench.BENCH_DIR / f"{name}.py").exists()


def test_missing_script_says_what_is_needed(monkeypatch, tmp_path):
    monkeypatch.setattr(bench, "BENCH_DIR", tmp_path)
    with pytest.raises(ImportError, match="source checkout"):
        bench._load("maps")
    with pytest.raises(ImportError, match="source checkout"):
        bench.run_script("dp")


def test_run_script_reads_the_json_a_script_prints_and_names_a_failure(monkeypatch, tmp_path):
    monkeypatch.setattr(bench, "BENCH_DIR", tmp_path)
    (tmp_path / "ok.py").write_text(
        "import json, sys\nprint('a line first')\nprint(json.dumps({'args': sys.argv[1:]}, indent=2))\n")
    assert bench.run_script("ok", "--json", "3") == {"args": ["--json", "3"]}
    (tmp_path / "bad.py").write_text("import sys\nprint('what went wrong', file=sys.stderr)\nsys.exit(3)\n")
    with pytest.raises(RuntimeError, match="(?s)bad.py.*exit 3.*what went wrong"):
        bench.run_script("bad")


def test_peak_rss_is_a_plausible_size_in_MiB():
    assert 10.0 < bench.peak_rss_MiB() < 1e6


def test_a_subprocess_reports_its_own_peak_not_its_parents():
    import subprocess

    import numpy as np

    ballast = np.ones(200 * 2**20 // 8)  # 200 MiB in this process
    code = "import hev_gym.analysis.bench as b; print(b.peak_rss_MiB())"
    child = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                 check=True).stdout)
    assert child < bench.peak_rss_MiB() - 150.0
    del ballast


def test_markdown_table_lists_every_key_with_its_goal():
    assert set(SPEC_KEYS) <= set(bench.GOALS)
    result = {"machine": bench.machine(), **{k: 1.5 for k in SPEC_KEYS}, "optimize_wall_s": None}
    table = bench.markdown_table(result)
    for k in SPEC_KEYS:
        assert f"`{k}`" in table
    assert "<= 0.5 s" in table and "`optimize_wall_s` | not run |" in table
    assert table.splitlines()[0].startswith("date ")


def test_goals_are_those_of_spec_10():
    g = bench.GOALS
    assert g["lap_point_realtime_factor"] == ">= 2000"
    assert g["lap_mujoco_realtime_factor"] == ">= 200" and g["lap_mujoco_over_floor"] == ">= 0.5"
    assert g["dp_wltc_wall_s"].startswith("<= 0.5 s") and g["dp_wltc_fine_wall_s"].startswith("<= 5 s")
    assert g["vector_steps_per_s"].startswith(">= 1e6") and g["cycle_vs_fastsim_ratio"].startswith("<= 1.0")
    assert g["optimize_wall_s"].startswith("<= 30 s") and g["maps_build_wall_s"] == "<= 0.5 s"
    assert g["vector_peak_MiB"] == "<= 300 MiB" and g["dp_wltc_fine_peak_MiB"].startswith("<= 1536 MiB")


def _fake_bench(monkeypatch):
    import hev_gym.agents.dp

    fake = {
        "maps": types.SimpleNamespace(measure=lambda: {"maps_build_wall_s": 0.1}),
        "lap": types.SimpleNamespace(measure=lambda vehicle: {
            "lap_mujoco_realtime_factor": 60.0, "mujoco_floor_realtime_factor": 300.0,
            "lap_mujoco_over_floor": 0.2, "lap_point_realtime_factor": 2000.0}),
        "vector": types.SimpleNamespace(
            vector_steps_per_s=lambda n, steps, dt, policy: 1e6,
            single_env_steps_per_s=lambda: 2e4,
            single_udds_wall_s=lambda: (0.5, None),
            fastsim_udds_wall_s=lambda: 1.0),
        "compile": types.SimpleNamespace(measure=lambda: {"kernel_compile_s": 30.0}),
    }
    scripts = {
        "vector": {"vector_steps_per_s": 1e6, "vector_peak_MiB": 250.0,
                   "vector_peak_before_env_MiB": 200.0},
        "dp": {"dp_wltc_wall_s": 4.0, "peak_rss_MiB": 400.0, "peak_rss_before_dp_MiB": 210.0},
        "optimize": {"optimize_wall_s": 25.0},
    }
    ran = []
    monkeypatch.setattr(bench, "_load", lambda name: fake[name])
    monkeypatch.setattr(bench, "run_script", lambda name, *a, **k: ran.append((name, a)) or scripts[name])
    monkeypatch.setattr(hev_gym.agents.dp, "solve_dp", lambda *a, **k: types.SimpleNamespace(wall_s=1.5))
    return ran


def _parse(argv):
    p = argparse.ArgumentParser()
    bench.add_bench_parser(p.add_subparsers(dest="command"))
    return p.parse_args(argv)


def test_bench_names_each_benchmark_on_stderr_and_keeps_json_on_stdout(monkeypatch, capsys):
    ran = _fake_bench(monkeypatch)
    assert bench.cmd_bench(_parse(["bench", "--json"])) == 0
    out, err = capsys.readouterr()
    r = json.loads(out)
    assert set(SPEC_KEYS) <= set(r)
    # the stubs' numbers must come through untouched: exact equality is the point
    assert r["dp_wltc_wall_s"] == 1.5 and r["dp_wltc_fine_wall_s"] == 4.0
    assert r["dp_wltc_fine_peak_MiB"] == 400.0 and r["vector_peak_MiB"] == 250.0
    assert r["dp_wltc_fine_baseline_MiB"] == 210.0 and r["vector_baseline_MiB"] == 200.0
    assert r["vector_steps_per_s_n1"] == 2e4 and r["kernel_compile_s"] == 30.0
    assert r["optimize_wall_s"] is None and r["cycle_vs_fastsim_ratio"] == 0.5
    assert r["machine"]["cpus"] >= 1
    assert ("dp", ("--soc-points", "1601", "--split-points", "81", "--no-replay", "--no-progress")) in ran
    n = len(bench.BENCHMARKS) - 1
    for i, what in enumerate(bench.BENCHMARKS[:-1], start=1):
        assert f"bench: [{i}/{n}] {what} ..." in err
    assert bench.BENCHMARKS[-1] not in err
    assert "bench: done in" in err
    assert bench.cmd_bench(_parse(["bench", "--json", "--no-progress"])) == 0
    assert capsys.readouterr().err == ""


def test_bench_optimize_flag_runs_the_design_loop(monkeypatch, capsys):
    ran = _fake_bench(monkeypatch)
    assert bench.cmd_bench(_parse(["bench", "--json", "--optimize"])) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["optimize_wall_s"] == 25.0
    assert ("optimize", ("--json",)) in ran
    n = len(bench.BENCHMARKS)
    assert f"bench: [{n}/{n}] {bench.BENCHMARKS[-1]} ..." in err


def test_vector_only_reports_the_peak_of_its_process(monkeypatch):
    vec = bench._load("vector")
    monkeypatch.setattr(vec, "vector_steps_per_s", lambda n, steps, dt, policy: 123.0)
    out = vec.main(["--vector-only", "--json", "--num-envs", "4", "--steps", "1"])
    assert out["vector_steps_per_s"] == 123.0
    assert out["vector_peak_MiB"] >= out["vector_peak_before_env_MiB"] > 10.0


def test_a_failing_benchmark_leaves_its_keys_null_and_the_others_run(monkeypatch, capsys):
    ran = _fake_bench(monkeypatch)

    def broken(name, *a, **k):
        if name == "dp":
            raise RuntimeError("benchmarks/dp.py failed (exit 1):\nNameError: boom")
        return {"vector": {"vector_steps_per_s": 1e6, "vector_peak_MiB": 250.0,
                           "vector_peak_before_env_MiB": 200.0}}[name]

    monkeypatch.setattr(bench, "run_script", broken)
    assert bench.cmd_bench(_parse(["bench", "--json"])) == 1
    out, err = capsys.readouterr()
    r = json.loads(out)
    assert r["dp_wltc_fine_wall_s"] is None and r["dp_wltc_fine_peak_MiB"] is None
    assert r["kernel_compile_s"] == 30.0 and r["vector_steps_per_s"] == 1e6
    assert "NameError: boom" in r["errors"]["dp_wltc_fine_wall_s"]
    assert "failed: RuntimeError" in err
    assert "`dp_wltc_fine_wall_s` failed: NameError: boom" in bench.markdown_table(r)
    assert ran == []
