"""Gymnasium environments: HEVLap-v0 (a lap of a track), HEVCycle-v0 (a drive cycle) and its numpy-batched vector env."""
