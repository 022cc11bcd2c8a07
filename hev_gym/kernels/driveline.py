"""The stability program (§7.5, (32)(33)) and the rear differential's torque split
((91)(92), §14.1), compiled.

ESP: the wanted yaw rate Ẏr,want = vx/Rturn (32) from the front-left steer angle (33); a
yaw-rate error beyond a dead band brakes ONE wheel (van Zanten, SAE 2000-01-1633):
oversteer the outer front, understeer the inner rear, with a torque proportional to the
error beyond the band, capped per wheel (``hev_gym.components.brakes`` explains the
choices). Yaw rates and steer angles are ISO 8855 (> 0 left); wheel order front-left,
front-right, rear-left, rear-right.

Differential split of the rear-axle torque Cw between the two rear wheels, left + right ==
Cw exactly: open 50/50; torque vectoring (91)(92) moves tvec = kvec·|Δrp| ≤ tvec,max of
|Cw| to the outer wheel (Δrp > 0 is a right turn, the left wheel outer); the limited-slip
differential (§14.1) moves tdiff·|Cw|·tanh(Δω/ωs) from the faster to the slower wheel
(``hev_gym.components.differential`` explains the smoothing). The final drive (93) is
part of the powertrain step (``kernels.powertrain``).

Every kernel reads a :class:`DrivelineTables` (built by :func:`driveline_tables` from a
built vehicle) and plain floats; the ``*_many`` kernels fill arrays for the numpy front
ends of the components (plots, docs).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from hev_gym.kernels.jit import jit

if TYPE_CHECKING:
    from hev_gym.components.brakes import Brakes
    from hev_gym.components.differential import Differential
    from hev_gym.components.vehicle import Vehicle

SPLIT_MODES = ("open", "lsd", "vectoring")
"""The differential's torque-split modes (§14); ``split_mode`` is the index in this tuple."""
SPLIT_OPEN, SPLIT_LSD, SPLIT_VECTORING = range(len(SPLIT_MODES))


class DrivelineTables(NamedTuple):
    """The constants of the ESP (§7.5) and the differential split (§14) (units in names)."""

    # ESP (§7.5): BrakesDesign esp_* fields and the wheels' own brake torques
    esp_enabled: float
    """1.0 when the ESP may brake single wheels, 0.0 when it is off."""
    esp_yaw_threshold_rad_s: float
    """Dead band, absolute part [rad/s]."""
    esp_relative_threshold: float
    """Dead band, relative part [-] of |Ẏr,want|."""
    esp_gain_Nms_rad: float
    """Wheel torque per rad/s of yaw-rate error beyond the band [N·m·s/rad]."""
    esp_min_speed_m_s: float
    """Below this |vx| the ESP stays off [m/s]."""
    esp_cap_front_Nm: float
    """Cap of a front wheel's ESP torque: min(ESP cap, that wheel's full-pedal torque) [N·m]."""
    esp_cap_rear_Nm: float
    """Cap of a rear wheel's ESP torque: min(ESP cap, that wheel's full-pedal torque) [N·m]."""
    # differential split (91)(92), §14.1: DifferentialDesign
    split_mode: float
    """Index of the mode in :data:`SPLIT_MODES`."""
    lsd_transfer: float
    """tdiff [-]: largest fraction of |Cw| the LSD moves to the slower wheel."""
    lsd_smoothing_rad_s: float
    """ωs [rad/s] of the LSD's tanh(Δω/ωs)."""
    vectoring_gain_per_mm: float
    """kvec [%/mm] of (92): tvec = kvec/100·|Δrp [mm]|."""
    max_transfer: float
    """tvec,max [-]: cap of the vectoring fraction (92)."""


_ESP_FIELDS = DrivelineTables._fields[:7]
_SPLIT_FIELDS = DrivelineTables._fields[7:]


def driveline_tables_of(brakes: Brakes | None, differential: Differential | None) -> DrivelineTables:
    """Return the :class:`DrivelineTables` of runtime brakes and a runtime differential.

    Either may be None: its fields are then NaN (its kernels are not meant to be called);
    the components keep such a half table for their own numpy front ends.
    """
    nan = math.nan
    if brakes is None:
        e = dict.fromkeys(_ESP_FIELDS, nan)
    else:
        b = brakes.design
        e = {
            "esp_enabled": 1.0 if b.esp_enabled else 0.0,
            "esp_yaw_threshold_rad_s": float(b.esp_yaw_threshold_rad_s),
            "esp_relative_threshold": float(b.esp_relative_threshold),
            "esp_gain_Nms_rad": float(b.esp_gain_Nms_rad),
            "esp_min_speed_m_s": float(b.esp_min_speed_m_s),
            "esp_cap_front_Nm": float(min(b.esp_max_torque_Nm, brakes.max_front_per_wheel_Nm)),
            "esp_cap_rear_Nm": float(min(b.esp_max_torque_Nm, 0.5 * brakes.max_rear_axle_Nm)),
        }
    if differential is None:
        s = dict.fromkeys(_SPLIT_FIELDS, nan)
    else:
        d = differential.design
        s = {
            "split_mode": float(SPLIT_MODES.index(d.mode)),
            "lsd_transfer": float(d.lsd_transfer),
            "lsd_smoothing_rad_s": float(d.lsd_smoothing_rad_s),
            "vectoring_gain_per_mm": float(d.vectoring_gain_per_mm),
            "max_transfer": float(d.max_transfer),
        }
    return DrivelineTables(**e, **s)


def driveline_tables(vehicle: Vehicle) -> DrivelineTables:
    """Return the :class:`DrivelineTables` of a built vehicle (its brakes and differential)."""
    return driveline_tables_of(vehicle.brakes, vehicle.differential)


def broadcast_flat(*args: ArrayLike) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Return (shape, arrays): the arguments broadcast together, as contiguous flat
    float64 arrays for a ``*_many`` kernel, and the shape to give its output."""
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in args))
    return arrays[0].shape, [np.ascontiguousarray(a).ravel() for a in arrays]


@jit
def _sign(x: float) -> float:
    """Return the sign of ``x`` as -1.0, 0.0 or 1.0 (NaN stays NaN, the sign of 0 kept)."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else x * 0.0)


# --------------------------------------------------------------------------- ESP (32)(33)


@jit
def esp_desired_yaw_rate(dl: DrivelineTables, vx_m_s: float, steer_angle_rad: float,
                         wheelbase_m: float, track_m: float) -> float:
    """Return the yaw rate the driver wants Ẏr,want = vx/Rturn [rad/s] (32)(33).

    ``steer_angle_rad`` is the front-left road-wheel angle δ (> 0 left). Rturn,f,l =
    |L/sin δ| (33) is the radius of the front-left wheel about the instantaneous centre on
    the rear-axle line; the centre of the car lies wv/2 further out when that wheel is
    inside the turn (δ > 0) and wv/2 further in when it is outside (δ < 0), and L/2 ahead
    of the rear axle (32). The flattened (32) prints ``+wv/2`` on both branches although
    its text says the radius depends on the wheel being inside or outside; the geometric
    sign is used. Written as a curvature, sin δ / sqrt((L/2·sin δ)² + (L·cos δ ±
    wv/2·|sin δ|)²), so δ = 0 gives exactly 0 (Rturn = ∞). ``dl`` is not read (the
    geometry comes in the arguments).
    """
    half_track = 0.5 * track_m
    s = math.sin(steer_angle_rad)
    abs_s = abs(s)
    # (33) Rturn,f,l·cos δ·|sin δ| = L·cos δ; (32) ± wv/2 for the inner / outer wheel
    lateral = wheelbase_m * math.cos(steer_angle_rad) + _sign(steer_angle_rad) * half_track * abs_s
    curvature = s / math.hypot(0.5 * wheelbase_m * abs_s, lateral)  # 1/Rturn, signed (32)
    return vx_m_s * curvature  # (32) Ẏr,want = vx/Rturn


@jit
def esp_wheel_brake_torques(dl: DrivelineTables, desired_yaw_rate: float, yaw_rate: float,
                            vx_m_s: float) -> tuple[float, float, float, float, bool]:
    """Return (fl, fr, rl, rr, active): the ESP's extra brake torque per wheel [N·m] and
    whether it brakes.

    The yaw-rate error e = Ẏr − Ẏr,want [rad/s] is acted on outside the dead band
    ``esp_yaw_threshold_rad_s + esp_relative_threshold·|Ẏr,want|``, with torque
    ``esp_gain·(|e| − band)`` capped per wheel, at speeds |vx| >= ``esp_min_speed_m_s``. A
    left wheel braked gives a yaw moment to the left (+), a right wheel to the right (−),
    so the wheel on the side of −e is braked: on the front axle when the car turns more
    than wanted (oversteer: e has the sign of the turn, the outer front), on the rear axle
    when it turns less (understeer: the inner rear). The turn's sign is that of Ẏr,want,
    or of Ẏr when nothing is wanted (a spin on a straight is oversteer).
    """
    err = yaw_rate - desired_yaw_rate
    band = dl.esp_yaw_threshold_rad_s + dl.esp_relative_threshold * abs(desired_yaw_rate)
    excess = abs(err) - band
    if not (excess > 0.0 and abs(vx_m_s) >= dl.esp_min_speed_m_s and dl.esp_enabled != 0.0):
        return 0.0, 0.0, 0.0, 0.0, False
    turn = _sign(desired_yaw_rate if desired_yaw_rate != 0.0 else yaw_rate)
    oversteer = err * turn > 0.0
    brake_left = err < 0.0
    torque = dl.esp_gain_Nms_rad * excess  # excess > 0 here
    if oversteer:
        cap = dl.esp_cap_front_Nm
        torque = torque if torque <= cap else cap
        if brake_left:
            return torque, 0.0, 0.0, 0.0, True
        return 0.0, torque, 0.0, 0.0, True
    cap = dl.esp_cap_rear_Nm
    torque = torque if torque <= cap else cap
    if brake_left:
        return 0.0, 0.0, torque, 0.0, True
    return 0.0, 0.0, 0.0, torque, True


@jit
def esp_desired_yaw_rate_many(dl: DrivelineTables, vx_m_s: np.ndarray, steer_angle_rad: np.ndarray,
                              wheelbase_m: np.ndarray, track_m: np.ndarray, out: np.ndarray) -> None:
    """Fill ``out`` with :func:`esp_desired_yaw_rate` of each entry (flat arrays)."""
    for i in range(out.size):
        out[i] = esp_desired_yaw_rate(dl, vx_m_s[i], steer_angle_rad[i], wheelbase_m[i], track_m[i])


@jit
def esp_wheel_brake_torques_many(dl: DrivelineTables, desired_yaw_rate: np.ndarray,
                                 yaw_rate: np.ndarray, vx_m_s: np.ndarray, torques_Nm: np.ndarray,
                                 active: np.ndarray) -> None:
    """Fill the (n, 4) ``torques_Nm`` and the (n,) boolean ``active`` with
    :func:`esp_wheel_brake_torques` of each entry (flat arrays)."""
    for i in range(active.size):
        fl, fr, rl, rr, on = esp_wheel_brake_torques(dl, desired_yaw_rate[i], yaw_rate[i], vx_m_s[i])
        torques_Nm[i, 0], torques_Nm[i, 1], torques_Nm[i, 2], torques_Nm[i, 3] = fl, fr, rl, rr
        active[i] = on


# --------------------------------------------------------------------------- differential split


@jit
def vectoring_fraction(dl: DrivelineTables, rack_m: float) -> float:
    """Return tvec = kvec·|Δrp| clipped to [0, tvec,max] [-] (92); Δrp in m, kvec in %/mm."""
    frac = dl.vectoring_gain_per_mm / 100.0 * (1000.0 * abs(rack_m))  # (92)
    cap = dl.max_transfer
    return frac if frac <= cap or frac != frac else cap


@jit
def differential_split(dl: DrivelineTables, axle_torque_Nm: float, rack_m: float,
                       rear_left_rad_s: float, rear_right_rad_s: float) -> tuple[float, float]:
    """Return the rear wheel torques (left_Nm, right_Nm); left + right == axle torque.

    Args:
        axle_torque_Nm: Cw [N·m], the powertrain's torque on the rear axle (93).
        rack_m: rack-and-pinion displacement Δrp [m], > 0 in a right turn (vectoring).
        rear_left_rad_s, rear_right_rad_s: rear wheel speeds [rad/s] (LSD only).
    """
    c = axle_torque_Nm
    half = 0.5 * c
    mode = dl.split_mode
    if mode == SPLIT_OPEN:
        shift = 0.0
    elif mode == SPLIT_VECTORING:
        # (91) right turn (Δrp > 0): + tvec·|Cw| to the outer left wheel; mirrored left
        shift = _sign(rack_m) * vectoring_fraction(dl, rack_m) * abs(c)
    else:  # LSD: a faster left wheel (Δω > 0) gives torque to the slower right wheel
        dw = rear_left_rad_s - rear_right_rad_s
        shift = -dl.lsd_transfer * abs(c) * math.tanh(dw / dl.lsd_smoothing_rad_s)
    left = half + shift
    right = c - left  # exact torque balance of the carrier
    return left, right


@jit
def differential_split_many(dl: DrivelineTables, axle_torque_Nm: np.ndarray, rack_m: np.ndarray,
                            rear_left_rad_s: np.ndarray, rear_right_rad_s: np.ndarray,
                            left_Nm: np.ndarray, right_Nm: np.ndarray) -> None:
    """Fill ``left_Nm`` and ``right_Nm`` with :func:`differential_split` of each entry."""
    for i in range(left_Nm.size):
        left_Nm[i], right_Nm[i] = differential_split(dl, axle_torque_Nm[i], rack_m[i],
                                                     rear_left_rad_s[i], rear_right_rad_s[i])
