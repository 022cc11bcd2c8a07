"""Deterministic dynamic programming (DP) on a known drive cycle: the fuel optimum (SPEC §4).

The benchmark every causal strategy (A-ECMS, ECMS, rules, an RL agent) is measured against:
with the whole speed profile known in advance, backward induction (Bellman) over a SOC grid
× a split grid finds the split schedule u(t) that burns the least fuel while ending at the
initial SOC.

How the problem is posed on HEVCycle-v0
---------------------------------------
* Stage = one env step (``dt``, 1 s), decision = the split u, held over the step's
  ``inner_dt`` sub-steps exactly as the env holds it; state = the SOC.
* Exogenous inputs per sub-step (gear, the predicted mean wheel speed the powertrain is read
  at, the axle torque the follower asks for C* = k·(Ce,Max + Ct,Max), the brake pedal kb)
  are recorded from one reference rollout of the env on the same cycle (A-ECMS splitting).
  They do not depend on the split: the follower asks for an axle *torque*, and the Fig. 18
  saturation (``psd.saturate_split``) delivers Ce + Ct = Cw for every split the paths can
  carry (the differential acts on the net shaft torque (93)(94), so charging through the
  motor does not change the axle torque); the gear schedule reads the driver's pedal, not
  the split. The only couplings left are second order — the engaged-engine driveline
  inertia of (90) and the fuel mass change the chassis's effective mass by < 1 % — and the
  follower's PI loop absorbs them; the replay test bounds their effect (< 1 % fuel).
  A split that would deliver less than the demand (both paths saturated, worse than the best
  split) would change the speed profile and is treated as infeasible.
* The stage cost (fuel [kg]) and the SOC change come from the env's own powertrain kernel,
  run over (sub-steps × SOC nodes × splits) by :func:`hev_gym.kernels.dp.stage_transitions`
  (the backward and forward passes are compiled too), with the demanded torque turned back into the pedal
  k = C*/(Ce,Max + Ct,Max) at each SOC (what the follower would press there).
* Speed: the transitions are evaluated at ``transition_nodes`` SOC nodes spanning the grid
  window and interpolated linearly in SOC onto the grid (the SOC enters only through the
  battery's open-circuit voltage and resistance, and the current limits near the SOC window
  edges, all smooth across the window); sub-steps in which the split cannot matter
  (braking, coasting, standstill, engine below idle) are solved for one split only; within
  one env step the battery is read at the step's starting SOC (it moves < 3e-4 per step).
  ``transition_nodes=None`` evaluates every grid point exactly (slow; used by the tests).
* Cost-to-go: linear interpolation in SOC on a uniform grid that has the initial SOC as a
  node; terminal cost 0 at SOC_end = SOC_init and :data:`INFEASIBLE_COST_KG` elsewhere (a
  finite "infinity"; every value is clamped to it, so nothing is ever NaN or inf).
* The forward pass re-optimises at the actual (off-grid) SOC with the stored cost-to-go.

:class:`DPPolicy` replays the optimal schedule open-loop in the env (SB3 ``predict``).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from tqdm import tqdm

from hev_gym.envs.cycle import CycleBatch, HEVCycleEnv
from hev_gym.kernels import dp as kdp
from hev_gym.kernels.cycle import LOG_FIELDS
from hev_gym.kernels.tables import powertrain_tables
from hev_gym.sim.powertrain import path_limits, solve

INFEASIBLE_COST_KG = 1.0e3
"""The finite "infinite" cost [kg of fuel]: 1000× the fuel of any standard cycle (≈ 1 kg
for a WLTC), so a single infeasible stage dominates every feasible schedule, yet sums and
linear interpolations of it stay finite."""
DEFAULT_HALF_WINDOW = 0.05
"""Half width of the default SOC grid window around the initial SOC [-]. A stage moves the
SOC by ~1e-4, so the grid spacing sets the DP's accuracy (linear interpolation of the
cost-to-go diffuses below one spacing): ±0.05 with 401 points gives 2.5e-4 and on WLTC
the charge-sustaining optimum of thesis_neutral (45.8 kWh) stays inside it; ±0.15 (7.5e-4)
cost 2 % more fuel. :attr:`DPResult.touches_window` flags an optimum at the edge."""
TERMINAL_PENALTY_KG_PER_SOC = 200.0
"""Weight of the exact L1 penalty on |SOC_end − SOC_final| [kg of fuel per unit SOC] that
enforces the terminal constraint. A linear penalty above the constraint's Lagrange
multiplier λ (the fuel value of a unit of SOC, E_pack/(η·LHV): ≈ 15 kg for the 45.8 kWh
thesis_neutral pack on WLTC, η ≈ 0.26; 200 kg covers any η ≥ 0.02) gives the constrained
optimum exactly, while staying piecewise linear — which linear interpolation of the
cost-to-go reproduces, unlike a 0/"infinity" step that bleeds across the grid when a
step moves the SOC by less than one grid spacing (Sundström & Guzzella, "A generic dynamic
programming Matlab function", 2009, discuss the same issue). It is not larger because the
interpolation still rounds the penalty's kink as it is carried back through the stages, and
that rounding — which inflates the cost-to-go near the end of the cycle — grows with the
weight (1000 kg cost 0.9 % more fuel than 100 kg on a 160 s test cycle at 201 points)."""
REACH_TOL_SOC = 1e-3
"""A terminal SOC counts as reached when the optimum ends within this of it [-] (the grid's
interpolation leaves ~1e-4)."""
SHORTFALL_TOL_NM = 1e-6
SHORTFALL_REL_TOL = 2e-3
"""A split that delivers less axle torque than the best split (or than the demand) by more
than ``SHORTFALL_TOL_NM`` + 0.2 % of the demand changes the speed profile and counts as
infeasible; 0.2 % is what one secant step of the pedal correction leaves where a path
saturates inside the step, far below the follower's own tracking error."""


# -- the exogenous inputs of a reference rollout -------------------------------------------
@dataclass(frozen=True)
class ExogenousTrace:
    """Per-sub-step inputs of the powertrain recorded from a reference rollout.

    Every array has shape (n_steps, n_inner): env steps × sub-steps.
    """

    gear: np.ndarray
    """Engaged gear (after any shift that ended in the sub-step)."""
    wheel_speed_rad_s: np.ndarray
    """Predicted mean wheel speed ω_w [rad/s] the env reads the powertrain at."""
    demand_Nm: np.ndarray
    """Axle torque that produces the recorded speeds with the engine declutched [N·m] (0
    when braking or coasting): the torque the follower's throttle delivered, less the
    coupling torque where the engine was engaged."""
    coupling_Nm: np.ndarray
    """Extra axle torque [N·m] the same acceleration needs when the engine is engaged:
    (me,coupled − me,declutched)·a·Re of (90) (negative when decelerating)."""
    brake_pedal: np.ndarray
    """Brake pedal kb [-] (25)."""
    soc: np.ndarray
    """SOC of the reference rollout at the start of each sub-step [-] (diagnostics)."""
    inner_dt_s: float
    """Sub-step length [s]."""
    reference_fuel_kg: float
    """Fuel of the reference rollout [kg]."""
    wall_s: float
    """Wall time of the reference rollout [s]."""

    @property
    def n_steps(self) -> int:
        """Return the number of env steps (DP stages)."""
        return int(self.gear.shape[0])

    @property
    def n_inner(self) -> int:
        """Return the number of sub-steps per env step."""
        return int(self.gear.shape[1])


def _env_kwargs(env_or_kwargs: Any) -> dict[str, Any]:
    """Return HEVCycle-v0 constructor kwargs from an env (its own) or a kwargs dict."""
    if isinstance(env_or_kwargs, dict):
        kw = dict(env_or_kwargs)
    else:
        inner = getattr(env_or_kwargs, "unwrapped", env_or_kwargs)
        kw = inner.kwargs if getattr(inner, "env_id", None) == HEVCycleEnv.env_id else {}
        if not kw or "num_envs" in kw:  # not a single HEVCycle-v0 env
            raise ValueError(
                f"solve_dp needs an HEVCycle-v0 env or its kwargs, got {type(inner).__name__}"
            )
    kw["control"] = "split"
    return kw


_TRACE_CACHE: dict[Any, tuple[ExogenousTrace, Any]] = {}


def record_exogenous(
    env_or_kwargs: Any, schedule: np.ndarray | None = None
) -> tuple[ExogenousTrace, HEVCycleEnv]:
    """Return (the exogenous per-sub-step inputs of a reference rollout, a fresh env).

    The reference splits with A-ECMS (``schedule=None``; cached per vehicle design, cycle,
    dt, inner_dt and SOC_init, since it takes one episode of the env) or replays a split
    ``schedule`` (one split per env step).
    """
    kw = _env_kwargs(env_or_kwargs)
    env = HEVCycleEnv(**kw)
    key = None
    if schedule is None:
        key = (env.design, env.cycle, env.decision_dt, env.inner_dt, env.soc_init)
        try:
            cached = _TRACE_CACHE.get(key)
        except TypeError:  # an unhashable design: no cache
            key, cached = None, None
        if cached is not None:
            return cached[0], env
    t0 = time.perf_counter()
    b = CycleBatch(
        env.vehicle, env.cycle, 1, env.decision_dt, env.inner_dt, env.soc_init, env.preview_s
    )
    n_inner = b.n_inner
    logs = []
    i = 0
    while not (b.finished[0] or b.state["failed"][0]):
        log = np.zeros((1, n_inner, len(LOG_FIELDS)))
        if schedule is None:
            b.step(None, None, log=log)  # A-ECMS splits inside the env
        else:
            b.step(None, np.array([float(schedule[min(i, len(schedule) - 1)])]), log=log)
        logs.append(log[0])
        i += 1
    wall = time.perf_counter() - t0
    log = np.concatenate(logs, axis=0)
    n_steps = log.shape[0] // n_inner
    log = log[: n_steps * n_inner]
    w, soc, k, kb, u = (log[:, c] for c in range(5))
    gear = log[:, 5].astype(np.int64)
    accel, mass = log[:, 6], log[:, 7]
    # the axle torque the chassis got (the env's own solve at the recorded inputs): the
    # torque that produced the recorded speeds, whatever split delivered it
    f = solve(
        env.vehicle,
        gear=gear,
        wheel_speed_rad_s=w,
        throttle_pedal=k,
        brake_pedal=kb,
        split=u,
        soc=soc,
        dt_s=env.inner_dt,
    )
    # the axle torque the engaged engine's driveline inertia takes, (90) coupled − declutched
    chassis = b.chassis
    d_mass = chassis.effective_mass_kg(mass, gear, True) - chassis.effective_mass_kg(
        mass, gear, False
    )
    coupling = d_mass * accel * b.wheel_radius_m
    driving = (k > 0.0) & (kb <= 0.0)
    demand = np.where(
        driving, np.maximum(f.axle_torque_Nm - np.where(f.engine_on, coupling, 0.0), 0.0), 0.0
    )
    shape = (n_steps, n_inner)
    trace = ExogenousTrace(
        gear=gear.reshape(shape),
        wheel_speed_rad_s=w.reshape(shape),
        demand_Nm=demand.reshape(shape),
        coupling_Nm=np.where(driving, coupling, 0.0).reshape(shape),
        brake_pedal=kb.reshape(shape),
        soc=soc.reshape(shape),
        inner_dt_s=env.inner_dt,
        reference_fuel_kg=float(b.state["fuel_used_kg"][0]),
        wall_s=wall,
    )
    if key is not None:
        _TRACE_CACHE[key] = (trace, None)
    return trace, env


# -- stage costs and transitions -------------------------------------------------------
@dataclass(frozen=True)
class Transitions:
    """Stage fuel and SOC change at SOC nodes, shape (n_steps, n_nodes, n_splits)."""

    soc_nodes: np.ndarray
    fuel_kg: np.ndarray
    dsoc: np.ndarray
    infeasible: np.ndarray


def stage_transitions(
    vehicle: Any, trace: ExogenousTrace, soc_nodes: np.ndarray, splits: np.ndarray
) -> Transitions:
    """Return the fuel [kg] and SOC change of every env step from every SOC node with every
    split, through the powertrain kernel (:func:`hev_gym.kernels.dp.stage_transitions`)."""
    nodes = np.ascontiguousarray(np.asarray(soc_nodes, dtype=float))
    u = np.ascontiguousarray(np.asarray(splits, dtype=float))
    shape = (trace.n_steps, nodes.size, u.size)
    fuel = np.empty(shape)
    dsoc = np.empty(shape)
    infeasible = np.empty(shape, dtype=np.bool_)

    def c(x: np.ndarray, dtype=np.float64) -> np.ndarray:
        return np.ascontiguousarray(x, dtype=dtype)

    kdp.stage_transitions(
        powertrain_tables(vehicle), c(trace.gear, np.int64), c(trace.wheel_speed_rad_s),
        c(trace.demand_Nm), c(trace.coupling_Nm), c(trace.brake_pedal), nodes, u,
        float(trace.inner_dt_s), SHORTFALL_TOL_NM, SHORTFALL_REL_TOL, fuel, dsoc, infeasible,
    )
    return Transitions(nodes, fuel, dsoc, infeasible)


# -- the solver ------------------------------------------------------------------------
@dataclass
class DPResult:
    """Return value of :func:`solve_dp`: the optimum and how it was found."""

    fuel_kg: float
    """Fuel of the optimal schedule on the DP's model [kg] (forward pass)."""
    split_schedule: np.ndarray
    """Optimal split u per env step, shape (n_steps,)."""
    soc_trajectory: np.ndarray
    """SOC at the start of every step and at the end, shape (n_steps + 1,)."""
    cost_to_go: dict[str, float]
    """Statistics of the cost-to-go table: ``value_kg`` J0(SOC_init), ``min_kg``,
    ``max_kg``, ``feasible_fraction`` (entries below the "infinite" cost), ``finite``."""
    wall_s: float
    """Wall time of the DP (transitions + backward + forward) [s], without the reference
    rollout (``timings_s["reference"]``)."""
    soc_grid: np.ndarray = field(repr=False)
    split_grid: np.ndarray = field(repr=False)
    soc_init: float = 0.0
    dt_s: float = 1.0
    timings_s: dict[str, float] = field(default_factory=dict)
    touches_window: bool = False
    """True when the optimal SOC trajectory reaches the grid window's edge (widen it)."""
    feasible: bool = True
    """True when the optimum's cost is below the "infinite" cost."""
    trace: ExogenousTrace | None = field(default=None, repr=False)
    """The exogenous inputs the optimum was found on."""
    transitions: Transitions | None = field(default=None, repr=False)
    env: Any = field(default=None, repr=False)
    cost_to_go_table: np.ndarray | None = field(default=None, repr=False)
    """The cost-to-go [kg] of every stage on :attr:`soc_grid`, shape (n_steps + 1, n_grid):
    what a closed-loop replay (:class:`DPPolicy`) decides on."""

    def fuel_at(self, soc_final: float) -> float:
        """Return the least fuel [kg] on the same speed profile that ends at ``soc_final``.

        The lower bound for any policy that ends the cycle at that SOC — no SOC
        correction involved — to the DP's accuracy: the optimum ends within ~1e-4 of the
        target (the grid's interpolation), worth λ·1e-4 ≈ 1.5 g of fuel on thesis_neutral,
        which matters only on cycles burning a few grams. Reuses this result's transitions
        (one zoomed backward and forward pass, well under a second on WLTC).

        Raises:
            ValueError: if ``soc_final`` lies outside this result's SOC grid window or
                cannot be reached on the speed profile.
        """
        if self.transitions is None or self.trace is None:
            raise ValueError("this DPResult carries no transitions to re-solve with")
        grid, nodes = self.soc_grid, self.transitions.soc_nodes
        lo, hi = min(grid[0], nodes[0]), max(grid[-1], nodes[-1])
        target = float(soc_final)
        if not (np.isfinite(target) and lo <= target <= hi):
            raise ValueError(f"soc_final={soc_final!r} must lie in the DP's SOC window [{lo:.4f}, {hi:.4f}]")
        wide = soc_grid_for(
            self.soc_init, grid.size, (lo, hi), self.env.vehicle.battery, anchor=target
        )
        res = _solve_zoomed(
            self.env, self.trace, wide, self.split_grid, nodes, target, True, self.transitions
        )
        if abs(res.soc_final - target) > REACH_TOL_SOC:
            raise ValueError(
                f"soc_final={target:.4f} cannot be reached on this speed profile (the closest "
                f"the DP gets is {res.soc_final:.4f})"
            )
        return res.fuel_kg

    @property
    def soc_final(self) -> float:
        """Return the final SOC of the optimal schedule on the DP's model."""
        return float(self.soc_trajectory[-1])


def soc_grid_for(
    soc_init: float,
    soc_points: int,
    soc_window: tuple[float, float] | None,
    battery: Any,
    anchor: float | None = None,
) -> np.ndarray:
    """Return a uniform SOC grid over the window with ``anchor`` (default ``soc_init``)
    exactly on a node.

    The anchor is the terminal SOC: the exact L1 terminal penalty has its kink there, and
    linear interpolation keeps a kink only on a node (off a node it would blur the penalty
    by up to ``TERMINAL_PENALTY_KG_PER_SOC`` × half a spacing, more than a short cycle's
    fuel). The start SOC may then fall between nodes; the forward pass works off-grid.
    """
    if soc_window is None:
        lo = max(battery.soc_min, soc_init - DEFAULT_HALF_WINDOW)
        hi = min(battery.soc_max, soc_init + DEFAULT_HALF_WINDOW)
    else:
        lo, hi = (float(x) for x in soc_window)
        if not (battery.soc_min <= lo <= soc_init <= hi <= battery.soc_max and lo < hi):
            raise ValueError(
                f"soc_window={soc_window!r} must satisfy soc_min={battery.soc_min} <= low <= "
                f"soc_init={soc_init} <= high <= soc_max={battery.soc_max}, low < high"
            )
    a = soc_init if anchor is None else float(anchor)
    step = (hi - lo) / (soc_points - 1)
    below = int(np.floor((a - lo) / step + 1e-9))
    grid = a + step * (np.arange(soc_points) - below)
    return grid[(grid >= battery.soc_min - 1e-12) & (grid <= battery.soc_max + 1e-12)]


class DPProgress:
    """Progress of one :func:`solve_dp` on stderr (stdout stays clean for ``--json``).

    ``mode`` True: a tqdm bar over the stages of every backward pass, with the phase as its
    description; None: that bar where stderr is a terminal, else one line when the solve
    starts; False: nothing. Unless False, one line when it finishes.
    """

    def __init__(self, mode: bool | None, label: str) -> None:
        self.enabled = mode is not False
        self.label = label
        self.t0 = time.perf_counter()
        use_bar = mode is True or (mode is None and _stderr_is_terminal())
        self.bar = (
            tqdm(total=0, desc=f"DP {label}: reference rollout", unit="stage", file=sys.stderr,
                 leave=False, dynamic_ncols=True)
            if use_bar
            else None
        )
        if self.enabled and self.bar is None:
            print(f"DP {label}: solving (reference rollout, transitions, backward and forward "
                  "passes) ...", file=sys.stderr, flush=True)

    def expect(self, stages: int) -> None:
        """Set how many stages the backward passes will report in all."""
        if self.bar is not None:
            self.bar.total = int(stages)
            self.bar.refresh()

    def phase(self, name: str) -> None:
        """Start a phase (its name is the bar's description)."""
        if self.bar is not None:
            self.bar.set_description(f"DP {self.label}: {name}", refresh=False)
            self.bar.refresh()

    def advance(self, stages: int = 1) -> None:
        """Report ``stages`` more stages done."""
        if self.bar is not None:
            self.bar.update(stages)

    def finish(self, result: DPResult | None) -> None:
        """Close the bar; print the one-line summary."""
        if self.bar is not None:
            self.bar.close()
        if not self.enabled:
            return
        wall = time.perf_counter() - self.t0
        if result is None:
            print(f"DP {self.label}: stopped after {wall:.1f} s", file=sys.stderr, flush=True)
            return
        print(f"DP {self.label}: done in {wall:.1f} s, {result.split_schedule.size} stages, "
              f"fuel {1000.0 * result.fuel_kg:.1f} g, SOC {result.soc_init:.3f} -> "
              f"{result.soc_final:.3f}", file=sys.stderr, flush=True)


def _stderr_is_terminal() -> bool:
    try:
        return bool(sys.stderr.isatty())
    except (AttributeError, ValueError):  # replaced or closed stderr
        return False


def solve_dp(
    env_or_kwargs: Any,
    soc_points: int = 401,
    split_points: int = 41,
    soc_window: tuple[float, float] | None = None,
    *,
    transition_nodes: int | None = 2,
    refine: int = 1,
    trace: ExogenousTrace | None = None,
    soc_final: float | None = None,
    zoom: bool = True,
    progress: bool | None = None,
) -> DPResult:
    """Return the DP optimum of a drive cycle of HEVCycle-v0 (least fuel, SOC_end = SOC_init).

    Args:
        env_or_kwargs: an HEVCycle-v0 env (its constructor kwargs are reused) or the kwargs.
        soc_points: SOC grid points (≥ 3).
        split_points: split grid points on [-1, 1] (≥ 2).
        soc_window: (low, high) of the SOC grid; default SOC_init ± 0.05 within the pack's
            window.
        transition_nodes: SOC nodes at which the stage transitions are evaluated exactly
            (interpolated linearly between them); None: at every grid point.
        refine: times the exogenous inputs are re-recorded from a replay of the last optimum
            and the DP solved again (0: A-ECMS reference only). One pass brings the
            second-order couplings (engine-coupled inertia, fuel mass, the follower's
            reaction to a charging split) in line with the schedule actually driven.
        trace: exogenous inputs of the first pass (default: an A-ECMS rollout, cached).
        soc_final: the terminal SOC the optimum must reach (default: SOC_init, charge
            sustaining). Solving at a policy's own final SOC gives the exact lower bound for
            that policy, with no SOC correction at all.
        zoom: solve again on a grid of ``soc_points`` fitted to the first optimum's SOC
            range (same transitions; see :func:`_solve_zoomed`).
        progress: on stderr (:class:`DPProgress`): True a tqdm bar over the stages, None
            (default) that bar where stderr is a terminal and else a line at the start,
            False nothing; unless False, a line at the finish.

    Raises:
        ValueError: on a bad grid size, window, refine count or env.
    """
    for name, value, low in (
        ("soc_points", soc_points, 3),
        ("split_points", split_points, 2),
        ("refine", refine, 0),
    ):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
            raise ValueError(f"{name}={value!r} must be an integer >= {low}")
    if transition_nodes is not None and (
        isinstance(transition_nodes, bool)
        or not isinstance(transition_nodes, (int, np.integer))
        or transition_nodes < 2
    ):
        raise ValueError(f"transition_nodes={transition_nodes!r} must be an integer >= 2 or None")
    bar = DPProgress(progress, _progress_label(env_or_kwargs))
    result = None
    try:
        result = _solve_dp(env_or_kwargs, soc_points, split_points, soc_window,
                           transition_nodes, refine, trace, soc_final, zoom, bar)
    finally:
        bar.finish(result)
    return result


def _progress_label(env_or_kwargs: Any) -> str:
    """Return the cycle's name for the progress lines ("cycle" where it has none yet)."""
    if isinstance(env_or_kwargs, dict):
        cycle = env_or_kwargs.get("cycle", "WLTC")
    else:  # an env: the cycle it loaded from its kwargs
        from hev_gym.sim.cycles import load_cycle

        cycle = load_cycle(_env_kwargs(env_or_kwargs).get("cycle", "WLTC"))
    name = getattr(cycle, "name", cycle)
    return name if isinstance(name, str) else "cycle"


def _solve_dp(
    env_or_kwargs: Any, soc_points: int, split_points: int, soc_window, transition_nodes,
    refine: int, trace: ExogenousTrace | None, soc_final: float | None, zoom: bool,
    bar: DPProgress,
) -> DPResult:
    t_ref = time.perf_counter()
    if trace is None:
        trace, env = record_exogenous(env_or_kwargs)
    else:
        env = HEVCycleEnv(**_env_kwargs(env_or_kwargs))
    ref_s = time.perf_counter() - t_ref
    target = env.soc_init if soc_final is None else float(soc_final)
    grid = soc_grid_for(env.soc_init, int(soc_points), soc_window, env.vehicle.battery, target)
    splits = np.linspace(-1.0, 1.0, int(split_points))
    nodes = (
        grid
        if transition_nodes is None or transition_nodes >= grid.size
        else np.linspace(grid[0], grid[-1], int(transition_nodes))
    )
    if not (grid[0] - 1e-12 <= target <= grid[-1] + 1e-12):
        raise ValueError(
            f"soc_final={soc_final!r} must lie in the SOC grid window [{grid[0]:.4f}, {grid[-1]:.4f}]"
        )
    bar.expect(trace.n_steps * (1 + int(refine)) * (2 if zoom else 1))
    result = _solve_zoomed(env, trace, grid, splits, nodes, target, zoom, bar=bar)
    result.timings_s["reference"] = ref_s
    for i in range(int(refine)):
        bar.phase(f"replay of the optimum {i + 1}/{int(refine)}")
        t0 = time.perf_counter()
        trace, _env = record_exogenous(env_or_kwargs, schedule=result.split_schedule)
        ref_s = time.perf_counter() - t0
        result = _solve_zoomed(env, trace, grid, splits, nodes, target, zoom, bar=bar)
        result.timings_s["reference"] = ref_s
    return result


PROGRESS_EVERY_STAGES = 50
"""The backward pass reports its stages to the progress bar in blocks of this many."""
ZOOM_MARGIN = 0.005
"""SOC margin [-] kept around the first pass's optimal trajectory by the zoomed grid."""


def _solve_zoomed(
    env, trace, grid, splits, nodes, soc_final: float, zoom: bool,
    tr: Transitions | None = None, bar: DPProgress | None = None, terminal_price: Any = None,
) -> DPResult:
    """Return the DP optimum on ``grid``, then (``zoom``) on a grid of as many points
    fitted to that optimum's SOC range: the same transitions, a finer spacing.

    Linear interpolation of the cost-to-go loses up to a few tenths of a percent of fuel when
    a stage moves the SOC by less than one spacing (WLTC, thesis_neutral: 401 points over
    ±0.05 give 0.34 % more fuel than the converged value, 1601 points 0.03 %); the zoomed
    second pass brings 401 points to the 1601-point accuracy for one more backward pass.
    The zoom is kept only when its optimum stays off the zoomed window's edges.
    """
    result = _solve_on_trace(env, trace, grid, splits, nodes, soc_final, tr, bar, terminal_price)
    if not zoom:
        return result
    if not result.feasible:
        if bar is not None:
            bar.advance(trace.n_steps)  # the zoomed pass is skipped
        return result
    battery = env.vehicle.battery
    traj = result.soc_trajectory
    margin = max(ZOOM_MARGIN, 0.25 * float(traj.max() - traj.min()))
    lo = max(grid[0], min(float(traj.min()), soc_final) - margin)
    hi = min(grid[-1], max(float(traj.max()), soc_final) + margin)
    if hi - lo >= 0.999 * (grid[-1] - grid[0]):
        if bar is not None:
            bar.advance(trace.n_steps)  # the zoomed pass is skipped
        return result
    fine = soc_grid_for(env.soc_init, grid.size, (lo, hi), battery, anchor=soc_final)
    zoomed = _solve_on_trace(env, trace, fine, splits, nodes, soc_final, result.transitions, bar,
                             terminal_price)
    if zoomed.touches_window or not zoomed.feasible or zoomed.fuel_kg > result.fuel_kg:
        return result
    zoomed.timings_s["transitions"] = result.timings_s["transitions"]
    zoomed.timings_s["backward"] += result.timings_s["backward"]
    zoomed.timings_s["forward"] += result.timings_s["forward"]
    zoomed.wall_s += result.wall_s
    return zoomed


def _solve_on_trace(
    env, trace: ExogenousTrace, grid, splits, nodes, soc_final: float,
    tr: Transitions | None = None, bar: DPProgress | None = None, terminal_price: Any = None,
) -> DPResult:
    """Return the DP optimum on one set of exogenous inputs (backward + forward pass) that
    ends at ``soc_final`` (``tr``: the stage transitions at ``nodes``, if already known;
    ``bar``: where to report the stages; ``terminal_price``: a function of the SOC grid
    giving the terminal cost [kg] instead of the constraint SOC_end = ``soc_final``)."""
    vehicle = env.vehicle
    soc0 = env.soc_init
    t0 = time.perf_counter()
    if tr is None:
        if bar is not None:
            bar.phase("stage transitions")
        tr = stage_transitions(vehicle, trace, nodes, splits)
    t1 = time.perf_counter()
    if bar is not None:
        bar.phase(f"backward pass on {grid.size} SOC points")
    n, big = trace.n_steps, INFEASIBLE_COST_KG
    lo, step = grid[0], grid[1] - grid[0]
    if terminal_price is None:  # terminal constraint SOC_end = soc_final as an exact L1 penalty
        terminal = np.minimum(TERMINAL_PENALTY_KG_PER_SOC * np.abs(grid - soc_final), big)
    else:
        terminal = np.minimum(np.asarray(terminal_price(grid), dtype=float), big)
    cost_to_go = kdp.backward_pass(nodes, grid, tr.fuel_kg, tr.dsoc, tr.infeasible, terminal, big)
    if bar is not None:
        bar.advance(n)
    t2 = time.perf_counter()
    if bar is not None:
        bar.phase("forward pass")
    # forward pass at the actual SOC
    index = np.empty(n, dtype=np.int64)
    soc_traj = np.empty(n + 1)
    total = float(kdp.forward_pass(nodes, grid, tr.fuel_kg, tr.dsoc, tr.infeasible, cost_to_go,
                                   float(soc0), big, index, soc_traj))
    schedule = np.asarray(splits, dtype=float)[index]
    t3 = time.perf_counter()
    feasible_entries = cost_to_go < big * (1.0 - 1e-9)
    j0 = float(kdp.cost_at(cost_to_go[0], float(soc0), lo, step, big))  # SOC_init may be off-node
    return DPResult(
        fuel_kg=total,
        split_schedule=schedule,
        soc_trajectory=soc_traj,
        cost_to_go={
            "value_kg": j0,
            "min_kg": float(cost_to_go.min()),
            "max_kg": float(cost_to_go.max()),
            "feasible_fraction": float(feasible_entries.mean()),
            "finite": bool(np.all(np.isfinite(cost_to_go))),
        },
        wall_s=t3 - t0,
        soc_grid=grid,
        split_grid=splits,
        soc_init=soc0,
        dt_s=env.decision_dt,
        timings_s={
            "transitions": t1 - t0,
            "backward": t2 - t1,
            "forward": t3 - t2,
        },
        touches_window=bool(
            soc_traj.min() <= grid[0] + 0.5 * step or soc_traj.max() >= grid[-1] - 0.5 * step
        ),
        feasible=bool(j0 < big * (1.0 - 1e-9)),
        trace=trace,
        transitions=tr,
        env=env,
        cost_to_go_table=cost_to_go,
    )


LAP_STAGE_S = 1.0
"""DP stage on a lap task [s]: ten decision steps. A stage moves the SOC by ~1e-4 on the
stint, a few grid spacings of the default 1601-point grid."""


LAP_FLOOR_MARGIN = 5e-3
"""The DP's grid stops this far [-] above the task's SOC floor: the replay on the env (whose
speed trace moves slightly with the split) must not touch the floor."""


def record_lap_exogenous(env_kwargs: dict[str, Any], stage_s: float = LAP_STAGE_S) -> ExogenousTrace:
    """Return the per-inner-step powertrain inputs of one episode of HEVLap-v0.

    For split control the driver's pedals, the gear and the speed trace do not depend on
    the split (Fig. 18 delivers Ce + Ct = Cw for every split the paths can carry), so one
    rollout records what every split schedule meets. It splits u = −1, the most charging
    split, so that it finishes the episode wherever any split can (a split that drains the
    pack may end it early at the SOC floor): gear, the driven
    wheels' speed the powertrain reads, the throttle and the brake pedal, per inner step,
    grouped into stages of ``stage_s``. The throttle k is stored as the demand
    k·(Ce,Max + Ct,Max) at the recorded SOC, which the transitions turn back into k.
    """
    from hev_gym.envs.lap import HEVLapEnv

    kw = dict(env_kwargs)
    inner = float(kw.get("inner_dt", 0.02))
    kw.pop("decision_dt", None)
    kw.update(control="split", dt=inner, render_mode=None)
    t0 = time.perf_counter()
    env = HEVLapEnv(**kw)
    env.reset(seed=0)
    rows = []
    u = np.full(1, -1.0, dtype=np.float32)
    while True:
        w = env.wheel_speed_rad_s()
        _, _, terminated, truncated, info = env.step(u)
        rows.append((info["gear"], w, info["throttle_pedal"], info["brake_pedal"], info["soc"]))
        if terminated or truncated:
            break
    wall = time.perf_counter() - t0
    n_inner = int(round(stage_s / inner))
    if n_inner < 1 or abs(n_inner * inner - stage_s) > 1e-9:
        raise ValueError(f"stage_s={stage_s!r} must be a multiple of inner_dt={inner}")
    a = np.asarray(rows, dtype=float)
    n_steps = a.shape[0] // n_inner
    a = a[: n_steps * n_inner]
    gear = a[:, 0].astype(np.int64)
    w, k, kb, soc = a[:, 1], a[:, 2], a[:, 3], a[:, 4]
    ct_max, ce_max = (path_limits(env.vehicle, gear, w, soc, inner))[:2]
    demand = np.where(kb > 0.0, 0.0, k * (ct_max + ce_max))
    shape = (n_steps, n_inner)
    return ExogenousTrace(
        gear=gear.reshape(shape), wheel_speed_rad_s=w.reshape(shape),
        demand_Nm=demand.reshape(shape), coupling_Nm=np.zeros(shape),
        brake_pedal=kb.reshape(shape), soc=soc.reshape(shape), inner_dt_s=inner,
        reference_fuel_kg=float(info["fuel_g"]) / 1000.0, wall_s=wall,
    )


def solve_lap_dp(
    env_or_kwargs: Any, soc_points: int = 1601, split_points: int = 41,
    stage_s: float = LAP_STAGE_S, transition_nodes: int | None = 2, zoom: bool = True,
) -> DPResult:
    """Return the DP optimum of an HEVLap-v0 task (split control) on its own cost.

    Per objective, with Ee booked as the SOC change times the pack's energy E_pack:

    * ``endurance``: fuel + s·Ee/LHV (s = ``CHARGE_SUSTAINING_S``), the SOC floor as the
      grid's lower edge (:data:`LAP_FLOOR_MARGIN` above it; below it is infeasible);
    * ``thesis``: the laps' time is the driver's, so the least FO (120) is the least
      E = Et + Ee: fuel + Ee/LHV;
    * ``charge_sustaining``: fuel + s·Ee/LHV + the terminal 10·|ΔSOC|·E_pack/LHV.

    The terminal cost prices SOC_end accordingly. The schedule holds one split per
    ``stage_s``; :class:`DPPolicy` replays it (closed loop) to score it on the env.
    """
    from hev_gym.core.constants import GASOLINE_LHV_J_KG
    from hev_gym.envs.lap import CHARGE_SUSTAINING_S, HEVLapEnv

    inner = getattr(env_or_kwargs, "unwrapped", env_or_kwargs)
    kw = inner.kwargs if getattr(inner, "env_id", None) == HEVLapEnv.env_id else dict(env_or_kwargs)
    kw["render_mode"] = None
    env = HEVLapEnv(**kw)
    trace = record_lap_exogenous(kw, stage_s)
    battery = env.vehicle.battery
    soc0 = env.soc_init
    floor = env.soc_floor + LAP_FLOOR_MARGIN if env.soc_floor > 0.0 else soc0 - DEFAULT_HALF_WINDOW
    lo = max(floor, battery.soc_min)
    hi = min(soc0 + DEFAULT_HALF_WINDOW, battery.soc_max)
    grid = soc_grid_for(soc0, int(soc_points), (lo, hi), battery)
    splits = np.linspace(-1.0, 1.0, int(split_points))
    nodes = grid if transition_nodes is None else np.linspace(grid[0], grid[-1], int(transition_nodes))
    per_soc = env.design.battery.energy_J / GASOLINE_LHV_J_KG  # kg of fuel energy per unit SOC
    price = (1.0 if env.objective == "thesis" else CHARGE_SUSTAINING_S) * per_soc
    sustain = 10.0 * per_soc if env.objective == "charge_sustaining" else 0.0

    def terminal(g: np.ndarray) -> np.ndarray:
        return price * (soc0 - g) + sustain * np.abs(g - soc0)

    t0 = time.perf_counter()
    result = _solve_zoomed(env, trace, grid, splits, nodes, soc0, zoom, terminal_price=terminal)
    result.dt_s = float(stage_s)
    result.timings_s["reference"] = trace.wall_s
    result.wall_s = time.perf_counter() - t0
    return result


class DPPolicy:
    """Replays a :class:`DPResult`'s split schedule open-loop (SB3 ``predict`` signature).

    In HEVCycle-v0 (``control="split"``, same step as the schedule) or in HEVLap-v0
    (``control="split"``; a schedule solved on the speed trace of a lap, whose entries each
    cover ``result.dt_s`` of the lap's clock). The step index is read from the env's clock
    (``t_s``), so the policy restarts with every ``reset``. Past the schedule's end it holds
    the last split. ``closed_loop`` (default on a lap): each stage's split is re-optimised
    at the env's actual SOC (``split_inputs()["soc"]``) on the stored cost-to-go, so the
    small differences between the recorded trace and the env (the split moves the speed
    trace slightly) do not accumulate over a stint.
    """

    def __init__(self, env: Any, result: DPResult, closed_loop: bool | None = None) -> None:
        self.env = env.unwrapped
        if self.env.control != "split":
            raise ValueError("DPPolicy replays splits: it needs an env with control='split'")
        self._cycle = self.env.env_id == HEVCycleEnv.env_id
        if self._cycle and abs(self.env.dt - result.dt_s) > 1e-12:
            raise ValueError(
                f"the schedule has steps of {result.dt_s} s, the env {self.env.dt} s"
            )
        self.result = result
        self.closed_loop = (not self._cycle) if closed_loop is None else bool(closed_loop)
        if self.closed_loop and (result.cost_to_go_table is None or result.transitions is None):
            raise ValueError("a closed-loop replay needs the result's cost-to-go and transitions")
        self._decided: tuple[int, float] | None = None

    def _closed_loop_split(self, i: int) -> float:
        """Return the split of stage ``i`` re-optimised at the env's actual SOC on the stored
        cost-to-go (what the forward pass does on the model), once per stage."""
        if self._decided is not None and self._decided[0] == i:
            return self._decided[1]
        r, tr = self.result, self.result.transitions
        soc = float(self.env.split_inputs()["soc"])
        index = np.empty(1, dtype=np.int64)
        traj = np.empty(2)
        kdp.forward_pass(tr.soc_nodes, r.soc_grid, tr.fuel_kg[i:i + 1], tr.dsoc[i:i + 1],
                         tr.infeasible[i:i + 1], r.cost_to_go_table[i:i + 2], soc,
                         INFEASIBLE_COST_KG, index, traj)
        u = float(r.split_grid[index[0]])
        self._decided = (i, u)
        return u

    def predict(
        self,
        obs: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return (action, state): the scheduled split of the env's current step."""
        n = self.result.split_schedule.size
        t = float(self.env.t_s)
        if self._cycle:
            i = int(round(t / self.result.dt_s))
        else:
            i = int(np.floor(t / self.result.dt_s + 1e-9))
        i = min(max(i, 0), n - 1)
        if self.closed_loop:
            return np.array([self._closed_loop_split(i)], dtype=np.float32), state
        return np.array([self.result.split_schedule[i]], dtype=np.float32), state


def make_dp_policy(
    env: Any, result: DPResult | None = None, closed_loop: bool | None = None, **solver_options: Any
) -> DPPolicy:
    """Return the :class:`DPPolicy` that replays ``result``, or the DP optimum of ``env``'s own
    task solved now: :func:`solve_dp` on HEVCycle-v0, :func:`solve_lap_dp` on HEVLap-v0, with
    ``solver_options`` (the registry's ``dp``).

    Raises:
        ValueError: solver options given together with a ``result``.
    """
    if result is None:
        solve = solve_dp if env.unwrapped.env_id == HEVCycleEnv.env_id else solve_lap_dp
        result = solve(env, **solver_options)
    elif solver_options:
        raise ValueError(f"dp: options {sorted(solver_options)} solve a DP; a given result is replayed as it is")
    return DPPolicy(env, result, closed_loop)
