"""The gym-free simulator layer that HEVLap-v0 and HEVCycle-v0 wrap (SPEC §11).

Nothing here imports gymnasium (a test runs these modules with gymnasium unimportable):

- ``lap``: :class:`~hev_gym.sim.lap.LapSim`, one car on laps of a track (set-up, reset, the
  inner steps, failures, info, the energy audit, a controller's inputs);
- ``cycle``: :class:`~hev_gym.sim.cycle.CycleBatch`, N cars on a drive cycle, with the
  same protocol;
- ``config``: the constants and the kwarg validation both envs share (the step length is
  ``dt``);
- ``rewards``: every objective once, as named reward terms;
- ``observations``: the registry of observation terms of each env;
- ``chassis``, ``powertrain``, ``cycle_driver``, ``cycles``, ``tracks``: the parts the
  simulators are built from.
"""
