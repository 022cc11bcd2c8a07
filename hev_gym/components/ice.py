"""Internal combustion engine (ICE) — thesis §11 and App. B, (71)-(84), (161)-(197), T8-T10.

A naturally aspirated, fixed-timing spark-ignition engine with indirect injection,
modelled by the 0-D crank-angle cycle of App. B (after Jeanmart [20] and Guzzella [21]):

* **Gas exchange** (valves open, App. B.1): throttle law (164) for the intake manifold
  pressure, isentropic nozzle flow (165) through the intake and exhaust valves with the
  flow/reflow cases (176)-(179), valve lift and flow areas (170)-(173) with T29, ideal
  gases (166)-(169) with T28, cylinder mass, smoke fraction and internal energy
  (174)-(185). The mixture trapped at intake closure gives mmix (186) and mφ (187).
* **Compression, combustion and expansion** (valves closed, App. B.2): the single-zone
  pressure equation (190) with the cosine heat release (192)(193), Woschni wall heat
  transfer (194)(195)(197) and the motored pressure (196).
* The residual gas couples one cycle to the next: the cycle is repeated until the trapped
  state stops changing (``CYCLE_TOLERANCE``).
* Cycle integrals give the gross indicated work (79), ηti (78), the pumping work (76),
  pmi (75); the ETH friction model (81) with T9 gives pmf, then pme (80), power and
  torque (82) and BSFC (83). Mass from (84), cylinder count from T10.

The whole cycle runs vectorised over a (throttle kt, speed ωt) grid once per design and
is reduced to :class:`ICEMaps`; the runtime :class:`ICE` reads the maps.

Crank angle convention (App. B, Fig. 116): 0° is firing TDC; expansion 0-180°, exhaust
180-360°, intake 360-540°, compression 540-720°.

Numerics: the gas exchange advances by linearly implicit Euler steps of 2° (1° during
blow-down), continuous in the state and exact in mass and energy; the closed phase by RK4
(8°, 2° through combustion). Three cycles typically converge the residual gas to 0.1 %.
Against a 10-30x finer reference the discretisation error is below 0.5 % on fuel and pmi at
full load (about 1 % on fuel at closed throttle), and a new design's 21 x 27 maps build in
about 0.15 s on two cores.

Where the flattened thesis equations are dimensionally inconsistent or ambiguous, the
physically sound reading is used; every such choice is documented where it is made and
listed in ``docs/deviations/ice.md`` (with the validation against T8 and the two missed
peak-speed targets).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.components.maps import GridMap2D
from hev_gym.core.checks import require_int, require_range
from hev_gym.core.constants import GASOLINE_LHV_J_KG, RAD_S_TO_RPM, RPM_TO_RAD_S, STOICH_AIR_FUEL
from hev_gym.core.deprecation import renamed_module_attributes

# =============================================================================== constants

P0_PA = 101325.0
"""p0 [Pa]: normal pressure (72)/(162)."""
T0_K = 298.15
"""T0 [K]: normal temperature (72)/(162)."""
R_AIR_J_KGK = 287.1
"""Rair [J/(kg·K)]: specific gas constant of air (72)."""
RHO0_KG_M3 = P0_PA / (R_AIR_J_KGK * T0_K)
"""ρ0 = p0/(Rair·T0) = 1.1837 kg/m³ (72)/(162): reference of the volumetric efficiency (71)."""
R_UNIVERSAL_J_MOLK = 8.3145
"""R [J/(mol·K)]: universal gas constant (165)/(166)."""

INTAKE_LOSS_PA = 1325.0
"""Δpin [Pa]: load loss of the intake manifold (164)."""
INTAKE_TEMPERATURE_K = 300.0
"""Tin [K]: temperature of the air-fuel mixture in the intake manifold (185)."""
EXHAUST_PRESSURE_PA = 110000.0
"""pex [Pa]: exhaust manifold pressure, above atmospheric by the exhaust-line loss (179)."""
EXHAUST_TEMPERATURE_K = 1000.0
"""Tex [K]: temperature of the smokes in the exhaust manifold (185)."""
WALL_TEMPERATURE_K = 1.3 * INTAKE_TEMPERATURE_K
"""Twall = T̃wall·Tin = 1.3·300 = 390 K: perfectly cooled cylinder walls (after (197))."""

# (167) air-fuel mixture, constant properties
CP_MIX_J_KGK = 1244.1
"""cp,a [J/(kg·K)] of the air-fuel mixture (167)."""
CV_MIX_J_KGK = 957.0
"""cv,a [J/(kg·K)] of the air-fuel mixture (167); Ra = cp,a − cv,a = 287.1, γa = 1.3."""

# (168)(169) + T28: smokes of the complete, stoichiometric combustion of CH1.8
_FUEL_Y = 1.8  # CH_y, x = 0 (gasoline assimilated to CH1.8)
_FUEL_Z = 1.0 + (_FUEL_Y - 2.0 * 0.0) / 4.0  # z = 1 + (y − 2x)/4
_M_CO2, _M_H2O, _M_N2 = 44.0, 18.0, 28.0  # T28 [kg/kmol]
_CP_CO2, _CP_H2O, _CP_N2 = 1072.7, 2048.1, 1089.6  # T28 [J/(kg·K)]
_MOLES_SMOKE = (1.0, _FUEL_Y / 2.0, 3.76 * _FUEL_Z)  # CO2, H2O, N2 per mole of fuel (ϑ = 0, φ = 1)
SMOKE_MOLAR_MASS_KG_MOL = (
    # (168) with ϑ = 0 (complete combustion) and φ = 1 (stoichiometric)
    (_MOLES_SMOKE[0] * _M_CO2 + _MOLES_SMOKE[1] * _M_H2O + _MOLES_SMOKE[2] * _M_N2)
    / sum(_MOLES_SMOKE)
    * 1e-3
)
"""Mm,f [kg/mol] of the smokes (168): 28.95 g/mol."""
CP_SMOKE_J_KGK = (
    # (169) mass-weighted heat capacity of CO2, H2O and N2
    (_M_CO2 * _CP_CO2 + _MOLES_SMOKE[1] * _M_H2O * _CP_H2O + _MOLES_SMOKE[2] * _M_N2 * _CP_N2)
    / (_M_CO2 + _MOLES_SMOKE[1] * _M_H2O + _MOLES_SMOKE[2] * _M_N2)
)
"""cp,f [J/(kg·K)] of the smokes (169) with T28: 1159 J/(kg·K)."""
R_SMOKE_J_KGK = R_UNIVERSAL_J_MOLK / SMOKE_MOLAR_MASS_KG_MOL  # (166) Rf = R/Mm,f
"""Rf [J/(kg·K)] of the smokes (166): 287.2 J/(kg·K)."""
CV_SMOKE_J_KGK = CP_SMOKE_J_KGK - R_SMOKE_J_KGK  # (166) cv = cp − R
"""cv,f [J/(kg·K)] of the smokes (166)."""

RICHNESS = 1.0
"""φ [-]: fuel richness; stoichiometric mixture at every load and speed (App. B.1)."""

DISCHARGE_COEFF = 0.6
"""cd [-]: valve discharge coefficient, A*nt = cd·Ant (after (169))."""
VALVES_PER_KIND = 2
"""Valves of each kind per cylinder: T29 is given for 4-valve systems (2 intake, 2 exhaust)."""
SEAT_ANGLE_RAD = math.radians(30.0)
"""ς: valve seat angle, 30° (T29)."""

WOSCHNI_COEFF = 129.8
"""Woschni constant of (195), for p in bar, B in m, T in K, w in m/s (= 3.26 with p in kPa)."""
WOSCHNI_C1 = 2.28
"""C1 [-] of (195): compression, combustion and expansion."""
WOSCHNI_C2_M_SK = 3.24e-3
"""C2 [m/(s·K)] of (195) from ignition on (0 during compression)."""

FRICTION_KF1_PA = 1.44e5
"""kf,1(Top) [Pa] of (81), T9 (SI), at operating temperature (walls 'pre-heated')."""
FRICTION_KF2 = 0.46
"""kf,2 [-] of (81), T9 (SI)."""
FRICTION_KF3_S2_M2 = 9.1e-4
"""kf,3 [s²/m²] of (81), T9 (SI)."""
FRICTION_KF4_M = 0.075
"""kf,4 [m] of (81), T9."""
BOOST_RATIO_MAX = 1.0
"""Πt,max [-] of (81): 1 for a naturally aspirated engine."""

MASS_INTERCEPT_KG = 80.30
"""Constant term of the engine mass fit (84) [kg]."""
MASS_PER_M3_KG = 28.69e3
"""Slope of the engine mass fit (84) [kg per m³ of total displacement]."""

CYLINDER_TABLE_EDGES_CC = (800.0, 1200.0, 1400.0, 2200.0, 2600.0, 3800.0, 4600.0, 5200.0, 6500.0)
"""Upper (open) edges of the T10 displacement bins [cc]; first bin starts at 500 cc."""
CYLINDER_TABLE_COUNTS = (1, 2, 3, 4, 5, 6, 8, 10, 12, 16)
"""ncyl of each T10 bin; the last bin [6.5, 8.2] l is closed."""

PR_LAMINAR = 0.995
"""Pressure ratio above which the valve flow (165) is linearised to zero at equal pressures.

The nozzle law (165) has an infinite slope dṁ/dp at pnt = pi (ṁ ∝ √(1 − pnt/pi)), which
makes any time-stepping scheme chatter around pressure equilibrium. As in orifice models
of system-simulation tools (e.g. the 'laminar flow pressure ratio' of Simscape's gas
orifices, default 0.999) the flow is taken linear in the pressure difference for
pnt/pi > 0.995, i.e. below a 0.5 % pressure difference, and equal to (165) elsewhere. The
trapped mass changes by less than 0.1 % when the band is narrowed to 0.999.
"""

CRANK_STEP_GAS_EXCHANGE_DEG = 2.0
"""Crank-angle step of the gas-exchange integration (linearly implicit Euler)."""
CRANK_STEP_BLOWDOWN_DEG = 1.0
"""Crank-angle step of the gas exchange from exhaust opening to 20° after BDC (blow-down)."""
CRANK_STEP_CLOSED_DEG = 8.0
"""Crank-angle step of the compression/expansion integration (classical RK4)."""
CRANK_STEP_COMBUSTION_DEG = 2.0
"""Crank-angle step of RK4 from ignition to the end of combustion at maximum speed."""
CYCLE_TOLERANCE = 1e-3
"""Relative change of the trapped mass and absolute change of the residual fraction between
two cycles below which the residual-gas state counts as converged."""
MAX_CYCLES = 12
"""Upper bound on the number of engine cycles iterated for the residual gas."""


# ================================================================================= design


@dataclass(frozen=True)
class ICEDesign:
    """Design of the spark-ignition engine (§11.6 black box); defaults are the T8 engine.

    Validation windows (crank angles in the App. B convention, 0° = firing TDC):

    * ``displacement_cc`` in [500, 8200] cc, the range of T10.
    * ``ignition_deg`` θs in [−45, 20]°: spark advance of SI engines reaches about 45°
      before TDC; earlier, a 2 ms burn is over long before TDC at low speed (ηti < 0 and
      torque falling with throttle). Combustion must also end before the exhaust opens at
      ``max_rpm`` (checked).
    * ``exhaust_open_deg`` θe,o in [90, 220]° (90° before to 40° after BDC).
    * ``exhaust_close_deg`` θe,c and ``intake_open_deg`` θi,o in [300, 420]° (within 60° of
      the gas-exchange TDC, so valve overlap or a closed-valve gap up to 120° is allowed).
    * ``intake_close_deg`` θi,c in [480, 640]° (60° before to 100° after BDC, late closing
      as in Miller/Atkinson timings). These windows keep the events ordered
      θe,o < θe,c, θi,o < θi,c, θe,o < θi,o and θi,c < ignition.
    * ``compression_ratio`` τ in [6, 16]: the range of spark-ignition engines; ``rod_ratio``
      β in [2.5, 5] (β > 1 for the slider-crank (77)); ``stroke_to_bore`` C/B in [0.5, 1.5];
      ``combustion_time_s`` tb in [0.5, 10] ms; ``idle_rpm`` in [400, 2000] and ``max_rpm``
      in [3000, 10000] rpm.
    * ``cylinders``: 0 (the default) takes ncyl from T10 as the data conditioner does;
      1-16 forces the count.

    Note: T8 lists 4 cylinders for 2513 cc, but T10 gives 5 for [2.2, 2.6[ l. The thesis's
    own T8 results (0.0477 g per cylinder) are for 4 cylinders, so the T8 engine is
    ``ICEDesign(cylinders=4)`` (``T8_ENGINE``); ``ICEDesign()`` follows T10.
    """

    displacement_cc: float = 2513.27
    """Vcc,tot [cc]: total displacement of all cylinders (T8: 4 x 628.3 cc)."""
    ignition_deg: float = -15.0
    """θs [°]: spark timing, crank angle of the start of combustion (192)."""
    intake_open_deg: float = 360.0
    """θi,o [°]: intake valve opening (173)."""
    intake_close_deg: float = 540.0
    """θi,c [°]: intake valve closing (173), (186)."""
    exhaust_open_deg: float = 140.0
    """θe,o [°]: exhaust valve opening (173)."""
    exhaust_close_deg: float = 360.0
    """θe,c [°]: exhaust valve closing (173)."""
    compression_ratio: float = 11.0
    """τ = VBDC/VTDC [-] (77)."""
    rod_ratio: float = 3.0
    """β [-]: connecting-rod length over crank radius (77)."""
    stroke_to_bore: float = 0.8
    """C/B [-]: stroke over bore (§11.2)."""
    combustion_time_s: float = 0.002
    """tb [s]: duration of combustion, constant at all speeds (193)."""
    idle_rpm: float = 1000.0
    """ωt,idle [rpm]: lowest running speed, first node of the maps."""
    max_rpm: float = 6000.0
    """ωt,max [rpm]: highest speed (50), last node of the maps."""
    cylinders: int = 0
    """ncyl [-]: 0 = from the displacement by T10; 1-16 forces the count (T8 has 4)."""

    def __post_init__(self) -> None:
        require_range("ice.displacement_cc", self.displacement_cc, 500.0, 8200.0, unit="cc")
        require_range("ice.ignition_deg", self.ignition_deg, -45.0, 20.0, unit="deg")
        require_range("ice.exhaust_open_deg", self.exhaust_open_deg, 90.0, 220.0, unit="deg")
        require_range("ice.exhaust_close_deg", self.exhaust_close_deg, 300.0, 420.0, unit="deg")
        require_range("ice.intake_open_deg", self.intake_open_deg, 300.0, 420.0, unit="deg")
        require_range("ice.intake_close_deg", self.intake_close_deg, 480.0, 640.0, unit="deg")
        require_range("ice.compression_ratio", self.compression_ratio, 6.0, 16.0)
        require_range("ice.rod_ratio", self.rod_ratio, 2.5, 5.0)
        require_range("ice.stroke_to_bore", self.stroke_to_bore, 0.5, 1.5)
        require_range("ice.combustion_time_s", self.combustion_time_s, 5e-4, 1e-2, unit="s")
        require_range("ice.idle_rpm", self.idle_rpm, 400.0, 2000.0, unit="rpm")
        require_range("ice.max_rpm", self.max_rpm, 3000.0, 10000.0, unit="rpm")
        require_int("ice.cylinders", self.cylinders, 0, 16)
        end_deg = self.ignition_deg + self.combustion_duration_deg(self.max_speed_rad_s)
        if end_deg >= self.exhaust_open_deg:
            raise ValueError(
                f"ice.ignition_deg={self.ignition_deg!r} with ice.combustion_time_s="
                f"{self.combustion_time_s!r} burns until {end_deg:.1f} deg at ice.max_rpm="
                f"{self.max_rpm!r}, after ice.exhaust_open_deg={self.exhaust_open_deg!r}; "
                "combustion must end before the exhaust valve opens"
            )

    # ------------------------------------------------------------------ derived values
    @property
    def n_cylinders(self) -> int:
        """Return ncyl: ``cylinders`` if set, else T10 on the displacement (half-open bins)."""
        if self.cylinders:
            return int(self.cylinders)
        i = int(np.searchsorted(CYLINDER_TABLE_EDGES_CC, self.displacement_cc, side="right"))
        return CYLINDER_TABLE_COUNTS[i]

    @property
    def total_displacement_m3(self) -> float:
        """Return Vcc,tot [m³]."""
        return self.displacement_cc * 1e-6

    @property
    def cylinder_volume_m3(self) -> float:
        """Return Vcc [m³]: swept volume of one cylinder (73)."""
        return self.total_displacement_m3 / self.n_cylinders

    @property
    def bore_m(self) -> float:
        """Return B [m] from Vcc = π(B/2)²C (73) with C = (C/B)·B."""
        return (4.0 * self.cylinder_volume_m3 / (math.pi * self.stroke_to_bore)) ** (1.0 / 3.0)

    @property
    def stroke_m(self) -> float:
        """Return C [m] = (C/B)·B."""
        return self.stroke_to_bore * self.bore_m

    @property
    def clearance_volume_m3(self) -> float:
        """Return VTDC [m³] = Vcc/(τ − 1)."""
        return self.cylinder_volume_m3 / (self.compression_ratio - 1.0)

    @property
    def bdc_volume_m3(self) -> float:
        """Return VBDC [m³] = τ·VTDC = Vcc·τ/(τ − 1)."""
        return self.compression_ratio * self.clearance_volume_m3

    @property
    def mass_kg(self) -> float:
        """Return mice [kg] = 80.30 + Vcc,tot[m³]·28.69e3 (84)."""
        return MASS_INTERCEPT_KG + self.total_displacement_m3 * MASS_PER_M3_KG

    @property
    def idle_speed_rad_s(self) -> float:
        """Return the idle speed [rad/s]."""
        return self.idle_rpm * RPM_TO_RAD_S

    @property
    def max_speed_rad_s(self) -> float:
        """Return the maximum speed [rad/s] (50)."""
        return self.max_rpm * RPM_TO_RAD_S

    def combustion_duration_deg(self, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return θb [°] = ωt·tb·180/π (193), the crank angle swept during combustion."""
        return np.asarray(speed_rad_s, dtype=float) * self.combustion_time_s * (180.0 / math.pi)

    def build(self, n_throttle: int = 21, n_speed: int = 27) -> ICE:
        """Return the runtime :class:`ICE`, its maps computed once and cached per design.

        Args:
            n_throttle: nodes of the throttle axis kt in [0, 1].
            n_speed: nodes of the speed axis from ``idle_rpm`` to ``max_rpm``.
        """
        require_int("ice.build.n_throttle", n_throttle, 2, 401)
        require_int("ice.build.n_speed", n_speed, 2, 401)
        return _build_engine(self, int(n_throttle), int(n_speed))


T8_ENGINE = ICEDesign(cylinders=4)
"""The example engine of T8: 4 cylinders, B = 10 cm, C = 8 cm, 2513 cc, θs = −15°."""


# ======================================================================= geometry (App. B)


def cylinder_volume_m3(design: ICEDesign, crank_deg: ArrayLike) -> np.ndarray:
    """Return Vc(θ) [m³], the cylinder volume of the slider-crank (77)/(181)."""
    th = np.radians(np.asarray(crank_deg, dtype=float))
    b = design.rod_ratio
    s = np.sin(th)
    # (181) Vc = Vcc/2·(1 − cos θ + β − √(β² − sin²θ) + 2/(τ − 1))
    return 0.5 * design.cylinder_volume_m3 * (
        1.0 - np.cos(th) + b - np.sqrt(b * b - s * s) + 2.0 / (design.compression_ratio - 1.0)
    )


def cylinder_volume_rate_m3_rad(design: ICEDesign, crank_deg: ArrayLike) -> np.ndarray:
    """Return dVc/dθ [m³/rad], the derivative of (181) with respect to the crank angle."""
    th = np.radians(np.asarray(crank_deg, dtype=float))
    b = design.rod_ratio
    s = np.sin(th)
    return 0.5 * design.cylinder_volume_m3 * (s + s * np.cos(th) / np.sqrt(b * b - s * s))


@dataclass(frozen=True)
class ValveGeometry:
    """Geometry of one valve from T29 (typical 4-valve proportions), all in metres.

    ``head_diameter_m`` is Dv (0.36·B intake, 0.30·B exhaust); the rest follows T29:
    seat diameter D = Dv/1.1, port Dp = D, stem Ds = 0.22·D, seat width
    w = 0.05·D/cos ς, mean seat diameter Dm = Dv − w, maximum lift lmax = 0.12·B.
    """

    head_diameter_m: float
    """Dv [m]: valve head diameter (T29)."""
    max_lift_m: float
    """lmax [m]: maximum valve lift (T29)."""

    def __post_init__(self) -> None:
        require_range("ice.valve.head_diameter_m", self.head_diameter_m, 0.0, None,
                      low_open=True, unit="m")
        require_range("ice.valve.max_lift_m", self.max_lift_m, 0.0, None, low_open=True, unit="m")

    @property
    def seat_diameter_m(self) -> float:
        """Return D = Dv/1.1 [m] (T29)."""
        return self.head_diameter_m / 1.1

    @property
    def port_diameter_m(self) -> float:
        """Return Dp ≈ D [m] (T29)."""
        return self.seat_diameter_m

    @property
    def stem_diameter_m(self) -> float:
        """Return Ds = 0.22·D [m] (T29)."""
        return 0.22 * self.seat_diameter_m

    @property
    def seat_width_m(self) -> float:
        """Return w = 0.05·D/cos ς [m] (T29)."""
        return 0.05 * self.seat_diameter_m / math.cos(SEAT_ANGLE_RAD)

    @property
    def mean_seat_diameter_m(self) -> float:
        """Return Dm = Dv − w [m] (T29)."""
        return self.head_diameter_m - self.seat_width_m

    def flow_area_m2(self, lift_m: ArrayLike) -> np.ndarray:
        """Return the minimal flow section Ant(l) [m²] of one valve, (170)-(172)."""
        lift = np.maximum(np.asarray(lift_m, dtype=float), 0.0)
        c, s = math.cos(SEAT_ANGLE_RAD), math.sin(SEAT_ANGLE_RAD)
        w, dv, dm = self.seat_width_m, self.head_diameter_m, self.mean_seat_diameter_m
        dp, ds = self.port_diameter_m, self.stem_diameter_m
        l1 = w / (s * c)
        l2 = w * math.tan(SEAT_ANGLE_RAD) + math.sqrt(((dp**2 - ds**2) / (4.0 * dm)) ** 2 - w**2)
        # (170) small lift: the section is the seat cone
        a_seat = math.pi * lift * c * (dv - 2.0 * w + 0.5 * lift * math.sin(2.0 * SEAT_ANGLE_RAD))
        # (171) intermediate lift: lateral section between valve and seat
        a_side = math.pi * dm * np.sqrt((lift - w * math.tan(SEAT_ANGLE_RAD)) ** 2 + w**2)
        # (172) high lift: the port minus the stem
        a_port = 0.25 * math.pi * (dp**2 - ds**2)
        return np.where(lift < l1, a_seat, np.where(lift < l2, a_side, a_port))


def intake_valve(design: ICEDesign) -> ValveGeometry:
    """Return the intake valve of T29: Dv,i = 0.36·B, lmax = 0.12·B."""
    return ValveGeometry(0.36 * design.bore_m, 0.12 * design.bore_m)


def exhaust_valve(design: ICEDesign) -> ValveGeometry:
    """Return the exhaust valve of T29: Dv,e = 0.30·B, lmax = 0.12·B."""
    return ValveGeometry(0.30 * design.bore_m, 0.12 * design.bore_m)


def valve_lift_m(
    crank_deg: ArrayLike, open_deg: float, close_deg: float, max_lift_m: float
) -> np.ndarray:
    """Return the valve lift l(θ) [m]: lmax·sin(π(θ − θo)/(θc − θo)) while open, else 0.

    (173) prints the sine without lmax (a dimensionless 'lift' of at most 1 m); the sine
    is the shape of the cam law and lmax (T29) its amplitude.
    """
    th = np.asarray(crank_deg, dtype=float)
    x = (th - open_deg) / (close_deg - open_deg)
    inside = (x > 0.0) & (x < 1.0)
    return np.where(inside, max_lift_m * np.sin(math.pi * np.clip(x, 0.0, 1.0)), 0.0)  # (173)


def intake_pressure_Pa(throttle: ArrayLike) -> np.ndarray:
    """Return pin [Pa] = (0.2 + 0.8·kt)(p0 − Δpin), the admission law (164); kt clipped to [0, 1]."""
    kt = np.clip(np.asarray(throttle, dtype=float), 0.0, 1.0)
    return (0.2 + 0.8 * kt) * (P0_PA - INTAKE_LOSS_PA)  # (164)


def friction_mean_pressure_Pa(design: ICEDesign, speed_rad_s: ArrayLike) -> np.ndarray:
    """Return pmf [Pa], the ETH friction model (81) with the SI values of T9.

    pmf = kf,1(Top)·(kf,2 + kf,3·C²·ωt²)·Πt,max·√(kf,4/B), walls at operating temperature
    (kf,1 = 1.44e5 Pa) and Πt,max = 1 (naturally aspirated).
    """
    w = np.asarray(speed_rad_s, dtype=float)
    c = design.stroke_m
    return (  # (81)
        FRICTION_KF1_PA
        * (FRICTION_KF2 + FRICTION_KF3_S2_M2 * c * c * w * w)
        * BOOST_RATIO_MAX
        * math.sqrt(FRICTION_KF4_M / design.bore_m)
    )


def nozzle_flow_function(
    pressure_ratio: ArrayLike, gamma: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Return ψ and dψ/dr of the isentropic nozzle law (165), ṁ = ρi·ci·A*·ψ(r), r = pnt/pi.

    ψ(r) = √(2/(γ − 1)·(r^(2/γ) − r^((γ+1)/γ))): the flattened (165) prints the second
    exponent as (γ − 1)/γ, which makes the root negative for r < 1; (γ + 1)/γ is the
    isentropic nozzle law. Below the critical ratio r* = (2/(γ + 1))^(γ/(γ − 1)) the throat
    is choked and ψ = ψ(r*) (the thesis does not say; blow-down at exhaust opening is
    choked). Above ``PR_LAMINAR`` ψ is linear in (1 − r), see there.
    """
    r = np.asarray(pressure_ratio, dtype=float)
    g = np.asarray(gamma, dtype=float)
    inv_g = 1.0 / g
    gm1 = g - 1.0
    r_crit = (2.0 / (g + 1.0)) ** (g / gm1)
    x = np.minimum(np.maximum(r, r_crit), PR_LAMINAR)
    a = x**inv_g
    psi_x = np.sqrt((2.0 / gm1) * a * (a - x))  # (165), r^(2/γ) − r^((γ+1)/γ) = a(a − r)
    dpsi_x = a * (2.0 * a * inv_g / x - 1.0 - inv_g) / (gm1 * psi_x)
    lam = r > PR_LAMINAR
    psi = np.where(lam, psi_x * ((1.0 - r) / (1.0 - PR_LAMINAR)), psi_x)
    dpsi = np.where(lam, psi_x * (-1.0 / (1.0 - PR_LAMINAR)), dpsi_x * (r > r_crit))
    return psi, dpsi


# ====================================================================== crank-angle cycle


def _crank_mesh(segments: list[tuple[float, float, float]]) -> np.ndarray:
    """Return crank-angle nodes [°] covering consecutive (start, stop, max step) segments."""
    nodes = [segments[0][0]]
    for a, b, step in segments:
        if b <= a:
            continue
        n = max(1, math.ceil((b - a) / step - 1e-9))
        nodes.extend(np.linspace(a, b, n + 1)[1:].tolist())
    return np.asarray(nodes)


def _split(start: float, stop: float, breaks, step: float) -> list[tuple[float, float, float]]:
    """Return segments of [start, stop] cut at the breaks inside it, all with one step."""
    pts = [start, *sorted(b for b in breaks if start < b < stop), stop]
    return [(a, b, step) for a, b in zip(pts[:-1], pts[1:], strict=True)]


@dataclass(frozen=True)
class _CycleGrid:
    """Crank-angle meshes and everything on them that depends on the design only."""

    closed_deg: np.ndarray  # nodes θi,c .. θe,o + 720
    closed_v: np.ndarray  # (n, 3) volume at step start, middle, end
    closed_dv: np.ndarray  # (n, 3) dV/dθ [m³/rad]
    closed_pumping: np.ndarray  # (n,) step lies in the exhaust or intake stroke
    closed_fired_from: int  # first step at or after ignition
    gx_deg: np.ndarray  # nodes θe,o .. θi,c (gas exchange)
    gx_v: np.ndarray  # (n + 1,) volume at the nodes
    gx_area_in: np.ndarray  # (n,) cd·nvalves·Ant of the intake valves at mid-step [m²]
    gx_area_ex: np.ndarray  # (n,) same for the exhaust valves
    gx_pumping: np.ndarray  # (n,) step lies in the exhaust or intake stroke


def _in_pumping_strokes(mid_deg: np.ndarray) -> np.ndarray:
    """Return True where the crank angle lies in the exhaust or intake stroke (180-540°)."""
    m = np.mod(mid_deg, 720.0)
    return (m >= 180.0) & (m < 540.0)


@functools.lru_cache(maxsize=64)
def _cycle_grid(design: ICEDesign) -> _CycleGrid:
    """Return the crank-angle meshes of one design (cached)."""
    ivc, evo = design.intake_close_deg, design.exhaust_open_deg + 720.0
    ign = design.ignition_deg + 720.0
    burn_end = ign + float(design.combustion_duration_deg(design.max_speed_rad_s))
    strokes = (540.0, 720.0, 900.0)
    segs = (
        _split(ivc, ign, strokes, CRANK_STEP_CLOSED_DEG)
        + _split(ign, burn_end, strokes, CRANK_STEP_COMBUSTION_DEG)
        + _split(burn_end, evo, strokes, CRANK_STEP_CLOSED_DEG)
    )
    closed = _crank_mesh(segs)
    stage = np.stack([closed[:-1], 0.5 * (closed[:-1] + closed[1:]), closed[1:]], axis=1)
    fired_from = int(np.searchsorted(closed, ign - 1e-9))

    gx_breaks = (180.0, 360.0, 540.0, design.exhaust_close_deg, design.intake_open_deg)
    blow_end = max(200.0, design.exhaust_open_deg + 20.0)
    gx = _crank_mesh(
        _split(design.exhaust_open_deg, blow_end, gx_breaks, CRANK_STEP_BLOWDOWN_DEG)
        + _split(blow_end, design.intake_close_deg, gx_breaks, CRANK_STEP_GAS_EXCHANGE_DEG)
    )
    mid = 0.5 * (gx[:-1] + gx[1:])
    iv, ev = intake_valve(design), exhaust_valve(design)
    k = DISCHARGE_COEFF * VALVES_PER_KIND
    a_in = k * iv.flow_area_m2(
        valve_lift_m(mid, design.intake_open_deg, design.intake_close_deg, iv.max_lift_m)
    )
    a_ex = k * ev.flow_area_m2(
        valve_lift_m(mid, design.exhaust_open_deg, design.exhaust_close_deg, ev.max_lift_m)
    )
    return _CycleGrid(
        closed_deg=closed,
        closed_v=cylinder_volume_m3(design, stage),
        closed_dv=cylinder_volume_rate_m3_rad(design, stage),
        closed_pumping=_in_pumping_strokes(stage[:, 1]),
        closed_fired_from=fired_from,
        gx_deg=gx,
        gx_v=cylinder_volume_m3(design, gx),
        gx_area_in=a_in,
        gx_area_ex=a_ex,
        gx_pumping=_in_pumping_strokes(mid),
    )


def _mix_properties(fc: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return cp,c, cv,c and γc of the cylinder mix with smoke fraction fc, (182)(183)."""
    f = np.clip(fc, 0.0, 1.0)
    cp = CP_MIX_J_KGK + f * (CP_SMOKE_J_KGK - CP_MIX_J_KGK)  # (182)
    cv = CV_MIX_J_KGK + f * (CV_SMOKE_J_KGK - CV_MIX_J_KGK)  # (182)
    return cp, cv, cp / cv  # (183)


@dataclass(frozen=True)
class CycleResult:
    """Return value of :func:`simulate_cycle`: per-cylinder quantities of the converged cycle.

    Every array has the broadcast shape of the throttle and speed inputs.
    """

    trapped_mass_kg: np.ndarray
    """mc(θi,c) [kg]: gas trapped at intake closure (fresh mixture + residual smokes)."""
    residual_fraction: np.ndarray
    """fc(θi,c) [-]: smoke (residual gas) fraction of the trapped gas."""
    fresh_mixture_kg: np.ndarray
    """mmix [kg] (186)."""
    fuel_per_cycle_kg: np.ndarray
    """mφ [kg] (187): fuel admitted per cylinder and cycle (burnt only when fired)."""
    heat_release_J: np.ndarray
    """Q = mφ·LHV [J] released by combustion (0 with fuel cut-off)."""
    gross_work_J: np.ndarray
    """Wm [J] (79): ∮p dV over the compression and expansion strokes (540-900°)."""
    pumping_work_J: np.ndarray
    """Wp [J] (76): −∮p dV over the exhaust and intake strokes (180-540°), > 0 is a loss."""
    wall_heat_J: np.ndarray
    """Heat lost to the walls from intake closure to exhaust opening [J] (Woschni)."""
    volumetric_efficiency: np.ndarray
    """r = mmix/(ρ0·Vcc) [-] (161)."""
    peak_pressure_Pa: np.ndarray
    """Highest cylinder pressure of the cycle [Pa]."""
    n_cycles: int
    """Engine cycles iterated until the residual-gas state converged."""
    converged: bool
    """True when the trapped state changed less than ``CYCLE_TOLERANCE`` in the last cycle."""
    trace_deg: np.ndarray | None = None
    """Crank angles [°] of the recorded trace, θi,c .. θi,c + 720 (``record_trace``)."""
    trace_volume_m3: np.ndarray | None = None
    """Cylinder volume [m³] along the trace."""
    trace_pressure_Pa: np.ndarray | None = None
    """Cylinder pressure [Pa] along the trace, shape (n_nodes, *inputs)."""

    @property
    def eta_ti(self) -> np.ndarray:
        """Return ηti = Wm/Q (78); NaN where no fuel burns."""
        q = self.heat_release_J
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(q > 0.0, self.gross_work_J / np.where(q > 0.0, q, 1.0), np.nan)


def simulate_cycle(
    design: ICEDesign,
    throttle: ArrayLike,
    speed_rad_s: ArrayLike,
    *,
    fired: ArrayLike = True,
    wall_heat: bool = True,
    record_trace: bool = False,
) -> CycleResult:
    """Return the converged engine cycle of App. B at each (kt, ωt), vectorised.

    All points advance together through the crank angle; the cycle is repeated until the
    residual-gas state at intake closure changes by less than ``CYCLE_TOLERANCE`` (relative
    trapped mass and absolute residual fraction), at most ``MAX_CYCLES`` times.

    Args:
        design: the engine.
        throttle: kt in [0, 1] (array or scalar), broadcast with ``speed_rad_s``.
        speed_rad_s: ωt [rad/s] (> 0).
        fired: False (or a boolean array) for fuel cut-off: no fuel is burnt.
        wall_heat: False switches the Woschni wall heat transfer off (analytic checks).
        record_trace: also return p(θ) and V(θ) of the last cycle.
    """
    kt, w, fire = np.broadcast_arrays(
        np.asarray(throttle, dtype=float), np.asarray(speed_rad_s, dtype=float),
        np.asarray(fired, dtype=bool),
    )
    shape = kt.shape
    if np.any(~np.isfinite(w)) or np.any(w <= 0.0):
        raise ValueError("simulate_cycle: speed_rad_s must be finite and > 0")
    if np.any(~np.isfinite(kt)):
        raise ValueError("simulate_cycle: throttle must be finite")
    res = _simulate(design, kt.ravel(), w.ravel(), fire.ravel().astype(float), wall_heat,
                    record_trace)
    trace_keys = ("trace_deg", "trace_volume_m3", "trace_pressure_Pa")
    out = {k: (v.reshape(shape) if isinstance(v, np.ndarray) else v)
           for k, v in res.items() if k not in trace_keys}
    if record_trace:
        out["trace_deg"] = res["trace_deg"]
        out["trace_volume_m3"] = res["trace_volume_m3"]
        out["trace_pressure_Pa"] = res["trace_pressure_Pa"].reshape((-1, *shape))
    return CycleResult(**out)


def _initial_trapped_state(design: ICEDesign, pin: np.ndarray):
    """Return a first guess (m, mf, U) at intake closure: ideal filling at pin.

    The residual (burnt gas at pex and Tex in VTDC) expands isentropically to pin and mixes
    at constant pressure with fresh mixture at Tin filling the rest of VBDC.
    """
    g = CP_SMOKE_J_KGK / CV_SMOKE_J_KGK
    t_res = EXHAUST_TEMPERATURE_K * (pin / EXHAUST_PRESSURE_PA) ** ((g - 1.0) / g)
    v_res = np.minimum(design.clearance_volume_m3 * (EXHAUST_PRESSURE_PA / pin) ** (1.0 / g),
                       0.9 * design.bdc_volume_m3)
    m_res = pin * v_res / (R_SMOKE_J_KGK * t_res)
    m_mix = pin * (design.bdc_volume_m3 - v_res) / ((CP_MIX_J_KGK - CV_MIX_J_KGK) * INTAKE_TEMPERATURE_K)
    m = m_res + m_mix
    fc = m_res / m
    cp, cv, _ = _mix_properties(fc)
    t = (m_mix * CP_MIX_J_KGK * INTAKE_TEMPERATURE_K + m_res * CP_SMOKE_J_KGK * t_res) / (m * cp)
    return m, fc * m, m * cv * t


def _simulate(design: ICEDesign, kt, w, fired, wall_heat: bool, record_trace: bool) -> dict:
    """Run cycles until the residual gas converges; flat arrays in, dict of flat arrays out."""
    grid = _cycle_grid(design)
    pin = intake_pressure_Pa(kt)
    m, mf, u = _initial_trapped_state(design, pin)
    converged = False
    for n_done in range(1, MAX_CYCLES + 1):
        cyc = _one_cycle(design, grid, pin, w, fired, m, mf, u, wall_heat, record_trace)
        m_new, mf_new, u_new = cyc["state"]
        dm = np.max(np.abs(m_new - m) / m)
        dfc = np.max(np.abs(mf_new / m_new - mf / m))
        converged = bool(dm < CYCLE_TOLERANCE and dfc < CYCLE_TOLERANCE)
        if converged or n_done == MAX_CYCLES:
            break  # the results are those of the cycle that burnt the state (m, mf, u)
        m, mf, u = m_new, mf_new, u_new
    fc = mf / m
    m_mix = (1.0 - fc) * m  # (186)
    m_fuel = m_mix / (1.0 + STOICH_AIR_FUEL / RICHNESS)  # (187)
    out = dict(
        trapped_mass_kg=m,
        residual_fraction=fc,
        fresh_mixture_kg=m_mix,
        fuel_per_cycle_kg=m_fuel,
        heat_release_J=cyc["heat_J"],
        gross_work_J=cyc["gross_J"],
        pumping_work_J=cyc["pumping_J"],
        wall_heat_J=cyc["wall_J"],
        volumetric_efficiency=m_mix / (RHO0_KG_M3 * design.cylinder_volume_m3),  # (161)
        peak_pressure_Pa=cyc["p_max"],
        n_cycles=n_done,
        converged=converged,
    )
    if record_trace:
        out["trace_deg"] = np.concatenate([grid.closed_deg, grid.gx_deg[1:] + 720.0])
        out["trace_volume_m3"] = np.concatenate([grid.closed_v[:, 0], grid.closed_v[-1:, 2],
                                                 grid.gx_v[1:]])
        out["trace_pressure_Pa"] = np.stack(cyc["trace"])
    return out


def _valve_flows(p_c, valves, gas):
    """Return [(q, dq/dp, H, f)] of the open valves at cylinder pressure ``p_c`` (165)-(179).

    ``valves`` holds (A*, pman, A*·ρi·ci of the manifold, γman, Hman, fman) per open valve;
    ``gas`` the frozen cylinder state (γc, √(γc/(Rc·Tc)), Hc, fc). q > 0 flows into the
    cylinder, H is its enthalpy and f its smoke fraction (upwind).
    """
    g, coef_cyl, h_cyl, fc = gas
    out = []
    for area, p_man, k_fwd, g_man, h_man, f_man in valves:
        inflow = p_man >= p_c  # (176)/(179) forward into the cylinder, else reflow (177)/(178)
        ratio = np.where(inflow, p_c / p_man, p_man / p_c)  # pnt/pi
        psi, dpsi = nozzle_flow_function(ratio, np.where(inflow, g_man, g))
        k_rev = area * coef_cyl * p_c  # A*·ρc·cc of the cylinder gas
        q = np.where(inflow, k_fwd * psi, -k_rev * psi)  # (165)
        dq = np.where(inflow, k_fwd * dpsi / p_man, -(k_rev / p_c) * (psi - ratio * dpsi))
        out.append((q, dq, np.where(inflow, h_man, h_cyl), np.where(inflow, f_man, fc)))
    return out


def _exact_step(a_coef, b_coef, h_over_w, valves, gas, p_old, f_old, p_tan):
    """Return p solving a·p = b + dt·Σ H_j(p)·q_j(p) with the full nozzle law (165).

    The residual F(p) = a·p − b − dt·Σ H·q is continuous and increasing in p (every flow
    falls as the cylinder pressure rises; enthalpy upwinded), so its root is unique. The
    bracket starts from the old pressure (F known) and the manifold pressures, then
    Newton steps are kept inside the bracket (bisection otherwise).
    """
    lo = np.where(f_old < 0.0, p_old, 1.0)  # F(0+) < 0: the inflow is at its choked maximum
    hi = np.where(f_old >= 0.0, p_old, np.inf)
    f_lo = np.where(f_old < 0.0, f_old, -np.inf)
    f_hi = np.where(f_old >= 0.0, f_old, np.inf)

    def resid(pc):
        r, dr = a_coef * pc - b_coef, a_coef
        for q, dq, hq, _ in _valve_flows(pc, valves, gas):
            r = r - h_over_w * hq * q
            dr = dr - h_over_w * hq * dq
        return r, dr

    def tighten(x, fx):
        nonlocal lo, hi, f_lo, f_hi
        neg = fx < 0.0
        up = neg & (x > lo)
        dn = ~neg & (x < hi)
        lo, f_lo = np.where(up, x, lo), np.where(up, fx, f_lo)
        hi, f_hi = np.where(dn, x, hi), np.where(dn, fx, f_hi)

    for _, p_man, *_rest in valves:  # the manifold pressures bound the reversal
        pm_ = np.broadcast_to(p_man, np.shape(p_old))
        tighten(pm_, resid(pm_)[0])
    x = np.clip(p_tan, lo, np.where(np.isfinite(hi), hi, 4.0 * np.maximum(p_tan, lo)))
    for _ in range(60):
        fx, dfx = resid(x)
        tighten(x, fx)
        if np.all((np.abs(fx) <= 1e-9 * np.abs(a_coef * x)) | (hi - lo <= 1e-9 * lo)):
            break
        newton = x - fx / dfx
        top = np.where(np.isfinite(hi), hi, 4.0 * np.maximum(x, lo))
        inside = np.isfinite(newton) & (newton > lo) & (newton < top)
        x = np.where(inside, newton, 0.5 * (lo + top))
    return x


def _laminar_slope(gamma) -> np.ndarray:
    """Return dψ/dr = −ψ(PR_LAMINAR)/(1 − PR_LAMINAR) < 0 of the laminar band of (165)."""
    a = PR_LAMINAR ** (1.0 / np.asarray(gamma, dtype=float))
    return -np.sqrt(2.0 / (gamma - 1.0) * a * (a - PR_LAMINAR)) / (1.0 - PR_LAMINAR)


def _piecewise_root(a_coef, b_coef, h_over_w, lines):
    """Return (p, [(q, H, f)], far) solving a·p = b + dt·Σ H_j·q_j(p), q_j piecewise linear.

    ``lines`` holds per valve (pman, inflow, own=(c0, c1, H, f), far=(c0, c1, H, f)):
    q = c0 + c1·p on the present side of pman and on the far (reversed) side. F(p) =
    a·p − b − dt·Σ H·q increases with p, so one side combination is consistent; all are
    tried (the own sides first). ``far`` marks roots beyond the laminar band of a reversed
    side, where the linear model is no longer the nozzle law, and points where no side
    combination is consistent; the caller solves those with the full law.
    """
    shape = np.shape(a_coef)
    n = len(lines)
    p_new = np.full(shape, np.nan)
    flows = [[np.zeros(shape), np.zeros(shape), np.zeros(shape)] for _ in range(n)]
    far = np.zeros(shape, dtype=bool)
    for combo in range(2**n):
        use = [(combo >> j) & 1 == 1 for j in range(n)]
        lhs, rhs = a_coef, b_coef
        for (_, _, own, rev_line), rev in zip(lines, use, strict=True):
            c0, c1, hq, _ = rev_line if rev else own
            lhs = lhs - h_over_w * hq * c1
            rhs = rhs + h_over_w * hq * c0
        pc = rhs / lhs
        ok = np.isnan(p_new)
        beyond = np.zeros(shape, dtype=bool)
        for (p_man, inflow, _, _), rev in zip(lines, use, strict=True):
            own_side = np.where(inflow, pc <= p_man, pc >= p_man)
            ok &= ~own_side if rev else own_side
            if rev:
                beyond |= np.where(inflow, pc * PR_LAMINAR > p_man, pc < PR_LAMINAR * p_man)
        if combo == 0:
            first = pc
        p_new = np.where(ok, pc, p_new)
        far |= ok & beyond
        for j, ((_, _, own, rev_line), rev) in enumerate(zip(lines, use, strict=True)):
            c0, c1, hq, fq = rev_line if rev else own
            for k, val in enumerate((c0 + c1 * pc, hq, fq)):
                flows[j][k] = np.where(ok, val, flows[j][k])
        if not np.any(np.isnan(p_new)):
            break
    unsolved = np.isnan(p_new)  # no consistent side: leave those to the exact solver
    if np.any(unsolved):
        p_new = np.where(unsolved, first, p_new)
        far |= unsolved
    return p_new, [tuple(f) for f in flows], far


def _one_cycle(design, grid: _CycleGrid, pin, w, fired, m, mf, u, wall_heat, record_trace):
    """Return one cycle from intake closure to the next: work, heat and the new trapped state.

    Compression, combustion and expansion (intake closure to exhaust opening) by RK4 on the
    pressure equation (190) in dimensional form; the gas exchange (exhaust opening to intake
    closure) by a linearly implicit Euler step of the mass and energy balances (174)-(185).
    """
    trace: list[np.ndarray] = []
    # ---------------------------------------------------------------- closed phase
    fc = mf / m
    cp, cv, g = _mix_properties(fc)
    r_gas = cp - cv  # (183)
    v_ivc = grid.closed_v[0, 0]
    p = (g - 1.0) * u / v_ivc
    t_ivc = p * v_ivc / (m * r_gas)
    m_fuel = (1.0 - fc) * m / (1.0 + STOICH_AIR_FUEL / RICHNESS)  # (186)(187)
    q_total = fired * m_fuel * GASOLINE_LHV_J_KG  # Q = mφ·LHV
    inv_mr = 1.0 / (m * r_gas)  # T = p·V/(m·R)
    bore = design.bore_m
    # Woschni (195): hw = 129.8·p[bar]^0.8·B^−0.2·T^−0.55·w^0.8 with T = p·V/(m·R), so
    # hw·A/ω·(T − Tw) = kq·sv(V)·p^0.25·w^0.8·(p·V/(m·R) − Tw): kq per point, sv per stage.
    k_wos = WOSCHNI_COEFF * 1e-4 * bore**-0.2 if wall_heat else 0.0  # 1e5^−0.8 = 1e-4
    kq = k_wos * inv_mr**-0.55 / w
    sv = grid.closed_v**-0.55 * (2.0 * 0.25 * math.pi * bore**2 + 4.0 * grid.closed_v / bore)
    c1_sp = WOSCHNI_C1 * design.stroke_m * w / math.pi  # C1·u, u = 2·C·n = C·ω/π
    kq_motored = kq * c1_sp**0.8  # C2 = 0: compression and the motored cycle (196)
    # (195) C2·Vcc·Tr/(pr·Vr)·(pc − pm), reference state at intake closure
    k_c2 = fired * WOSCHNI_C2_M_SK * design.cylinder_volume_m3 * t_ivc / (p * v_ivc)
    burn_rad = w * design.combustion_time_s  # θb (193) in rad
    burn_max_deg = float(np.max(burn_rad)) * 180.0 / math.pi
    ign_deg = design.ignition_deg + 720.0
    tw = WALL_TEMPERATURE_K
    q_rate = q_total * 0.5 * math.pi / burn_rad  # Q·π/(2θb) of (192)

    def combustion(theta_deg):
        """Return Q·dχ/dθ [J/rad] (192) at one crank angle, or None outside every burn."""
        x_deg = theta_deg - ign_deg
        if x_deg <= 0.0 or x_deg >= burn_max_deg:
            return None
        x = math.radians(x_deg) / burn_rad
        return np.where(x < 1.0, q_rate * np.sin(math.pi * np.minimum(x, 1.0)), 0.0)

    gross = np.zeros_like(p)
    pump = np.zeros_like(p)
    wall = np.zeros_like(p)
    p_max = p.copy()
    pm = None
    deg = grid.closed_deg
    if record_trace:
        trace.append(p.copy())
    for i in range(deg.size - 1):
        h = math.radians(deg[i + 1] - deg[i])
        vs, dvs, svs = grid.closed_v[i], grid.closed_dv[i], sv[i]
        ths = (deg[i], 0.5 * (deg[i] + deg[i + 1]), deg[i + 1])
        if i >= grid.closed_fired_from and pm is None:
            pm = p.copy()  # (196): the motored pressure leaves p at ignition
        ks, ls, qs, ps = [], [], [], []
        pp, pmp_ = p, pm
        for s, (j, c) in enumerate(((0, 0.0), (1, 0.5), (1, 0.5), (2, 1.0))):
            if s:
                pp = p + c * h * ks[-1]
                if pm is not None:
                    pmp_ = pm + c * h * ls[-1]
            v, dv = vs[j], dvs[j]
            root = np.sqrt(np.sqrt(pp))  # p^0.25
            temp = pp * (v * inv_mr)
            if pm is None:  # compression: (190) without combustion, C2 = 0
                qw = kq_motored * svs[j] * root * (temp - tw)
                ks.append(-g * pp * (dv / v) - (g - 1.0) / v * qw)
            else:
                wspeed = c1_sp + k_c2 * np.maximum(pp - pmp_, 0.0)
                qw = kq * svs[j] * root * wspeed**0.8 * (temp - tw)  # (194)(195)
                qc = combustion(ths[j])
                heat = -qw if qc is None else qc - qw
                ks.append(-g * pp * (dv / v) + (g - 1.0) / v * heat)  # (190)
                qwm = kq_motored * svs[j] * np.sqrt(np.sqrt(pmp_)) * (pmp_ * (v * inv_mr) - tw)
                ls.append(-g * pmp_ * (dv / v) - (g - 1.0) / v * qwm)  # (196)
            qs.append(qw)
            ps.append(pp)
        dw = h / 6.0 * (ps[0] * dvs[0] + 2.0 * (ps[1] + ps[2]) * dvs[1] + ps[3] * dvs[2])
        wall += h / 6.0 * (qs[0] + 2.0 * (qs[1] + qs[2]) + qs[3])
        p = p + h / 6.0 * (ks[0] + 2.0 * (ks[1] + ks[2]) + ks[3])
        if pm is not None:
            pm = pm + h / 6.0 * (ls[0] + 2.0 * (ls[1] + ls[2]) + ls[3])
        if grid.closed_pumping[i]:
            pump -= dw
        else:
            gross += dw
        np.maximum(p_max, p, out=p_max)
        if record_trace:
            trace.append(p.copy())

    # ------------------------------------------------------- exhaust valve opens
    v = grid.closed_v[-1, 2]
    fc = np.where(fired > 0.0, 1.0, fc)  # the burnt charge is all smokes
    mf = fc * m
    cp, cv, g = _mix_properties(fc)
    u = p * v / (g - 1.0)

    # ------------------------------------------------------------- gas exchange
    g_in = CP_MIX_J_KGK / CV_MIX_J_KGK
    r_in = CP_MIX_J_KGK - CV_MIX_J_KGK
    g_ex = CP_SMOKE_J_KGK / CV_SMOKE_J_KGK
    h_in = CP_MIX_J_KGK * INTAKE_TEMPERATURE_K  # Hin = cp,a·Tin (185)
    h_ex = CP_SMOKE_J_KGK * EXHAUST_TEMPERATURE_K  # Hex = cp,f·Tex (185)
    # ρi·ci = pi·√(γ/(R·T)) of the manifolds, the upstream state of forward flow (165)
    k_in_up = pin * math.sqrt(g_in / (r_in * INTAKE_TEMPERATURE_K))
    k_ex_up = EXHAUST_PRESSURE_PA * math.sqrt(g_ex / (R_SMOKE_J_KGK * EXHAUST_TEMPERATURE_K))
    valves = (
        (grid.gx_area_in, pin, k_in_up, g_in, h_in, 0.0),  # (176)(177), fi = 0
        (grid.gx_area_ex, EXHAUST_PRESSURE_PA, k_ex_up, g_ex, h_ex, 1.0),  # (178)(179), fe = 1
    )
    lam_slope = {g_in: float(_laminar_slope(g_in)), g_ex: float(_laminar_slope(g_ex))}
    gdeg = grid.gx_deg
    for i in range(gdeg.size - 1):
        h_over_w = math.radians(gdeg[i + 1] - gdeg[i]) / w  # dt = dθ/ω
        v0, v1 = grid.gx_v[i], grid.gx_v[i + 1]
        dv = v1 - v0
        fc = mf / m
        cp, cv, g = _mix_properties(fc)
        p = (g - 1.0) * u / v0  # (180) with U = m·cv·T
        t_gas = u / (m * cv)
        # Linearly implicit step: the energy balance U_new = U − ½(p + p_new)·ΔV
        # + dt·Σ H_j·q_j(p_new) with U_new = p_new·V_new/(γ − 1) is one equation in p_new,
        # the flows linearised at p. Far from pressure equilibrium the tangent is used; as
        # its step nears the manifold pressure (tangent step λ > ½ of the gap) the slope
        # blends into the chord to (pman, 0), and beyond pman the reversed flow follows the
        # laminar line (upwind H, f). The step is thus continuous in the state, never
        # overshoots equilibrium, and mass and energy use the same flows (exact balance).
        a_coef = v1 / (g - 1.0) + 0.5 * dv
        b_coef = u - 0.5 * p * dv
        open_valves = [(areas[i], p_man, areas[i] * k_up, g_man, h_man, f_man)
                       for areas, p_man, k_up, g_man, h_man, f_man in valves if areas[i] > 0.0]
        if open_valves:
            gas = (g, np.sqrt(g / ((cp - cv) * t_gas)), cp * t_gas, fc)
            flows0 = _valve_flows(p, open_valves, gas)
            lhs, rhs = a_coef, b_coef
            for q, dq, hq, _ in flows0:
                lhs = lhs - h_over_w * hq * dq
                rhs = rhs + h_over_w * hq * (q - dq * p)
            p_tan = rhs / lhs
            # fraction λ of the gap to each manifold pressure that the tangent step covers
            lams = []
            for (_, p_man, *_r) in open_valves:
                gap = p_man - p
                safe = np.where(gap == 0.0, 1.0, gap)
                lams.append((gap, safe, (p_tan - p) / safe))
            if len(open_valves) == 1 and not np.any(lams[0][2] > 0.5):
                q, dq, hq, fq = flows0[0]
                p_new, flows, far = p_tan, [(q + dq * (p_tan - p), hq, fq)], None
            else:
                lam_cyl = _laminar_slope(g)
                lines = []
                for (q, dq, hq, fq), (area, p_man, k_fwd, g_man, h_man, f_man), (
                        gap, safe, lam) in zip(flows0, open_valves, lams, strict=True):
                    inflow = p_man >= p
                    lam = np.where(np.abs(gap) > 1e-12 * p_man, lam, 0.0)  # at pman: laminar
                    blend = np.minimum(np.maximum(2.0 * lam - 1.0, 0.0), 1.0)
                    slope = dq + blend * (-q / safe - dq)  # tangent → chord through (pman, 0)
                    s_fwd = k_fwd * lam_slope[g_man] / p_man  # laminar inflow slope (< 0)
                    s_rev = area * gas[1] * lam_cyl * p_man  # laminar outflow slope (< 0)
                    s_far = np.where(inflow, s_rev, s_fwd)
                    lines.append((p_man, inflow, (q - slope * p, slope, hq, fq),
                                  (-s_far * p_man, s_far, np.where(inflow, gas[2], h_man),
                                   np.where(inflow, fc, f_man))))
                p_new, flows, far = _piecewise_root(a_coef, b_coef, h_over_w, lines)
            if far is not None and np.any(far):  # reversed beyond the laminar band
                idx = np.nonzero(far)[0]
                sub = [(ar, pm_ if np.ndim(pm_) == 0 else pm_[idx],
                        kf if np.ndim(kf) == 0 else kf[idx], gm, hm, fm)
                       for ar, pm_, kf, gm, hm, fm in open_valves]
                gsub = tuple(x if np.ndim(x) == 0 else x[idx] for x in gas)
                f_old = a_coef * p - b_coef
                for q, _, hq, _ in flows0:
                    f_old = f_old - h_over_w * hq * q
                p_x = _exact_step(a_coef[idx], b_coef[idx], h_over_w[idx], sub, gsub, p[idx],
                                  f_old[idx], p_new[idx])
                p_new = p_new.copy()
                p_new[idx] = p_x
                flows = [(qa.copy(), ha.copy(), fa.copy()) for qa, ha, fa in flows]
                for (qa, ha, fa), (qx, _, hx, fx) in zip(flows, _valve_flows(p_x, sub, gsub),
                                                         strict=True):
                    qa[idx], ha[idx], fa[idx] = qx, hx, fx
        else:
            p_new, flows = b_coef / a_coef, []
        dw = 0.5 * (p + p_new) * dv
        for q_j, h_j, f_j in flows:
            m = m + h_over_w * q_j  # (174)
            mf = mf + h_over_w * f_j * q_j  # (175)
            u_add = h_over_w * h_j * q_j  # (185) enthalpy carried by the flow
            b_coef = b_coef + u_add
        mf = np.clip(mf, 0.0, m)
        u = b_coef - 0.5 * p_new * dv  # (185) U_new = U − ½(p + p_new)·ΔV + dt·ΣH·q
        if grid.gx_pumping[i]:
            pump -= dw
        else:
            gross += dw
        np.maximum(p_max, p_new, out=p_max)
        if record_trace:
            trace.append(p_new.copy())
    return dict(state=(m, mf, u), heat_J=q_total, gross_J=gross, pumping_J=pump, wall_J=wall,
                p_max=p_max, trace=trace)


# ================================================================================== maps


@dataclass(frozen=True)
class ICEMaps:
    """Engine maps on a (throttle kt, speed ωt) grid, the reduced form of the cycle model.

    2-D arrays have shape (n_kt, n_w): row i is ``throttle[i]``, column j ``speed_rad_s[j]``.
    Mean pressures are per cylinder and cycle; ``pmi = pmi,gross − pmp`` (75),
    ``pme = pmi − pmf`` (80). The ``motoring_*`` curves (n_w,) are for fuel cut-off at kt = 0.
    """

    throttle: np.ndarray
    """kt [-]: throttle axis, 0..1."""
    speed_rad_s: np.ndarray
    """ωt [rad/s]: speed axis, idle..max."""
    torque_Nm: np.ndarray
    """Cice [N·m] (82) of the firing engine."""
    fuel_per_cycle_kg: np.ndarray
    """mφ [kg] (187): fuel per cylinder and cycle."""
    fuel_rate_kg_s: np.ndarray
    """ṁφ [kg/s] of the whole engine = ncyl·mφ·ωt/(4π)."""
    pmi_Pa: np.ndarray
    """pmi [Pa] (75): indicated mean pressure, net of pumping."""
    pme_Pa: np.ndarray
    """pme [Pa] (80): mean effective pressure."""
    pmp_Pa: np.ndarray
    """pmp [Pa] (76): pumping mean pressure, positive = loss."""
    pmf_Pa: np.ndarray
    """pmf [Pa] (81): friction mean pressure."""
    eta_ti: np.ndarray
    """ηti [-] (78): gross indicated (internal thermodynamic) efficiency."""
    bsfc_g_kWh: np.ndarray
    """BSFC [g/kWh] (83); NaN where the power is ≤ 0."""
    volumetric_efficiency: np.ndarray
    """r [-] (71): fresh mixture trapped over ρ0·Vcc."""
    wall_heat_per_cycle_J: np.ndarray
    """Heat lost to the cylinder walls per cylinder and cycle [J] (Woschni)."""
    motoring_torque_Nm: np.ndarray
    """Engine-braking torque [N·m] (< 0) at kt = 0 with fuel cut-off, (n_w,)."""
    motoring_pmi_Pa: np.ndarray
    """pmi [Pa] of the unfired cycle at kt = 0 (negative: pumping + wall heat), (n_w,)."""
    motoring_pmp_Pa: np.ndarray
    """pmp [Pa] of the unfired cycle at kt = 0, (n_w,)."""
    n_cycles: int = 0
    """Engine cycles iterated until the residual gas converged."""

    def __post_init__(self) -> None:
        shape = (np.size(self.throttle), np.size(self.speed_rad_s))
        for name in ("torque_Nm", "fuel_per_cycle_kg", "fuel_rate_kg_s", "pmi_Pa", "pme_Pa",
                     "pmp_Pa", "pmf_Pa", "eta_ti", "bsfc_g_kWh", "volumetric_efficiency",
                     "wall_heat_per_cycle_J"):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"ICEMaps.{name} has shape {np.shape(getattr(self, name))}, "
                                 f"expected {shape}")
        for name in ("motoring_torque_Nm", "motoring_pmi_Pa", "motoring_pmp_Pa"):
            if np.shape(getattr(self, name)) != shape[1:]:
                raise ValueError(f"ICEMaps.{name} has shape {np.shape(getattr(self, name))}, "
                                 f"expected {shape[1:]}")


def build_maps(design: ICEDesign, n_throttle: int = 21, n_speed: int = 27) -> ICEMaps:
    """Return the :class:`ICEMaps` of a design: the App. B cycle on the whole grid at once.

    The firing grid and the unfired kt = 0 row (fuel cut-off) run in one vectorised call.
    """
    kt = np.linspace(0.0, 1.0, n_throttle)
    w = np.linspace(design.idle_speed_rad_s, design.max_speed_rad_s, n_speed)
    rows = np.append(kt, 0.0)[:, None]
    fired = np.append(np.ones(n_throttle, dtype=bool), False)[:, None]
    res = simulate_cycle(design, rows, w[None, :], fired=fired)
    vcc = design.cylinder_volume_m3
    n_cyl = design.n_cylinders
    per_cycle_to_torque = n_cyl / (4.0 * math.pi)  # (82): ncyl cylinders fire every 4π rad

    pmp = res.pumping_work_J / vcc  # (76) pmp = Wp/Vcc
    pmi = res.gross_work_J / vcc - pmp  # (75) pmi = ηti·Q/Vcc − pmp
    pmf = np.broadcast_to(friction_mean_pressure_Pa(design, w), pmi.shape)  # (81)
    pme = pmi - pmf  # (80)
    torque = pme * vcc * per_cycle_to_torque  # (82) Cice = Pice/ωt
    fuel = res.fuel_per_cycle_kg
    fuel_rate = fuel * w * per_cycle_to_torque  # ṁφ = ncyl·mφ·ωt/(4π)
    power = torque * w
    with np.errstate(divide="ignore", invalid="ignore"):
        bsfc = np.where(power > 0.0, 3.6e9 * fuel_rate / np.where(power > 0.0, power, 1.0),
                        np.nan)  # (83) in g/kWh
    f = slice(0, n_throttle)
    return ICEMaps(
        throttle=kt,
        speed_rad_s=w,
        torque_Nm=torque[f],
        fuel_per_cycle_kg=fuel[f],
        fuel_rate_kg_s=fuel_rate[f],
        pmi_Pa=pmi[f],
        pme_Pa=pme[f],
        pmp_Pa=pmp[f],
        pmf_Pa=np.array(pmf[f]),
        eta_ti=res.eta_ti[f],
        bsfc_g_kWh=bsfc[f],
        volumetric_efficiency=res.volumetric_efficiency[f],
        wall_heat_per_cycle_J=res.wall_heat_J[f],
        motoring_torque_Nm=torque[-1],
        motoring_pmi_Pa=pmi[-1],
        motoring_pmp_Pa=pmp[-1],
        n_cycles=res.n_cycles,
    )


@functools.lru_cache(maxsize=32)
def _build_engine(design: ICEDesign, n_throttle: int, n_speed: int) -> ICE:
    """Return the runtime engine of a design (cached on the frozen, hashable design)."""
    return ICE(design, build_maps(design, n_throttle, n_speed))


# =============================================================================== runtime


class ICE:
    """Runtime engine: pure, vectorised reads of the :class:`ICEMaps` (bilinear, clamped).

    Inputs broadcast; throttle is clamped to [0, 1] and per-cycle values are held at the
    map edge outside [idle, max] (no extrapolation; rates such as power and fuel flow still
    scale with the actual speed). Whether the engine runs, idles or is declutched is the
    powertrain's decision; ``fuel_rate_kg_s`` is for a firing engine and
    ``motoring_torque_Nm`` for the overrun with fuel cut-off.

    Energy audit: ``power_flows_W`` splits the fuel power exactly into shaft power,
    friction, pumping, wall heat and exhaust loss; ``motoring_power_flows_W`` splits the
    power absorbed in overrun into friction, pumping and the cycle's heat loss.
    """

    def __init__(self, design: ICEDesign, maps: ICEMaps) -> None:
        self.design = design
        self.maps = maps
        kt, w = maps.throttle, maps.speed_rad_s
        self._torque = GridMap2D(kt, w, maps.torque_Nm)
        self._fuel_cycle = GridMap2D(kt, w, maps.fuel_per_cycle_kg)
        self._pmf = GridMap2D(kt, w, maps.pmf_Pa)
        self._pmp = GridMap2D(kt, w, maps.pmp_Pa)
        self._wall = GridMap2D(kt, w, maps.wall_heat_per_cycle_J)
        self._cycle_rate = design.n_cylinders / (4.0 * math.pi)  # cycles of all cylinders per rad
        self._torque_envelope = np.maximum.accumulate(maps.torque_Nm, axis=0)

    # ---------------------------------------------------------------- identity
    @property
    def n_cylinders(self) -> int:
        """Return ncyl."""
        return self.design.n_cylinders

    @property
    def mass_kg(self) -> float:
        """Return mice [kg] (84)."""
        return self.design.mass_kg

    @property
    def idle_speed_rad_s(self) -> float:
        """Return the idle speed [rad/s]."""
        return self.design.idle_speed_rad_s

    @property
    def max_speed_rad_s(self) -> float:
        """Return the maximum speed [rad/s] (50)."""
        return self.design.max_speed_rad_s

    # ---------------------------------------------------------------- torque and fuel
    def full_load_curve(self) -> list[dict[str, float]]:
        """Return the full-load curve on the map's speed grid: ``{rpm, torque_Nm, power_kW}``
        per speed (kt = 1, the map's own nodes, so anyone can check T8's curve)."""
        w = np.asarray(self.maps.speed_rad_s, dtype=float)
        c = np.asarray(self.max_torque_Nm(w), dtype=float)
        return [{"rpm": float(wi / RPM_TO_RAD_S), "torque_Nm": float(ci), "power_kW": float(ci * wi / 1e3)}
                for wi, ci in zip(w, c, strict=True)]

    def max_torque_Nm(self, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the full-load torque Cice,max(ωt) [N·m] (kt = 1)."""
        return self._torque(1.0, speed_rad_s)

    def torque_Nm(self, throttle: ArrayLike, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the firing engine's torque Cice(kt, ωt) [N·m] (82)."""
        return self._torque(throttle, speed_rad_s)

    def fuel_per_cycle_kg(self, throttle: ArrayLike, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return mφ(kt, ωt) [kg], fuel per cylinder and cycle (187)."""
        return self._fuel_cycle(throttle, speed_rad_s)

    def fuel_rate_kg_s(self, throttle: ArrayLike, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the firing engine's fuel mass flow ṁφ = ncyl·mφ·ωt/(4π) [kg/s].

        mφ is interpolated per cycle (held at the map edge outside [idle, max]) and scaled by
        the actual speed, so that fuel power and shaft power (torque·ωt) scale alike
        everywhere (exact energy audit).
        """
        w = np.asarray(speed_rad_s, dtype=float)
        return self._fuel_cycle(throttle, w) * w * self._cycle_rate

    def bsfc_g_kWh(self, throttle: ArrayLike, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the brake specific fuel consumption [g/kWh] (83); NaN where power ≤ 0."""
        w = np.asarray(speed_rad_s, dtype=float)
        power = self.torque_Nm(throttle, w) * w
        fuel = self.fuel_rate_kg_s(throttle, w)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(power > 0.0, 3.6e9 * fuel / np.where(power > 0.0, power, 1.0), np.nan)

    def throttle_for_torque(self, torque_Nm: ArrayLike, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return kt in [0, 1] such that ``torque_Nm(kt, ωt) == torque_Nm`` (clipped at the ends).

        The exact inverse of the bilinear torque map along kt at the given speed (the map is
        monotone in kt for sensible designs, see the tests; otherwise its running maximum
        along kt is inverted): below the kt = 0 torque it returns 0, above full load 1.
        """
        tq, w = np.broadcast_arrays(np.asarray(torque_Nm, dtype=float),
                                    np.asarray(speed_rad_s, dtype=float))
        ws = self.maps.speed_rad_s
        wc = np.clip(w, ws[0], ws[-1])
        j = np.clip(np.searchsorted(ws, wc, side="right") - 1, 0, ws.size - 2)
        ty = (wc - ws[j]) / (ws[j + 1] - ws[j])
        table = self._torque_envelope
        kts = self.maps.throttle
        n = kts.size

        def node(i: np.ndarray) -> np.ndarray:  # torque at kt node i and this speed
            return table[i, j] * (1.0 - ty) + table[i, j + 1] * ty

        # k = the last interior kt node whose torque is <= tq (0 if none): a binary search,
        # valid because the envelope is non-decreasing along kt; it never builds the
        # (n_kt, N) column of every node (6x faster on 1e6 points, same bits)
        k = np.zeros(tq.shape, dtype=np.intp)
        top = np.full(tq.shape, n - 2, dtype=np.intp)
        for _ in range(int(np.ceil(np.log2(n - 1))) + 1):
            mid = (k + top + 1) // 2
            below = node(mid) <= tq
            k = np.where(below, mid, k)
            top = np.where(below, top, mid - 1)
        lo, hi = node(k), node(k + 1)
        frac = np.clip((tq - lo) / (hi - lo), 0.0, 1.0)
        return np.clip(kts[k] + frac * (kts[k + 1] - kts[k]), 0.0, 1.0)

    def map_tables(self) -> dict[str, np.ndarray | float]:
        """Return copies of the map axes and tables the runtime methods interpolate.

        Keys: ``throttle`` (n_kt,) and ``speed_rad_s`` (n_w,) axes; ``torque_Nm`` and
        ``fuel_per_cycle_kg`` (n_kt, n_w) as in :class:`ICEMaps`; ``torque_envelope_Nm``
        (n_kt, n_w), the running maximum along kt that :meth:`throttle_for_torque` inverts;
        ``cycles_per_rad`` (float), ncyl/(4π), the factor of :meth:`fuel_rate_kg_s`. For
        the compiled kernels (``hev_gym.kernels.tables``).
        """
        return {
            "throttle": self._torque.x.copy(),
            "speed_rad_s": self._torque.y.copy(),
            "torque_Nm": self._torque.values.copy(),
            "fuel_per_cycle_kg": self._fuel_cycle.values.copy(),
            "torque_envelope_Nm": self._torque_envelope.copy(),
            "cycles_per_rad": self._cycle_rate,
        }

    def motoring_torque_Nm(self, speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the engine-braking torque [N·m] (< 0) in overrun with fuel cut-off.

        Closed throttle (kt = 0, pin by (164)) and no fuel burnt: the cycle's pumping and
        wall-heat losses plus friction (81). Modern injection cuts the fuel in overrun, so
        this is the drag of a clutched-in engine that the driver is not asking to drive.
        """
        return np.interp(np.asarray(speed_rad_s, dtype=float), self.maps.speed_rad_s,
                         self.maps.motoring_torque_Nm)

    # ---------------------------------------------------------------- energy audit
    def power_flows_W(
        self, throttle: ArrayLike, speed_rad_s: ArrayLike
    ) -> dict[str, np.ndarray]:
        """Return the power flows [W] of the firing engine; ``fuel = shaft + losses`` exactly.

        Keys: ``fuel_W`` (ṁφ·LHV), ``shaft_W`` (Cice·ωt), ``friction_W`` (pmf),
        ``pumping_W`` (pmp), ``wall_heat_W`` (Woschni, closed phase) and ``exhaust_W``: the
        rest of the fuel heat, which is not turned into gross indicated work and leaves
        with the exhaust gas (the remainder, so the balance closes to float precision).
        """
        kt = np.asarray(throttle, dtype=float)
        w = np.asarray(speed_rad_s, dtype=float)
        rate = w * self._cycle_rate  # cycles per second, all cylinders
        vcc = self.design.cylinder_volume_m3
        fuel = self.fuel_rate_kg_s(kt, w) * GASOLINE_LHV_J_KG
        shaft = self.torque_Nm(kt, w) * w
        friction = self._pmf(kt, w) * vcc * rate
        pumping = self._pmp(kt, w) * vcc * rate
        wall = self._wall(kt, w) * rate
        exhaust = fuel - shaft - friction - pumping - wall
        return dict(fuel_W=fuel, shaft_W=shaft, friction_W=friction, pumping_W=pumping,
                    wall_heat_W=wall, exhaust_W=exhaust)

    def motoring_power_flows_W(self, speed_rad_s: ArrayLike) -> dict[str, np.ndarray]:
        """Return the power flows [W] in overrun with fuel cut-off.

        ``shaft_W`` (< 0, power taken from the driveline) = −(``friction_W`` + ``pumping_W``
        + ``cycle_loss_W``), where ``cycle_loss_W`` is the net work lost by the unfired
        compression/expansion (wall heat transfer).
        """
        ws = self.maps.speed_rad_s
        w = np.asarray(speed_rad_s, dtype=float)
        rate = w * self._cycle_rate
        vcc = self.design.cylinder_volume_m3
        shaft = self.motoring_torque_Nm(w) * w
        friction = friction_mean_pressure_Pa(self.design, ws)
        friction = np.interp(w, ws, friction) * vcc * rate
        pumping = np.interp(w, ws, self.maps.motoring_pmp_Pa) * vcc * rate
        cycle_loss = -shaft - friction - pumping
        return dict(shaft_W=shaft, friction_W=friction, pumping_W=pumping,
                    cycle_loss_W=cycle_loss)

    # ---------------------------------------------------------------- report
    def summary(self) -> dict[str, float | int]:
        """Return the headline numbers (SPEC §6 ``info`` keys) in report units.

        Maxima are taken on the map nodes; torque and power on the full-load curve.
        """
        m = self.maps
        rpm = m.speed_rad_s * RAD_S_TO_RPM
        full = m.torque_Nm[-1]
        power = full * m.speed_rad_s
        i_t, i_p = int(np.argmax(full)), int(np.argmax(power))
        return {
            "displacement_cc": float(self.design.displacement_cc),
            "n_cyl": int(self.n_cylinders),
            "max_torque_Nm": float(full[i_t]),
            "max_torque_rpm": float(rpm[i_t]),
            "max_power_kW": float(power[i_p] / 1e3),
            "max_power_rpm": float(rpm[i_p]),
            "max_pmi_bar": float(np.max(m.pmi_Pa) / 1e5),
            "max_pme_bar": float(np.max(m.pme_Pa) / 1e5),
            "max_indicated_efficiency": float(np.nanmax(m.eta_ti)),
            "mass_kg": float(self.mass_kg),
            "max_fuel_per_cylinder_g": float(np.max(m.fuel_per_cycle_kg) * 1e3),
            "pumping_bar_min": float(np.min(m.pmp_Pa) / 1e5),
            "pumping_bar_max": float(np.max(m.pmp_Pa) / 1e5),
        }


__getattr__ = renamed_module_attributes(
    __name__, {"Engine": "ICE", "EngineDesign": "ICEDesign", "EngineMaps": "ICEMaps"}, globals())  # old spelling
