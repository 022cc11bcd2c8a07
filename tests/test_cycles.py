"""Tests for hev_gym.sim.cycles: standard cycles, CSV/array input, errors and cycle queries."""

from __future__ import annotations

import os
import pickle
import sys

import numpy as np
import pytest

from hev_gym.sim import cycles
from hev_gym.sim.cycles import (
    CYCLE_NAMES,
    KMH_PER_M_S,
    DriveCycle,
    MissingCycleDependencyError,
    cycle_from_trace,
    load_cycle,
)


def ramp_cycle() -> DriveCycle:
    """0 -> 10 m/s at 1 m/s^2, 10 s cruise, 10 -> 0 m/s at -2 m/s^2 (analytic reference)."""
    t = np.array([0.0, 10.0, 20.0, 25.0])
    v = np.array([0.0, 10.0, 10.0, 0.0])
    return DriveCycle("ramp", t, v, source="test")


# -- standard cycles against their published lengths -------------------------------------------


@pytest.mark.parametrize(
    ("name", "distance_km", "duration_s", "max_kmh"),
    [
        ("WLTC", 23.27, (1800, 1800), 131.3),  # UN GTR 15 class 3b: 23.266 km
        ("WLTC3a", 23.19, (1800, 1800), 131.3),  # class 3a: 23.194 km
        ("NEDC", 11.0, (1180, 1180), 120.0),  # UNECE R83: 11.007 km
        ("UDDS", 11.99, (1369, 1370), 91.25),  # 40 CFR 86 App. I: 7.45 mi, 56.7 mph
        ("HWFET", 16.5, (765, 765), 96.4),  # 40 CFR 600 App. I: 10.26 mi, 59.9 mph
        ("FTP75", 17.77, (2474, 2474), 91.25),  # 11.04 mi over 1874 s + 600 s soak
    ],
)
def test_standard_cycle_distance_duration_and_top_speed(name, distance_km, duration_s, max_kmh):
    cycle = load_cycle(name)
    assert cycle.name == name
    assert cycle.distance_m / 1000.0 == pytest.approx(distance_km, rel=0.02)
    assert duration_s[0] <= cycle.duration_s <= duration_s[1]
    assert cycle.max_speed_m_s * KMH_PER_M_S == pytest.approx(max_kmh, abs=0.1)
    assert cycle.speed_m_s[0] == 0.0 and cycle.speed_m_s[-1] == 0.0
    assert np.all(np.diff(cycle.time_s) == 1.0)  # every standard cycle is 1 Hz
    assert cycle.source


def test_wltc_mean_speed_matches_gtr15():
    # GTR 15 Annex 1: class 3b averages 46.5 km/h over 1800 s including stops.
    assert load_cycle("WLTC").mean_speed_m_s * KMH_PER_M_S == pytest.approx(46.5, abs=0.1)


def test_wltc_starts_like_gtr15_table():
    # GTR 15 Annex 1 Table A1/12: 0 km/h up to 11 s, then 0.2, 1.7, 5.4, 9.9 km/h.
    v_kmh = load_cycle("WLTC").speed_at(np.arange(16.0)) * KMH_PER_M_S
    np.testing.assert_allclose(v_kmh[:12], 0.0)
    np.testing.assert_allclose(v_kmh[12:16], [0.2, 1.7, 5.4, 9.9], atol=1e-9)


def test_nedc_follows_r83_segment_timing():
    """UNECE R83 Annex 4: ECE-15 = 195 s, repeated 4 times, then the 400 s EUDC."""
    nedc = load_cycle("NEDC")
    v_kmh = nedc.speed_m_s * KMH_PER_M_S
    ece = v_kmh[0:195]
    for k in range(1, 4):
        np.testing.assert_array_equal(v_kmh[195 * k : 195 * (k + 1)], ece)
    # R83 Table 1: idle to 11 s, 0 -> 15 km/h from 11 s to 15 s, 15 km/h to 23 s.
    np.testing.assert_allclose(v_kmh[[10, 11, 15, 23]], [0.0, 0.0, 15.0, 15.0], atol=1e-9)
    np.testing.assert_allclose(np.diff(v_kmh[11:16]), 3.75, atol=1e-9)  # 1.04 m/s^2
    np.testing.assert_allclose(v_kmh[61:86], 32.0, atol=1e-9)  # steady 32 km/h, 61-85 s
    np.testing.assert_allclose(v_kmh[143:156], 50.0, atol=1e-9)  # steady 50 km/h, 143-155 s
    # EUDC (starts at 780 s): 120 km/h for 10 s ending at 1126 s, stopped from 1160 s.
    np.testing.assert_allclose(v_kmh[1116:1126], 120.0, atol=1e-9)
    np.testing.assert_array_equal(v_kmh[1160:], 0.0)
    # R83: ECE-15 is 1.013 km, EUDC 6.955 km (1 Hz trapezoidal sums of the table).
    ece_m = DriveCycle("ece", nedc.time_s[:196], nedc.speed_m_s[:196]).distance_m
    assert ece_m == pytest.approx(1013.0, rel=0.01)
    assert nedc.distance_m - 4 * ece_m == pytest.approx(6955.0, rel=0.01)


def test_ftp75_is_udds_soak_then_first_505_s():
    udds, ftp = load_cycle("UDDS"), load_cycle("FTP75")
    n = len(udds)
    np.testing.assert_array_equal(ftp.speed_m_s[:n], udds.speed_m_s)
    soak = (ftp.time_s > udds.duration_s) & (ftp.time_s <= udds.duration_s + 600.0)
    assert np.count_nonzero(soak) == 600
    np.testing.assert_array_equal(ftp.speed_m_s[soak], 0.0)
    hot = ftp.time_s > udds.duration_s + 600.0
    np.testing.assert_array_equal(ftp.speed_m_s[hot], udds.speed_m_s[1:506])
    first_505 = DriveCycle("b1", udds.time_s[:506], udds.speed_m_s[:506]).distance_m
    assert ftp.distance_m == pytest.approx(udds.distance_m + first_505, rel=1e-12)
    assert ftp.duration_s == udds.duration_s + 600.0 + 505.0


@pytest.mark.parametrize(
    ("alias", "canonical"),
    [
        ("wltc", "WLTC"),
        ("WLTC3b", "WLTC"),
        ("wltc_3b", "WLTC"),
        ("Wltc3A", "WLTC3a"),
        ("nedc", "NEDC"),
        ("udds", "UDDS"),
        ("hwfet", "HWFET"),
        ("ftp-75", "FTP75"),
        (" FTP 75 ", "FTP75"),
    ],
)
def test_names_are_case_insensitive_and_cached(alias, canonical):
    assert load_cycle(alias) is load_cycle(canonical)


def test_every_listed_name_loads():
    for name in CYCLE_NAMES:
        assert load_cycle(name).duration_s > 0.0


def test_resampled_cycles_are_cached():
    assert load_cycle("UDDS", dt_s=0.5) is load_cycle("udds", dt_s=0.5)
    assert load_cycle("UDDS", dt_s=0.5) is not load_cycle("UDDS", dt_s=0.25)


@pytest.mark.parametrize(
    ("typo", "suggestion"),
    [("WLTP", "WLTC"), ("nedcc", "NEDC"), ("hwfte", "HWFET"), ("wltcc", "WLTC")],
)
def test_unknown_name_lists_names_and_suggests_nearest(typo, suggestion):
    with pytest.raises(ValueError) as err:
        load_cycle(typo)
    msg = str(err.value)
    assert repr(typo) in msg
    assert f"did you mean {suggestion!r}" in msg
    for name in CYCLE_NAMES:
        assert name in msg


def test_unknown_name_suggestion_keeps_documented_spelling():
    with pytest.raises(ValueError, match=r"did you mean 'WLTC3a'"):
        load_cycle("wltc3aa")


@pytest.mark.parametrize("bad", [42, None, (np.zeros(3),), {"t": [0, 1]}])
def test_bad_source_type_raises(bad):
    with pytest.raises(ValueError, match="is not a cycle"):
        load_cycle(bad)


# -- missing packages --------------------------------------------------------------------------


@pytest.fixture
def fresh_cache(monkeypatch, tmp_path):
    """No cycle in memory and an empty on-disk trace cache."""
    monkeypatch.setenv("HEV_GYM_CACHE", str(tmp_path / "cache"))
    cycles._builtin_cycle.cache_clear()
    yield tmp_path / "cache"
    cycles._builtin_cycle.cache_clear()


def test_a_fastsim_trace_is_read_from_the_disk_cache_the_second_time(monkeypatch, fresh_cache):
    first = load_cycle("UDDS")
    files = list(fresh_cache.glob("fastsim-*-udds.csv.json"))
    assert len(files) == 1
    cycles._builtin_cycle.cache_clear()
    monkeypatch.setitem(sys.modules, "fastsim", None)  # an import would now fail
    second = load_cycle("UDDS")
    assert np.array_equal(second.time_s, first.time_s)  # the same floats: bit identity is the point
    assert np.array_equal(second.speed_m_s, first.speed_m_s)
    files[0].write_text("{not json")  # a damaged cache file is rebuilt from the package
    cycles._builtin_cycle.cache_clear()
    monkeypatch.delitem(sys.modules, "fastsim")
    assert np.array_equal(load_cycle("UDDS").speed_m_s, first.speed_m_s)


@pytest.mark.parametrize(
    ("name", "package"),
    [
        ("WLTC", "wltp"),
        ("WLTC3a", "wltp"),
        ("NEDC", "wltp"),
        ("UDDS", "fastsim"),
        ("HWFET", "fastsim"),
        ("FTP75", "fastsim"),
    ],
)
def test_missing_package_says_what_to_install(monkeypatch, fresh_cache, name, package):
    # A None entry in sys.modules makes every import of that package fail.
    for module in [m for m in sys.modules if m == package or m.startswith(package + ".")]:
        monkeypatch.delitem(sys.modules, module)
    monkeypatch.setitem(sys.modules, package, None)
    with pytest.raises(ImportError) as err:
        load_cycle(name)
    assert isinstance(err.value, MissingCycleDependencyError)
    assert f"pip install {package}" in str(err.value)
    assert repr(name) in str(err.value)


def test_package_is_only_imported_when_its_cycle_is_asked_for(monkeypatch, fresh_cache):
    monkeypatch.setitem(sys.modules, "fastsim", None)
    assert load_cycle("WLTC").duration_s == 1800.0  # wltp cycles need no fastsim


# -- CSV files ---------------------------------------------------------------------------------


def write(tmp_path, text: str, name: str = "my_cycle.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_csv_round_trip(tmp_path):
    cycle = load_cycle("HWFET")
    path = cycle.to_csv(tmp_path / "hwfet_copy.csv")
    assert path.read_text().splitlines()[0] == "time_s,speed_kmh"
    back = load_cycle(path)
    assert back.name == "hwfet_copy"
    np.testing.assert_array_equal(back.time_s, cycle.time_s)
    np.testing.assert_allclose(back.speed_m_s, cycle.speed_m_s, rtol=1e-11, atol=1e-12)
    assert load_cycle(str(path)) is back  # cached by path, mtime and size


def test_csv_reads_kmh_extra_columns_comments_and_blank_lines(tmp_path):
    path = write(
        tmp_path,
        "# exported trace\nSpeed_kmh, note ,time_s\n0,start,0\n\n36,,1.5\n72, cruise ,3\n",
    )
    cycle = load_cycle(path)
    np.testing.assert_array_equal(cycle.time_s, [0.0, 1.5, 3.0])
    np.testing.assert_allclose(cycle.speed_m_s, [0.0, 10.0, 20.0])
    assert str(path) in cycle.source


def test_csv_edit_is_picked_up(tmp_path):
    path = write(tmp_path, "time_s,speed_kmh\n0,0\n1,3.6\n")
    assert load_cycle(path).max_speed_m_s == pytest.approx(1.0)
    path.write_text("time_s,speed_kmh\n0,0\n1,3.6\n2,7.2\n")
    os.utime(path, ns=(1, 10**9))  # guarantee a new mtime even on coarse filesystems
    assert load_cycle(path).max_speed_m_s == pytest.approx(2.0)


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("", "is empty"),
        (
            "time_s,speed_m_s\n0,0\n1,1\n",
            r"line 1: missing column 'speed_kmh' \(speeds must be given in km/h\)",
        ),
        ("time,speed_kmh\n0,0\n1,1\n", "line 1: missing column 'time_s'"),
        ("0,0\n1,1\n2,2\n", "line 1: missing column 'time_s'"),
        ("time_s,speed_kmh\n0,0\n", "1 data row"),
        ("time_s,speed_kmh\n0,0\n1,fast\n2,3\n", r"line 3: speed_kmh='fast' is not a number"),
        ("time_s,speed_kmh\n0,0\nx,1\n", r"line 3: time_s='x' is not a number"),
        ("time_s,speed_kmh\n0,0\n1,nan\n", r"line 3: speed_kmh='nan' is not finite"),
        ("time_s,speed_kmh\n0,0\n1,5\n2,-1\n", r"line 4: speed_kmh=-1.0 is negative"),
        ("time_s,speed_kmh\n0,0\n2,5\n2,6\n", r"line 4: time_s=2.0 is not greater"),
        ("time_s,speed_kmh\n0,0\n2,5\n1,6\n", r"line 4: time_s=1.0 is not greater"),
        ("time_s,speed_kmh\n1,0\n2,5\n", r"line 2: the first time_s must be 0"),
        ("time_s,speed_kmh\n0,0\n1\n", r"line 3: expected at least 2 comma-separated values"),
    ],
)
def test_bad_csv_names_file_and_problem(tmp_path, text, problem):
    path = write(tmp_path, text)
    with pytest.raises(ValueError, match=problem) as err:
        load_cycle(path)
    assert str(path) in str(err.value)


@pytest.mark.parametrize("missing", ["nope.csv", "some/dir/trace.txt"])
def test_missing_csv_file(tmp_path, missing):
    path = tmp_path / missing
    with pytest.raises(ValueError, match="does not exist") as err:
        load_cycle(str(path))
    assert str(path) in str(err.value)


def test_csv_path_that_is_a_directory(tmp_path):
    with pytest.raises(ValueError, match="is not a file"):
        load_cycle(tmp_path)


# -- arrays and DriveCycle input ---------------------------------------------------------------


def test_tuple_and_list_of_arrays_in_m_s():
    t, v = np.array([0.0, 1.0, 2.0]), np.array([0.0, 2.0, 0.0])
    for source in [(t, v), [t.tolist(), v.tolist()]]:
        cycle = load_cycle(source)
        assert cycle.name == "custom"
        np.testing.assert_array_equal(cycle.speed_m_s, v)
        assert cycle.distance_m == pytest.approx(2.0)


def test_drive_cycle_passes_through_and_resamples():
    cycle = ramp_cycle()
    assert load_cycle(cycle) is cycle
    fine = load_cycle(cycle, dt_s=0.5)
    assert fine is load_cycle(ramp_cycle(), dt_s=0.5)  # equal cycles share the cache entry
    assert len(fine) == 51


@pytest.mark.parametrize("dt", [0.0, -1.0, float("nan"), float("inf"), "x"])
def test_bad_dt_raises(dt):
    with pytest.raises(ValueError, match="dt_s"):
        load_cycle("NEDC", dt_s=dt)


# -- DriveCycle validation: every bad field ----------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"name": ""}, "DriveCycle.name"),
        ({"name": 3}, "DriveCycle.name"),
        ({"source": None}, "DriveCycle.source"),
        ({"time_s": [0.5, 1.0, 2.0]}, r"DriveCycle.time_s\[0\]=0.5 must be 0"),
        ({"time_s": [0.0, 1.0, 1.0]}, r"DriveCycle.time_s must be strictly increasing"),
        ({"time_s": [0.0, 2.0, 1.0]}, r"time_s\[2\]=1.0 <= time_s\[1\]=2.0"),
        ({"time_s": [0.0, 1.0, np.inf]}, r"DriveCycle.time_s\[2\]=inf is not finite"),
        (
            {"time_s": [0.0, 1.0]},
            "DriveCycle.time_s and DriveCycle.speed_m_s must have the same length",
        ),
        ({"time_s": [[0.0, 1.0, 2.0]]}, "DriveCycle.time_s must be 1-D"),
        ({"time_s": ["a", "b", "c"]}, "DriveCycle.time_s=.* is not a numeric array"),
        ({"time_s": [0.0], "speed_m_s": [0.0]}, "DriveCycle.time_s has 1 sample"),
        ({"speed_m_s": [0.0, -0.1, 0.0]}, r"DriveCycle.speed_m_s\[1\]=-0.1 is out of range"),
        ({"speed_m_s": [0.0, np.nan, 0.0]}, r"DriveCycle.speed_m_s\[1\]=nan is not finite"),
        ({"speed_m_s": None}, "DriveCycle.speed_m_s"),
    ],
)
def test_drive_cycle_rejects_bad_field(kwargs, field):
    args = {"name": "c", "time_s": [0.0, 1.0, 2.0], "speed_m_s": [0.0, 1.0, 0.0], "source": "s"}
    args.update(kwargs)
    with pytest.raises(ValueError, match=field):
        DriveCycle(**args)


def test_drive_cycle_copies_and_freezes_its_arrays():
    t, v = np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0])
    cycle = DriveCycle("c", t, v)
    v[1] = 99.0
    assert cycle.speed_m_s[1] == 1.0
    with pytest.raises(ValueError):
        cycle.speed_m_s[1] = 5.0
    with pytest.raises(ValueError):
        load_cycle("WLTC").time_s[0] = 1.0
    with pytest.raises(AttributeError):
        cycle.name = "other"


def test_pickle_equality_and_hash():
    cycle = load_cycle("NEDC")
    back = pickle.loads(pickle.dumps(cycle))
    assert back == cycle and hash(back) == hash(cycle)
    assert not back.speed_m_s.flags.writeable
    assert cycle != load_cycle("WLTC")
    assert "NEDC" in repr(cycle) and "1180" in repr(cycle)


# -- analytic checks of the queries ------------------------------------------------------------


def test_summary_values_of_ramp():
    cycle = ramp_cycle()
    assert cycle.duration_s == 25.0
    assert cycle.distance_m == pytest.approx(50.0 + 100.0 + 25.0)  # triangle, box, triangle
    assert cycle.mean_speed_m_s == pytest.approx(175.0 / 25.0)
    assert cycle.max_speed_m_s == 10.0
    assert len(cycle) == 4


def test_acceleration_is_central_difference():
    t = np.arange(0.0, 11.0)
    cycle = DriveCycle("quad", t, 0.5 * 0.3 * t**2)  # v = a t^2 / 2 -> dv/dt = a t
    acc = cycle.acceleration_m_s2()
    np.testing.assert_allclose(acc[1:-1], 0.3 * t[1:-1], rtol=1e-12)  # exact for a quadratic
    assert acc[0] == pytest.approx(0.3 * 0.5)  # one-sided at the ends
    wltc_acc = load_cycle("WLTC").acceleration_m_s2()
    assert wltc_acc.shape == (1801,) and np.abs(wltc_acc).max() < 2.0  # GTR 15: gentle cycle


def test_acceleration_on_uneven_grid():
    t = np.array([0.0, 1.0, 3.0, 4.0])
    cycle = DriveCycle("lin", t, 2.0 * t)
    np.testing.assert_allclose(cycle.acceleration_m_s2(), 2.0)


def test_speed_at_interpolates_clamps_and_vectorises():
    cycle = ramp_cycle()
    assert cycle.speed_at(5.0) == pytest.approx(5.0)
    assert isinstance(cycle.speed_at(5.0), float)
    np.testing.assert_allclose(
        cycle.speed_at([-1.0, 0.0, 15.0, 22.5, 25.0, 100.0]), [0.0, 0.0, 10.0, 5.0, 0.0, 0.0]
    )
    assert cycle.speed_at(np.zeros((2, 3))).shape == (2, 3)
    with pytest.raises(ValueError, match="t_s"):
        cycle.speed_at([1.0, np.nan])


def test_preview_points_shape_and_end_hold():
    cycle = ramp_cycle()
    np.testing.assert_allclose(cycle.preview(0.0, 4.0, 4), [1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(cycle.preview(24.0, 2.0, 2), [0.0, 0.0])  # past the end
    batch = cycle.preview(np.array([0.0, 10.0, 20.0]), 5.0, 5)
    assert batch.shape == (3, 5)
    np.testing.assert_allclose(batch[1], 10.0)
    np.testing.assert_allclose(batch[2], [8.0, 6.0, 4.0, 2.0, 0.0])


@pytest.mark.parametrize(
    ("args", "name"),
    [
        ((0.0, 0.0, 3), "horizon_s"),
        ((0.0, -1.0, 3), "horizon_s"),
        ((0.0, 5.0, 0), "n"),
        ((0.0, 5.0, 2.5), "n"),
        ((np.inf, 5.0, 3), "t_s"),
    ],
)
def test_preview_rejects_bad_arguments(args, name):
    with pytest.raises(ValueError, match=name):
        ramp_cycle().preview(*args)


def test_resample_keeps_distance_and_covers_the_end():
    wltc = load_cycle("WLTC")
    fine = wltc.resample(0.1)
    assert len(fine) == 18001
    np.testing.assert_allclose(np.diff(fine.time_s), 0.1, rtol=1e-9)
    assert fine.distance_m == pytest.approx(wltc.distance_m, rel=1e-12)  # linear: exact
    np.testing.assert_allclose(fine.speed_at(wltc.time_s), wltc.speed_m_s, atol=1e-12)
    odd = ramp_cycle().resample(2.0)  # 25 s is not a multiple of 2 s
    assert odd.time_s[-1] == 26.0 and odd.speed_m_s[-1] == 0.0
    assert odd.time_s[0] == 0.0 and np.all(np.diff(odd.time_s) == 2.0)
    coarse = ramp_cycle().resample(100.0)
    np.testing.assert_array_equal(coarse.time_s, [0.0, 100.0])
    with pytest.raises(ValueError, match="dt_s"):
        ramp_cycle().resample(-0.1)


# -- recorded traces ---------------------------------------------------------------------------


def test_cycle_from_trace_shifts_time_and_clips_noise():
    t = np.array([12.0, 12.1, 12.2, 12.3])
    v = np.array([-5e-4, 3.0, 4.0, 5.0])
    lap = cycle_from_trace(t, v)
    assert lap.name == "lap" and lap.source == "recorded speed trace"
    np.testing.assert_allclose(lap.time_s, [0.0, 0.1, 0.2, 0.3], atol=1e-12)
    assert lap.speed_m_s[0] == 0.0 and lap.speed_m_s[3] == 5.0
    assert cycle_from_trace(t, np.abs(v), name="lap 3").name == "lap 3"


@pytest.mark.parametrize(
    ("t", "v", "match"),
    [
        (
            [0.0, 1.0, 2.0],
            [0.0, -0.5, 1.0],
            r"cycle_from_trace.speed_m_s\[1\]=-0.5 is out of range",
        ),
        ([0.0, 1.0, 2.0], [0.0, np.nan, 1.0], r"cycle_from_trace.speed_m_s\[1\]=nan is not finite"),
        ([0.0, 1.0, 1.0], [0.0, 1.0, 1.0], "DriveCycle.time_s must be strictly increasing"),
        ([0.0, 1.0], [0.0, 1.0, 1.0], "same length"),
    ],
)
def test_cycle_from_trace_rejects_bad_traces(t, v, match):
    with pytest.raises(ValueError, match=match):
        cycle_from_trace(t, v)
