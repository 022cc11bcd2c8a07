"""The compiled physics kernel: each runtime equation written once (SPEC §11).

Every function here is a numba ``@njit(cache=True)`` function over flat per-design tables
(namedtuples of floats and numpy arrays built once per design from the components), so
the single envs, the vector env, the DP and the design loop all call the same code.
``NUMBA_DISABLE_JIT=1`` runs the same functions as plain Python (the debugger's view).

Modules (imports go downward only; none loads gymnasium, mujoco or scipy):

- ``jit``: the one decorator every kernel uses.
- ``tire``: the tyre of §5.2: vertical force (18), the Bakker–Nyborg–Pacejka (1987)
  magic formula with combined slip, load clamp and road friction, ∂Fx/∂κ, rolling
  resistance (9); its per-design ``TireTables`` (peak slips, the chassis's factor table).
- ``chassis``: aero (96)-(99); the 1-D road loads (2)(9)(96), effective mass (90) and
  step (1); the point single-track step (4)(5); the MuJoCo chassis's forces and its
  physics-step loop around the C ``mj_step``.
- ``track``: the track geometry of §4.1-§4.3: centreline position, heading and curvature
  at s, the projection (εsc, σt of (10)), Rturn (13)(15) and Lrs (13), over a per-track
  ``TrackTables`` (the arc-length table of ``hev_gym.sim.tracks``).
- ``driver``: the thesis's driver (§4): steering (10) (PID on the lateral error, PD on
  the heading error at the look-ahead point, curvature feed-forward) and pedal (11)-(16)
  (stopping and security distances, throttle ramp, braking to vturn); its
  ``DriverTables`` and the controllers' memory arrays (``PEDAL_STATE``, ``STEER_STATE``).
- ``driveline``: the ESP (§7.5, (32)(33): wanted yaw rate, one-wheel braking) and the
  differential's torque split (open, limited-slip §14.1, torque vectoring (91)(92));
  its ``DrivelineTables``.
- ``objective``: FO (120) and the failure FO of Part II §3.5.
- ``rewards``: the reward terms of every objective for one car's env step (the objectives
  are described in ``hev_gym.sim.rewards``).
- ``lap`` and ``cycle``: HEVLap-v0's inner steps and the cycle batch's step, each with the
  observation's raw quantities at named slots (``OBS_SLOTS``, read by the registry of
  ``hev_gym.sim.observations``).
"""
