"""The README's Results tables are the ones rendered from the stored `hev-gym compare` JSON."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _module(name: str = "make_results"):
    spec = importlib.util.spec_from_file_location(name, ROOT / "docs" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_readme_results_are_rendered_from_the_stored_compare_output():
    mod = _module()
    text = (ROOT / "README.md").read_text()
    assert mod.updated_readme(text) == text, "run: python docs/make_results.py"


def test_stored_results_are_compare_rows_with_dp_as_reference():
    mod = _module()
    paths = [mod.RESULTS / f"{stem}.json" for stem in mod.ORDER]
    assert all(p.exists() for p in paths)
    for path in paths:
        rows = json.loads(path.read_text())
        policies = [r["policy"] for r in rows]
        assert "dp" in policies, path
        for r in rows:
            assert {"soc_corrected_fuel_L_per_100km", "gap_to_dp_pct", "fuel_g",
                    "soc_correction_efficiency"} <= set(r), path
            assert r["completed"], (path, r["policy"])
        dp = rows[policies.index("dp")]["soc_corrected_fuel_L_per_100km"]
        assert all(r["soc_corrected_fuel_L_per_100km"] >= dp for r in rows), path


def test_a_changed_number_makes_the_check_fail():
    mod = _module()
    text = (ROOT / "README.md").read_text()
    block = text.split(mod.BEGIN, 1)[1].split(mod.END, 1)[0]
    row = next(line for line in block.splitlines() if line.startswith("| `"))
    stale = text.replace(row, row.replace("|", "| 0 |", 2), 1)
    assert stale != text
    assert mod.updated_readme(stale) == text


def test_rl_page_is_rendered_from_the_stored_agent_results():
    mod = _module("make_rl")
    data = json.loads(mod.OUT_JSON.read_text())
    assert mod.PAGE.read_text() == mod.page(data), "run: python docs/make_rl.py --render"
    assert mod.FIGURE.exists() and mod.FIGURE.stat().st_size > 10_000


def test_rl_results_are_means_over_three_training_seeds_on_four_cycles():
    """Every group's mean and std are those of its seeds' own results; the shipped groups
    have >= 3 training seeds; "beats A-ECMS" is what the numbers say."""
    import numpy as np

    mod = _module("make_rl")
    data = json.loads(mod.OUT_JSON.read_text())
    assert data["cycles"] == ["WLTC", "UDDS", "HWFET", "NEDC"]
    for name in ("cycle_ppo", "cycle_sac"):
        g = data["groups"][name]
        assert len({r["seed"] for r in g["runs"]}) >= 3, name
        for c in data["cycles"]:
            vals = [r["cycles"][c]["soc_corrected_fuel_L_per_100km"] for r in g["runs"]]
            assert all(r["cycles"][c]["completed"] for r in g["runs"])
            assert g["mean"][c] == pytest.approx(np.mean(vals), rel=1e-12)
            assert g["std"][c] == pytest.approx(np.std(vals), rel=1e-9, abs=1e-12)
            ref = data["aecms"][c]["soc_corrected_fuel_L_per_100km"]
            assert g["beats_aecms"][c] == (g["mean"][c] < ref)
        for r in g["runs"]:
            assert r["training_wall_time_s"] <= 30 * 60  # each run within the 30-min budget
            assert r["curve"] and all(p["wall_s"] is not None for p in r["curve"])


def test_the_lap_agents_results_are_the_track_tables_rows_over_three_seeds():
    """rl_lap.json's per-seed returns are the seed group's member rows of the stored track
    tables; its means and stds are those of the seeds; "beats A-ECMS" and the gap to DP are
    what the numbers say; every run kept to the 30-min budget."""
    import numpy as np

    mod = _module("make_rl")
    data = json.loads(mod.LAP_JSON.read_text())
    assert data["tracks"] == ["reference", "random:1001", "random:1002", "random:1003"]
    assert {"lap_ppo_k2", "lap_ppo_plan", "lap_eq_ppo", "lap_split_grid"} <= set(data["groups"])
    tables = {t: json.loads(mod._track_file(t).read_text()) for t in data["tracks"]}
    for g in data["groups"].values():
        names = [r["name"] for r in g["runs"]]
        assert len(set(names)) >= 3
        for t in data["tracks"]:
            group = next(r for r in tables[t] if r.get("n_training_seeds") and sorted(
                Path(m["policy"]).stem for m in r["training_seeds"]) == sorted(names))
            members = {Path(m["policy"]).stem: m["return"] for m in group["training_seeds"]}
            vals = [r["tracks"][t]["return"] for r in g["runs"]]
            assert vals == [members[n] for n in names]  # copied, not recomputed
            assert g["mean"][t] == pytest.approx(np.mean(vals), rel=1e-12)
            assert g["mean"][t] == pytest.approx(group["return"], rel=1e-12)
            assert g["std"][t] == pytest.approx(np.std(vals), rel=1e-9, abs=1e-12)
            base = data["baselines"][t]
            assert g["beats_aecms"][t] == (g["mean"][t] > base["aecms"]["return"])
            dp = base["dp"]["return"]
            assert g["gap_to_dp_pct"][t] == pytest.approx(100.0 * (dp - g["mean"][t]) / abs(dp),
                                                          rel=1e-12)
        for r in g["runs"]:
            assert r["training_wall_time_s"] <= 30 * 60
            assert "random:1001" not in r["training_tracks"]  # the unseen tracks stay unseen
            assert r["curve"] and all(p["wall_s"] is not None for p in r["curve"])
    assert mod.LAP_FIGURE.exists() and mod.LAP_FIGURE.stat().st_size > 10_000
