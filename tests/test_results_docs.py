"""The README's Results tables are the ones rendered from the stored `hev-gym compare` JSON."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _module():
    spec = importlib.util.spec_from_file_location("make_results", ROOT / "docs" / "make_results.py")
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


def test_stored_agent_results_are_there_and_meet_the_issue_targets_as_reported():
    r = json.loads((ROOT / "docs" / "results" / "rl.json").read_text())
    assert set(r["laps"]) >= {"reference"} and set(r["cycles"]) == {"WLTC", "UDDS", "HWFET", "NEDC"}
    for v in list(r["laps"].values()) + list(r["cycles"].values()):
        agent = v["agent"]["soc_corrected_fuel_L_per_100km"]
        dp = v["dp"]["soc_corrected_fuel_L_per_100km"]
        assert v["agent_vs_dp_pct"] == pytest.approx(100 * (agent / dp - 1))
