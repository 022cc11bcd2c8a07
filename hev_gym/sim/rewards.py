"""The objectives of HEVLap-v0 and HEVCycle-v0, each written once, as named reward terms.

Both envs take their rewards from here: the terms are evaluated by one compiled function,
:func:`hev_gym.kernels.rewards.reward_terms` (the lap calls it once per env step, the cycle
batch's ``kernels.cycle.reward_rows`` once per car), with an :class:`Objective`'s weights.
The reward of a step is the sum of its terms (``info["reward_terms"]``). Gym-free.

Notation: Et, Ee the fuel and the battery's electrochemical energy since reset [J]
((121)(122); Ee < 0 when the pack is charged), LHV the fuel's lower heating value
(:data:`~hev_gym.core.constants.GASOLINE_LHV_J_KG`), E_pack the pack's energy [J], ΔSOC =
SOC_end − SOC_init, p the share of the episode done (the lap: distance / the laps' length;
the cycle: t / T), v − v* the cycle's speed-tracking error.

| objective | unit | terms (each step, and at the end) | envs |
|---|---|---|---|
| `endurance` | g | fuel −ΔEt/LHV; electric_equivalent −2.5·ΔEe/LHV; failure −2000 g·(1 − p) | lap |
| `thesis` | s | time −Δt; energy −αFO·sFO·(√E(t+Δt) − √E(t)), E = Et + Ee (120); failure −(FO_fail − FO) (Part II §3.5) | lap, cycle |
| `charge_sustaining` | g | fuel; electric_equivalent −2.5·ΔEe/LHV; soc_terminal at the end −10·abs(ΔSOC)·E_pack/LHV; failure −1000 g·(1 − p) | lap, cycle |
| `soc_corrected` | g | fuel; electric_equivalent −ΔEe/(0.26·LHV); soc_terminal 0; failure −1000 g·(1 − p) | cycle |

The cycle adds the tracking term to every objective, −1 g·s/m²·Δ∫(v − v*)² dt (the grams
objectives) or −0.1 s·s/m²·Δ∫(v − v*)² dt (``thesis``). The undiscounted return of a
finished ``thesis`` episode (tracking aside) is −FO of (120); a failed one's is −FO_fail =
−(t_max + αFO·sFO·√E_cap)·D/d (the FO of a finisher at the time limit with a full tank and
a full pack, scaled by the distance it did not cover), worse than any finisher.

A batch of cars reports every term of its objective every step (0.0 where it does not
apply), so every car has the same keys; the lap reports ``soc_terminal`` only on its last
step and ``failure`` only on a failed or time-limited one.
"""

from __future__ import annotations

from dataclasses import dataclass

from hev_gym.core.checks import unknown_name_error
from hev_gym.core.constants import GASOLINE_LHV_J_KG
from hev_gym.kernels.rewards import TERM_FIELDS, RewardWeights

CHARGE_SUSTAINING_S = 2.5
"""Equivalence factor s of ``endurance`` and ``charge_sustaining``: the fuel energy that buys
one joule of electrochemical energy (the engine's ~36 % best efficiency through the motor
and the pack and back, ≈ 1/0.4)."""
SOC_TERMINAL_WEIGHT = 10.0
"""Terminal SOC penalty of ``charge_sustaining``: 10× the fuel of the pack energy moved, so
ending off the initial SOC never pays."""
SOC_CORRECTION_EFFICIENCY = 0.26
"""Equivalent engine-to-battery efficiency η of ``soc_corrected``: each joule of
electrochemical energy costs 1/(η·LHV) of fuel, and no terminal term is paid, so the return
is minus the SOC-corrected fuel (SAE J1711-style,
:func:`hev_gym.kernels.objective.soc_corrected_fuel_kg`) in grams, less the tracking term.
0.26 is the marginal efficiency the charge-sustaining DP finds for ``thesis_neutral`` on
WLTC, UDDS, HWFET and NEDC (0.253–0.272, ``compare``'s ``soc_correction_efficiency``): the
price at which ``compare`` scores a run's SOC change."""
ENDURANCE_FAILURE_G = 2000.0
"""Fuel [g] a failed endurance stint is charged per unit of the distance it did not cover:
more than the whole stint costs at any pace, so every finisher beats every failure."""
FAILURE_G = 1000.0
"""The same for ``charge_sustaining`` and ``soc_corrected`` [g]."""
TRACKING_WEIGHT_G_S_M2 = 1.0
"""The cycle's speed-tracking penalty of the grams objectives [g of fuel per (m/s)²·s]. At the
edge of the regulations' ±2 km/h band (0.56 m/s) it costs 0.31 g/s, the engine's fuel rate
at a light cruise load, so an agent cannot buy fuel by leaving the trace; a follower within
0.3 km/h RMS pays < 10 g on a UDDS."""
TRACKING_WEIGHT_S_S_M2 = 0.1
"""The same penalty for ``thesis`` [s of FO per (m/s)²·s]: 1 g of fuel is ≈ 0.08 s of FO (120)
at a UDDS-size energy (dFO/dE = αFO·sFO/(2√E), E ≈ 20 MJ)."""


@dataclass(frozen=True)
class Objective:
    """An objective: its unit, its terms and their weights (the module's table)."""

    name: str
    unit: str
    """``"s"`` (FO (120)) or ``"g"`` (grams of fuel)."""
    step_terms: tuple[str, ...]
    """The terms paid every step."""
    end_terms: tuple[str, ...]
    """The terms paid on the last step (``soc_terminal``)."""
    electric_weight: float = 0.0
    soc_terminal_weight: float = 0.0
    failure_g: float = 0.0
    tracking_weight: float = 0.0
    """Weight of the cycle's tracking term (the objective's unit per (m/s)²·s)."""
    doc: str = ""

    @property
    def fo(self) -> bool:
        """Return True for an FO (120) objective (seconds)."""
        return self.unit == "s"

    def names(self, tracking: bool) -> tuple[str, ...]:
        """Return the objective's term names in order (with the tracking term when
        ``tracking``; ``failure`` last)."""
        return (*self.step_terms, *(("tracking",) if tracking else ()), *self.end_terms,
                "failure")

    def columns(self, tracking: bool) -> tuple[int, ...]:
        """Return the columns of :data:`~hev_gym.kernels.rewards.TERM_FIELDS` of :meth:`names`."""
        return tuple(TERM_FIELDS.index(k) for k in self.names(tracking))

    def weights(self, alpha: float, worst_fo_s: float = 0.0) -> RewardWeights:
        """Return the compiled kernel's weights with αFO = ``alpha`` and the worst
        finisher's FO ``worst_fo_s`` [s] (an FO objective's failure, Part II §3.5)."""
        return RewardWeights(
            fo=self.fo, alpha=float(alpha), electric_weight=float(self.electric_weight),
            soc_terminal_weight=float(self.soc_terminal_weight), failure_g=float(self.failure_g),
            tracking_weight=float(self.tracking_weight), lhv_J_kg=float(GASOLINE_LHV_J_KG),
            worst_fo_s=float(worst_fo_s),
        )


_GRAMS = ("fuel", "electric_equivalent")

OBJECTIVES = {
    o.name: o
    for o in (
        Objective(
            "endurance", "g", _GRAMS, (), electric_weight=CHARGE_SUSTAINING_S,
            failure_g=ENDURANCE_FAILURE_G, tracking_weight=TRACKING_WEIGHT_G_S_M2,
            doc="fuel + 2.5·Ee/LHV [g]; a failed or truncated stint pays 2000 g·(1 − p)",
        ),
        Objective(
            "thesis", "s", ("time", "energy"), (), tracking_weight=TRACKING_WEIGHT_S_S_M2,
            doc="FO (120): time + αFO·sFO·√(Et + Ee) [s]; a failure's return is −FO_fail",
        ),
        Objective(
            "charge_sustaining", "g", _GRAMS, ("soc_terminal",),
            electric_weight=CHARGE_SUSTAINING_S, soc_terminal_weight=SOC_TERMINAL_WEIGHT,
            failure_g=FAILURE_G, tracking_weight=TRACKING_WEIGHT_G_S_M2,
            doc="fuel + 2.5·Ee/LHV + 10·abs(ΔSOC)·E_pack/LHV [g]",
        ),
        Objective(
            "soc_corrected", "g", _GRAMS, ("soc_terminal",),
            electric_weight=1.0 / SOC_CORRECTION_EFFICIENCY, soc_terminal_weight=0.0,
            failure_g=FAILURE_G, tracking_weight=TRACKING_WEIGHT_G_S_M2,
            doc="fuel + Ee/(0.26·LHV) [g], the SOC-corrected fuel (soc_terminal is 0)",
        ),
    )
}
"""Every objective by name."""

LAP_OBJECTIVES = ("endurance", "thesis", "charge_sustaining")
"""The objectives HEVLap-v0 offers (its default first)."""
CYCLE_OBJECTIVES = ("charge_sustaining", "soc_corrected", "thesis")
"""The objectives HEVCycle-v0 offers (its default first)."""


def objective(name: str) -> Objective:
    """Return the objective called ``name``; raise ``ValueError`` naming the allowed ones."""
    try:
        return OBJECTIVES[name]
    except KeyError:
        raise unknown_name_error("objective", name, tuple(OBJECTIVES)) from None
