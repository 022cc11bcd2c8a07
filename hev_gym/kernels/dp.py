"""Dynamic programming over a drive cycle, compiled: stage transitions and the backward pass.

The DP's state is the SOC, its decision the split u held over an env step of ``n_inner``
sub-steps; the rest of the car (speed, gear, the follower's demand) is exogenous, recorded
from a reference rollout (``hev_gym.agents.dp``). :func:`stage_transitions` runs the powertrain
kernel for every env step × SOC node × split — the batch of the vector env, with the grid
as its N — and :func:`backward_pass` the Bellman recursion on the SOC grid.

Per sub-step the demand is what the follower's throttle delivered with the engine
declutched, plus the (90) coupling torque where the candidate split engages the engine
(the thermal share of its own Fig. 18 saturation), turned into a pedal over the full
scale Ce,Max + Ct,Max. A charging split (u < 0) puts (1 − ηdiff²)·|u|·Cw more on the axle
than asked (the generating torque passes the differential the other way, (93)(94)): the
follower would ease off to hold the trace, so the pedal that delivers the demand is found
by one secant step (the axle torque is linear in k until a path saturates). A candidate
that delivers clearly less than the best split at that state is infeasible.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hev_gym.kernels import powertrain as pk
from hev_gym.kernels.jit import jit, parallel_jit, prange

if TYPE_CHECKING:
    from hev_gym.kernels.tables import PowertrainTables


@jit
def _pedal_for(demand_Nm: float, full_Nm: float, braking: bool) -> float:
    """Return the throttle that asks for ``demand_Nm`` at the axle (0 when braking)."""
    if braking:
        return 0.0
    k = demand_Nm / full_Nm
    return 0.0 if k < 0.0 else (1.0 if k > 1.0 else k)


@parallel_jit
def stage_transitions(
    tb: PowertrainTables, gear: np.ndarray, wheel_speed_rad_s: np.ndarray,
    demand_Nm: np.ndarray, coupling_Nm: np.ndarray, brake_pedal: np.ndarray,
    nodes: np.ndarray, splits: np.ndarray, dt: float, tol_Nm: float, rel_tol: float,
    fuel_kg: np.ndarray, dsoc: np.ndarray, infeasible: np.ndarray,
) -> None:
    """Write the fuel [kg], the SOC change and infeasibility of every env step from every
    SOC node with every split (outputs (n_steps, n_nodes, n_splits)).

    The exogenous inputs are (n_steps, n_inner): gear, wheel speed, the declutched demand
    and the coupling torque at the axle [N·m], the brake pedal. The battery is read at the
    step's starting SOC (the node) in each of its sub-steps.
    """
    n_steps, n_inner = gear.shape
    kn = nodes.shape[0]
    ku = splits.shape[0]
    for t in prange(n_steps):
        row = np.empty(pk.N_FLOWS)
        gap = np.empty(ku)
        tol = np.empty(ku)
        for a in range(kn):
            soc = nodes[a]
            for b in range(ku):
                fuel_kg[t, a, b] = 0.0
                dsoc[t, a, b] = 0.0
                infeasible[t, a, b] = False
            for m in range(n_inner):
                g = gear[t, m]
                w = wheel_speed_rad_s[t, m]
                kb = brake_pedal[t, m]
                braking = kb > 0.0
                lim = pk.path_limits(tb, g, w, soc, dt)
                ct_max = lim.thermal_max_Nm
                ce_max = lim.electric_max_Nm
                ce_min = lim.electric_min_Nm
                available = lim.engine_available
                full = ct_max + ce_max
                full = full if full > 1e-9 else 1e-9
                dem_dec = demand_Nm[t, m]
                cpl = coupling_Nm[t, m]
                k_dec = _pedal_for(dem_dec, full, braking)
                e_max, e_min = pk.traction_limits(tb, ce_max, ce_min)
                # the split matters only where the engine can run and torque is asked for
                relevant = (k_dec > 0.0 or cpl > 0.0) and available
                n_u = ku if relevant else 1
                for b in range(n_u):
                    u = splits[b]
                    uc = -1.0 if u < -1.0 else (1.0 if u > 1.0 else u)
                    # (90): does this split engage the engine (Fig. 18 thermal share)?
                    ce, ct = pk.saturate_split(k_dec * (e_max + ct_max), uc, e_max, e_min, ct_max)
                    engaged = ct > 1e-9 and available
                    dem = dem_dec + (cpl if engaged and not braking else 0.0)
                    dem = dem if dem > 0.0 else 0.0
                    k = _pedal_for(dem, full, braking)
                    pk.solve_at_limits(tb, lim, g, w, k, kb, u, soc, dt, row)
                    dem = dem_dec + (cpl if row[pk.F_ENGINE_ON] > 0.0 else 0.0)
                    dem = dem if dem > 0.0 else 0.0
                    if u < 0.0:
                        ax = row[pk.F_AXLE_TORQUE]
                        k1 = k
                        if ax > 1e-9:
                            k1 = k * dem / ax
                            k1 = 0.0 if k1 < 0.0 else (1.0 if k1 > 1.0 else k1)
                        pk.solve_at_limits(tb, lim, g, w, k1, kb, u, soc, dt, row)
                    fuel_kg[t, a, b] += row[pk.F_FUEL_RATE] * dt
                    dsoc[t, a, b] += row[pk.F_SOC_NEXT] - soc
                    gap[b] = dem - row[pk.F_AXLE_TORQUE]
                    tol[b] = tol_Nm + rel_tol * abs(dem)
                if not relevant:  # every split takes the same sub-step
                    f0 = row[pk.F_FUEL_RATE] * dt
                    d0 = row[pk.F_SOC_NEXT] - soc
                    for b in range(1, ku):
                        fuel_kg[t, a, b] += f0
                        dsoc[t, a, b] += d0
                    continue
                lowest = gap[0]
                for b in range(1, ku):
                    lowest = gap[b] if gap[b] < lowest else lowest
                lowest = lowest if lowest > 0.0 else 0.0
                for b in range(ku):
                    if gap[b] > lowest + tol[b]:
                        infeasible[t, a, b] = True


@jit
def cost_at(j_table: np.ndarray, s: float, lo: float, step: float, big: float) -> float:
    """Return the cost-to-go interpolated linearly at SOC ``s`` on the even grid (``big``
    outside it)."""
    ng = j_table.shape[0]
    x = (s - lo) / step
    if x < -1e-9 or x > ng - 1 + 1e-9:
        return big
    x = 0.0 if x < 0.0 else (ng - 1.0 if x > ng - 1.0 else x)
    k0 = int(x)
    k0 = ng - 2 if k0 > ng - 2 else k0
    f = x - k0
    return j_table[k0] * (1.0 - f) + j_table[k0 + 1] * f


@jit
def _backward(
    weights: np.ndarray, cols: np.ndarray, fuel_kg: np.ndarray, dsoc: np.ndarray,
    infeasible: np.ndarray, grid: np.ndarray, big: float, out: np.ndarray,
) -> None:
    """Fill ``out[t]`` from ``out[t + 1]`` for t = n − 1 … 0 (one serial pass: a parallel
    loop per stage would wait at a barrier per stage on a busy machine)."""
    lo = grid[0]
    step = grid[1] - grid[0]
    ku = fuel_kg.shape[2]
    for t in range(fuel_kg.shape[0] - 1, -1, -1):
        j_next = out[t + 1]
        for p in range(grid.shape[0]):
            a0 = cols[p]
            w0 = weights[p, 0]
            w1 = weights[p, 1]
            best = np.inf
            for b in range(ku):
                fuel = w0 * fuel_kg[t, a0, b] + w1 * fuel_kg[t, a0 + 1, b]
                s_next = grid[p] + (w0 * dsoc[t, a0, b] + w1 * dsoc[t, a0 + 1, b])
                if (w0 > 0.0 and infeasible[t, a0, b]) or (w1 > 0.0 and infeasible[t, a0 + 1, b]):
                    q = big + fuel
                else:
                    q = fuel + cost_at(j_next, s_next, lo, step, big)
                best = q if q < best else best
            out[t, p] = best if best < big else big


def interpolation_weights(nodes: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (the left node of each x, its two linear weights) on ``nodes`` (clamped)."""
    x = np.clip(np.asarray(x, dtype=float), nodes[0], nodes[-1])
    if nodes.size == 1:
        return np.zeros(x.size, dtype=np.int64), np.column_stack([np.ones(x.size), np.zeros(x.size)])
    j = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, nodes.size - 2)
    frac = (x - nodes[j]) / (nodes[j + 1] - nodes[j])
    return j.astype(np.int64), np.column_stack([1.0 - frac, frac])


def backward_pass(
    nodes: np.ndarray, grid: np.ndarray, fuel_kg: np.ndarray, dsoc: np.ndarray,
    infeasible: np.ndarray, terminal_kg: np.ndarray, big: float,
) -> np.ndarray:
    """Return the cost-to-go [kg] (n_steps + 1, n_grid) of the Bellman recursion.

    At each SOC grid point the transitions are interpolated linearly between the SOC
    nodes they were computed at (infeasible where a node with weight is), the next cost
    linearly on the even grid (``big`` off it); the last row is ``terminal_kg``.
    """
    n = fuel_kg.shape[0]
    if nodes.size == 1:
        fuel_kg = np.concatenate([fuel_kg, fuel_kg], axis=1)
        dsoc = np.concatenate([dsoc, dsoc], axis=1)
        infeasible = np.concatenate([infeasible, infeasible], axis=1)
    cols, weights = interpolation_weights(nodes, grid)
    out = np.empty((n + 1, grid.size))
    out[n] = terminal_kg
    _backward(weights, np.ascontiguousarray(cols), fuel_kg, dsoc, infeasible, grid, big, out)
    return out


@jit
def forward_pass(
    nodes: np.ndarray, grid: np.ndarray, fuel_kg: np.ndarray, dsoc: np.ndarray,
    infeasible: np.ndarray, cost_to_go: np.ndarray, soc0: float, big: float,
    schedule_index: np.ndarray, soc_traj: np.ndarray,
) -> float:
    """Return the fuel [kg] of the optimal policy driven from ``soc0`` at the actual SOC,
    writing each stage's split index and the SOC trajectory. Ties (the split does not
    matter) go to the last index, the split closest to pure electric."""
    n, kn, ku = fuel_kg.shape
    lo = grid[0]
    step = grid[1] - grid[0]
    soc = soc0
    soc_traj[0] = soc
    total = 0.0
    q = np.empty(ku)
    nxt = np.empty(ku)
    fu = np.empty(ku)
    for t in range(n):
        x = soc if soc > nodes[0] else nodes[0]
        x = nodes[kn - 1] if x > nodes[kn - 1] else x
        if kn == 1:
            a0 = 0
            w1 = 0.0
        else:
            a0 = 0
            while a0 < kn - 2 and x >= nodes[a0 + 1]:
                a0 += 1
            w1 = (x - nodes[a0]) / (nodes[a0 + 1] - nodes[a0])
        w0 = 1.0 - w1
        a1 = a0 + 1 if kn > 1 else a0
        low = np.inf
        for b in range(ku):
            fu[b] = w0 * fuel_kg[t, a0, b] + w1 * fuel_kg[t, a1, b]
            nxt[b] = soc + (w0 * dsoc[t, a0, b] + w1 * dsoc[t, a1, b])
            if (w0 > 0.0 and infeasible[t, a0, b]) or (w1 > 0.0 and infeasible[t, a1, b]):
                q[b] = big + fu[b]
            else:
                q[b] = fu[b] + cost_at(cost_to_go[t + 1], nxt[b], lo, step, big)
            low = q[b] if q[b] < low else low
        m = 0
        for b in range(ku):
            if q[b] <= low + 1e-15:
                m = b
        schedule_index[t] = m
        total += fu[m]
        soc = nxt[m]
        soc_traj[t + 1] = soc
    return total
