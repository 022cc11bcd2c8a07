"""The thesis's driver (§4): steering (10) and pedal (11)-(16) on their kernel.

The steering's reference values were computed with the pure-Python ``SteeringController``
of commit 949a9f5, before the law moved into ``hev_gym.kernels.driver``; the kernel must
reproduce them (to round-off). The pedal law is the racing driver of
docs/deviations/lap.md, tested by its properties: the ramp (14), the brake point from (12),
(13) and (16), decisive braking held until vturn, kv acting on every radius (15), the pace
cap, and no brake/throttle chatter on an approach.
"""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest

from hev_gym.components.driver import (
    DriverDesign,
    PedalController,
    SteeringController,
    SteeringGains,
)
from hev_gym.kernels import driver as kernel

RTOL = 1e-13

PEDAL_ARGS = dict(mass_kg=1700.0, max_brake_force_N=20000.0, lateral_grip_m_s2=9.0,
                  grip_force_N=15000.0)
SPORT = DriverDesign(ka_per_s=5.0, kmax=0.7, ksecu=0.18, kturn_m=5.0, kv_per_s=1.3)
SPORT_ARGS = dict(mass_kg=1500.0, max_brake_force_N=12000.0)  # no grip cap, grip = Fb,max

PEDAL_STEPS = [  # speed [m/s], roadside [m], turn radius [m], dt [s]
    (0.0, 200.0, 50.0, 0.01), (5.0, 200.0, 50.0, 0.1), (10.0, 200.0, 50.0, 0.2),
    (20.0, 200.0, 50.0, 0.3), (30.0, 40.0, 25.0, 0.01), (30.0, 10.0, 25.0, 0.01),
    (30.0, 0.2, 25.0, 0.01), (12.0, 20.0, 400.0, 0.01), (25.0, 30.0, 0.0, 0.01),
    (25.0, 300.0, 0.0, 0.05), (8.0, 15.0, 6.0, 0.05),
]

STEER_STEPS = [  # lateral error [m], heading error [rad], curvature [1/m], dt [s]
    (0.2, 0.05, 0.01, 0.01), (0.25, 0.04, 0.012, 0.01), (-0.1, -0.02, -0.02, 0.02),
    (0.0, 0.0, 0.0, 0.01), (0.9, 0.3, 0.05, 5.0), (0.8, 0.2, 0.05, 0.01),
    (-0.9, -0.1, -0.04, 10.0), (0.05, 0.01, 0.0, 0.01),
]
RACK = [-0.0014280987654320988, 0.06019048148148147, -0.13953080246913582, 0.080005,
        -0.00896049382716049, -0.005160493827160495, -0.010671604938271604, 0.836701]
"""Δrp of STEER_STEPS in sequence, SteeringController(2.78, 8.1, 0.075) (the integral
saturates at steps 5 and 7)."""
RACK_AFTER_RESET = 0.006141802469135803
"""Δrp of (0.3, -0.05, 0.02, 0.01) right after a reset: no derivative terms."""


def pedal(design: DriverDesign | None = None, **kw) -> PedalController:
    return PedalController(design or DriverDesign(), **(kw or PEDAL_ARGS))


def steering() -> SteeringController:
    return SteeringController(2.78, 8.1, 0.075)


# --------------------------------------------------------------------------- pedal (11)-(16)

A_MAX = min(PEDAL_ARGS["max_brake_force_N"], PEDAL_ARGS["grip_force_N"]) / PEDAL_ARGS["mass_kg"]
KB_MAX = PEDAL_ARGS["grip_force_N"] / PEDAL_ARGS["max_brake_force_N"]


def brake_point_m(p: PedalController, v: float, r: float) -> float:
    """Lrs at the brake point: (16)'s distance from v to vturn at the full deceleration of
    (12), plus (13)'s security distance at vturn."""
    vt = p.turn_speed_m_s(r)
    return (v**2 - vt**2) / (2 * A_MAX) + p.security_distance_m(vt, r)


def test_throttle_ramps_by_ka_up_to_kmax_on_an_open_road():  # (14)
    p = pedal(DriverDesign(ka_per_s=2.0, kmax=0.8))
    got = [p.pedals(10.0, 300.0, 1e4, 0.1)[0] for _ in range(6)]
    np.testing.assert_allclose(got, [0.2, 0.4, 0.6, 0.8, 0.8, 0.8], rtol=1e-12)
    assert p.pedals(10.0, 300.0, 1e4, 0.1)[1] == 0.0  # exactly: the throttle branch sets no brake


def test_the_brake_point_is_the_braking_distance_plus_the_security_distance_at_vturn():
    p = pedal()
    v, r = 30.0, 25.0
    lrs = brake_point_m(p, v, r)
    # outside the brake point (by more than the entry hysteresis): no brake
    k, kb = p.pedals(v, lrs + 5.0, r, 0.01)
    assert kb == 0.0  # exactly: the throttle branch sets no brake
    # inside it: decisive braking at the full deceleration of (12), within the grip cap
    p.reset()
    k, kb = p.pedals(v, lrs - 5.0, r, 0.01)
    assert k == 0.0 and 0.95 * KB_MAX <= kb <= KB_MAX  # k exactly 0: the brake branch cuts it
    assert p.state[kernel.PEDAL_BRAKING] == 1.0  # a flag, not a derived float


def test_braking_holds_until_vturn_then_releases_without_chatter():
    p = pedal()
    r = 25.0
    vt = p.turn_speed_m_s(r)
    lrs = brake_point_m(p, 30.0, r)
    assert p.pedals(30.0, lrs - 1.0, r, 0.01)[1] > 0.0
    # below the envelope but still above vturn: the brake stays on (hysteresis)
    assert p.pedals(0.5 * (30.0 + vt), 1e3, r, 0.01)[1] > 0.0
    # vturn reached: off the brake, and the throttle does not snap back
    k, kb = p.pedals(vt - 0.01, 1e3, r, 0.01)
    assert kb == 0.0 and k <= p.design.ka_per_s * 0.01 + 1e-12


def test_an_approach_to_a_turn_has_one_reversal():
    """A point mass with the driver's pedals on a straight into a turn at Lrs = 0: throttle,
    one decisive brake, the turn's speed reached before the roadside, no chatter."""
    p = pedal()
    m, dt, r = PEDAL_ARGS["mass_kg"], 0.01, 20.0
    v, x, road = 10.0, 0.0, 400.0
    signs, kbs = [], []
    while x < road:
        k, kb = p.pedals(v, road - x, r, dt)
        a = 4.0 * k - kb * PEDAL_ARGS["max_brake_force_N"] / m
        v = max(v + a * dt, 0.0)
        x += v * dt
        signs.append(1 if k > 0 else (-1 if kb > 0 else 0))
        kbs.append(kb)
    nz = [s for s in signs if s]
    reversals = sum(1 for a, b in zip(nz, nz[1:], strict=False) if a != b)
    assert reversals == 1
    assert max(kbs) >= 0.95 * KB_MAX
    assert v <= p.turn_speed_m_s(r) + kernel.BRAKE_ENTRY_M_S  # at the turn's speed by the roadside


def test_kv_moves_the_turn_speed_on_every_radius_and_never_exceeds_the_grip():  # (15)
    for r in (5.0, 14.0, 30.0, 54.0, 200.0):
        v = [pedal(DriverDesign(kv_per_s=kv)).turn_speed_m_s(r) for kv in (0.5, 0.75, 1.0, 2.0, 5.0)]
        assert all(b > a for a, b in zip(v, v[1:], strict=False)), (r, v)
        assert v[-1] <= math.sqrt(PEDAL_ARGS["lateral_grip_m_s2"] * r)
    # far below the grip it is (15) itself
    assert pedal(DriverDesign(kv_per_s=0.1)).turn_speed_m_s(5.0) == pytest.approx(0.5, rel=1e-3)
    assert pedal().turn_speed_m_s(0.0) == 0.0


def test_distances_follow_12_and_13():
    p = pedal()
    np.testing.assert_allclose([p.stopping_distance_m(v) for v in (0.0, 10.0, 33.3)],
                               [v**2 / (2 * A_MAX) for v in (0.0, 10.0, 33.3)], rtol=RTOL)
    d = p.design
    for v, r in ((10.0, 20.0), (20.0, 500.0)):
        assert p.security_distance_m(v, r) == pytest.approx(
            (1 + d.ksecu * (1 + d.kturn_m / r)) * v**2 / (2 * A_MAX), rel=RTOL)


def test_the_pace_cap_governs_the_throttle():
    p = pedal(DriverDesign(ka_per_s=100.0, pace_kmh=72.0))  # 20 m/s
    assert p.pedals(15.0, 300.0, 1e4, 0.1) == (1.0, 0.0)
    assert p.pedals(19.5, 300.0, 1e4, 0.1)[0] == pytest.approx(0.5)
    assert p.pedals(20.5, 300.0, 1e4, 0.1) == (0.0, 0.0)  # above the cap: coast, no brake
    with pytest.raises(ValueError, match="driver.pace_kmh"):
        DriverDesign(pace_kmh=-5.0)


def test_stopping_distance_uses_the_smaller_force():  # (12)
    t = kernel.driver_tables(pedal(), None)
    force = min(PEDAL_ARGS["max_brake_force_N"], PEDAL_ARGS["grip_force_N"])
    v = 27.0
    assert kernel.stopping_distance_m(t, v) == pytest.approx(v**2 / (2 * force / 1700.0))


def test_throttle_is_the_state_and_reset_releases_it():
    p = pedal()
    p.pedals(5.0, 200.0, 50.0, 0.2)
    assert p.throttle_pedal == pytest.approx(0.4) and p.state[kernel.PEDAL_THROTTLE] == p.throttle_pedal
    p.reset()
    assert p.throttle_pedal == 0.0 and np.all(p.state == 0.0)


def test_changing_a_pedal_parameter_rebuilds_the_tables():
    p = pedal()
    assert p.tables.ka_per_s == 2.0
    p.design = SPORT
    p.mass_kg = 1234.0
    assert p.tables.ka_per_s == SPORT.ka_per_s and p.tables.mass_kg == 1234.0
    p.lateral_grip_m_s2 = None
    assert p.tables.lateral_grip_capped == 0.0
    assert p.turn_speed_m_s(200.0) == pytest.approx(1.3 * 200.0)


def test_the_kernel_is_the_controller():
    p = pedal(SPORT, **SPORT_ARGS)
    got = [p.pedals(*a) for a in PEDAL_STEPS]
    assert all(type(k) is float and type(kb) is float for k, kb in got)
    tables = kernel.driver_tables(PedalController(SPORT, **SPORT_ARGS), None)
    state = np.zeros(kernel.N_PEDAL_STATE)
    direct = [kernel.pedals(tables, state, *a) for a in PEDAL_STEPS]
    np.testing.assert_allclose(direct, got, rtol=RTOL, atol=0.0)


# --------------------------------------------------------------------------- steering (10)


def test_rack_reproduces_the_reference_sequence():
    s = steering()
    got = [s.rack_m(*a) for a in STEER_STEPS]
    np.testing.assert_allclose(got, RACK, rtol=RTOL, atol=0.0)
    # clamped at -2 m·s by the seventh step, then one step of 0.05 m for 0.01 s
    assert s.state[kernel.STEER_INTEGRAL] == pytest.approx(-2.0 + 0.05 * 0.01)
    s.reset()
    assert np.all(s.state == 0.0)
    assert s.rack_m(0.3, -0.05, 0.02, 0.01) == pytest.approx(RACK_AFTER_RESET, rel=RTOL)
    # the kernel itself
    tables = kernel.driver_tables(None, steering())
    state = np.zeros(kernel.N_STEER_STATE)
    direct = [kernel.rack_m(tables, state, *a) for a in STEER_STEPS]
    np.testing.assert_allclose(direct, RACK, rtol=RTOL, atol=0.0)
    kernel.steer_reset(state)
    assert kernel.rack_m(tables, state, 0.3, -0.05, 0.02, 0.01) == pytest.approx(
        RACK_AFTER_RESET, rel=RTOL)


def test_steer_state_layout():
    s = steering()
    s.rack_m(0.2, 0.05, 0.01, 0.01)
    assert kernel.N_STEER_STATE == len(kernel.STEER_STATE) == 4
    assert s.state[kernel.STEER_INTEGRAL] == pytest.approx(0.002)
    assert s.state[kernel.STEER_PREV_LATERAL] == 0.2
    assert s.state[kernel.STEER_PREV_HEADING] == 0.05
    assert s.state[kernel.STEER_HAS_PREV] == 1.0


def test_feed_forward_is_the_ackermann_angle():  # fR,sc of (10)
    s = steering()
    kappa = 1.0 / 40.0
    assert s.rack_m(0.0, 0.0, kappa, 0.01) == pytest.approx(-2.78 * kappa / 8.1)


def test_changing_a_steering_parameter_rebuilds_the_tables():
    s = steering()
    s.gains = SteeringGains(lateral_kp_m_per_m=0.0, lateral_ki_m_per_m_s=0.0,
                            lateral_kd_m_s_per_m=0.0, heading_kp_m_per_rad=0.0,
                            heading_kd_m_s_per_rad=0.0)
    s.wheelbase_m = 0.0
    assert s.rack_m(0.5, 0.2, 0.05, 0.01) == 0.0


def test_look_ahead_is_at_least_three_metres():
    s = steering()
    assert s.look_ahead_m(0.0) == 3.0
    assert s.look_ahead_m(20.0) == pytest.approx(0.35 * 20.0)
    assert s.look_ahead_m(20.0) == kernel.look_ahead_m(s.tables, 20.0)


# --------------------------------------------------------------------------- tables, copies


def test_driver_tables_join_the_halves():
    p, s = pedal(), steering()
    both = kernel.driver_tables(p, s)
    n = len(kernel._PEDAL_FIELDS)
    for name in kernel.DriverTables._fields:
        half = p.tables if name in p.tables._fields[:n] else s.tables
        assert getattr(both, name) == getattr(half, name), name
    assert all(math.isnan(getattr(p.tables, f)) for f in kernel.DriverTables._fields[n:])
    assert all(math.isnan(getattr(s.tables, f)) for f in kernel.DriverTables._fields[:n])
    assert all(type(v) is float for v in both)


@pytest.mark.parametrize("how", [copy.deepcopy, lambda c: pickle.loads(pickle.dumps(c))])
def test_copies_continue_exactly(how):
    p, s = pedal(), steering()
    for a, b in zip(PEDAL_STEPS[:4], STEER_STEPS[:4], strict=True):
        p.pedals(*a)
        s.rack_m(*b)
    p2, s2 = how(p), how(s)
    rest = list(zip(PEDAL_STEPS[4:8], STEER_STEPS[4:8], strict=True))
    one = [(p.pedals(*a), s.rack_m(*b)) for a, b in rest]
    two = [(p2.pedals(*a), s2.rack_m(*b)) for a, b in rest]
    assert one == two
