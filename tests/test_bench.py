"""`hev-gym bench` plumbing (the benchmarks themselves are not timed tests, SPEC §10)."""

from __future__ import annotations

import pytest

import hev_gym.bench as bench


def test_every_benchmark_script_loads_and_has_its_entry_point():
    assert callable(bench._load("maps").measure)
    assert callable(bench._load("lap").measure)
    vec = bench._load("vector")
    assert callable(vec.vector_steps_per_s) and callable(vec.single_udds_wall_s)
    assert callable(vec.fastsim_udds_wall_s)


def test_missing_script_says_what_is_needed(monkeypatch, tmp_path):
    monkeypatch.setattr(bench, "BENCH_DIR", tmp_path)
    with pytest.raises(ImportError, match="source checkout"):
        bench._load("maps")


def test_markdown_table_lists_every_key_with_its_goal():
    keys = ["lap_mujoco_realtime_factor", "mujoco_floor_realtime_factor", "lap_point_realtime_factor",
            "cycle_udds_wall_s", "fastsim_udds_wall_s", "cycle_vs_fastsim_ratio", "vector_steps_per_s",
            "dp_wltc_wall_s", "maps_build_wall_s"]
    assert set(keys) <= set(bench.GOALS)
    table = bench.markdown_table({k: 1.5 for k in keys})
    for k in keys:
        assert f"`{k}`" in table
    assert "<= 0.5 s" in table


def test_bench_names_each_benchmark_on_stderr_and_keeps_json_on_stdout(monkeypatch, capsys):
    import argparse
    import json
    import types

    import agents.dp

    fake = {
        "maps": types.SimpleNamespace(measure=lambda: {"maps_build_wall_s": 0.1}),
        "lap": types.SimpleNamespace(measure=lambda vehicle: {
            "lap_mujoco_realtime_factor": 60.0, "mujoco_floor_realtime_factor": 300.0,
            "lap_point_realtime_factor": 2000.0}),
        "vector": types.SimpleNamespace(
            vector_steps_per_s=lambda n, steps, dt, policy: 1e6,
            single_udds_wall_s=lambda: (0.5, None),
            fastsim_udds_wall_s=lambda: 1.0),
    }
    monkeypatch.setattr(bench, "_load", lambda name: fake[name])
    monkeypatch.setattr(agents.dp, "solve_dp", lambda *a, **k: types.SimpleNamespace(wall_s=1.5))
    p = argparse.ArgumentParser()
    bench.add_bench_parser(p.add_subparsers(dest="command"))
    assert bench.cmd_bench(p.parse_args(["bench", "--json"])) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["dp_wltc_wall_s"] == 1.5
    for i, what in enumerate(bench.BENCHMARKS, start=1):
        assert f"bench: [{i}/{len(bench.BENCHMARKS)}] {what} ..." in err
    assert "bench: done in" in err
    assert bench.cmd_bench(p.parse_args(["bench", "--json", "--no-progress"])) == 0
    assert capsys.readouterr().err == ""
