"""The thesis's driver (§4): steering (10) and pedal (11)-(16) on their kernel.

The reference values were computed with the pure-Python ``PedalController`` and
``SteeringController`` of commit 949a9f5, before the laws moved into
``hev_gym.kernels.driver``; the kernel must reproduce them (to round-off), called directly
and through the controllers.
"""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest

from hev_gym.driver import DriverDesign, PedalController, SteeringController, SteeringGains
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
PEDALS = [(0.02, 0.0), (0.22, 0.0), (0.62, 0.0), (1.0, 0.0), (0.0, 0.7171875), (0.0, 0.75),
          (0.0, 0.75), (0.02, 0.0), (0.0, 0.75), (0.0, 0.08854166666666666), (0.1, 0.0)]
"""(k, kb) of PEDAL_STEPS in sequence, default DriverDesign, PEDAL_ARGS."""
PEDALS_SPORT = [(0.05, 0.0), (0.55, 0.0), (0.7, 0.0), (0.7, 0.0), (0.7, 0.0), (0.7, 0.0),
                (0.7, 0.0), (0.7, 0.0), (0.0, 1.0), (0.0, 0.13020833333333334), (0.25, 0.0)]
"""(k, kb) of PEDAL_STEPS in sequence, SPORT design, SPORT_ARGS."""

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


@pytest.mark.parametrize(("design", "args", "expected"),
                         [(DriverDesign(), PEDAL_ARGS, PEDALS), (SPORT, SPORT_ARGS, PEDALS_SPORT)])
def test_pedals_reproduce_the_reference_sequence(design, args, expected):
    p = PedalController(design, **args)
    got = [p.pedals(*s) for s in PEDAL_STEPS]
    np.testing.assert_allclose(got, expected, rtol=RTOL, atol=0.0)
    assert all(type(k) is float and type(kb) is float for k, kb in got)
    # the kernel itself, on its own tables and memory
    tables = kernel.driver_tables(PedalController(design, **args), None)
    state = np.zeros(kernel.N_PEDAL_STATE)
    direct = [kernel.pedals(tables, state, *s) for s in PEDAL_STEPS]
    np.testing.assert_allclose(direct, expected, rtol=RTOL, atol=0.0)
    assert state[kernel.PEDAL_THROTTLE] == expected[-1][0]


def test_distances_and_turn_speed_reproduce_the_reference():  # (12)(13)(15)
    p, q = pedal(), pedal(SPORT, **SPORT_ARGS)
    np.testing.assert_allclose([p.stopping_distance_m(v) for v in (0.0, 10.0, 33.3)],
                               [0.0, 5.666666666666666, 62.837099999999985], rtol=RTOL)
    assert q.stopping_distance_m(10.0) == pytest.approx(6.25, rel=RTOL)
    np.testing.assert_allclose(
        [p.security_distance_m(v, r) for v, r in ((10.0, 20.0), (30.0, 0.0), (20.0, 500.0))],
        [10.347333333333333, 240801.08999999997, 36.25397333333333], rtol=RTOL)
    np.testing.assert_allclose([p.turn_speed_m_s(r) for r in (0.0, 5.0, 20.0, 200.0)],
                               [0.0, 5.0, 13.416407864998739, 42.42640687119285], rtol=RTOL)
    np.testing.assert_allclose([q.turn_speed_m_s(r) for r in (20.0, 200.0)], [26.0, 260.0],
                               rtol=RTOL)


def test_stopping_distance_uses_the_smaller_force():  # (12)
    t = kernel.driver_tables(pedal(), None)
    force = min(PEDAL_ARGS["max_brake_force_N"], PEDAL_ARGS["grip_force_N"])
    v = 27.0
    assert kernel.stopping_distance_m(t, v) == pytest.approx(v**2 / (2 * force / 1700.0))


def test_throttle_is_the_state_and_reset_releases_it():
    p = pedal()
    p.pedals(5.0, 200.0, 50.0, 0.2)
    assert p.throttle == pytest.approx(0.4) and p.state[kernel.PEDAL_THROTTLE] == p.throttle
    p.reset()
    assert p.throttle == 0.0 and np.all(p.state == 0.0)


def test_changing_a_pedal_parameter_rebuilds_the_tables():
    p = pedal()
    assert p.tables.ka_per_s == 2.0
    p.design = SPORT
    p.mass_kg = 1234.0
    assert p.tables.ka_per_s == SPORT.ka_per_s and p.tables.mass_kg == 1234.0
    p.lateral_grip_m_s2 = None
    assert p.tables.lateral_grip_capped == 0.0
    assert p.turn_speed_m_s(200.0) == pytest.approx(1.3 * 200.0)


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
    for name in kernel.DriverTables._fields:
        half = p.tables if name in p.tables._fields[:10] else s.tables
        assert getattr(both, name) == getattr(half, name), name
    assert all(math.isnan(getattr(p.tables, n)) for n in kernel.DriverTables._fields[10:])
    assert all(math.isnan(getattr(s.tables, n)) for n in kernel.DriverTables._fields[:10])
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
