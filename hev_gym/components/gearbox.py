"""Six-speed dual-clutch gearbox between engine and motor shaft — thesis §13, (87)-(90).

The gearbox couples the ICE crankshaft (speed ωt, torque Cice) to the motor shaft
(speed ωsh, torque Csh) through one of six ratios ``ig = ωt/ωsh`` (87). Its mesh
efficiency falls with engine speed (88) and is applied in the direction of the power
flow, so that ``Cice·ωt == Csh·ωsh + loss_W`` holds exactly in both driving and
engine-braking. Its mass follows (89) and its inertia enters the vehicle as an
effective-mass factor (90).

Shift schedule (§13.1). The thesis selects the gear from the (ωsh, kt) and, when braking,
(ωsh, kb) planes of the MathWorks transmission-controller model [23], but its Fig. 56/57
are not in the text. The schedule implemented here is designed from what §13.1 states
(all thresholds are engine speeds ωt = ig·ωsh, so one rule serves every gear):

* up-shift g -> g+1 when the engine speed in gear g exceeds
  ``ω_up(kt) = ωt,min + (ωt,max - ωt,min)·clip((kt - kt,min)/(kt,max - kt,min), 0, 1)``:
  light throttle shifts early at ωt,min, full throttle late at ωt,max;
* down-shift g -> g-1 when the engine speed *in gear g-1* would still be below
  ``(1 - h)·ω_up(kt)``; the "security range" h (``hysteresis``) is the fraction by which
  the shaft speed must fall after an up-shift before the down-shift comes back, so the
  two lines never cross and the box cannot oscillate between two gears at a steady
  state;
* when braking (kb > 0) the down-shift line uses kb instead of kt,
  ``(1 - h)·(ωt,min + (ωt,max - ωt,min)·clip((kb - kb,min)/(kb,max - kb,min), 0, 1))``, so
  harder braking down-shifts earlier (engine braking, ready to accelerate out of the
  turn); no up-shift is scheduled while braking (only the over-speed guard may up-shift);
* multi-gear jumps (kick-down, lift-off) go straight to the gear the lines select;
* guards: never a gear that puts the engine above the 6000 rpm limit (50) when a higher
  gear exists, never one below idle when a lower gear exists; over-speed wins if a ratio
  step is so large that both cannot hold. A scheduled up-shift is refused when it would
  land the engine below ``idle/(1 - h)`` (same security range at the idle guard).

The shift itself lasts ``shift_time_s`` = 0.1 s (dual clutch, §13.1). ``ShiftState``
models it as a linear hand-over between the two clutches: over the shift the effective
ratio ramps from the old to the new ratio, ``i(s) = (1 - s)·i_old + s·i_new``,
s = t/Tshift. The transmitted shaft torque is ``i(s)·η·Cice`` and the engine speed
``i(s)·ωsh``: there is no torque hole (the "continuous torque transmission" of §13.1),
torque and engine speed are continuous, and the energy balance of (88) holds during
the shift. The clutch-slip heat and the engine's inertia are not modelled (the thesis
models neither; the engine is a map without inertia).

Units: SI inside (rad/s, N·m, W); the rpm in the design names are the thesis's own
optimisation parameters ωt,min/ωt,max and are converted once in the runtime object.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.core.checks import require_range
from hev_gym.core.constants import RPM_TO_RAD_S
from hev_gym.kernels.driveline import broadcast_flat
from hev_gym.kernels.powertrain import schedule_gear_many

N_GEARS = 6
"""Number of forward gears of the thesis gearbox (§13)."""

_PROGRESS_TOL = 1e-9
"""A shift whose progress is within this of 1 is complete (float rounding of Σdt)."""


# --------------------------------------------------------------------------- design


@dataclass(frozen=True)
class GearboxDesign:
    """Design of the six-speed gearbox (§13): ratios, shift schedule, efficiency (88).

    ``ratios``, ``min_shift_rpm`` and ``max_shift_rpm`` are the thesis's optimisation
    parameters (dotted names ``gearbox.ratios``, ``gearbox.min_shift_rpm``,
    ``gearbox.max_shift_rpm``).
    """

    ratios: tuple[float, ...] = (3.5, 2.2, 1.7, 1.3, 1.0, 0.8)
    """ig,1..ig,6 [-]: ratios ωt/ωsh (87), exactly six, strictly decreasing, each in (0.3, 6]."""
    min_shift_rpm: float = 2289.0
    """ωt,min [rpm]: engine speed of the up-shift line at light throttle (kt <= kt,min)."""
    max_shift_rpm: float = 3704.0
    """ωt,max [rpm]: engine speed of the up-shift line at heavy throttle (kt >= kt,max)."""
    shift_time_s: float = 0.1
    """Tshift [s]: duration of one dual-clutch shift (§13.1)."""
    throttle_min: float = 0.2
    """kt,min [-]: throttle below which the up-shift line sits at ωt,min."""
    throttle_max: float = 0.9
    """kt,max [-]: throttle above which the up-shift line sits at ωt,max."""
    brake_min: float = 0.1
    """kb,min [-]: braking load below which the braking down-shift line sits at ωt,min."""
    brake_max: float = 0.7
    """kb,max [-]: braking load above which the braking down-shift line sits at ωt,max."""
    hysteresis: float = 0.1
    """h [-]: "security range" between up- and down-shift lines (§13.1), a fraction of the
    up-shift engine speed. 0.1 keeps a 10 % shaft-speed band after every shift; with the
    smallest default ratio step (1.0/0.8 = 1.25) the engine then lands 28 % above the
    down-shift line after an up-shift, and a ±5 % speed ripple (driver, road) never makes
    the box hunt. Automatic-transmission shift maps use bands of this size or larger
    (e.g. the MathWorks example [23])."""
    eta0: float = 0.95
    """ηg,0 [-]: mesh efficiency between two gears at zero speed (88)."""
    eta1_per_rad_s: float = 0.02
    """ηg,1 [-]: speed coefficient of (88). The thesis prints its unit as (rad/s)^-1, but
    (88) divides it by ωg,1 [rad/s] and multiplies by ωt [rad/s], so it is used as a
    dimensionless number (ηg,1/ωg,1 = 5e-5 s/rad); the name keeps the brief's spelling."""
    omega1_rad_s: float = 400.0
    """ωg,1 [rad/s]: reference speed of (88)."""
    idle_rpm: float = 1000.0
    """ICE idle speed [rpm] (§11): the gear guard never leaves the engine below it when a
    lower gear exists. Wire it to the ICE design's idle speed."""
    max_ice_rpm: float = 6000.0
    """ICE speed limit [rpm] (50): the gear guard never exceeds it when a higher gear
    exists. Wire it to the ICE design's limit."""

    def __post_init__(self) -> None:
        try:
            ratios = tuple(float(r) for r in self.ratios)
        except (TypeError, ValueError):
            raise ValueError(
                f"gearbox.ratios={self.ratios!r} must be a sequence of {N_GEARS} numbers"
            ) from None
        if len(ratios) != N_GEARS:
            raise ValueError(
                f"gearbox.ratios={self.ratios!r} must hold exactly {N_GEARS} ratios, "
                f"got {len(ratios)}"
            )
        for j, r in enumerate(ratios, start=1):
            require_range(f"gearbox.ratios[{j}]", r, 0.3, 6.0, low_open=True)
        if any(b >= a for a, b in zip(ratios[:-1], ratios[1:], strict=True)):
            raise ValueError(
                f"gearbox.ratios={self.ratios!r} must be strictly decreasing "
                "(ig,1 > ig,2 > ... > ig,6, §13.5)"
            )
        object.__setattr__(self, "ratios", ratios)
        require_range("gearbox.idle_rpm", self.idle_rpm, 0.0, None, low_open=True, unit="rpm")
        require_range(
            "gearbox.max_ice_rpm",
            self.max_ice_rpm,
            self.idle_rpm,
            None,
            low_open=True,
            unit="rpm",
        )
        require_range(
            "gearbox.min_shift_rpm",
            self.min_shift_rpm,
            self.idle_rpm,
            self.max_ice_rpm,
            unit="rpm",
        )
        require_range(
            "gearbox.max_shift_rpm",
            self.max_shift_rpm,
            self.min_shift_rpm,
            self.max_ice_rpm,
            low_open=True,
            unit="rpm",
        )
        require_range("gearbox.shift_time_s", self.shift_time_s, 0.0, 2.0, low_open=True, unit="s")
        require_range("gearbox.throttle_min", self.throttle_min, 0.0, 1.0, high_open=True)
        require_range(
            "gearbox.throttle_max", self.throttle_max, self.throttle_min, 1.0, low_open=True
        )
        require_range("gearbox.brake_min", self.brake_min, 0.0, 1.0, high_open=True)
        require_range("gearbox.brake_max", self.brake_max, self.brake_min, 1.0, low_open=True)
        require_range(
            "gearbox.hysteresis", self.hysteresis, 0.0, 0.5, low_open=True, high_open=True
        )
        require_range("gearbox.eta0", self.eta0, 0.0, 1.0, low_open=True)
        require_range(
            "gearbox.omega1_rad_s", self.omega1_rad_s, 0.0, None, low_open=True, unit="rad/s"
        )
        # (88) must stay a positive efficiency up to the engine-speed limit (50).
        high = self.eta0 * self.omega1_rad_s / self.max_engine_speed_rad_s
        require_range("gearbox.eta1_per_rad_s", self.eta1_per_rad_s, 0.0, high, high_open=True)

    @property
    def max_engine_speed_rad_s(self) -> float:
        """Return the ICE speed limit (50) [rad/s]."""
        return self.max_ice_rpm * RPM_TO_RAD_S

    def build(self) -> Gearbox:
        """Return the runtime gearbox for this design (cached per design)."""
        return _build_gearbox(self)


@functools.lru_cache(maxsize=64)
def _build_gearbox(design: GearboxDesign) -> Gearbox:
    return Gearbox(design)


# --------------------------------------------------------------------------- runtime


class Gearbox:
    """Runtime gearbox: ratios, efficiency (88), torque/speed transfer, shift schedule.

    All methods are pure and vectorised: gears are integers 1..6 (arrays broadcast with
    the other arguments), speeds in rad/s, torques in N·m, powers in W.
    """

    def __init__(self, design: GearboxDesign) -> None:
        self.design = design
        self.ratios = np.asarray(design.ratios, dtype=float)
        self.n_gears = N_GEARS
        self.idle_speed_rad_s = design.idle_rpm * RPM_TO_RAD_S
        self.max_engine_speed_rad_s = design.max_engine_speed_rad_s
        self.min_shift_speed_rad_s = design.min_shift_rpm * RPM_TO_RAD_S
        self.max_shift_speed_rad_s = design.max_shift_rpm * RPM_TO_RAD_S
        self._eta_slope_s_rad = design.eta1_per_rad_s / design.omega1_rad_s

    # ----------------------------------------------------------------- kinematics (87)

    def ratio(self, gear: ArrayLike) -> np.ndarray:
        """Return ig for ``gear`` (1..6); raises ``ValueError`` for any other gear."""
        return self.ratios[_gear_index(gear, self.n_gears)]

    def engine_speed_rad_s(self, gear: ArrayLike, shaft_speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the engine speed ωt = ig·ωsh [rad/s] (87)."""
        return self.ratio(gear) * np.asarray(shaft_speed_rad_s, dtype=float)

    def shaft_speed_rad_s(self, gear: ArrayLike, engine_speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the motor-shaft speed ωsh = ωt/ig [rad/s] (87)."""
        return np.asarray(engine_speed_rad_s, dtype=float) / self.ratio(gear)

    # ----------------------------------------------------------------- efficiency (88)

    def efficiency(self, engine_speed_rad_s: ArrayLike, shaft_torque_sign: ArrayLike) -> np.ndarray:
        """Return ηgb = (ηg,0 - ηg,1/ωg,1·ωt)^sign(Csh) (88).

        ``shaft_torque_sign`` > 0 (driving: power from the engine to the shaft) gives the
        mesh efficiency itself, < 0 (engine braking: power from the shaft into the engine)
        its inverse, 0 gives 1 (no power flows). The engine speed is taken as |ωt| and
        held at the 6000 rpm limit (50), where (88) is still the value the design check
        guarantees to be positive.
        """
        w = np.minimum(
            np.abs(np.asarray(engine_speed_rad_s, dtype=float)), self.max_engine_speed_rad_s
        )
        base = self.design.eta0 - self._eta_slope_s_rad * w  # (88) mesh efficiency
        return base ** np.sign(np.asarray(shaft_torque_sign, dtype=float))  # (88) ^sign(Csh)

    def shaft_torque_at_ratio_Nm(
        self, gear_ratio: ArrayLike, engine_torque_Nm: ArrayLike, engine_speed_rad_s: ArrayLike
    ) -> np.ndarray:
        """Return Csh = i·ηgb^sign·Cice [N·m] for an arbitrary (e.g. mid-shift) ratio i."""
        c = np.asarray(engine_torque_Nm, dtype=float)
        # (88) sign(Csh) = sign(Cice) since ig > 0
        return np.asarray(gear_ratio, dtype=float) * self.efficiency(engine_speed_rad_s, c) * c

    def shaft_torque_Nm(
        self, gear: ArrayLike, engine_torque_Nm: ArrayLike, engine_speed_rad_s: ArrayLike
    ) -> np.ndarray:
        """Return the motor-shaft torque Csh = ig·ηgb^sign(Csh)·Cice [N·m] (88).

        Driving (Cice > 0): Csh = ig·η·Cice < ig·Cice. Engine braking (Cice < 0):
        Csh = ig·Cice/η, i.e. the shaft must supply the mesh loss as well.
        """
        return self.shaft_torque_at_ratio_Nm(self.ratio(gear), engine_torque_Nm, engine_speed_rad_s)

    def loss_at_ratio_W(
        self, gear_ratio: ArrayLike, engine_torque_Nm: ArrayLike, engine_speed_rad_s: ArrayLike
    ) -> np.ndarray:
        """Return the mesh loss Cice·ωt - Csh·ωsh [W] (>= 0) at an arbitrary ratio."""
        i = np.asarray(gear_ratio, dtype=float)
        c = np.asarray(engine_torque_Nm, dtype=float)
        w = np.asarray(engine_speed_rad_s, dtype=float)
        c_sh = self.shaft_torque_at_ratio_Nm(i, c, w)
        return c * w - c_sh * (w / i)

    def loss_W(
        self, gear: ArrayLike, engine_torque_Nm: ArrayLike, engine_speed_rad_s: ArrayLike
    ) -> np.ndarray:
        """Return the gearbox loss [W]: ``Cice·ωt == Csh·ωsh + loss_W`` exactly.

        ωsh = ωt/ig (87). The loss is >= 0 whenever the engine turns forwards
        (ωt >= 0), in driving and in engine braking alike.
        """
        return self.loss_at_ratio_W(self.ratio(gear), engine_torque_Nm, engine_speed_rad_s)

    # ----------------------------------------------------------------- shift schedule

    def _line_rad_s(self, load: np.ndarray, low: float, high: float) -> np.ndarray:
        """Return ωt,min + (ωt,max - ωt,min)·clip((load - low)/(high - low), 0, 1) [rad/s]."""
        x = np.minimum(np.maximum((load - low) / (high - low), 0.0), 1.0)
        return (
            self.min_shift_speed_rad_s
            + (self.max_shift_speed_rad_s - self.min_shift_speed_rad_s) * x
        )

    def upshift_speed_rad_s(self, throttle: ArrayLike) -> np.ndarray:
        """Return the engine speed of the up-shift line ω_up(kt) [rad/s] (§13.1)."""
        d = self.design
        return self._line_rad_s(np.asarray(throttle, dtype=float), d.throttle_min, d.throttle_max)

    def downshift_speed_rad_s(self, throttle: ArrayLike, brake: ArrayLike) -> np.ndarray:
        """Return the down-shift line [rad/s]: engine speed in the LOWER gear below which
        the box down-shifts; uses kb when braking (kb > 0), kt otherwise (§13.1)."""
        return self._downshift_from_up(
            self.upshift_speed_rad_s(throttle), np.asarray(brake, dtype=float)
        )

    def _downshift_from_up(self, w_up: np.ndarray, brake: np.ndarray) -> np.ndarray:
        d = self.design
        w_brake = self._line_rad_s(brake, d.brake_min, d.brake_max)
        return (1.0 - d.hysteresis) * np.where(brake > 0.0, w_brake, w_up)

    def select_gear(
        self, gear: ArrayLike, shaft_speed_rad_s: ArrayLike, throttle: ArrayLike, brake: ArrayLike
    ) -> np.ndarray:
        """Return the gear (1..6) the schedule selects from the current ``gear``.

        Vectorised over arrays of gears, shaft speeds, throttles (kt in [0, 1]) and
        braking loads (kb in [0, 1]), which broadcast; the lines and guards are those of
        :func:`hev_gym.kernels.powertrain.schedule_gear_at` (module docstring). The shaft
        speed is taken as |ωsh|. Braking (kb > 0) takes precedence over throttle.
        """
        g = _gear_index(gear, self.n_gears) + 1
        shape, (gf, w, k, kb) = broadcast_flat(g, shaft_speed_rad_s, throttle, brake)
        out = np.empty(gf.size, dtype=np.int64)
        schedule_gear_many(*self._schedule_floats, gf.astype(np.int64), w, k, kb, out)
        return out.reshape(shape)[()]

    @functools.cached_property
    def _schedule_floats(self) -> tuple:
        """Return the schedule's constants as the arguments of ``schedule_gear_many``."""
        d = self.design
        return (
            np.ascontiguousarray(self.ratios, dtype=np.float64),
            float(self.idle_speed_rad_s),
            float(self.idle_speed_rad_s / (1.0 - d.hysteresis)),
            float(self.max_engine_speed_rad_s),
            float(self.min_shift_speed_rad_s),
            float(self.max_shift_speed_rad_s - self.min_shift_speed_rad_s),
            float(d.throttle_min),
            float(d.throttle_max - d.throttle_min),
            float(d.brake_min),
            float(d.brake_max - d.brake_min),
            float(1.0 - d.hysteresis),
        )

    # ----------------------------------------------------------------- mass and inertia

    @staticmethod
    def mass_kg(max_engine_torque_Nm: ArrayLike) -> np.ndarray:
        """Return the gearbox mass mgb = 26.614 + 0.047·Cice,max [kg] (89)."""
        return 26.614 + 0.047 * np.asarray(max_engine_torque_Nm, dtype=float)  # (89)

    @staticmethod
    def effective_mass_factor_at_ratio(diff_ratio: ArrayLike, gear_ratio: ArrayLike) -> np.ndarray:
        """Return me/m = 1.04 + 0.0025·(idiff·ig)² (90) for an arbitrary gear ratio."""
        overall = np.asarray(diff_ratio, dtype=float) * np.asarray(gear_ratio, dtype=float)
        return 1.04 + 0.0025 * overall**2  # (90)

    def effective_mass_factor(self, diff_ratio: ArrayLike, gear: ArrayLike) -> np.ndarray:
        """Return the effective-mass factor me/m = 1.04 + 0.0025·(idiff·ig)² [-] (90)."""
        return self.effective_mass_factor_at_ratio(diff_ratio, self.ratio(gear))


def _gear_index(gear, n_gears: int) -> np.ndarray:
    """Return the 0-based index array of 1-based ``gear``; raise on non-gears."""
    g = np.asarray(gear)
    if g.dtype.kind not in "iu":
        gf = g.astype(float)
        if not np.all(np.isfinite(gf)) or np.any(gf != np.round(gf)):
            raise ValueError(f"gear={gear!r} must be whole numbers in 1..{n_gears}")
        g = gf.astype(int)
    if np.any((g < 1) | (g > n_gears)):
        raise ValueError(f"gear={gear!r} is out of range; allowed gears are 1..{n_gears}")
    return g - 1


# --------------------------------------------------------------------------- shifting


class ShiftState:
    """Stateful gear selector with 0.1 s dual-clutch shifts (§13.1), vectorised.

    Holds, per vehicle, the engaged (or target) ``gear``, the gear being released
    ``from_gear`` and the shift ``progress`` s in [0, 1] (1 = not shifting). While a
    shift runs, the effective ratio ``ratio`` = (1 - s)·i_old + s·i_new carries the
    torque (module docstring); a new shift starts only when the previous one is done.

    Args:
        gearbox: the runtime gearbox.
        gear: initial gear(s), 1..6; an array gives one state per element.
    """

    def __init__(self, gearbox: Gearbox, gear: ArrayLike = 1) -> None:
        self.gearbox = gearbox
        self.reset(gear)

    def reset(self, gear: ArrayLike = 1) -> None:
        """Engage ``gear`` with no shift in progress."""
        g = _gear_index(gear, self.gearbox.n_gears) + 1
        self.gear = np.array(g, dtype=int)
        self.from_gear = self.gear.copy()
        self.progress = np.ones(self.gear.shape, dtype=float)

    @property
    def shifting(self) -> np.ndarray:
        """Return True where a shift is in progress."""
        return self.progress < 1.0

    @property
    def ratio(self) -> np.ndarray:
        """Return the effective ratio ωt/ωsh now (blended during a shift) [-]."""
        r = self.gearbox.ratios
        s = self.progress
        return (1.0 - s) * r[self.from_gear - 1] + s * r[self.gear - 1]

    def step(
        self, shaft_speed_rad_s: ArrayLike, throttle: ArrayLike, brake: ArrayLike, dt_s: float
    ) -> np.ndarray:
        """Advance the state by ``dt_s`` and return the effective ratio at its end.

        Where no shift runs, the schedule (``Gearbox.select_gear``) is consulted and a
        shift to its gear starts now; a running shift advances by dt/Tshift and ends when
        its progress reaches 1.
        """
        if not dt_s >= 0.0:
            raise ValueError(f"dt_s={dt_s!r} must be >= 0")
        target = self.gearbox.select_gear(self.gear, shaft_speed_rad_s, throttle, brake)
        target = np.broadcast_to(target, self.gear.shape)
        start = (~self.shifting) & (target != self.gear)
        self.from_gear = np.where(start, self.gear, self.from_gear)
        self.gear = np.where(start, target, self.gear).astype(int)
        self.progress = np.where(start, 0.0, self.progress)
        progress = self.progress + dt_s / self.gearbox.design.shift_time_s
        # ten 0.01 s steps must end a 0.1 s shift despite float rounding
        self.progress = np.where(progress >= 1.0 - _PROGRESS_TOL, 1.0, progress)
        self.from_gear = np.where(self.progress >= 1.0, self.gear, self.from_gear)
        return self.ratio

    def engine_speed_rad_s(self, shaft_speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the engine speed ωt = i·ωsh [rad/s] with the effective ratio."""
        return self.ratio * np.asarray(shaft_speed_rad_s, dtype=float)

    def shaft_torque_Nm(
        self, engine_torque_Nm: ArrayLike, engine_speed_rad_s: ArrayLike
    ) -> np.ndarray:
        """Return the transmitted shaft torque i·ηgb^sign·Cice [N·m] (88)."""
        return self.gearbox.shaft_torque_at_ratio_Nm(
            self.ratio, engine_torque_Nm, engine_speed_rad_s
        )

    def loss_W(self, engine_torque_Nm: ArrayLike, engine_speed_rad_s: ArrayLike) -> np.ndarray:
        """Return the mesh loss [W]; ``Cice·ωt == Csh·ωt/i + loss_W`` exactly."""
        return self.gearbox.loss_at_ratio_W(self.ratio, engine_torque_Nm, engine_speed_rad_s)
