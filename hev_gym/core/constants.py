"""Physical constants used across the model, each with its thesis source."""

GRAVITY_M_S2 = 9.81
"""Gravitational acceleration g."""

GASOLINE_LHV_J_KG = 43e6
"""Lower heating value of gasoline, LHV = 43 MJ/kg (§6.3, (20))."""

GASOLINE_DENSITY_KG_L = 0.7
"""Gasoline density ρφ = 0.7 kg/L (§12.1)."""

AIR_DENSITY_KG_M3 = 1.184
"""Air density ρ0 used by the aerodynamics (§15.2, (96))."""

STOICH_AIR_FUEL = 14.7
"""Stoichiometric air/fuel mass ratio ma,1 for CH1.8 ((74), (187))."""

AMBIENT_C = 27.0
"""Ambient, case and coolant temperature of the ETM thermal network (App. A.3)."""

RPM_TO_RAD_S = 2.0 * 3.141592653589793 / 60.0
"""Multiply rpm by this to get rad/s."""

RAD_S_TO_RPM = 1.0 / RPM_TO_RAD_S
"""Multiply rad/s by this to get rpm."""
