"""The ``hev-gym`` command: info JSON keys, plots, error handling."""

from __future__ import annotations

import json

import pytest

from hev_gym.apps.cli import main

INFO_KEYS = {
    "vehicle": None,
    "ice": {"displacement_cc", "n_cyl", "max_torque_Nm", "max_torque_rpm", "max_power_kW",
            "max_power_rpm", "max_pmi_bar", "max_pme_bar", "max_indicated_efficiency", "mass_kg",
            "full_load"},
    "etm": {"max_torque_Nm", "base_speed_rpm", "max_power_kW", "turns_per_coil", "n_coils", "mass_kg"},
    "battery": {"n_series", "n_parallel", "n_cells", "voltage_V", "energy_kWh", "mass_kg"},
    "mass_kg": {"total", "chassis", "ice", "gearbox", "differential", "etm", "battery", "fuel", "brakes"},
}


def test_info_json_has_exactly_the_spec_keys(capsys):
    assert main(["info", "thesis_example", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert set(info) == set(INFO_KEYS)
    for group, keys in INFO_KEYS.items():
        if keys is not None:
            assert set(info[group]) == keys, group
    assert info["vehicle"] == "thesis_example"


def test_info_text_and_plots(tmp_path, capsys):
    assert main(["info", "thesis_neutral", "--plots", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "max_torque_Nm" in out
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert "thesis_neutral_bsfc_map.png" in pngs
    assert "thesis_neutral_etm_efficiency_map.png" in pngs
    assert all((tmp_path / p).stat().st_size > 5000 for p in pngs)


def test_info_set_override(capsys):
    assert main(["info", "thesis_neutral", "--json", "--set", "ice.displacement_cc=2000"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["ice"]["displacement_cc"] == pytest.approx(2000.0)


@pytest.mark.parametrize(
    "argv,fragment",
    [
        (["info", "no_such_vehicle"], "unknown vehicle"),
        (["info", "thesis_neutral", "--set", "etm.pole_pair=4"], "did you mean 'etm.pole_pairs'"),
        (["info", "thesis_neutral", "--set", "battery.soc_init"], "KEY=VALUE"),
        (["info", "thesis_neutral", "--set", "ice.displacement_cc=100"], "ice.displacement_cc"),
        (["perf", "no_such_vehicle"], "unknown vehicle"),
    ],
)
def test_errors_exit_2_one_line(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert fragment in err
    assert err.count("\n") == 1
    assert "Traceback" not in err


LAP_KEYS = {
    "policy", "vehicle", "track", "completed", "failure", "lap_time_s", "distance_m", "fuel_g",
    "fuel_L_per_100km", "Et_MJ", "Ee_MJ", "energy_MJ", "regen_MJ", "soc_start", "soc_end", "FO",
    "alpha", "sim_s", "wall_s", "realtime_factor", "soc_corrected_fuel_L_per_100km",
    "wheel_positive_MJ", "return", "objective", "laps", "braking_time_fraction", "pedal_reversals",
}


def test_lap_json_keys_and_plots(tmp_path, capsys):
    assert main(["lap", "--chassis", "point", "--json", "--plots", str(tmp_path)]) == 0
    row = json.loads(capsys.readouterr().out)
    assert set(row) == LAP_KEYS
    assert row["completed"] and row["policy"] == "aecms" and row["track"] == "reference"
    assert row["energy_MJ"] == pytest.approx(row["Et_MJ"] + row["Ee_MJ"])
    names = {p.name for p in tmp_path.glob("*.png")}
    for fig in ("speed_gear", "pedal", "accel_fuel", "track_map", "bsfc_points", "etm_points",
                "energy_split", "mass_split"):
        assert f"thesis_neutral_reference_{fig}.png" in names, fig


@pytest.mark.parametrize(
    "argv,fragment",
    [
        (["lap", "--policy", "nope"], "aecms"),
        (["lap", "--track", "nowhere"], "reference"),
        (["lap", "--policy", "missing_model.zip"], "not found"),
    ],
)
def test_lap_errors_exit_2(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1


def test_cycle_json_row(tmp_path, capsys):
    csv = tmp_path / "c.csv"
    csv.write_text("time_s,speed_kmh\n" + "\n".join(f"{t},{min(t, 40 - t) * 3.0 if t < 40 else 0.0}" for t in range(0, 61)))
    assert main(["cycle", "--cycle", str(csv), "--json", "--plots", str(tmp_path)]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["completed"] and row["cycle"] and "speed_rmse_kmh" in row and "lap_time_s" not in row
    assert any(p.name.endswith("_speed_soc.png") for p in tmp_path.glob("*.png"))


def test_cycle_unknown_policy_exit_2(capsys):
    assert main(["cycle", "--policy", "dpp"]) == 2
    assert "aecms" in capsys.readouterr().err
