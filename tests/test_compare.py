"""hev-gym compare: rows of SPEC §6 plus gap_to_dp_pct, table and JSON."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from hev_gym.analysis.compare import add_compare_parser, cmd_compare, compare, format_compare_table

T_S = np.arange(0.0, 61.0)
CYCLE = (T_S, np.interp(T_S, [0, 5, 25, 45, 55, 60], [0, 0, 12, 12, 0, 0]))
ROW_KEYS = {
    "policy", "vehicle", "cycle", "completed", "failure", "distance_m", "fuel_g",
    "fuel_L_per_100km", "Et_MJ", "Ee_MJ", "energy_MJ", "regen_MJ", "soc_start", "soc_end",
    "FO", "alpha", "sim_s", "wall_s", "realtime_factor", "speed_rmse_kmh",
    "soc_corrected_fuel_L_per_100km", "wheel_positive_MJ", "gap_to_dp_pct",
    "soc_correction_efficiency", "soc_correction_source", "dp_bound_g", "gap_to_dp_bound_pct",
    "return", "delta_soc", "objective",
}


@pytest.fixture(scope="module")
def rows():
    return compare(
        "thesis_neutral", cycle=CYCLE, policies=("aecms", "rule", "dp"),
        dp_options={"soc_points": 101, "split_points": 21, "soc_window": (0.59, 0.61)},
    )


def test_rows_have_the_spec_keys_and_gaps(rows):
    assert [r["policy"] for r in rows] == ["aecms", "rule", "dp"]
    for r in rows:
        assert set(r) == ROW_KEYS
        assert r["completed"]
    dp = rows[-1]
    assert dp["gap_to_dp_pct"] == pytest.approx(0.0, abs=1e-12)
    for r in rows[:-1]:
        expect = 100 * (r["soc_corrected_fuel_L_per_100km"] / dp["soc_corrected_fuel_L_per_100km"] - 1)
        assert r["gap_to_dp_pct"] == pytest.approx(expect)
    assert "gap to DP" in format_compare_table(rows)


def test_with_dp_fuel_is_corrected_at_the_dp_marginal_cost_of_charge(rows):
    from hev_gym.components.vehicle import load_vehicle
    from hev_gym.core.constants import GASOLINE_DENSITY_KG_L, GASOLINE_LHV_J_KG

    pack = load_vehicle("thesis_neutral").battery.energy_J
    for r in rows:
        assert r["soc_correction_source"] == "dp_marginal"
        eta = r["soc_correction_efficiency"]
        assert 0.1 < eta < 0.5
        kg = r["fuel_g"] / 1e3 + (r["soc_start"] - r["soc_end"]) * pack / (eta * GASOLINE_LHV_J_KG)
        l100 = kg / GASOLINE_DENSITY_KG_L / (r["distance_m"] / 1e5)
        assert r["soc_corrected_fuel_L_per_100km"] == pytest.approx(l100, rel=2e-3)


def test_dp_bound_rows_carry_the_bound_or_none(rows):
    """The bound itself is tested in tests/agents/test_dp.py; on this 60 s cycle (a few
    grams of fuel) it is only as good as the DP's terminal-SOC tolerance, λ·1e-4 ≈ 1.5 g."""
    window = (0.59, 0.61)  # the DP's SOC window in the fixture
    for r in rows:
        if window[0] <= r["soc_end"] <= window[1]:
            assert r["dp_bound_g"] > 0.0
            assert r["gap_to_dp_bound_pct"] == pytest.approx(
                100 * (r["fuel_g"] / r["dp_bound_g"] - 1))
        else:
            assert r["dp_bound_g"] is None and r["gap_to_dp_bound_pct"] is None
    assert abs(rows[-1]["gap_to_dp_bound_pct"]) < 2.0  # dp against its own bound


def test_without_dp_the_gap_is_none():
    rows = compare("thesis_neutral", cycle=CYCLE, policies=("rule",))
    assert rows[0]["gap_to_dp_pct"] is None
    assert rows[0]["soc_correction_source"] == "default"
    assert rows[0]["soc_correction_efficiency"] == 0.30


def test_track_compare_has_a_dp_row_replayed_in_the_lap_env(tmp_path):
    traces = {}
    rows = compare("thesis_neutral", track="reference", chassis="point",
                   policies=("dp", "aecms"), traces=traces)
    assert [r["policy"] for r in rows] == ["dp", "aecms"]
    dp, aecms = rows
    assert dp["completed"] and dp["track"] == "reference"
    assert dp["gap_to_dp_pct"] == 0.0
    assert dp["lap_time_s"] == pytest.approx(aecms["lap_time_s"], rel=0.02)  # the driver sets it
    assert dp["fuel_g"] != aecms["fuel_g"]  # a different split schedule
    from hev_gym.analysis.compare import _make_env, compare_figures

    paths = compare_figures(traces, _make_env("thesis_neutral", None, "reference", "point"),
                            tmp_path, prefix="reference")
    assert len(paths) == 1 + 2 * len(traces)
    assert all(p.exists() and p.stat().st_size > 1000 for p in paths)


def test_cli_json_is_a_list_of_rows(capsys, tmp_path):
    p = argparse.ArgumentParser()
    add_compare_parser(p.add_subparsers(dest="command"))
    csv = tmp_path / "c.csv"
    csv.write_text("time_s,speed_kmh\n" + "\n".join(f"{t:g},{v * 3.6:g}" for t, v in zip(*CYCLE, strict=True)))
    args = p.parse_args(["compare", "--cycle", str(csv), "--policies", "rule,ecms", "--ecms-s", "2.5", "--json"])
    assert cmd_compare(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert isinstance(out, list) and [r["policy"] for r in out] == ["rule", "ecms"]
    assert set(out[0]) == ROW_KEYS


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({}, "exactly one"),
        ({"cycle": CYCLE, "track": "reference"}, "exactly one"),
        ({"cycle": CYCLE, "policies": ("magic",)}, "unknown policy"),
        ({"cycle": CYCLE, "policies": ()}, "no policies"),
    ],
)
def test_bad_requests_raise_one_line_value_errors(kwargs, match):
    with pytest.raises(ValueError, match=match) as e:
        compare("thesis_neutral", **kwargs)
    assert "\n" not in str(e.value)


def test_cli_progress_goes_to_stderr_and_json_stays_valid_on_stdout(capsys, tmp_path):
    p = argparse.ArgumentParser()
    add_compare_parser(p.add_subparsers(dest="command"))
    csv = tmp_path / "c.csv"
    csv.write_text("time_s,speed_kmh\n" + "\n".join(f"{t:g},{v * 3.6:g}" for t, v in zip(*CYCLE, strict=True)))
    args = p.parse_args(["compare", "--cycle", str(csv), "--policies", "rule,dp", "--json"])
    assert cmd_compare(args) == 0
    captured = capsys.readouterr()
    assert [r["policy"] for r in json.loads(captured.out)] == ["rule", "dp"]
    err = captured.err
    for line in ("compare: [1/2] rule ...", "compare: [2/2] dp ..."):
        assert line in err
    assert "compare: [1/2] rule: done in" in err and "compare: [2/2] dp: done in" in err
    assert "DP c: done in" in err  # the DP's own line (stderr is not a terminal here)
    quiet = p.parse_args(["compare", "--cycle", str(csv), "--policies", "rule", "--no-progress"])
    assert cmd_compare(quiet) == 0
    assert capsys.readouterr().err == ""
