"""The powertrain kernel against frozen values of the numpy implementation it replaced.

``tests/data/powertrain_reference.npz`` holds random states of three bundled vehicles and
what the vectorised numpy ``powertrain.solve``, ``aecms_split`` and the gearbox schedule
returned for them (``tests/data/make_powertrain_reference.py`` says how it was made).
The kernel computes the same equations in the same order, so it agrees to round-off; a
physics change fails here until the file is re-pinned on purpose.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hev_gym.components.vehicle import load_vehicle
from hev_gym.core.constants import GASOLINE_LHV_J_KG
from hev_gym.kernels import powertrain as pk
from hev_gym.kernels.tables import powertrain_tables
from hev_gym.sim.powertrain import LOSS_NAMES, aecms_split, solve

REF = np.load(Path(__file__).parent / "data" / "powertrain_reference.npz")
VEHICLES = ("thesis_neutral", "thesis_sport", "thesis_example")


def _inputs(name: str) -> dict[str, np.ndarray]:
    keys = ("gear", "wheel_speed_rad_s", "throttle_pedal", "brake_pedal", "split", "soc")
    return {k: REF[f"{name}/{k}"] for k in keys}


@pytest.mark.parametrize("name", VEHICLES)
def test_solve_matches_the_frozen_numpy_step(name):
    v = load_vehicle(name).build()
    f = solve(v, dt_s=0.1, **_inputs(name))
    fields = [str(x) for x in REF["fields"]]
    ref = REF[f"{name}/flows"]
    for j, field in enumerate(fields):
        got = np.asarray(getattr(f, field), dtype=float)
        scale = np.maximum(np.abs(ref[:, j]), 1.0)
        err = np.max(np.abs(got - ref[:, j]) / scale)
        assert err < 1e-9, (field, err)
    losses = REF[f"{name}/losses_W"]
    assert [str(x) for x in REF["losses"]] == list(LOSS_NAMES)
    for j, loss in enumerate(LOSS_NAMES):
        err = np.max(np.abs(f.losses_W[loss] - losses[:, j]) / np.maximum(np.abs(losses[:, j]), 1.0))
        assert err < 1e-9, (loss, err)


@pytest.mark.parametrize("name", VEHICLES)
def test_aecms_and_schedule_match_the_frozen_numpy_choices(name):
    v = load_vehicle(name).build()
    x = _inputs(name)
    s = REF[f"{name}/s"]
    got = np.array([
        aecms_split(v, gear=int(g), wheel_speed_rad_s=float(w), throttle_pedal=float(k),
                    soc=float(q), s=float(e), dt_s=0.1)
        for g, w, k, q, e in zip(x["gear"], x["wheel_speed_rad_s"], x["throttle_pedal"],
                                 x["soc"], s, strict=True)
    ])
    ref = REF[f"{name}/aecms_split"]
    # the choice is a grid point: allow a rare tie flipped by the last bit of a logarithm
    assert np.mean(got == ref) >= 0.99
    tb = powertrain_tables(v)
    sched = np.array([
        pk.schedule_gear(tb, int(g), tb.diff_ratio * float(w), float(k), float(kb))
        for g, w, k, kb in zip(x["gear"], x["wheel_speed_rad_s"], x["throttle_pedal"],
                               x["brake_pedal"], strict=True)
    ])
    assert np.array_equal(sched, REF[f"{name}/scheduled_gear"])


def test_every_step_closes_its_energy_balance():
    v = load_vehicle("thesis_neutral").build()
    x = _inputs("thesis_neutral")
    f = solve(v, dt_s=0.1, **x)
    w = np.maximum(x["wheel_speed_rad_s"], 0.0)
    inputs = GASOLINE_LHV_J_KG * f.fuel_rate_kg_s + f.electrochemical_power_W
    out = f.axle_torque_Nm * w + sum(f.losses_W[k] for k in LOSS_NAMES)
    assert np.max(np.abs(inputs - out) / np.maximum(np.abs(inputs), 1.0)) < 1e-9
    assert all(np.all(f.losses_W[k] >= -1e-6) for k in ("ice", "clutches", "gearbox", "etm", "vsi", "dcdc"))


def test_bad_inputs_name_the_parameter():
    v = load_vehicle("thesis_neutral").build()
    kw = dict(gear=2, wheel_speed_rad_s=50.0, throttle_pedal=0.5, brake_pedal=0.0, split=0.2,
              soc=0.6)
    with pytest.raises(ValueError, match="soc=nan"):
        solve(v, dt_s=0.1, **{**kw, "soc": float("nan")})
    with pytest.raises(ValueError, match="dt_s=0"):
        solve(v, dt_s=0.0, **kw)
    with pytest.raises(ValueError, match="gear=2.5"):
        solve(v, dt_s=0.1, **{**kw, "gear": 2.5})
