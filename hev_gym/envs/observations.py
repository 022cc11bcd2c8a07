"""Observation entries both envs share: what a powertrain controller reads on the CAN bus."""

POWERTRAIN_OBS_NAMES = (
    "soc",
    "soc_error",
    "throttle_pedal",
    "brake_pedal",
    "gear",
    "ice_speed_frac",
    "thermal_max_kNm",
    "electric_max_kNm",
    "winding_frac",
    "magnet_frac",
)
"""SOC and its error to SOCref, the pedals, gear/6, engine speed / max, the thermal and
electric paths' available wheel torques [kN·m], winding and magnet temperature as
fractions of their failure limits."""
