"""Electric traction motor (ETM): a 3-phase interior-PM synchronous machine — thesis §8, App. A.

Six design parameters (T3) size the whole machine: pole pairs p, rotor length lr, inner
rotor radius Rir, magnet thickness ePM, outer stator radius Ros and wire section SCu.
From them the module builds, once per design:

* the geometry and winding (129)-(134) and the masses (58), (150);
* the magnet operating point on the temperature-dependent N40UH demagnetisation curve,
  crossed with the air-gap load line (138)-(142), and the inductances (135)-(137);
* the dq operating point: Id = 0 below the base speed (46)-(49), flux weakening above
  it (51)-(56), torque (43), base speed (50);
* the losses (148)-(152), the steady-state thermal network (143)-(147) with its
  resistances (153)-(160), and the copper resistivity (130): the temperature <->
  resistance / magnet-flux coupling is iterated to its fixed point, vectorised;
* the VSI (57) and maps of the losses and temperatures over (speed, torque fraction).

The runtime :class:`ETM` reads those maps; :meth:`ETM.operating_point` solves one
point exactly (no maps).

Reading of the thesis (details and reasons in ``docs/deviations/etm.md``):

* **Per-phase RMS phasor model, one coil per phase.** (35), (43)-(45) and (148) carry the
  phase count mph, so Id, Iq, Ud, Uq, E0 and Is are RMS per-phase components and the
  electrical power is mph·(Ud·Id + Uq·Iq) = QCu + Cem·ωsh exactly. As printed, nc (133)
  and Zs (129) are those of one coil of nc turns; we keep this reduced model, which is the
  one behind T4/T5 (T5's copper loss is mph·Zs,coil·Is² with Is ≈ Jmax·SCu).
* **Current-density limit** Jmax = 5 A/mm² applies to that RMS current: Is,max = Jmax·SCu.
  Ce,Max,0 is the shaft torque at Is,max, Id = 0, base speed, at the steady-state
  temperatures of that point.
* **Magnet surface (142)**: the printed radius (Ris - ePM) = Rir + eag lies inside the
  magnet; we read it as (Ris - eag) = Ror, the magnet's air-gap face where (139) sets
  Bag = BPM.
* (137) is dimensionally incomplete; Lrated = nc²·µ0·Ac/eag (the q-axis path of the
  interior-magnet design D crosses the air gap only).
* Flux weakening: the voltage of the rated point (51) with ε = 1 is the voltage limit;
  above the base speed Id is injected only where the Id = 0 voltage would exceed it.
* The iron losses (149) and the windage (152), which the dq circuit does not contain,
  act as a drag on the air-gap torque: Cem = Cetm + (QS,Fe + QR,Fe + QWF)/ωsh.
* (152) in its dimensionally consistent source form (kρ·Dr·(lr + 0.6τp)·vr²); its heat is
  released in the bearings and the cooling air (case temperature), not inside the shaft.
* **The √2 of the thesis.** With a strictly RMS reading the T4 motor gives 400 N·m at
  5 A/mm², not 595 N·m. The thesis's three motors (T4, T16, T24) all sit √2 above that
  reading (1.49, 1.47, 1.42): the thesis evidently put the phase-current amplitude
  √2·Iph of (36) into (42)/(43). We follow the thesis and carry that factor in the
  flux linkage (:data:`THESIS_AMPLITUDE_FACTOR`); the T4 motor then gives 569 N·m
  (T16 830 vs 857, T24 418 vs 416). The cost is a back-EMF √2 above the coil's RMS
  value; power balance stays exact. Set the constant to 1 for the strict reading.
* **The bus fixes the turn count, not the machine.** The printed winding (nc = 23 turns
  of 12 mm² for T4) needs 2.2 kV RMS per phase, beyond linear modulation (§10.1: 367 V);
  no connection of a phase's coils needs less than one coil's voltage. The same copper as
  fewer turns of a larger section (:meth:`ETMDesign.rewound`) has the same torque,
  losses, temperatures and bus power at n'/nc of the voltage; each motor reports the most
  turns that fit (``bus_turns_per_coil``: 3 for T4).
* **Zws (159)** is the equivalent insulation layer over the slot walls, the S slots in
  parallel (9.3e-4 K/W for T4). The thesis's T6 implies 0.24 K/W, its printed number
  summed over the slots in series (``slot_reading="thesis"``, for validation); that is an
  insulation layer four times the slot's depth.

Sign convention: torque > 0 motoring, < 0 generating; speed ≥ 0. Bus power > 0 is drawn
from the DC bus. Energy audit, exact to float precision:
``bus_power_W == torque_Nm * speed_rad_s + losses_W + vsi_loss_W``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.components.maps import GridMap2D
from hev_gym.core.checks import require_int, require_range
from hev_gym.core.constants import AMBIENT_C, RAD_S_TO_RPM, RPM_TO_RAD_S
from hev_gym.core.deprecation import renamed_module_attributes

# --------------------------------------------------------------------------- fixed constants

N_PHASES = 3
"""mph [-]: number of phases (§8.4)."""

SLOTS_PER_POLE_PER_PHASE = 2
"""Spp [-]: slots per pole and per phase, so S = 2·2p·mph (App. A.2, Fig. 28)."""

MAX_POLE_PAIRS = 16
"""Largest pole-pair count accepted by :class:`ETMDesign` (a design-space bound)."""

AIR_GAP_M = 0.002
"""eag [m]: air-gap thickness, 2 mm (App. A.2, Fig. 28)."""

SLOT_FILL_FACTOR = 0.75
"""Copper fill of a slot, 75 % (133)."""

SHAFT_RADIUS_M = 0.03
"""Rsh [m]: motor-shaft radius, 3 cm (App. A.3, rotor iron volume)."""

TEETH_LENGTH_FRACTION = 5.0 / 7.0
"""lt/(Ros - Ris) [-]: tooth length as a fraction of the stator depth (App. A.2)."""

CURRENT_DENSITY_LIMIT_A_M2 = 5.0e6
"""Jmax [A/m²]: RMS current density limit of the winding, 5 A/mm² (§8.6); sets Ce,Max,0."""

THESIS_AMPLITUDE_FACTOR = math.sqrt(2.0)
"""√2: the thesis's torque constant uses the phase-current amplitude √2·Iph of (36) in
(43) (see the module docstring); 1.0 gives the strict RMS phasor reading."""

LEAKAGE_COEFFICIENT = 1.3
"""λ0 [-]: magnet flux leakage coefficient of design D (142)."""

D_AXIS_INDUCTANCE_PU = 0.49
"""Ld [p.u.] of Lrated, design D (135)."""

Q_AXIS_INDUCTANCE_PU = 1.0
"""Lq [p.u.] of Lrated, design D (136)."""

VACUUM_PERMEABILITY_H_M = 4.0e-7 * math.pi
"""µ0 [H/m] (137), (139)-(141)."""

COPPER_RESISTIVITY_20C_OHM_M = 1.68e-8
"""σCu at 20 °C [Ω·m] (130)."""

COPPER_RESISTIVITY_TEMP_COEFF_PER_K = 0.003862
"""Temperature coefficient of the copper resistivity [1/K] (130)."""

COPPER_DENSITY_KG_M3 = 9000.0
"""ρCu [kg/m³] (58)."""

MAGNET_DENSITY_KG_M3 = 7700.0
"""ρPM [kg/m³]: sintered NdFeB (58)."""

MAGNET_REFERENCE_C = 20.0
"""Reference temperature of the N40UH datasheet values [°C]."""

MAGNET_REMANENCE_T = 1.28
"""Br(20 °C) [T] of N40UH: datasheet-typical 1.26-1.29 T (Arnold Magnetic Technologies,
"Neodymium Iron Boron Magnet Catalog", N40-family typical 1285 mT; K&J Magnetics
specification 12.6-12.9 kG). The thesis's Fig. 112 curves are not in its text."""

MAGNET_REMANENCE_TEMP_COEFF_PER_K = -0.0012
"""α(Br) [1/K]: reversible remanence coefficient, -0.12 %/°C (Arnold catalog, all grades).
The thesis's own T5 rotor iron losses scale with TPM as Br(TPM) with this coefficient."""

MAGNET_RECOIL_PERMEABILITY = 1.05
"""µrec [-]: relative recoil permeability of sintered NdFeB (datasheet-typical 1.05); the
slope µ0·µrec of the upper demagnetisation line, so Hcb = Br/(µ0·µrec) (≈ 970 kA/m at
20 °C, above the datasheet minimum of about 900 kA/m)."""

MAGNET_INTRINSIC_COERCIVITY_A_M = 1.99e6
"""HcJ(20 °C) [A/m] of N40UH: ≥ 25 kOe = 1990 kA/m (the 'UH' class, 180 °C grade)."""

MAGNET_COERCIVITY_TEMP_COEFF_PER_K = -0.005
"""α(HcJ) [1/K]: -0.5 %/°C, datasheet-typical for UH-grade NdFeB (-0.45 to -0.55 %/°C)."""

MAGNET_KNEE_SQUARENESS = 0.95
"""Hk/HcJ [-]: field of the knee of the normal curve relative to HcJ; sintered NdFeB
datasheets give a squareness Hk/HcJ of 0.90-0.95."""

STEEL_LOSS_COEFFICIENT = 3.8e-3
"""KFe [W/(kg·Hz^ϕ·T^ε)]: M400-50A iron-loss coefficient (151)."""

STEEL_FREQUENCY_EXPONENT = 1.54
"""ϕ [-]: frequency exponent of the M400-50A loss law (151)."""

STEEL_FLUX_EXPONENT = 1.84
"""ε [-]: flux-density exponent of the M400-50A loss law (151)."""

STEEL_DENSITY_KG_M3 = 7700.0
"""ρFe [kg/m³]: M400-50A (151)."""

WINDAGE_COEFFICIENT_W_S2_M4 = 10.0
"""kρ [W·s²/m⁴]: friction-and-windage factor for small and medium machines (152), in
QWF = kρ·Dr·(lr + 0.6τp)·vr² (Pyrhönen, Jokinen, Hrabovcová, Design of Rotating Electrical
Machines, 2008, friction and windage losses)."""

ROTOR_CONDUCTIVITY_W_MK = 30.0
"""κrotor [W/(K·m)]: rotor core (154)."""

MAGNET_CONDUCTIVITY_W_MK = 8.95
"""κPM [W/(K·m)]: NdFeB magnets (155)."""

SHAFT_CONDUCTIVITY_W_MK = 30.0
"""κshf [W/(K·m)]: martensitic shaft steel (156)."""

BEARING_WIDTH_M = 0.040
"""lb [m]: bearing thickness (156); also the end-winding overhang (160)."""

STATOR_STEEL_CONDUCTIVITY_W_MK = 28.0
"""κFe [W/(K·m)]: M400-50A stator teeth and yoke (157), (158)."""

SLOT_CONDUCTIVITY_W_MK = 0.408
"""κCu,Fe [W/(K·m)]: equivalent conductivity of the air and insulation in a slot (159)."""

END_WINDING_AIR_SPEED_M_S = 7.5
"""vin [m/s]: inner air speed of the fan over the end windings (160)."""

VSI_EFFICIENCY = 0.95
"""ηVSI [-] (57): 0.95 motoring, 1/0.95 generating."""

LINEAR_MODULATION_LIMIT = math.sqrt(3.0) / (2.0 * math.sqrt(2.0))
"""m̂VSI,max [-]: the thesis's linear-modulation limit of m̂VSI = Uph/Ubus (57), √3/(2√2) =
0.612 (§10.1; the default of ``PowerElectronicsDesign.max_modulation``), 367 V at 600 V. It is
sinusoidal PWM's line-to-line RMS ratio; for the phase RMS voltage the strict limit is
Ubus/√6 (space-vector PWM, 0.408), which changes the turn count that fits, not the motor."""

SLOT_READINGS = ("model", "thesis")
"""Readings of the winding-to-stator resistance Zws (159): ``"model"`` (the product's) and
``"thesis"`` (the number behind the thesis's T6, for validation; see
:func:`winding_to_stator_resistance_K_W`)."""

TEMPERATURE_CAP_C = 1000.0
"""Temperature reported where the winding-resistance loop runs away (no finite fixed
point, §8.6's "fatal loop"): far above any insulation class and the magnets' Curie point,
so every over-temperature check fires, while the maps stay finite."""

# Dry air at 1 atm, quadratic fits through 0, 100 and 200 °C of Çengel, Heat and Mass
# Transfer, Table A-15 (the data the thesis takes from the Engineering Toolbox, (153)):
# k = 0.02364 / 0.03095 / 0.03779 W/(m·K), ν = 1.338 / 2.306 / 3.455e-5 m²/s,
# Pr = 0.7362 / 0.7111 / 0.6974. Evaluated on [-20, 300] °C.
_AIR_CONDUCTIVITY_FIT = (0.02364, 7.545e-5, -2.35e-8)
_AIR_VISCOSITY_FIT = (1.338e-5, 8.775e-8, 9.05e-11)
_AIR_PRANDTL_FIT = (0.7362, -3.08e-4, 5.7e-7)

_NC_TOL = 1e-9
"""Relative tolerance of floor() in (133): a slot that holds exactly n turns in decimal must
not lose one to float rounding."""

_FIXED_POINT_TOL_K = 1e-4
"""Convergence of the temperature fixed point [K]."""

_FIXED_POINT_MAX_ITER = 60
"""Iteration cap of the temperature fixed point (it converges in ~5-15)."""

# --------------------------------------------------------------------------- design


@dataclass(frozen=True)
class ETMDesign:
    """Dimensions of the PMSM (T3), defaults the T4 motor; ``build()`` gives a :class:`ETM`.

    Everything else (phases, slots, air gap, fill, shaft, materials, thermal constants) is
    fixed by the module constants. Derived geometry (129)-(134) and masses (58) are
    properties.
    """

    pole_pairs: int = 4
    """p [-] (T3): number of pole pairs, an integer in [1, 16]."""
    rotor_length_m: float = 0.4
    """lr [m] (T3): active length of rotor and stator."""
    inner_rotor_radius_m: float = 0.06
    """Rir [m] (T3): outer radius of the rotor iron, on which the magnets sit (> Rsh)."""
    magnet_thickness_m: float = 0.03
    """ePM [m] (T3): radial thickness of the permanent magnets."""
    outer_stator_radius_m: float = 0.16
    """Ros [m] (T3): outer radius of the stator (> Rir + ePM + eag)."""
    wire_section_mm2: float = 12.0
    """SCu [mm²] (T3): copper section of one wire (at most 0.75·Sslot, so that nc ≥ 1)."""

    def __post_init__(self) -> None:
        try:
            float(self.pole_pairs)
        except (TypeError, ValueError):
            raise ValueError(
                f"etm.pole_pairs={self.pole_pairs!r} is not a number; allowed: a whole number "
                f"in [1, {MAX_POLE_PAIRS}]"
            ) from None
        p = require_int("etm.pole_pairs", self.pole_pairs, 1, MAX_POLE_PAIRS)
        object.__setattr__(self, "pole_pairs", p)

        def check(field: str, low: float, **kwargs) -> None:
            value = require_range(f"etm.{field}", getattr(self, field), low, None, **kwargs)
            object.__setattr__(self, field, value)

        check("rotor_length_m", 0.0, low_open=True, unit="m")
        check(
            "inner_rotor_radius_m",
            SHAFT_RADIUS_M,
            low_open=True,
            unit=f"m (must exceed the shaft radius Rsh = {SHAFT_RADIUS_M:g} m)",
        )
        check("magnet_thickness_m", 0.0, low_open=True, unit="m")
        ris = self.inner_rotor_radius_m + self.magnet_thickness_m + AIR_GAP_M
        check(
            "outer_stator_radius_m",
            ris,
            low_open=True,
            unit=f"m (must exceed Rir + ePM + eag = {ris:g} m, the stator bore)",
        )
        check("wire_section_mm2", 0.0, low_open=True, unit="mm2")
        max_mm2 = self.max_wire_section_mm2
        require_range(
            "etm.wire_section_mm2",
            self.wire_section_mm2,
            0.0,
            max_mm2,
            low_open=True,
            unit=f"mm2 (largest section {max_mm2:g} mm2 = 0.75·Sslot, which gives nc = 1 turn)",
        )

    # -- geometry (129)-(134), Fig. 28 and Fig. 109 ---------------------------------------

    @property
    def rotor_outer_radius_m(self) -> float:
        """Return Ror = Rir + ePM [m], the magnets' air-gap face (Fig. 28)."""
        return self.inner_rotor_radius_m + self.magnet_thickness_m

    @property
    def stator_inner_radius_m(self) -> float:
        """Return Ris = Ror + eag [m], the stator bore (Fig. 28)."""
        return self.rotor_outer_radius_m + AIR_GAP_M

    @property
    def teeth_length_m(self) -> float:
        """Return lt = 5/7·(Ros - Ris) [m], the tooth (and slot) depth (App. A.2)."""
        return TEETH_LENGTH_FRACTION * (self.outer_stator_radius_m - self.stator_inner_radius_m)

    @property
    def yoke_inner_radius_m(self) -> float:
        """Return Rms = Ris + lt [m], the inner radius of the stator yoke (App. A.2)."""
        return self.stator_inner_radius_m + self.teeth_length_m

    @property
    def n_slots(self) -> int:
        """Return S = 2·2p·mph [-], the number of stator slots (App. A.2)."""
        return SLOTS_PER_POLE_PER_PHASE * 2 * self.pole_pairs * N_PHASES

    @property
    def n_coils(self) -> int:
        """Return S/2 [-], the number of coils (one coil fills two slots, §8.6)."""
        return self.n_slots // 2

    @property
    def slot_outer_width_m(self) -> float:
        """Return bms = √(2Rms²(1 - cos(2π/2S))) [m], the slot's wide base (134)."""
        return _chord(self.yoke_inner_radius_m, 2.0 * math.pi / (2 * self.n_slots))

    @property
    def slot_inner_width_m(self) -> float:
        """Return bis = √(2Ris²(1 - cos(2π/2S))) [m], the slot's narrow base (134)."""
        return _chord(self.stator_inner_radius_m, 2.0 * math.pi / (2 * self.n_slots))

    @property
    def slot_area_m2(self) -> float:
        """Return Sslot = (bms + bis)·lt/2 [m²], one trapezoidal slot (134)."""
        return 0.5 * (self.slot_outer_width_m + self.slot_inner_width_m) * self.teeth_length_m

    @property
    def max_wire_section_mm2(self) -> float:
        """Return 0.75·Sslot [mm²], the largest wire section that leaves nc ≥ 1 (133)."""
        return SLOT_FILL_FACTOR * self.slot_area_m2 * 1e6

    @property
    def wire_section_m2(self) -> float:
        """Return SCu [m²]."""
        return self.wire_section_mm2 * 1e-6

    @property
    def turns_per_coil(self) -> int:
        """Return nc = floor(0.75·Sslot/SCu) [-], the turns of one coil (133)."""
        return int(
            math.floor(SLOT_FILL_FACTOR * self.slot_area_m2 / self.wire_section_m2 * (1 + _NC_TOL))
        )

    @property
    def coil_width_m(self) -> float:
        """Return lc = √(2Rms²(1 - cos(2π/mph))) [m], the end-connection width (132)."""
        return _chord(self.yoke_inner_radius_m, 2.0 * math.pi / N_PHASES)

    @property
    def turn_length_m(self) -> float:
        """Return lCu = 2(lr + lc) [m], the length of one turn (131)."""
        return 2.0 * (self.rotor_length_m + self.coil_width_m)

    @property
    def slot_perimeter_m(self) -> float:
        """Return Lslot = bis + bms + 2·√(((bms - bis)/2)² + lt²) [m], a slot's perimeter (159).

        The trapezoid's legs are √(((bms - bis)/2)² + lt²); (159) prints (bis + bms)/2.
        """
        half = 0.5 * (self.slot_outer_width_m - self.slot_inner_width_m)
        leg = math.hypot(half, self.teeth_length_m)
        return self.slot_inner_width_m + self.slot_outer_width_m + 2.0 * leg

    @property
    def magnet_surface_m2(self) -> float:
        """Return SPM = 2π·Ror/(2p)·lr [m²], one magnet's air-gap face (142).

        (142) prints (Ris - ePM); we read (Ris - eag) = Ror, see ``docs/deviations/etm.md``.
        """
        return (
            2.0 * math.pi * self.rotor_outer_radius_m / (2 * self.pole_pairs) * self.rotor_length_m
        )

    @property
    def coil_area_m2(self) -> float:
        """Return Ac = lc·lr [m²], the area of one turn (137)."""
        return self.coil_width_m * self.rotor_length_m

    @property
    def rated_inductance_H(self) -> float:
        """Return Lrated = nc²·µ0·Ac/eag [H], the per-unit base of (135)-(137)."""
        return self.turns_per_coil**2 * VACUUM_PERMEABILITY_H_M * self.coil_area_m2 / AIR_GAP_M

    @property
    def max_current_A(self) -> float:
        """Return Is,max = Jmax·SCu [A RMS], the current at the 5 A/mm² limit (§8.6)."""
        return CURRENT_DENSITY_LIMIT_A_M2 * self.wire_section_m2

    # -- volumes and mass (58), (150) -----------------------------------------------------

    @property
    def copper_volume_m3(self) -> float:
        """Return VCu = 2nc(lc + lr)·SCu·S/2 [m³], all coils with end windings (150)."""
        return (
            2
            * self.turns_per_coil
            * (self.coil_width_m + self.rotor_length_m)
            * self.wire_section_m2
            * self.n_coils
        )

    @property
    def stator_iron_volume_m3(self) -> float:
        """Return VS,Fe = π(Ros² - Ris²)·lr - VCu [m³] (150)."""
        ring = (
            math.pi
            * (self.outer_stator_radius_m**2 - self.stator_inner_radius_m**2)
            * self.rotor_length_m
        )
        return ring - self.copper_volume_m3

    @property
    def rotor_iron_volume_m3(self) -> float:
        """Return VR,Fe = π(Rir² - Rsh²)·lr [m³] (App. A.3)."""
        return math.pi * (self.inner_rotor_radius_m**2 - SHAFT_RADIUS_M**2) * self.rotor_length_m

    @property
    def magnet_volume_m3(self) -> float:
        """Return VPM = π(Ror² - Rir²)·lr [m³], a full magnet ring (58)."""
        return (
            math.pi
            * (self.rotor_outer_radius_m**2 - self.inner_rotor_radius_m**2)
            * self.rotor_length_m
        )

    @property
    def mass_kg(self) -> float:
        """Return metm = ρCu·VCu + ρFe(VS,Fe + VR,Fe) + ρPM·VPM [kg] (58)."""
        return (
            COPPER_DENSITY_KG_M3 * self.copper_volume_m3
            + STEEL_DENSITY_KG_M3 * (self.stator_iron_volume_m3 + self.rotor_iron_volume_m3)
            + MAGNET_DENSITY_KG_M3 * self.magnet_volume_m3
        )

    def rewound(self, turns_per_coil: int) -> ETMDesign:
        """Return this design with ``turns_per_coil`` turns of the same copper per slot.

        The wire section becomes nc·SCu/n' (n' parallel strands or a thicker conductor), so
        nc'·SCu' = nc·SCu and (133) gives exactly n' turns. Ampere-turns, copper volume and
        masses (150), (58), the copper loss (148) at a given torque and every temperature are
        unchanged; currents scale by nc/n', inductances (137) by (n'/nc)², the flux linkage
        (42) and all voltages by n'/nc. This is how a winding is fitted to its bus voltage.
        """
        n = require_int("turns_per_coil", turns_per_coil, 1, self.turns_per_coil)
        return ETMDesign(
            pole_pairs=self.pole_pairs,
            rotor_length_m=self.rotor_length_m,
            inner_rotor_radius_m=self.inner_rotor_radius_m,
            magnet_thickness_m=self.magnet_thickness_m,
            outer_stator_radius_m=self.outer_stator_radius_m,
            wire_section_mm2=self.turns_per_coil * self.wire_section_mm2 / n,
        )

    def build(
        self,
        max_shaft_speed_rad_s: float = 7500.0 * RPM_TO_RAD_S,
        bus_voltage_V: float = 600.0,
        slot_reading: str = "model",
    ) -> ETM:
        """Return the runtime motor for a top shaft speed and DC-bus voltage (cached).

        Args:
            max_shaft_speed_rad_s: ωsh,Max [rad/s]; the vehicle passes ωt,Max/ig,6 (50).
                The base speed is ωb = ωsh,Max/3 (50).
            bus_voltage_V: Ubus [V], for the bus current and the modulation index (57).
            slot_reading: the reading of Zws (159), ``"model"`` (every vehicle) or
                ``"thesis"`` (the T6 validation only; see
                :func:`winding_to_stator_resistance_K_W`).
        """
        if slot_reading not in SLOT_READINGS:
            raise ValueError(f"etm: slot_reading={slot_reading!r}; allowed: {', '.join(SLOT_READINGS)}")
        require_range(
            "etm.max_shaft_speed_rad_s",
            max_shaft_speed_rad_s,
            0.0,
            None,
            low_open=True,
            unit="rad/s",
        )
        require_range("etm.bus_voltage_V", bus_voltage_V, 0.0, None, low_open=True, unit="V")
        return _build_motor(self, float(max_shaft_speed_rad_s), float(bus_voltage_V), slot_reading)


def _chord(radius_m: float, angle_rad: float) -> float:
    """Return √(2R²(1 - cos θ)) [m], the chord of ``angle_rad`` at ``radius_m`` (Al-Kashi)."""
    return math.sqrt(2.0 * radius_m**2 * (1.0 - math.cos(angle_rad)))


# --------------------------------------------------------------------------- material laws


def copper_resistivity_ohm_m(temperature_C: ArrayLike) -> np.ndarray:
    """Return σCu(T) = 1.68e-8·(1 + 0.003862·(T - 20)) [Ω·m] (130); vectorised."""
    t = np.asarray(temperature_C, dtype=float)
    return COPPER_RESISTIVITY_20C_OHM_M * (
        1.0 + COPPER_RESISTIVITY_TEMP_COEFF_PER_K * (t - 20.0)
    )  # (130)


def magnet_remanence_T(temperature_C: ArrayLike) -> np.ndarray:
    """Return Br(TPM) [T] of N40UH, linear in temperature (App. A.2, Fig. 112)."""
    t = np.asarray(temperature_C, dtype=float)
    return np.maximum(
        MAGNET_REMANENCE_T * (1.0 + MAGNET_REMANENCE_TEMP_COEFF_PER_K * (t - MAGNET_REFERENCE_C)),
        0.0,
    )


def magnet_intrinsic_coercivity_A_m(temperature_C: ArrayLike) -> np.ndarray:
    """Return HcJ(TPM) [A/m] of N40UH, linear in temperature, not below 0."""
    t = np.asarray(temperature_C, dtype=float)
    return np.maximum(
        MAGNET_INTRINSIC_COERCIVITY_A_M
        * (1.0 + MAGNET_COERCIVITY_TEMP_COEFF_PER_K * (t - MAGNET_REFERENCE_C)),
        0.0,
    )


def magnet_flux_density_T(
    temperature_C: ArrayLike,
    magnet_thickness_m: float,
    air_gap_m: float = AIR_GAP_M,
) -> np.ndarray:
    """Return BPM [T], the magnet operating point at TPM (138)-(141); vectorised.

    The second-quadrant normal curve is two lines (App. A.2): the recoil line
    B = Br(T) + µ0·µrec·H down to the knee at H = -Hk = -0.95·HcJ(T), then a line from the
    knee to (-HcJ(T), 0). Where the recoil line reaches B = 0 before the knee (the cold
    magnet), it alone is the curve, ending at -Hcb = -Br/(µ0·µrec). The load line of the
    air gap is (141): B = -µ0·(ePM/eag)·H. The model is reversible (no memory of an
    irreversible demagnetisation).
    """
    br = magnet_remanence_T(temperature_C)
    hcj = magnet_intrinsic_coercivity_A_m(temperature_C)
    mu_rec = VACUUM_PERMEABILITY_H_M * MAGNET_RECOIL_PERMEABILITY
    load = VACUUM_PERMEABILITY_H_M * magnet_thickness_m / air_gap_m  # (141): B = -load·H
    # intersection with the recoil line: B = Br - µrec·B/load
    b_recoil = br / (1.0 + mu_rec / load)
    h_recoil = -b_recoil / load
    h_knee = MAGNET_KNEE_SQUARENESS * hcj
    b_knee = br - mu_rec * h_knee
    knee_in_quadrant = b_knee > 0.0
    # intersection with the knee line B = s·(H + HcJ), s = b_knee/(HcJ - Hk)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(knee_in_quadrant, b_knee / np.maximum(hcj - h_knee, 1e-12), 0.0)
        b_knee_line = load * s * hcj / (load + s)
    on_knee = knee_in_quadrant & (h_recoil < -h_knee)
    return np.where(on_knee, b_knee_line, b_recoil)


def _poly(coeffs: tuple[float, float, float], t):
    """Return c0 + c1·t + c2·t² of an air-property fit."""
    return coeffs[0] + t * (coeffs[1] + t * coeffs[2])


def air_gap_nusselt(taylor: ArrayLike, prandtl: ArrayLike) -> np.ndarray:
    """Return Nu of the air gap for the modified Taylor number Ta and Pr (153).

    Nu = 2 (Ta ≤ 41), 0.212·Ta^0.63·Pr^0.27 (41 < Ta ≤ 100), 0.386·Ta^0.5·Pr^0.27 (Ta > 100):
    the Becker & Kaye (1962) correlations, whose Ta = ωsh·Rm^0.5·eag^1.5/ν (critical 41.2).
    """
    ta = np.asarray(taylor, dtype=float)
    pr = np.asarray(prandtl, dtype=float)
    laminar = np.full_like(ta, 2.0)
    vortex = 0.212 * np.maximum(ta, 1e-30) ** 0.63 * pr**0.27
    turbulent = 0.386 * np.sqrt(np.maximum(ta, 0.0)) * pr**0.27
    return np.where(ta <= 41.0, laminar, np.where(ta <= 100.0, vortex, turbulent))  # (153)


# --------------------------------------------------------------------------- one-time physics


@dataclass(frozen=True)
class _Constants:
    """Design-dependent numbers of the electrical, loss and thermal models (computed once)."""

    p: int
    nc: int
    turn_resistance_per_ohm_m: float  # Zs/σCu = nc·lCu/SCu (129)
    magnet_thickness_m: float
    flux_per_tesla_m2: float  # φPM/BPM = SPM/λ0 (142)
    ld_H: float
    lq_H: float
    max_current_A: float
    stator_iron_kg: float
    rotor_iron_kg: float
    windage_per_speed2: float  # QWF/ωsh² (152)
    gap_radius_m: float
    gap_area_m2: float
    g_ws: float  # 1/Zws (159)
    g_wa: float  # 1/Zwa (160)
    g_sc: float  # 1/(Zsy + Zst) (157), (158)
    g_mr: float  # 1/Zmr (155)
    g_rs: float  # 1/Zrs (154)
    g_shf: float  # 1/Zshf (156)


def winding_to_stator_resistance_K_W(d: ETMDesign, reading: str = "model") -> float:
    """Return Zws [K/W], the conduction resistance between the winding and the stator (159).

    ``"model"`` (the product's reading): (159) prints 0.25·Sslot/(Lslot·lr·κCu,Fe), which has
    units of m·K/W. It is read as the equivalent-layer resistance of slot-insulation models
    (Boglietti et al., IEEE Trans. Ind. Appl. 44(4), 2008): a layer of equivalent thickness
    (1 - fill)·Sslot/Lslot = 0.25·Sslot/Lslot over each slot wall Lslot·lr, with the S slots
    as parallel paths: Zws = 0.25·Sslot/(κCu,Fe·Lslot²·lr·S), 9.3e-4 K/W for T4.

    ``"thesis"``: the printed expression's number taken as K/W per slot, with the S slots in
    series, S·0.25·Sslot/(Lslot·lr·κCu,Fe) = 0.242 K/W for T4 (259× the model's). The thesis's
    T5 losses and T6 temperatures imply Zws = 0.240 ± 0.001 K/W at all three of its speeds,
    which is this number. It is physically impossible: for T4 it is an insulation layer of
    equivalent thickness 0.24 K/W × κCu,Fe × S·Lslot·lr ≈ 0.21 m, four times the slot's
    depth. Kept for the T6 validation (``ETMDesign.build(slot_reading="thesis")``).
    """
    if reading not in SLOT_READINGS:
        raise ValueError(f"etm: slot_reading={reading!r}; allowed: {', '.join(SLOT_READINGS)}")
    l_slot = d.slot_perimeter_m
    per_slot = (1.0 - SLOT_FILL_FACTOR) * d.slot_area_m2 / (SLOT_CONDUCTIVITY_W_MK * l_slot * d.rotor_length_m)
    if reading == "thesis":
        return per_slot * d.n_slots  # [m·K/W] read as K/W, S slots in series
    return per_slot / (l_slot * d.n_slots)  # equivalent layer over the slot walls, S in parallel


def _constants(d: ETMDesign, slot_reading: str = "model") -> _Constants:
    """Return the design constants of the model: winding, magnets, losses, thermal network."""
    lr = d.rotor_length_m
    rsh = SHAFT_RADIUS_M
    ror = d.rotor_outer_radius_m
    ris = d.stator_inner_radius_m
    rms = d.yoke_inner_radius_m
    l_rated = d.rated_inductance_H
    # (152) Pyrhönen's friction and windage: kρ·Dr·(lr + 0.6τp)·vr², τp = π·Dr/(2p) [m]
    pole_pitch_m = math.pi * ror / d.pole_pairs
    windage = WINDAGE_COEFFICIENT_W_S2_M4 * 2.0 * ror * (lr + 0.6 * pole_pitch_m) * ror**2
    # thermal resistances [K/W]
    z_rs = math.log(d.inner_rotor_radius_m / rsh) / (
        2 * math.pi * ROTOR_CONDUCTIVITY_W_MK * lr
    )  # (154)
    z_mr = math.log(ror / d.inner_rotor_radius_m) / (
        2 * math.pi * MAGNET_CONDUCTIVITY_W_MK * lr
    )  # (155)
    l_bs = 0.5 * (lr + BEARING_WIDTH_M)
    axial = l_bs / (2 * math.pi * SHAFT_CONDUCTIVITY_W_MK * rsh**2)
    r_sh_a = 1.0 / (2 * math.pi * SHAFT_CONDUCTIVITY_W_MK * lr) + axial  # (156)
    r_sh_b = 1.0 / (4 * math.pi * SHAFT_CONDUCTIVITY_W_MK * BEARING_WIDTH_M) + axial  # (156)
    z_shf = 0.5 * (r_sh_a + r_sh_b)  # (156)
    v_fe = d.stator_iron_volume_m3
    v_cu = d.copper_volume_m3
    z_st = math.log(rms / ris) / (
        2 * math.pi * STATOR_STEEL_CONDUCTIVITY_W_MK * lr * v_fe / (v_fe + v_cu)
    )  # (157)
    z_sy = math.log(d.outer_stator_radius_m / rms) / (
        2 * math.pi * STATOR_STEEL_CONDUCTIVITY_W_MK * lr
    )  # (158), Zsy
    z_ws = winding_to_stator_resistance_K_W(d, slot_reading)  # (159)
    h_wa = 15.5 * (0.29 * END_WINDING_AIR_SPEED_M_S + 1.0)  # (160)
    s_wa = 2 * math.pi * ris * 2 * BEARING_WIDTH_M  # (160)
    z_wa = 1.0 / (h_wa * s_wa)  # (160)
    gap_radius = 0.5 * (ror + ris)
    return _Constants(
        p=d.pole_pairs,
        nc=d.turns_per_coil,
        turn_resistance_per_ohm_m=d.turns_per_coil * d.turn_length_m / d.wire_section_m2,  # (129)
        magnet_thickness_m=d.magnet_thickness_m,
        flux_per_tesla_m2=THESIS_AMPLITUDE_FACTOR * d.magnet_surface_m2 / LEAKAGE_COEFFICIENT,  # (142)
        ld_H=D_AXIS_INDUCTANCE_PU * l_rated,  # (135)
        lq_H=Q_AXIS_INDUCTANCE_PU * l_rated,  # (136)
        max_current_A=d.max_current_A,
        stator_iron_kg=STEEL_DENSITY_KG_M3 * v_fe,  # (150)
        rotor_iron_kg=STEEL_DENSITY_KG_M3 * d.rotor_iron_volume_m3,
        windage_per_speed2=windage,
        gap_radius_m=gap_radius,
        gap_area_m2=2 * math.pi * gap_radius * lr,
        g_ws=1.0 / z_ws,
        g_wa=1.0 / z_wa,
        g_sc=1.0 / (z_sy + z_st),
        g_mr=1.0 / z_mr,
        g_rs=1.0 / z_rs,
        g_shf=1.0 / z_shf,
    )


def _magnet_state(c: _Constants, magnet_C):
    """Return (BPM [T], ψPM = nc·φPM [Wb]) at the magnet temperature (42), (138)-(142)."""
    b = magnet_flux_density_T(magnet_C, c.magnet_thickness_m)
    return b, np.maximum(c.nc * b * c.flux_per_tesla_m2, 1e-9)  # (142), (42); floor: demagnetised


def _iron_and_windage_W(c: _Constants, speed_rad_s, b_pm):
    """Return (QS,Fe, QR,Fe, QWF) [W] (149)-(152) at the shaft speed and magnet flux density."""
    f = c.p * speed_rad_s / (2 * math.pi)  # electrical frequency [Hz]
    specific = (
        STEEL_LOSS_COEFFICIENT * f**STEEL_FREQUENCY_EXPONENT * b_pm**STEEL_FLUX_EXPONENT
    )  # (149)
    return (
        c.stator_iron_kg * specific,
        c.rotor_iron_kg * specific,
        c.windage_per_speed2 * speed_rad_s**2,
    )


def _dq_state(
    c: _Constants, em_torque_Nm, speed_rad_s, psi_Wb, zs_ohm, base_speed_rad_s, voltage_limit_V
):
    """Return (Id, Iq, Ud, Uq) [A, V RMS per phase] for the air-gap torque Cem; vectorised.

    Id = 0 up to the base speed (46)-(49), and above it wherever the Id = 0 voltage stays
    within the limit; otherwise flux weakening (53)-(56) holds |Udq| at the limit, solved for
    the smallest |Id| (a coarse scan towards negative Id brackets the root, bisection
    refines it). A point whose voltage cannot be brought down to the limit gets the Id of
    least voltage.
    """
    m, p = N_PHASES, c.p
    we = p * speed_rad_s  # ωe = p·ωsh
    xd, xq = we * c.ld_H, we * c.lq_H
    dl = c.ld_H - c.lq_H
    iq0 = em_torque_Nm / (m * p * psi_Wb)  # (47)
    i_d = np.zeros_like(iq0)  # (46)
    ud0 = -xq * iq0  # (48)
    uq0 = zs_ohm * iq0 + we * psi_Wb  # (49)
    need = (speed_rad_s > base_speed_rad_s) & (np.hypot(ud0, uq0) > voltage_limit_V)
    idx = np.flatnonzero(need)
    if idx.size:
        tq, w_e, psi, zs, start = (
            em_torque_Nm[idx],
            we[idx],
            psi_Wb[idx],
            zs_ohm[idx],
            i_d[idx],
        )
        u2 = voltage_limit_V**2

        def excess(i_d_trial):
            ex = (slice(None),) + (None,) * (np.ndim(i_d_trial) - 1)
            w = w_e[ex]
            iq = tq[ex] / (m * p * (psi[ex] + dl * i_d_trial))  # (53)
            ud = zs[ex] * i_d_trial - w * c.lq_H * iq  # (55)
            uq = zs[ex] * iq + w * c.ld_H * i_d_trial + w * psi[ex]  # (54)
            return ud * ud + uq * uq - u2  # (56)

        span = 3.0 * (np.max(psi) / c.ld_H + c.max_current_A)
        grid = start[:, None] - np.linspace(0.0, span, 97)[None, :]
        f = excess(grid)
        below = f < 0.0
        has_root = below.any(axis=1)
        first = np.argmax(below, axis=1)
        best = np.argmin(f, axis=1)
        rows = np.arange(idx.size)
        hi = np.where(has_root, grid[rows, np.maximum(first - 1, 0)], grid[rows, best])
        lo = np.where(has_root, grid[rows, first], grid[rows, best])
        for _ in range(48):
            mid = 0.5 * (hi + lo)
            pos = excess(mid) > 0.0
            hi = np.where(pos, mid, hi)
            lo = np.where(pos, lo, mid)
        i_d = i_d.copy()
        i_d[idx] = np.where(has_root, 0.5 * (hi + lo), grid[rows, best])
    iq = em_torque_Nm / (m * p * (psi_Wb + dl * i_d))  # (43), (53)
    ud = zs_ohm * i_d - xq * iq  # (44), (55)
    uq = zs_ohm * iq + xd * i_d + we * psi_Wb  # (45), (54)
    return i_d, iq, ud, uq


def _solve_temperatures(c: _Constants, copper_coeffs, q_sfe, q_rfe, g_ag):
    """Return the node temperatures (Tw, Tstator, TPM, Trotor, Tshaft) [°C] of (143)-(147).

    The copper loss is linear in the winding temperature at a fixed current,
    QCu = a + b·Tw (129), (130), (148), so the network plus that coupling is one linear
    system per point, solved exactly (batched). A point with no finite fixed point (the
    winding loop runs away) gets :data:`TEMPERATURE_CAP_C` everywhere.

    The friction and windage loss QWF does not enter the network: it is generated in the
    bearings and in the cooling air, both held at Tcase = Tcoolant by the perfect-cooling
    hypothesis of App. A.3, i.e. at the case end of Zshf (see ``docs/deviations/etm.md``).
    """
    a, b = copper_coeffs
    n = a.size
    ta = AMBIENT_C  # case and coolant (App. A.3)
    g = np.zeros((n, 5, 5))
    rhs = np.zeros((n, 5))
    # (143) winding
    g[:, 0, 0] = c.g_ws + c.g_wa - b
    g[:, 0, 1] = -c.g_ws
    rhs[:, 0] = a + c.g_wa * ta
    # (144) stator
    g[:, 1, 1] = c.g_sc + c.g_ws + g_ag
    g[:, 1, 0] = -c.g_ws
    g[:, 1, 2] = -g_ag
    rhs[:, 1] = q_sfe + c.g_sc * ta
    # (145) magnets
    g[:, 2, 2] = g_ag + c.g_mr
    g[:, 2, 1] = -g_ag
    g[:, 2, 3] = -c.g_mr
    rhs[:, 2] = q_rfe
    # (146) rotor core (the printed Zwr is the magnet-rotor resistance Zmr of (145))
    g[:, 3, 3] = c.g_mr + c.g_rs
    g[:, 3, 2] = -c.g_mr
    g[:, 3, 4] = -c.g_rs
    # (147) shaft; QWF is released at the bearings (case side), not in the shaft
    g[:, 4, 4] = c.g_rs + c.g_shf
    g[:, 4, 3] = -c.g_rs
    rhs[:, 4] = c.g_shf * ta
    t = np.linalg.solve(g, rhs[..., None])[..., 0]
    runaway = (
        ~np.all(np.isfinite(t), axis=1) | (t[:, 0] < ta - 1e-6) | (t[:, 0] > TEMPERATURE_CAP_C)
    )
    t[runaway] = TEMPERATURE_CAP_C
    return t.T


def network_temperatures_C(
    design: ETMDesign,
    copper_W: ArrayLike,
    stator_iron_W: ArrayLike,
    rotor_iron_W: ArrayLike,
    speed_rad_s: ArrayLike,
    slot_reading: str = "model",
) -> np.ndarray:
    """Return the node temperatures (Tw, Tstator, TPM, Trotor, Tshaft) [°C], shape (5, n),
    of the thermal network (143)-(147) for imposed losses.

    The losses are held fixed (no winding-resistance or magnet-flux coupling); only the
    air-gap properties of Zag (153) follow the temperatures, to their fixed point. The
    friction and windage loss leaves at the case, as in the runtime model. This is the
    network the runtime solve uses, for checking it against losses given from outside
    (the thesis's T5 with its T6).
    """
    c = _constants(design, slot_reading)
    q_cu, q_s, q_r, w = (
        np.asarray(a, dtype=float).ravel()
        for a in np.broadcast_arrays(copper_W, stator_iron_W, rotor_iron_W, speed_rad_s)
    )
    temps = np.full((5, q_cu.size), AMBIENT_C)
    for _ in range(_FIXED_POINT_MAX_ITER):
        g_ag = _gap_conductance(c, w, 0.5 * (temps[1] + temps[2]))
        solved = _solve_temperatures(c, (q_cu, np.zeros_like(q_cu)), q_s, q_r, g_ag)
        converged = np.max(np.abs(solved - temps)) < _FIXED_POINT_TOL_K
        temps = solved
        if converged:
            break
    return temps


def _gap_conductance(c: _Constants, speed_rad_s, air_C):
    """Return 1/Zag [W/K] (153) at the shaft speed and the air-gap temperature."""
    t = np.clip(air_C, -20.0, 300.0)
    kappa = _poly(_AIR_CONDUCTIVITY_FIT, t)
    nu = _poly(_AIR_VISCOSITY_FIT, t)
    pr = _poly(_AIR_PRANDTL_FIT, t)
    taylor = speed_rad_s * math.sqrt(c.gap_radius_m) * AIR_GAP_M**1.5 / nu  # (153)
    nu_gap = air_gap_nusselt(taylor, pr)
    return nu_gap * kappa * c.gap_area_m2 / AIR_GAP_M  # (153)


def _steady_state(
    c: _Constants, torque_Nm, speed_rad_s, base_speed_rad_s, voltage_limit_V, stator_current_A=None
):
    """Return the steady operating point (dict of flat arrays) at a shaft torque and speed.

    Iterates the temperature fixed point: magnet temperature -> BPM, ψPM and iron losses;
    winding temperature -> Zs (129)(130); air-gap temperature -> Zag (153); then the dq
    state, the copper loss and the thermal network (143)-(147). Each point relaxes its own
    update by 1/(1 - s), s the secant slope of its magnet-temperature map, and keeps a
    bracket of that temperature which a step may not leave (it bisects instead): near the
    knee of the demagnetisation curve the magnet-flux feedback is strongly negative and
    plain iteration would oscillate. With ``stator_current_A`` the point is set by an RMS
    current at Id = 0 instead (the rated point) and the shaft torque follows.
    """
    w = np.asarray(speed_rad_s, dtype=float).ravel()
    n = w.size
    if stator_current_A is None:
        tq = np.broadcast_to(np.asarray(torque_Nm, dtype=float), w.shape).ravel()
    moving = w > 0.0
    w_safe = np.where(moving, w, 1.0)

    def electrical(temps):
        tw, tpm = temps[0], temps[2]
        b_pm, psi = _magnet_state(c, tpm)
        q_sfe, q_rfe, q_wf = _iron_and_windage_W(c, w, b_pm)
        drag = np.where(moving, (q_sfe + q_rfe + q_wf) / w_safe, 0.0)
        zs = copper_resistivity_ohm_m(tw) * c.turn_resistance_per_ohm_m  # (129), (130)
        if stator_current_A is None:
            shaft = tq
            cem = tq + drag
            i_d, i_q, u_d, u_q = _dq_state(c, cem, w, psi, zs, base_speed_rad_s, voltage_limit_V)
        else:
            i_q = np.full(n, float(stator_current_A))
            i_d = np.zeros(n)  # (46)
            cem = N_PHASES * c.p * psi * i_q  # (43) with Id = 0
            shaft = cem - drag
            u_d = -c.p * w * c.lq_H * i_q  # (48)
            u_q = zs * i_q + c.p * w * psi  # (49)
        return {
            "torque_Nm": shaft,
            "em_torque_Nm": cem,
            "speed_rad_s": w,
            "id_A": i_d,
            "iq_A": i_q,
            "ud_V": u_d,
            "uq_V": u_q,
            "magnet_flux_density_T": b_pm,
            "flux_linkage_Wb": psi,
            "resistance_ohm": zs,
            "copper_W": N_PHASES * zs * (i_d * i_d + i_q * i_q),  # (148)
            "stator_iron_W": q_sfe,
            "rotor_iron_W": q_rfe,
            "windage_friction_W": q_wf,
        }

    temps = np.full((5, n), AMBIENT_C)
    relax = np.ones(n)
    low = np.full(n, AMBIENT_C)  # magnet temperatures known to heat further (losses ≥ 0)
    high = np.full(n, np.inf)  # magnet temperatures known to cool
    last_x = last_g = None
    for _ in range(_FIXED_POINT_MAX_ITER):
        st = electrical(temps)
        # QCu = a + b·Tw at the present currents (129), (130), (148)
        k = (
            N_PHASES
            * (st["id_A"] ** 2 + st["iq_A"] ** 2)
            * COPPER_RESISTIVITY_20C_OHM_M
            * c.turn_resistance_per_ohm_m
        )
        copper = (
            k * (1.0 - 20.0 * COPPER_RESISTIVITY_TEMP_COEFF_PER_K),
            k * COPPER_RESISTIVITY_TEMP_COEFF_PER_K,
        )
        g_ag = _gap_conductance(c, w, 0.5 * (temps[1] + temps[2]))
        solved = _solve_temperatures(c, copper, st["stator_iron_W"], st["rotor_iron_W"], g_ag)
        residual = solved - temps
        x, g = temps[2], solved[2]
        f = g - x
        low = np.where(f >= 0.0, np.maximum(low, x), low)
        high = np.where(f < 0.0, np.minimum(high, x), high)
        done = (np.max(np.abs(residual), axis=0) < _FIXED_POINT_TOL_K) | (
            high - low < _FIXED_POINT_TOL_K
        )
        if n == 0 or np.all(done):
            break
        # secant slope s of the magnet-temperature map; relaxing by 1/(1 - s) cancels a
        # negative (oscillating) feedback. A step leaving the bracket [low, high] bisects it.
        if last_x is not None:
            dx = x - last_x
            with np.errstate(divide="ignore", invalid="ignore"):
                slope = np.where(np.abs(dx) > 1e-9, (g - last_g) / dx, 0.0)
            relax = np.clip(1.0 / (1.0 - np.minimum(slope, 0.0)), 1e-6, 1.0)
        last_x, last_g = x, g
        target = x + relax * f
        outside = ((target <= low) | (target >= high)) & np.isfinite(high)
        target = np.where(outside, 0.5 * (low + high), target)
        # the other nodes follow the losses directly; the magnet node takes the safeguarded step
        temps = np.where(done, temps, solved)
        temps[2] = np.where(done, x, target)
    st = electrical(temps)
    st["temperatures_C"] = temps
    return st


def _vsi_loss_W(ac_power_W):
    """Return the VSI loss [W] ≥ 0 for the motor-terminal power (57).

    Motoring (P_ac ≥ 0): Pbus = P_ac/ηVSI; generating: Pbus = P_ac·ηVSI (ηVSI = 1/0.95 in
    the thesis's notation), so the loss is P_ac·(1/0.95 - 1) or 0.05·|P_ac|.
    """
    return np.where(
        ac_power_W >= 0.0,
        ac_power_W * (1.0 / VSI_EFFICIENCY - 1.0),
        -ac_power_W * (1.0 - VSI_EFFICIENCY),
    )


# --------------------------------------------------------------------------- runtime


@dataclass(frozen=True)
class ETMOperatingPoint:
    """One exactly solved steady operating point (arrays shaped like the inputs).

    Currents and voltages are RMS per-phase dq components (phasor reading of (43)-(45)).
    Power balance: ``bus_power_W = torque_Nm·speed_rad_s + copper_loss_W +
    stator_iron_loss_W + rotor_iron_loss_W + windage_friction_loss_W + vsi_loss_W``.
    """

    torque_Nm: np.ndarray
    """Cetm [N·m]: shaft torque (+ motoring)."""
    speed_rad_s: np.ndarray
    """ωsh [rad/s]."""
    em_torque_Nm: np.ndarray
    """Cem [N·m]: air-gap torque (43), shaft torque plus the iron and windage drag."""
    direct_current_A: np.ndarray
    """Id [A RMS] (46), (53)-(56)."""
    quadrature_current_A: np.ndarray
    """Iq [A RMS] (47), (53)."""
    direct_voltage_V: np.ndarray
    """Ud [V RMS] (44), (48), (55)."""
    quadrature_voltage_V: np.ndarray
    """Uq [V RMS] (45), (49), (54)."""
    stator_current_A: np.ndarray
    """Is = √(Id² + Iq²) [A RMS] (148)."""
    phase_voltage_V: np.ndarray
    """Uph = √(Ud² + Uq²) [V RMS]."""
    modulation_index: np.ndarray
    """m̂VSI = Uph/Ubus [-] (57); not limited by the bus, see the module notes."""
    magnet_flux_density_T: np.ndarray
    """BPM [T] (141) at TPM."""
    copper_loss_W: np.ndarray
    """QCu [W] (148)."""
    stator_iron_loss_W: np.ndarray
    """QS,Fe [W] (149)."""
    rotor_iron_loss_W: np.ndarray
    """QR,Fe [W] (149)."""
    windage_friction_loss_W: np.ndarray
    """QWF [W] (152)."""
    winding_C: np.ndarray
    """Tw [°C] (143)."""
    stator_C: np.ndarray
    """Tstator [°C] (144)."""
    magnet_C: np.ndarray
    """TPM [°C] (145)."""
    rotor_C: np.ndarray
    """Trotor [°C] (146)."""
    shaft_C: np.ndarray
    """Tshaft [°C] (147)."""
    ac_power_W: np.ndarray
    """mph·(Ud·Id + Uq·Iq) [W], power at the motor terminals."""
    vsi_loss_W: np.ndarray
    """VSI loss [W] (57)."""
    bus_power_W: np.ndarray
    """Pbus = Ubus·Ibus [W] (57)."""
    bus_current_A: np.ndarray
    """Ibus [A] (57)."""

    @property
    def losses_W(self) -> np.ndarray:
        """Return QCu + QS,Fe + QR,Fe + QWF [W]."""
        return (
            self.copper_loss_W
            + self.stator_iron_loss_W
            + self.rotor_iron_loss_W
            + self.windage_friction_loss_W
        )


class ETM:
    """Runtime ETM built from a :class:`ETMDesign`: envelope, losses, bus power, temperatures.

    All methods are vectorised (numpy broadcasting; scalars give 0-d arrays). Torque > 0
    is motoring, < 0 generating; speeds must be ≥ 0. The map-based methods evaluate a
    torque beyond the envelope with the losses and temperatures of the envelope edge at
    that speed and a speed beyond ``max_speed_rad_s`` with those at the top speed (maps are
    clamped, never extrapolated); callers keep requests inside the envelope.

    Attributes:
        design: the :class:`ETMDesign`.
        base_speed_rad_s: ωb = ωsh,Max/3 [rad/s] (50).
        max_speed_rad_s: ωsh,Max [rad/s] (50).
        max_torque_Nm: Ce,Max,0 [N·m], shaft torque at 5 A/mm² at the base speed.
        max_power_W: Ce,Max,0·ωb [W], the rated mechanical power (T4 Petm,rated).
        rated_bus_power_W: bus power at (Ce,Max,0, ωb) [W] (T4 Pbus,rated).
        rated_bus_current_A: its bus current [A] (T4 Ibus,rated).
        voltage_limit_V: RMS phase voltage of the rated point, the flux-weakening limit (51).
        rated_modulation_index: voltage_limit_V/Ubus [-], the largest Uph/Ubus of the map.
        bus_phase_voltage_limit_V: m̂VSI,max·Ubus [V RMS], the VSI's linear-modulation limit.
        bus_turns_per_coil: the most turns per coil whose voltages stay within that limit with
            the same copper (see :meth:`ETMDesign.rewound`); 0 if even one turn exceeds it.
            Torque, losses, temperatures and bus power do not depend on the turn count.
        bus_voltage_V: Ubus [V].
        turns_per_coil: nc [-] (133).
        n_coils: S/2 [-].
        mass_kg: metm [kg] (58).
    """

    vsi_efficiency = VSI_EFFICIENCY
    """ηVSI [-] (57) of the inverter in front of the machine."""

    def __init__(
        self,
        design: ETMDesign,
        max_shaft_speed_rad_s: float,
        bus_voltage_V: float,
        slot_reading: str = "model",
    ) -> None:
        self.design = design
        self.slot_reading = slot_reading
        self.max_speed_rad_s = float(max_shaft_speed_rad_s)
        self.base_speed_rad_s = self.max_speed_rad_s / 3.0  # (50)
        self.bus_voltage_V = float(bus_voltage_V)
        self.turns_per_coil = design.turns_per_coil
        self.n_coils = design.n_coils
        self.mass_kg = design.mass_kg
        c = _constants(design, slot_reading)
        self._c = c
        rated = _steady_state(
            c,
            None,
            np.array([self.base_speed_rad_s]),
            self.base_speed_rad_s,
            math.inf,
            stator_current_A=design.max_current_A,
        )
        self._rated = {
            k: (v[..., 0] if k == "temperatures_C" else float(v[0])) for k, v in rated.items()
        }
        t_max = self._rated["torque_Nm"]
        tw_c, tpm_c = self._rated["temperatures_C"][0], self._rated["temperatures_C"][2]
        demagnetised = magnet_flux_density_T(tpm_c, design.magnet_thickness_m) <= 0.0
        if tw_c >= TEMPERATURE_CAP_C or demagnetised:
            raise ValueError(
                f"etm: at 5 A/mm2 this design overheats (copper loss "
                f"{self._rated['copper_W'] / 1e3:.3g} kW, winding {tw_c:.0f} °C, magnets "
                f"{tpm_c:.0f} °C: no torque left, §8.6); make the slots smaller "
                "(etm.outer_stator_radius_m, etm.pole_pairs) or the rotor shorter "
                "(etm.rotor_length_m)"
            )
        if not t_max > 0.0:
            raise ValueError(
                f"etm: this design's air-gap torque at 5 A/mm2 "
                f"({self._rated['em_torque_Nm']:.3g} N·m) does not cover its iron and windage "
                "losses at the base speed; enlarge the magnets (etm.magnet_thickness_m) or the "
                "rotor (etm.inner_rotor_radius_m)"
            )
        self.max_torque_Nm = t_max
        self.max_power_W = t_max * self.base_speed_rad_s
        self.voltage_limit_V = float(
            math.hypot(self._rated["ud_V"], self._rated["uq_V"])
        )  # (51), ε = 1
        # the bus: the flux-weakening voltage is the largest phase voltage of the whole map
        self.rated_modulation_index = self.voltage_limit_V / self.bus_voltage_V  # Uph/Ubus (57)
        self.bus_phase_voltage_limit_V = LINEAR_MODULATION_LIMIT * self.bus_voltage_V
        self.bus_turns_per_coil = int(
            math.floor(self.turns_per_coil * self.bus_phase_voltage_limit_V / self.voltage_limit_V * (1 + _NC_TOL))
        )
        rated_losses = (
            self._rated["copper_W"]
            + self._rated["stator_iron_W"]
            + self._rated["rotor_iron_W"]
            + self._rated["windage_friction_W"]
        )
        p_ac = self.max_power_W + rated_losses
        self.rated_bus_power_W = float(p_ac + _vsi_loss_W(np.asarray(p_ac)))
        self.rated_bus_current_A = self.rated_bus_power_W / self.bus_voltage_V
        self._build_maps()

    # -- maps -------------------------------------------------------------------------

    def _build_maps(self) -> None:
        """Solve the steady state on a (speed, torque fraction) grid and store the maps."""
        wb, wmax = self.base_speed_rad_s, self.max_speed_rad_s
        # finer near standstill, where the iron losses (149) grow as f^1.54
        below = wb * np.linspace(0.0, 1.0, 14) ** 1.5
        speeds = np.unique(np.concatenate([below, np.linspace(wb, wmax, 25)]))
        fractions = np.linspace(-1.0, 1.0, 33)
        w, k = np.meshgrid(speeds, fractions, indexing="ij")
        torque = k * self.max_torque_Nm_at(w)
        sol = _steady_state(self._c, torque.ravel(), w.ravel(), wb, self.voltage_limit_V)
        shape = w.shape

        def grid_map(values):
            return GridMap2D(speeds, fractions, np.asarray(values).reshape(shape))

        self._speeds = speeds
        self._fractions = fractions
        self._copper = grid_map(sol["copper_W"])
        self._stator_iron = grid_map(sol["stator_iron_W"])
        self._rotor_iron = grid_map(sol["rotor_iron_W"])
        self._windage = grid_map(sol["windage_friction_W"])
        total = (
            sol["copper_W"] + sol["stator_iron_W"] + sol["rotor_iron_W"] + sol["windage_friction_W"]
        )
        self._total_loss = grid_map(total)
        self._winding = grid_map(sol["temperatures_C"][0])
        self._magnet = grid_map(sol["temperatures_C"][2])

    def map_tables(self) -> dict[str, np.ndarray]:
        """Return copies of the map axes and tables the map-based methods interpolate.

        Keys: ``speed_rad_s`` (n_w,) and ``torque_fraction`` (n_f,) axes (the torque axis is
        the fraction of :meth:`max_torque_Nm_at`), and on that grid (n_w, n_f)
        ``total_loss_W`` (QCu + QS,Fe + QR,Fe + QWF), ``winding_C`` and ``magnet_C``. For
        the compiled kernels (``hev_gym.kernels.tables``); bilinear and clamped
        like :class:`~hev_gym.components.maps.GridMap2D`.
        """
        return {
            "speed_rad_s": self._speeds.copy(),
            "torque_fraction": self._fractions.copy(),
            "total_loss_W": self._total_loss.values.copy(),
            "winding_C": self._winding.values.copy(),
            "magnet_C": self._magnet.values.copy(),
        }

    def _map_coords(self, torque_Nm, speed_rad_s):
        """Return validated (torque, speed, torque fraction) arrays, broadcast together."""
        t = np.asarray(torque_Nm, dtype=float)
        w = np.asarray(speed_rad_s, dtype=float)
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(w))):
            raise ValueError(
                f"etm: torque and speed must be finite, got torque={torque_Nm!r}, speed={speed_rad_s!r}"
            )
        if np.any(w < 0.0):
            raise ValueError(f"etm: speed_rad_s must be >= 0, got {speed_rad_s!r}")
        t, w = np.broadcast_arrays(t, w)
        frac = np.clip(t / self.max_torque_Nm_at(w), -1.0, 1.0)
        return t, w, frac

    # -- envelope (34), (50)-(52) -------------------------------------------------------

    def max_torque_Nm_at(self, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the motoring envelope Ce,Max(ωsh) [N·m]: Ce,Max,0 up to ωb, then Ce,Max,0·ωb/ωsh.

        Constant torque below the base speed, constant power Ce,Max,0·ωb above it (§8.4).
        """
        w = np.asarray(speed_rad_s, dtype=float)
        return self.max_torque_Nm * np.minimum(1.0, self.base_speed_rad_s / np.maximum(w, 1e-300))

    def max_generating_torque_Nm_at(self, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the generating envelope magnitude [N·m], equal to the motoring one.

        The thesis states the PMSM works as motor or generator "according to the direction
        of the current"; the same current and voltage limits bound both, so we take the
        generating limit equal to :meth:`max_torque_Nm_at`.
        """
        return self.max_torque_Nm_at(speed_rad_s)

    # -- losses and power (map based) ---------------------------------------------------

    def loss_components_W(
        self,
        torque_Nm: ArrayLike,
        speed_rad_s: ArrayLike,
    ) -> dict[str, np.ndarray]:
        """Return the motor losses by kind [W]: ``copper``, ``stator_iron``, ``rotor_iron``,
        ``windage_friction`` ((148)-(152), from the maps)."""
        _, w, f = self._map_coords(torque_Nm, speed_rad_s)
        return {
            "copper": self._copper(w, f),
            "stator_iron": self._stator_iron(w, f),
            "rotor_iron": self._rotor_iron(w, f),
            "windage_friction": self._windage(w, f),
        }

    def losses_W(self, torque_Nm: ArrayLike, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the motor losses QCu + QS,Fe + QR,Fe + QWF [W] ≥ 0 (from the maps)."""
        _, w, f = self._map_coords(torque_Nm, speed_rad_s)
        return self._total_loss(w, f)

    def ac_power_W(self, torque_Nm: ArrayLike, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the motor-terminal power torque·speed + losses [W] (+ drawn)."""
        t, w, f = self._map_coords(torque_Nm, speed_rad_s)
        return t * w + self._total_loss(w, f)

    def torque_limits_Nm(
        self,
        speed_rad_s: ArrayLike,
        bus_power_min_W: ArrayLike,
        bus_power_max_W: ArrayLike,
    ) -> tuple[np.ndarray | float, np.ndarray | float]:
        """Return (t_lo, t_hi) [N·m]: the torque range whose bus power lies in the limits.

        Exact for the maps: at a fixed speed the bus power is piecewise linear in torque
        (breakpoints at the map's torque fractions and at zero terminal power), so the
        inverse is read at those nodes. Only the branch where bus power rises with torque
        is used: at low speed a large generating torque costs more copper loss than it
        returns, and torques below the bus-power minimum are never useful. Because the
        motor spins with the wheels its no-load losses need power: with
        ``bus_power_max_W`` = 0, ``t_hi`` is slightly negative (a drag on the shaft).
        """
        w = np.atleast_1d(np.asarray(speed_rad_s, dtype=float))
        lo = np.broadcast_to(np.asarray(bus_power_min_W, dtype=float), w.shape)
        hi = np.broadcast_to(np.asarray(bus_power_max_W, dtype=float), w.shape)
        f = self._fractions
        n = f.size
        tmax = self.max_torque_Nm_at(w)[..., None]
        t = f * tmax  # (..., n)
        p_ac = t * w[..., None] + self._total_loss(w[..., None], f)
        j0 = np.argmin(p_ac, axis=-1)[..., None]
        below = np.arange(n) < j0
        p_ac = np.where(below, np.take_along_axis(p_ac, j0, -1), p_ac)
        t = np.where(below, np.take_along_axis(t, j0, -1), t)
        p_ac = np.maximum.accumulate(p_ac, axis=-1)

        def inverse(p_bus):
            target = np.where(p_bus >= 0.0, p_bus * VSI_EFFICIENCY, p_bus / VSI_EFFICIENCY)  # (57)
            cnt = np.sum(p_ac <= target[..., None], axis=-1)
            i = np.clip(cnt - 1, 0, n - 2)[..., None]
            t0 = np.take_along_axis(t, i, -1)[..., 0]
            t1 = np.take_along_axis(t, i + 1, -1)[..., 0]
            q0 = np.take_along_axis(p_ac, i, -1)[..., 0]
            q1 = np.take_along_axis(p_ac, i + 1, -1)[..., 0]
            with np.errstate(divide="ignore", invalid="ignore"):
                a = np.where(q1 > q0, (target - q0) / (q1 - q0), 0.0)
            out = t0 + np.clip(a, 0.0, 1.0) * (t1 - t0)
            out = np.where(cnt >= n, t[..., -1], out)
            return np.where(cnt == 0, t[..., 0], out)

        t_hi = inverse(hi)
        t_lo = np.minimum(inverse(lo), t_hi)
        # a relative 1e-9 inside both limits (float round-off of the forward map)
        span = 1e-9 * tmax[..., 0]
        t_hi = np.maximum(t_hi - span, t[..., 0])
        t_lo = np.minimum(t_lo + span, t_hi)
        shape = np.shape(speed_rad_s)
        if shape:
            return t_lo.reshape(shape), t_hi.reshape(shape)
        return float(t_lo[0]), float(t_hi[0])

    def vsi_loss_W(self, torque_Nm: ArrayLike, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the VSI loss [W] ≥ 0 at the operating point (57)."""
        return _vsi_loss_W(self.ac_power_W(torque_Nm, speed_rad_s))

    def bus_power_W(self, torque_Nm: ArrayLike, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the DC-bus power [W], + drawn from the bus, - returned to it (57).

        Exactly ``torque·speed + losses_W + vsi_loss_W`` (same operations, same order).
        """
        p_ac = self.ac_power_W(torque_Nm, speed_rad_s)
        return p_ac + _vsi_loss_W(p_ac)

    def bus_current_A(self, torque_Nm: ArrayLike, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return Ibus = Pbus/Ubus [A] (57)."""
        return self.bus_power_W(torque_Nm, speed_rad_s) / self.bus_voltage_V

    def efficiency(self, torque_Nm: ArrayLike, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the motor efficiency ηetm [-] (Fig. 29), VSI excluded.

        Motoring: Cetm·ωsh/(Cetm·ωsh + losses). Generating: (|Cetm|·ωsh - losses)/(|Cetm|·ωsh),
        not below 0. Zero at zero mechanical power.
        """
        t, w, f = self._map_coords(torque_Nm, speed_rad_s)
        mech = t * w
        loss = self._total_loss(w, f)
        with np.errstate(divide="ignore", invalid="ignore"):
            motoring = mech / (mech + loss)
            generating = np.maximum(-mech - loss, 0.0) / (-mech)
        return np.where(mech > 0.0, motoring, np.where(mech < 0.0, generating, 0.0))

    def temperatures_C(
        self,
        torque_Nm: ArrayLike,
        speed_rad_s: ArrayLike,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return the steady (winding Tw, magnet TPM) temperatures [°C] (143)-(147), from maps."""
        _, w, f = self._map_coords(torque_Nm, speed_rad_s)
        return self._winding(w, f), self._magnet(w, f)

    # -- exact solve ---------------------------------------------------------------------

    def operating_point(self, torque_Nm: ArrayLike, speed_rad_s: ArrayLike) -> ETMOperatingPoint:
        """Return the exactly solved steady operating point (no maps), arrays shaped like the inputs."""
        t, w, _ = self._map_coords(torque_Nm, speed_rad_s)
        shape = t.shape
        sol = _steady_state(
            self._c, t.ravel(), w.ravel(), self.base_speed_rad_s, self.voltage_limit_V
        )
        losses = (
            sol["copper_W"] + sol["stator_iron_W"] + sol["rotor_iron_W"] + sol["windage_friction_W"]
        )
        p_ac = sol["torque_Nm"] * sol["speed_rad_s"] + losses
        vsi = _vsi_loss_W(p_ac)
        p_bus = p_ac + vsi
        u_ph = np.hypot(sol["ud_V"], sol["uq_V"])
        temps = sol["temperatures_C"]

        def r(a):
            return np.asarray(a, dtype=float).reshape(shape)

        return ETMOperatingPoint(
            torque_Nm=r(sol["torque_Nm"]),
            speed_rad_s=r(sol["speed_rad_s"]),
            em_torque_Nm=r(sol["em_torque_Nm"]),
            direct_current_A=r(sol["id_A"]),
            quadrature_current_A=r(sol["iq_A"]),
            direct_voltage_V=r(sol["ud_V"]),
            quadrature_voltage_V=r(sol["uq_V"]),
            stator_current_A=r(np.hypot(sol["id_A"], sol["iq_A"])),
            phase_voltage_V=r(u_ph),
            modulation_index=r(u_ph / self.bus_voltage_V),  # (57)
            magnet_flux_density_T=r(sol["magnet_flux_density_T"]),
            copper_loss_W=r(sol["copper_W"]),
            stator_iron_loss_W=r(sol["stator_iron_W"]),
            rotor_iron_loss_W=r(sol["rotor_iron_W"]),
            windage_friction_loss_W=r(sol["windage_friction_W"]),
            winding_C=r(temps[0]),
            stator_C=r(temps[1]),
            magnet_C=r(temps[2]),
            rotor_C=r(temps[3]),
            shaft_C=r(temps[4]),
            ac_power_W=r(N_PHASES * (sol["ud_V"] * sol["id_A"] + sol["uq_V"] * sol["iq_A"])),
            vsi_loss_W=r(vsi),
            bus_power_W=r(p_bus),
            bus_current_A=r(p_bus / self.bus_voltage_V),  # (57)
        )

    def summary(self) -> dict[str, float | int]:
        """Return the motor's headline numbers (T4), keyed for ``hev-gym info``."""
        return {
            "max_torque_Nm": float(self.max_torque_Nm),
            "base_speed_rpm": float(self.base_speed_rad_s * RAD_S_TO_RPM),
            "max_power_kW": float(self.max_power_W / 1e3),
            "turns_per_coil": int(self.turns_per_coil),
            "n_coils": int(self.n_coils),
            "mass_kg": float(self.mass_kg),
            "rated_bus_power_kW": float(self.rated_bus_power_W / 1e3),
            "rated_bus_current_A": float(self.rated_bus_current_A),
            "rated_phase_voltage_V": float(self.voltage_limit_V),
            "rated_modulation_index": float(self.rated_modulation_index),
            "bus_turns_per_coil": int(self.bus_turns_per_coil),
        }


@functools.lru_cache(maxsize=64)
def _build_motor(
    design: ETMDesign, max_shaft_speed_rad_s: float, bus_voltage_V: float, slot_reading: str = "model"
) -> ETM:
    """Return the cached runtime motor of a design, top speed, bus voltage and Zws reading."""
    return ETM(design, max_shaft_speed_rad_s, bus_voltage_V, slot_reading)


__getattr__ = renamed_module_attributes(
    __name__, {"Motor": "ETM", "MotorDesign": "ETMDesign", "MotorOperatingPoint": "ETMOperatingPoint"},  # old spelling
    globals())
