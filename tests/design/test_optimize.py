"""The CMA-ES design loop: outputs, best kept, resume bit for bit, processes vs Ray, errors."""

from __future__ import annotations

import csv
import json
import pickle
import sys

import numpy as np
import pytest

from hev_gym.components.vehicle import load_vehicle
from hev_gym.design.evaluate import evaluate_candidate
from hev_gym.design.optimize import (
    OBJECTIVE_TOL,
    PARAMETER_TOL,
    STOP_OBJECTIVE,
    STOP_PARAMETERS,
    CandidateEvaluator,
    default_popsize,
    import_ray,
    optimize,
)
from hev_gym.design.space import DesignSpace

PARAMS = ["gearbox.min_shift_rpm", "etm.wire_section_mm2"]
"""A two-parameter space that changes the gear schedule and the motor (maps are rebuilt)."""
RUN = dict(alpha=1.0, params=PARAMS, popsize=4, seed=0, chassis="point", progress=False)
"""Settings shared by every run compared with the reference run (laps take seconds)."""
FIGURES = ("speed_gear", "accel_fuel", "track_map", "bsfc_points", "etm_points", "energy_split", "mass_split")


def comparable(history):
    """Return the history without the wall times (the only entries that differ between runs)."""
    return [{k: v for k, v in row.items() if k != "wall_s"} for row in history]


@pytest.fixture(scope="module")
def pool_run(tmp_path_factory):
    """Return the OptimizeResult of 2 generations × 4 candidates in 2 spawned worker processes."""
    return optimize(generations=2, workers=2, out=tmp_path_factory.mktemp("pool_run"), **RUN)


def test_two_generations_write_every_output(pool_run):
    out = pool_run.out
    for name in ("best.toml", "best.json", "history.csv", "history.json", "convergence.png", "checkpoint.pkl"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    for fig in FIGURES:
        assert (out / f"best_{fig}.png").is_file(), fig
    assert len(pool_run.generations) == 2 and pool_run.stop_reason in ("generations", STOP_OBJECTIVE,
                                                                        STOP_PARAMETERS)
    h = pool_run.history
    assert len(h) == 1 + 2 * 4
    assert [(r["generation"], r["index"]) for r in h] == [(0, 0)] + [(g, i) for g in (1, 2) for i in range(4)]
    rows = list(csv.DictReader(open(out / "history.csv")))
    assert len(rows) == len(h)
    assert list(rows[0])[:2 + len(PARAMS)] == ["generation", "index", *PARAMS]
    for key in ("FO", "lap_time_s", "energy_MJ", "completed", "failure"):
        assert key in rows[0]
    data = json.loads((out / "history.json").read_text())
    assert data["candidates"] == json.loads(json.dumps(h))
    assert [p["name"] for p in data["parameters"]] == PARAMS
    for r in h:
        assert set(r["params"]) == set(PARAMS) and all(0.0 <= v <= 1.0 for v in r["x01"])


def test_best_fo_is_kept_or_improved(pool_run):
    fo = [r["FO"] for r in pool_run.history]
    assert pool_run.best_FO == min(fo) <= pool_run.base_FO == fo[0]
    so_far = [g["best_so_far_FO"] for g in pool_run.generations]
    assert so_far == sorted(so_far, reverse=True) and so_far[-1] == pool_run.best_FO
    for g in pool_run.generations:
        gen_fo = [r["FO"] for r in pool_run.history if r["generation"] == g["generation"]]
        assert g["best_FO"] == min(gen_fo) and g["median_FO"] == pytest.approx(float(np.median(gen_fo)))
    assert pool_run.best_row["completed"]


def test_best_toml_is_the_best_design(pool_run, capsys):
    from hev_gym.apps.cli import main

    path = pool_run.out / "best.toml"
    design = load_vehicle(str(path))
    assert design == pool_run.best_design
    space = DesignSpace(PARAMS)
    np.testing.assert_allclose(space.values_of(design), [pool_run.best_params[n] for n in PARAMS], rtol=1e-12)
    assert main(["info", str(path)]) == 0
    assert "thesis_neutral_optimized" in capsys.readouterr().out
    # the saved vehicle, evaluated alone, scores the best FO again (the loop is deterministic)
    again = evaluate_candidate(str(path), {}, alpha=RUN["alpha"], chassis="point", seed=RUN["seed"])
    assert again["FO"] == pool_run.best_FO


def test_resume_equals_an_uninterrupted_run(pool_run, tmp_path):
    first = optimize(generations=1, workers=2, out=tmp_path, figures=False, **RUN)
    assert first.stop_reason == "generations" and len(first.generations) == 1
    resumed = optimize(generations=2, workers=2, out=tmp_path, resume=True, figures=False, **RUN)
    assert comparable(resumed.history) == comparable(pool_run.history)
    assert resumed.generations == pool_run.generations
    assert resumed.best_FO == pool_run.best_FO and resumed.best_params == pool_run.best_params
    with open(tmp_path / "checkpoint.pkl", "rb") as f:
        es_resumed = pickle.load(f)["es"]
    with open(pool_run.out / "checkpoint.pkl", "rb") as f:
        es_straight = pickle.load(f)["es"]
    np.testing.assert_array_equal(es_resumed.mean, es_straight.mean)
    np.testing.assert_array_equal(es_resumed.sm.C, es_straight.sm.C)
    assert es_resumed.sigma == es_straight.sigma
    # and both draw the same next generation
    np.testing.assert_array_equal(np.asarray(es_resumed.ask()), np.asarray(es_straight.ask()))


def test_ray_gives_the_same_history_as_processes(pool_run, tmp_path):
    try:
        import ray
    except ImportError as e:
        pytest.fail(f'ray cannot be imported ({e}); install it with: pip install "hev-gym[ray]"')
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        result = optimize(generations=2, ray="auto", out=tmp_path, figures=False, **RUN)
    finally:
        ray.shutdown()
    assert comparable(result.history) == comparable(pool_run.history)
    assert result.generations == pool_run.generations


def test_an_unbuildable_region_never_crashes_the_loop(tmp_path):
    # every candidate has Rir + ePM + eag ≥ Ros or slots too small for the wire: all unbuildable
    params = ["etm.outer_stator_radius_m=0.12:0.121", "etm.inner_rotor_radius_m=0.089:0.09"]
    result = optimize(alpha=1.0, params=params, generations=1, popsize=3, workers=1, out=tmp_path,
                      progress=False, figures=False)
    cands = [r for r in result.history if r["generation"] == 1]
    assert len(cands) == 3 and all(r["failure"] == "unbuildable" and r["error"] for r in cands)
    assert all(r["FO"] > result.base_FO for r in cands)
    assert result.best_row["generation"] == 0 and (tmp_path / "best.toml").is_file()


def test_a_fresh_run_never_overwrites_a_checkpoint(pool_run):
    with pytest.raises(ValueError, match="already holds a checkpoint"):
        optimize(generations=2, workers=1, out=pool_run.out, **RUN)


@pytest.mark.parametrize("change, match", [
    (dict(popsize=6), "popsize"),
    (dict(alpha=2.0), "alpha"),
    (dict(params=["gearbox.min_shift_rpm"]), "design space"),
    (dict(base_vehicle="thesis_eco"), "base vehicle"),
])
def test_resume_refuses_a_different_run(pool_run, change, match):
    with pytest.raises(ValueError, match=match):
        optimize(generations=3, workers=1, out=pool_run.out, resume=True, **{**RUN, **change})


def test_resume_needs_a_checkpoint(tmp_path):
    with pytest.raises(ValueError, match="no checkpoint"):
        optimize(generations=2, workers=1, out=tmp_path, resume=True, **RUN)


@pytest.mark.parametrize("kwargs, match", [
    (dict(alpha=-1.0), "alpha"),
    (dict(alpha=float("nan")), "alpha"),
    (dict(generations=0), "generations"),
    (dict(popsize=1), "popsize"),
    (dict(workers=0), "workers"),
    (dict(seed=-1), "seed"),
    (dict(chassis="robotran"), "chassis"),
    (dict(policy="greedy"), "policy"),
    (dict(params="thesis_125"), "thesis125"),
    (dict(ray=""), "ray"),
])
def test_bad_settings_raise(tmp_path, kwargs, match):
    args = dict(alpha=1.0, params=PARAMS, generations=1, workers=1, out=tmp_path, progress=False)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        optimize(**args)
    assert not (tmp_path / "checkpoint.pkl").exists()


def test_default_population_is_larger_than_twice_the_dimension():
    assert default_popsize(6) == 13 > 2 * 6 and default_popsize(1) == 3


class _FakeES:
    def __init__(self, stop=None):
        self._stop = stop or {}

    def stop(self):
        return self._stop


def _gen(best, mean, completed=True, spread=0.0):
    return {"best_FO": best, "best_completed": completed, "mean_x01": mean, "spread_FO": spread}


def test_stopping_rules_of_section_3_2():
    from hev_gym.design.optimize import _stop_reason

    es = _FakeES()
    assert _stop_reason([_gen(90.0, [0.5, 0.5])], es) is None
    assert _stop_reason([_gen(90.0, [0.5, 0.5]), _gen(90.0 + 0.5 * OBJECTIVE_TOL, [0.9, 0.1])], es) == STOP_OBJECTIVE
    # two bests that tie by chance while the population still spreads widely: not converged
    assert _stop_reason([_gen(90.0, [0.5, 0.5]), _gen(90.0 + 0.5 * OBJECTIVE_TOL, [0.9, 0.1], spread=4.0)], es) is None
    # an unchanged objective of failed laps is no convergence
    assert _stop_reason([_gen(9e5, [0.5, 0.5], False), _gen(9e5, [0.9, 0.1], False)], es) is None
    assert _stop_reason([_gen(90.0, [0.5, 0.5]), _gen(89.0, [0.5 + 0.5 * PARAMETER_TOL, 0.5])], es) == STOP_PARAMETERS
    assert _stop_reason([_gen(90.0, [0.5, 0.5]), _gen(89.0, [0.6, 0.5])], es) is None
    assert _stop_reason([_gen(90.0, [0.5, 0.5])], _FakeES({"tolx": 1e-11})) == "cma:tolx"


def test_missing_ray_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(ImportError, match=r'pip install "hev-gym\[ray\]"'):
        import_ray()
    with pytest.raises(ImportError, match=r'pip install "hev-gym\[ray\]"'):
        CandidateEvaluator(workers=2, ray="auto")


def test_inline_evaluator_runs_jobs_in_order():
    jobs = [dict(base_name_or_path="thesis_neutral", overrides={"etm.outer_stator_radius_m": 0.12,
                                                                "etm.inner_rotor_radius_m": r}, alpha=1.0)
            for r in (0.09, 0.095)]
    with CandidateEvaluator(workers=1) as ev:
        assert ev.kind == "inline"
        results = ev.map(jobs)
    assert [r["failure"] for r in results] == ["unbuildable", "unbuildable"]
    assert "0.122" in results[0]["error"] and "0.127" in results[1]["error"]
