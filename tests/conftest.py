"""Test-suite settings: the on-disk cycle cache of hev_gym.sim.cycles lives in a folder of this
session, so the suite neither reads nor writes the user's cache."""

from __future__ import annotations

import os

import pytest


@pytest.fixture(autouse=True, scope="session")
def _session_cycle_cache(tmp_path_factory):
    previous = os.environ.get("HEV_GYM_CACHE")
    os.environ["HEV_GYM_CACHE"] = str(tmp_path_factory.mktemp("hev_gym_cache"))
    yield
    if previous is None:
        os.environ.pop("HEV_GYM_CACHE", None)
    else:
        os.environ["HEV_GYM_CACHE"] = previous
