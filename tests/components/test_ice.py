"""Tests of the engine model (hev_gym/components/ice.py): thesis §11, App. B, T8-T10."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from hev_gym.components import ice
from hev_gym.components.ice import T8_ENGINE, ICEDesign
from hev_gym.core.constants import GASOLINE_LHV_J_KG, RPM_TO_RAD_S


@pytest.fixture(scope="module")
def engine():
    return T8_ENGINE.build()


# ------------------------------------------------------------------ design: T10, T8, (84)


@pytest.mark.parametrize(
    ("cc", "n_cyl"),
    [
        (500.0, 1), (799.99, 1), (800.0, 2), (1199.99, 2), (1200.0, 3), (1399.99, 3),
        (1400.0, 4), (2199.99, 4), (2200.0, 5), (2599.99, 5), (2600.0, 6), (3799.99, 6),
        (3800.0, 8), (4599.99, 8), (4600.0, 10), (5199.99, 10), (5200.0, 12), (6499.99, 12),
        (6500.0, 16), (8200.0, 16),
    ],
)
def test_t10_cylinder_count_at_bin_edges(cc, n_cyl):
    # T10: half-open bins [a, b[ as printed, the last one [6.5, 8.2] closed
    assert ICEDesign(displacement_cc=cc).n_cylinders == n_cyl


def test_cylinders_override_and_t8_conflict():
    # T8 lists 4 cylinders for 2513 cc although T10 gives 5 for [2.2, 2.6[ l
    assert ICEDesign().n_cylinders == 5
    assert ICEDesign(cylinders=4).n_cylinders == 4
    assert T8_ENGINE.n_cylinders == 4


def test_t8_bore_stroke_and_cylinder_volume():
    d = T8_ENGINE
    assert d.bore_m == pytest.approx(0.10, rel=1e-5)  # T8: B = 10 cm
    assert d.stroke_m == pytest.approx(0.08, rel=1e-5)  # T8: C = 8 cm
    assert d.cylinder_volume_m3 * 1e6 == pytest.approx(628.32, rel=1e-4)  # T8: 2513/4 cc
    # (73) Vcc = π(B/2)²C
    assert math.pi * (d.bore_m / 2) ** 2 * d.stroke_m == pytest.approx(d.cylinder_volume_m3)
    assert d.stroke_m / d.bore_m == pytest.approx(0.8)
    assert d.bdc_volume_m3 / d.clearance_volume_m3 == pytest.approx(11.0)  # τ = VBDC/VTDC


@pytest.mark.parametrize(
    ("cc", "mass_kg"),
    [
        (2513.27, 80.30 + 2.51327e-3 * 28.69e3),
        (500.0, 94.650),  # Fig. 84: 500 cc engine of T16
        (1598.0, 126.163),  # Fig. 91: 1598 cc engine of T20
        (2862.0, 162.430),  # Fig. 98: 2862 cc engine of T24
    ],
)
def test_mass_eq84(cc, mass_kg):
    # (84) mice = 80.30 + Vcc,tot[m³]·28.69e3; the thesis pie charts round Vcc,tot
    assert ICEDesign(displacement_cc=cc).mass_kg == pytest.approx(mass_kg, rel=2e-4)


BAD_VALUES = [
    ("displacement_cc", [499.0, 8201.0, float("nan"), float("inf"), "big"]),
    ("ignition_deg", [-46.0, 21.0, float("nan")]),
    ("intake_open_deg", [299.0, 421.0, float("nan")]),
    ("intake_close_deg", [479.0, 641.0, float("inf")]),
    ("exhaust_open_deg", [89.0, 221.0, float("nan")]),
    ("exhaust_close_deg", [299.0, 421.0, float("-inf")]),
    ("compression_ratio", [5.9, 16.1, float("nan")]),
    ("rod_ratio", [2.4, 5.1, float("nan")]),
    ("stroke_to_bore", [0.49, 1.51, float("nan")]),
    ("combustion_time_s", [0.0, -0.002, 0.0004, 0.0101, float("nan")]),
    ("idle_rpm", [399.0, 2001.0, float("nan")]),
    ("max_rpm", [2999.0, 10001.0, float("inf")]),
    ("cylinders", [-1, 17, 2.5, True]),
]


@pytest.mark.parametrize(
    ("field", "value"), [(f, v) for f, values in BAD_VALUES for v in values]
)
def test_every_bad_design_value_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        ICEDesign(**{field: value})


def test_combustion_must_end_before_exhaust_opens():
    # 20° + 6000 rpm·2 ms (72°) = 92° > θe,o = 90°
    with pytest.raises(ValueError, match="ignition_deg"):
        ICEDesign(ignition_deg=20.0, exhaust_open_deg=90.0)
    ICEDesign(ignition_deg=10.0, exhaust_open_deg=90.0)  # 82° < 90°: fine


@pytest.mark.parametrize("kwargs", [dict(n_throttle=1), dict(n_speed=1), dict(n_throttle=2.5)])
def test_bad_build_arguments_raise(kwargs):
    name = next(iter(kwargs))
    with pytest.raises(ValueError, match=name):
        T8_ENGINE.build(**kwargs)


# ------------------------------------------------------------------ App. B building blocks


def test_cylinder_volume_eq77_limits_and_derivative():
    d = T8_ENGINE
    assert ice.cylinder_volume_m3(d, 0.0) == pytest.approx(d.clearance_volume_m3)
    assert ice.cylinder_volume_m3(d, 180.0) == pytest.approx(d.bdc_volume_m3)
    assert ice.cylinder_volume_m3(d, 720.0) == pytest.approx(d.clearance_volume_m3)
    th = np.linspace(1.0, 719.0, 50)
    h = 1e-4
    numeric = (ice.cylinder_volume_m3(d, th + h) - ice.cylinder_volume_m3(d, th - h)) / (
        2 * math.radians(h))
    assert np.allclose(ice.cylinder_volume_rate_m3_rad(d, th), numeric, rtol=1e-6, atol=1e-12)


def test_intake_law_eq164():
    assert ice.intake_pressure_Pa(0.0) == pytest.approx(0.2 * 100000.0)
    assert ice.intake_pressure_Pa(1.0) == pytest.approx(100000.0)  # p0 − Δpin
    assert ice.intake_pressure_Pa(0.5) == pytest.approx(0.6 * 100000.0)


def test_smoke_properties_eq168_eq169_t28():
    # CH1.8, complete stoichiometric combustion: 1 CO2 + 0.9 H2O + 3.76·1.45 N2
    moles = np.array([1.0, 0.9, 3.76 * 1.45])
    masses = moles * np.array([44.0, 18.0, 28.0])
    assert ice.SMOKE_MOLAR_MASS_KG_MOL * 1e3 == pytest.approx(masses.sum() / moles.sum())
    cp = (masses * np.array([1072.7, 2048.1, 1089.6])).sum() / masses.sum()
    assert ice.CP_SMOKE_J_KGK == pytest.approx(cp)
    assert ice.CP_MIX_J_KGK / ice.CV_MIX_J_KGK == pytest.approx(1.3, abs=1e-4)  # (167)


def test_valve_lift_eq173():
    lmax = 0.012
    assert ice.valve_lift_m(450.0, 360.0, 540.0, lmax) == pytest.approx(lmax)
    assert ice.valve_lift_m([350.0, 360.0, 540.0, 600.0], 360.0, 540.0, lmax).tolist() == [0.0] * 4


def test_valve_area_eq170_172_continuous_and_port_limited():
    v = ice.intake_valve(T8_ENGINE)
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    l1 = v.seat_width_m / (s * c)  # (170)/(171) boundary
    l2 = v.seat_width_m * math.tan(math.radians(30)) + math.sqrt(
        ((v.port_diameter_m**2 - v.stem_diameter_m**2) / (4 * v.mean_seat_diameter_m)) ** 2
        - v.seat_width_m**2)  # (171)/(172) boundary
    for edge in (l1, l2):
        lo, hi = v.flow_area_m2([edge * (1 - 1e-9), edge * (1 + 1e-9)])
        assert lo == pytest.approx(hi, rel=1e-6)
    port = math.pi / 4 * (v.port_diameter_m**2 - v.stem_diameter_m**2)
    assert v.flow_area_m2(v.max_lift_m) == pytest.approx(port)  # (172) at full lift
    areas = v.flow_area_m2(np.linspace(0.0, v.max_lift_m, 200))
    assert areas[0] == 0.0 and np.all(np.diff(areas) >= -1e-15)


@pytest.mark.parametrize("gamma", [1.3, 1.33, 1.4])
def test_nozzle_flow_eq165_choked_and_equilibrium(gamma):
    r_crit = (2 / (gamma + 1)) ** (gamma / (gamma - 1))
    psi_star = (2 / (gamma + 1)) ** ((gamma + 1) / (2 * (gamma - 1)))  # choked mass flux
    psi, dpsi = ice.nozzle_flow_function(np.array([0.1, 0.5 * r_crit, r_crit]), gamma)
    assert np.allclose(psi, psi_star, rtol=1e-12)
    assert np.all(dpsi[:2] == 0.0)
    psi1, _ = ice.nozzle_flow_function(1.0, gamma)
    assert psi1 == 0.0
    # subsonic value against the textbook formula
    r = 0.8
    ref = math.sqrt(2 / (gamma - 1) * (r ** (2 / gamma) - r ** ((gamma + 1) / gamma)))
    assert ice.nozzle_flow_function(r, gamma)[0] == pytest.approx(ref, rel=1e-12)
    # derivative against finite differences, and continuity into the laminar band
    h = 1e-7
    num = (ice.nozzle_flow_function(r + h, gamma)[0] - ice.nozzle_flow_function(r - h, gamma)[0]) / (2 * h)
    assert ice.nozzle_flow_function(r, gamma)[1] == pytest.approx(num, rel=1e-5)
    edge = ice.PR_LAMINAR
    lo, hi = ice.nozzle_flow_function(np.array([edge - 1e-12, edge + 1e-12]), gamma)[0]
    assert lo == pytest.approx(hi, rel=1e-6)


def test_friction_eq81_t9():
    d = T8_ENGINE
    w = 2600 * RPM_TO_RAD_S
    expected = 1.44e5 * (0.46 + 9.1e-4 * 0.08**2 * w**2) * 1.0 * math.sqrt(0.075 / 0.10)
    assert ice.friction_mean_pressure_Pa(d, w) == pytest.approx(expected, rel=1e-5)
    assert expected / 1e5 == pytest.approx(1.112, abs=1e-3)


def test_isentropic_compression_without_combustion_or_wall_heat():
    # Analytic check: valves closed, no heat release, no wall heat -> p·V^γ = const (190)
    d = T8_ENGINE
    res = ice.simulate_cycle(d, [0.3, 1.0], 3000 * RPM_TO_RAD_S, fired=False, wall_heat=False,
                             record_trace=True)
    th, vol, p = res.trace_deg, res.trace_volume_m3, res.trace_pressure_Pa
    closed = (th >= d.intake_close_deg) & (th <= d.exhaust_open_deg + 720.0)
    for k in range(2):
        fc = res.residual_fraction[k]
        gamma = (ice.CP_MIX_J_KGK + fc * (ice.CP_SMOKE_J_KGK - ice.CP_MIX_J_KGK)) / (
            ice.CV_MIX_J_KGK + fc * (ice.CV_SMOKE_J_KGK - ice.CV_MIX_J_KGK))
        pv = p[closed, k] * vol[closed] ** gamma
        assert np.ptp(pv) / pv[0] < 0.01
        assert np.ptp(pv) / pv[0] < 1e-3  # and the RK4 integration (8° steps) does far better
        # the pressure really rose by the compression ratio to the power γ at TDC
        assert p[closed, k].max() / p[closed, k][0] == pytest.approx(
            (vol[closed][0] / vol[closed].min()) ** gamma, rel=1e-3)


def test_closed_phase_first_law():
    # Q − Qwall − W = ΔU over intake closure → exhaust opening (θe,o = 180°: W = Wm (79))
    d = ICEDesign(cylinders=4, exhaust_open_deg=180.0)
    res = ice.simulate_cycle(d, 1.0, 3000 * RPM_TO_RAD_S, record_trace=True)
    th, vol, p = res.trace_deg, res.trace_volume_m3, res.trace_pressure_Pa
    i0 = int(np.argmin(np.abs(th - d.intake_close_deg)))
    i1 = int(np.argmin(np.abs(th - (d.exhaust_open_deg + 720.0))))
    fc = float(res.residual_fraction)
    gamma = (ice.CP_MIX_J_KGK + fc * (ice.CP_SMOKE_J_KGK - ice.CP_MIX_J_KGK)) / (
        ice.CV_MIX_J_KGK + fc * (ice.CV_SMOKE_J_KGK - ice.CV_MIX_J_KGK))
    du = (p[i1] * vol[i1] - p[i0] * vol[i0]) / (gamma - 1.0)
    balance = float(res.heat_release_J - res.wall_heat_J - res.gross_work_J)
    assert balance == pytest.approx(float(du), rel=2e-3)
    assert 0.0 < float(res.wall_heat_J) < 0.3 * float(res.heat_release_J)


def test_cycle_iteration_converges(engine):
    assert 1 <= engine.maps.n_cycles < ice.MAX_CYCLES
    res = ice.simulate_cycle(T8_ENGINE, np.array([[0.0], [0.5], [1.0]]),
                             np.array([1200.0, 5800.0]) * RPM_TO_RAD_S)
    assert res.converged and res.trapped_mass_kg.shape == (3, 2)
    assert np.all((res.residual_fraction > 0.0) & (res.residual_fraction < 0.3))


# ------------------------------------------------------------------ maps


def test_maps_shapes_and_finite(engine):
    m = engine.maps
    assert m.throttle[0] == 0.0 and m.throttle[-1] == 1.0
    assert m.speed_rad_s[0] == pytest.approx(1000 * RPM_TO_RAD_S)
    assert m.speed_rad_s[-1] == pytest.approx(6000 * RPM_TO_RAD_S)
    for name in ("torque_Nm", "fuel_per_cycle_kg", "fuel_rate_kg_s", "pmi_Pa", "pme_Pa", "pmp_Pa",
                 "pmf_Pa", "eta_ti", "volumetric_efficiency", "wall_heat_per_cycle_J"):
        arr = getattr(m, name)
        assert arr.shape == (21, 27), name
        assert np.all(np.isfinite(arr)), name
    assert np.all(np.isfinite(m.motoring_torque_Nm))
    power = m.torque_Nm * m.speed_rad_s
    assert np.all(np.isfinite(m.bsfc_g_kWh[power > 0]))
    assert np.all(np.isnan(m.bsfc_g_kWh[power <= 0]))


def test_map_identities(engine):
    m, d = engine.maps, T8_ENGINE
    n, vcc = d.n_cylinders, d.cylinder_volume_m3
    assert np.allclose(m.pme_Pa, m.pmi_Pa - m.pmf_Pa)  # (80)
    assert np.allclose(m.torque_Nm, m.pme_Pa * n * vcc / (4 * math.pi))  # (82)
    assert np.allclose(m.fuel_rate_kg_s, n * m.fuel_per_cycle_kg * m.speed_rad_s / (4 * math.pi))
    q = m.fuel_per_cycle_kg * GASOLINE_LHV_J_KG
    assert np.allclose(m.pmi_Pa, m.eta_ti * q / vcc - m.pmp_Pa)  # (75)
    assert np.allclose(m.volumetric_efficiency,
                       m.fuel_per_cycle_kg * (1 + 14.7) / (ice.RHO0_KG_M3 * vcc))  # (161)(187)
    ok = np.isfinite(m.bsfc_g_kWh)
    bsfc = 3.6e9 * m.fuel_rate_kg_s / (m.torque_Nm * m.speed_rad_s)  # (83)
    assert np.allclose(m.bsfc_g_kWh[ok], bsfc[ok])
    assert 200.0 < np.nanmin(m.bsfc_g_kWh) < 320.0  # a plausible best BSFC for an NA SI engine


def test_torque_monotone_in_throttle(engine):
    assert np.all(np.diff(engine.maps.torque_Nm, axis=0) > 0.0)


def test_fuel_non_negative_and_increasing_with_throttle(engine):
    fuel = engine.maps.fuel_per_cycle_kg
    assert np.all(fuel > 0.0)
    assert np.all(np.diff(fuel, axis=0) > 0.0)
    w = np.linspace(0.0, 700.0, 9)
    assert np.all(engine.fuel_rate_kg_s(np.linspace(0, 1, 9), w) >= 0.0)


def test_volumetric_efficiency_falls_at_high_speed(engine):
    ve = engine.maps.volumetric_efficiency[-1]
    rpm = engine.maps.speed_rad_s / RPM_TO_RAD_S
    assert ve[-1] < ve[rpm < 2000].min() - 0.05
    assert np.all(np.diff(ve[rpm > 2500]) < 0.0)
    assert 0.8 < ve.min() and ve.max() < 1.05


def test_pumping_positive_and_larger_at_closed_throttle(engine):
    pmp = engine.maps.pmp_Pa
    assert np.all(pmp > 0.0)  # (76): pumping is a loss for a throttled NA engine
    assert np.all(pmp[0] > pmp[-1])
    # at closed throttle the pumping loop is at least the manifold pressure difference
    assert np.all(pmp[0] > ice.EXHAUST_PRESSURE_PA - ice.intake_pressure_Pa(0.0) - 0.1e5)


# ------------------------------------------------------------------ runtime


def test_runtime_identity(engine):
    assert engine.n_cylinders == 4
    assert engine.mass_kg == pytest.approx(T8_ENGINE.mass_kg)
    assert engine.idle_speed_rad_s == pytest.approx(1000 * RPM_TO_RAD_S)
    assert engine.max_speed_rad_s == pytest.approx(6000 * RPM_TO_RAD_S)
    w = engine.maps.speed_rad_s
    assert np.allclose(engine.max_torque_Nm(w), engine.maps.torque_Nm[-1])
    assert np.allclose(engine.torque_Nm(engine.maps.throttle[:, None], w), engine.maps.torque_Nm)
    assert np.allclose(engine.fuel_rate_kg_s(engine.maps.throttle[:, None], w),
                       engine.maps.fuel_rate_kg_s)


def test_throttle_for_torque_inverts_torque(engine):
    rng = np.random.default_rng(0)
    kt = rng.uniform(0.0, 1.0, 500)
    w = rng.uniform(engine.idle_speed_rad_s, engine.max_speed_rad_s, 500)
    tq = engine.torque_Nm(kt, w)
    kt_back = engine.throttle_for_torque(tq, w)
    assert np.allclose(kt_back, kt, atol=1e-9)
    assert np.allclose(engine.torque_Nm(kt_back, w), tq, rtol=0, atol=1e-9)
    # outside the envelope: clipped
    assert np.all(engine.throttle_for_torque(engine.max_torque_Nm(w) + 50.0, w) == 1.0)
    assert np.all(engine.throttle_for_torque(engine.torque_Nm(0.0, w) - 50.0, w) == 0.0)
    assert engine.throttle_for_torque(100.0, 300.0).shape == ()


def test_motoring_torque_negative(engine):
    w = np.linspace(engine.idle_speed_rad_s, engine.max_speed_rad_s, 40)
    mot = engine.motoring_torque_Nm(w)
    assert np.all(mot < 0.0)
    assert np.all(np.diff(mot) < 0.0)  # friction (81) grows with ωt²
    assert np.all(mot < engine.torque_Nm(0.0, w))  # fuel cut-off loses the kt = 0 combustion work


def test_power_flows_balance_exactly(engine):
    rng = np.random.default_rng(1)
    kt = rng.uniform(0.0, 1.0, 300)
    # speeds also below idle and above the maximum: per-cycle values held, rates scaled
    w = rng.uniform(0.5 * engine.idle_speed_rad_s, 1.2 * engine.max_speed_rad_s, 300)
    f = engine.power_flows_W(kt, w)
    losses = f["friction_W"] + f["pumping_W"] + f["wall_heat_W"] + f["exhaust_W"]
    assert np.allclose(f["fuel_W"], f["shaft_W"] + losses, rtol=1e-12, atol=1e-6)
    assert np.allclose(f["fuel_W"], engine.fuel_rate_kg_s(kt, w) * GASOLINE_LHV_J_KG)
    assert np.allclose(f["shaft_W"], engine.torque_Nm(kt, w) * w)
    for name in ("friction_W", "pumping_W", "wall_heat_W", "exhaust_W"):
        assert np.all(f[name] > 0.0), name
    m = engine.motoring_power_flows_W(w)
    assert np.allclose(-m["shaft_W"], m["friction_W"] + m["pumping_W"] + m["cycle_loss_W"],
                       rtol=1e-12, atol=1e-6)
    assert np.all(m["shaft_W"] < 0.0) and np.all(m["cycle_loss_W"] > 0.0)


def test_bsfc_runtime(engine):
    w = 3000 * RPM_TO_RAD_S
    b = engine.bsfc_g_kWh(1.0, w)
    assert b == pytest.approx(3.6e9 * engine.fuel_rate_kg_s(1.0, w) / (engine.torque_Nm(1.0, w) * w))
    assert np.isnan(engine.bsfc_g_kWh(0.0, engine.max_speed_rad_s))  # negative torque there


def test_summary_keys_and_types(engine):
    s = engine.summary()
    assert set(s) == {
        "displacement_cc", "n_cyl", "max_torque_Nm", "max_torque_rpm", "max_power_kW",
        "max_power_rpm", "max_pmi_bar", "max_pme_bar", "max_indicated_efficiency", "mass_kg",
        "max_fuel_per_cylinder_g", "pumping_bar_min", "pumping_bar_max",
    }
    assert isinstance(s["n_cyl"], int) and s["n_cyl"] == 4
    assert all(isinstance(v, float) for k, v in s.items() if k != "n_cyl")
    assert s["max_torque_Nm"] == pytest.approx(engine.maps.torque_Nm[-1].max())
    assert 0.0 < s["pumping_bar_min"] < s["pumping_bar_max"]
    assert 0.0 < s["max_indicated_efficiency"] < 1.0 - 11.0 ** (1.0 - 1.33)  # below Otto


def test_build_is_cached_and_pickles():
    a = T8_ENGINE.build()
    assert ICEDesign(cylinders=4).build() is a  # equal frozen designs share the maps
    assert T8_ENGINE.build(n_throttle=5, n_speed=7) is not a
    b = pickle.loads(pickle.dumps(a))
    assert np.array_equal(b.torque_Nm(0.5, 300.0), a.torque_Nm(0.5, 300.0))


def test_simulate_cycle_rejects_bad_speed():
    with pytest.raises(ValueError, match="speed_rad_s"):
        ice.simulate_cycle(T8_ENGINE, 1.0, 0.0)
    with pytest.raises(ValueError, match="throttle"):
        ice.simulate_cycle(T8_ENGINE, float("nan"), 300.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(displacement_cc=500.0),
        dict(displacement_cc=8200.0),
        dict(exhaust_close_deg=400.0, intake_open_deg=320.0),  # 80° valve overlap
        dict(exhaust_close_deg=300.0, intake_open_deg=420.0, intake_close_deg=480.0),
        dict(compression_ratio=6.0),
        dict(ignition_deg=-45.0),
    ],
)
def test_design_space_corners_build_sound_maps(kwargs):
    e = ICEDesign(**kwargs).build(n_throttle=6, n_speed=7)
    m = e.maps
    assert m.n_cycles < ice.MAX_CYCLES
    assert np.all(np.isfinite(m.torque_Nm)) and np.all(np.isfinite(m.motoring_torque_Nm))
    assert np.all(np.diff(m.torque_Nm, axis=0) > 0.0)
    assert np.all(m.fuel_per_cycle_kg > 0.0)
    assert np.all(m.motoring_torque_Nm < 0.0)


def test_throttle_for_torque_search_equals_the_full_column_inversion(engine):
    """The binary search over the kt envelope gives the same bits as counting, at every
    point, the envelope nodes below the asked torque (the straightforward inversion)."""
    rng = np.random.default_rng(3)
    ws = engine.maps.speed_rad_s
    w = rng.uniform(ws[0] - 20.0, ws[-1] + 20.0, 20_000)
    tq = rng.uniform(-50.0, 1.2 * engine.maps.torque_Nm.max(), 20_000)
    tab = engine.map_tables()
    env, kts = tab["torque_envelope_Nm"], tab["throttle"]
    wc = np.clip(w, ws[0], ws[-1])
    j = np.clip(np.searchsorted(ws, wc, side="right") - 1, 0, ws.size - 2)
    ty = (wc - ws[j]) / (ws[j + 1] - ws[j])
    col = env[:, j] * (1.0 - ty) + env[:, j + 1] * ty
    k = np.clip(np.sum(col[1:-1] <= tq, axis=0), 0, kts.size - 2)
    lo = np.take_along_axis(col, k[None], axis=0)[0]
    hi = np.take_along_axis(col, (k + 1)[None], axis=0)[0]
    frac = np.clip((tq - lo) / (hi - lo), 0.0, 1.0)
    expect = np.clip(kts[k] + frac * (kts[k + 1] - kts[k]), 0.0, 1.0)
    assert np.array_equal(engine.throttle_for_torque(tq, w), expect, equal_nan=True)
