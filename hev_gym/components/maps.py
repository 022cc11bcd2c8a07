"""Regular-grid maps: the reduced form of every expensive component model.

Engine and motor physics run once per design on a grid; stepping then reads these
maps by bilinear interpolation. Everything here is vectorised and broadcasts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike


@dataclass(frozen=True)
class GridMap2D:
    """Bilinear interpolant of ``values[i, j]`` sampled at ``(x[i], y[j])``.

    Queries outside the grid are clamped to its edge (no extrapolation), so a map
    never returns a value the physics did not produce.
    """

    x: np.ndarray
    y: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        x = np.asarray(self.x, dtype=float)
        y = np.asarray(self.y, dtype=float)
        v = np.asarray(self.values, dtype=float)
        if v.shape != (x.size, y.size):
            raise ValueError(f"values shape {v.shape} does not match grid ({x.size}, {y.size})")
        if np.any(np.diff(x) <= 0) or np.any(np.diff(y) <= 0):
            raise ValueError("grid axes must be strictly increasing")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "values", v)

    def __call__(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Return the interpolated value(s) at ``(x, y)``; inputs broadcast."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        i, tx = _locate(self.x, x)
        j, ty = _locate(self.y, y)
        v = self.values
        v00 = v[i, j]
        v10 = v[i + 1, j]
        v01 = v[i, j + 1]
        v11 = v[i + 1, j + 1]
        return (v00 * (1 - tx) + v10 * tx) * (1 - ty) + (v01 * (1 - tx) + v11 * tx) * ty


def _locate(grid: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the cell index and the fractional position of ``q`` in ``grid`` (clamped)."""
    qc = np.clip(q, grid[0], grid[-1])
    i = np.clip(np.searchsorted(grid, qc, side="right") - 1, 0, grid.size - 2)
    t = (qc - grid[i]) / (grid[i + 1] - grid[i])
    return i, t


def interp1(x_grid: np.ndarray, y_grid: np.ndarray, x: ArrayLike) -> np.ndarray:
    """Return ``np.interp`` of ``x`` on a 1-D table, clamped at its ends."""
    return np.interp(np.asarray(x, dtype=float), x_grid, y_grid)
