"""Generate the bundled track files ``tracks/*.json`` from their design here.

Run from the repository root::

    python -m tracks.make_tracks          # rewrite reference.json, fast.json, city.json
    python -m tracks.make_tracks --check  # exit 1 if a file differs from its design

Every bundled track is designed for hev-gym; none is a survey of a real road. The
thesis's reference track (Part II §2.7, §3.4, Fig. 73 / Fig. 80) is only shown as a
figure, so ``reference`` is drawn in its spirit, like the thesis's own tool: a few
check-points joined by the periodic cubic spline (§4.1), scaled so the lap is 900.21 m.
``fast`` and ``city`` are straights joined by circular corners
(:func:`hev_gym.sim.tracks.rounded_polygon`). Coordinates are rounded to the millimetre.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from hev_gym.sim.tracks import DEFAULT_WIDTH_M, Track, rounded_polygon

TRACK_DIR = Path(__file__).resolve().parent

REFERENCE_LENGTH_M = 900.21
"""Length of the thesis reference lap (Part II §3.4, (120) text)."""

# Check-points 1..13 of the reference lap, counter-clockwise, before scaling [m]. 1-2: main
# straight; 2-4: the slow east end (the corner between 3 and 4 where the thesis's driver
# hesitates, Fig. 74); 4-6: the chicane (left, right, left); 7-8: back straight; 9-13: the
# slow west end back onto the main straight.
REFERENCE_CHECKPOINTS_M = [
    (0.0, 0.0), (240.0, 0.0), (281.0, 12.0), (285.0, 56.0), (251.0, 68.0), (231.0, 102.0),
    (165.0, 124.0), (20.0, 130.0), (-42.0, 122.0), (-68.0, 100.0), (-72.0, 58.0),
    (-62.0, 20.0), (-38.0, 3.0),
]

# fast: corner vertices [m] and corner radii [m]; the 1.2 km main straight ends in the
# one slow corner (60 m), the rest are sweepers up to 260 m, including a right-hander
FAST_VERTICES_M = [
    (1150.0, 0.0), (1330.0, 260.0), (1130.0, 600.0), (760.0, 560.0), (420.0, 860.0),
    (-120.0, 820.0), (-330.0, 470.0), (-250.0, 90.0), (-60.0, 0.0),
]
FAST_RADII_M = [70.0, 150.0, 160.0, 260.0, 130.0, 110.0, 250.0, 140.0, 250.0]

# city: a loop around blocks, every corner 90° (left- and right-handers), radii 12-20 m
CITY_VERTICES_M = [
    (330.0, 0.0), (330.0, 140.0), (210.0, 140.0), (210.0, 270.0), (40.0, 270.0),
    (40.0, 170.0), (-70.0, 170.0), (-70.0, 60.0), (-150.0, 60.0), (-150.0, 0.0),
]
CITY_RADII_M = [14.0, 12.0, 15.0, 18.0, 12.0, 16.0, 12.0, 14.0, 12.0, 20.0]


def _rounded(points: np.ndarray) -> list[list[float]]:
    """Return the points as lists rounded to the millimetre."""
    return [[round(float(x), 3), round(float(y), 3)] for x, y in points]


def reference_track() -> Track:
    """Return the reference track: 13 check-points, scaled to the 900.21 m lap."""
    points = np.array(REFERENCE_CHECKPOINTS_M)
    scale = REFERENCE_LENGTH_M / Track(points).length_m
    return Track(
        _rounded(points * scale),
        DEFAULT_WIDTH_M,
        "reference",
        "designed here for hev-gym in the spirit of the thesis reference track (Part II "
        "§2.7, §3.4, Fig. 73/80, shown only as a figure): a 900.21 m 'patatoïd' with two "
        "straights, a chicane between check-points 4 and 6 (numbered from 1) and slow "
        "corners; 4 m wide, flat",
    )


def fast_track() -> Track:
    """Return the fast circuit: about 4.2 km, a 1.2 km main straight and fast corners."""
    return Track(
        _rounded(rounded_polygon(FAST_VERTICES_M, FAST_RADII_M, spacing_m=25.0)),
        DEFAULT_WIDTH_M,
        "fast",
        "designed here for hev-gym in the spirit of a classic high-speed circuit: a 4.2 km "
        "loop with a 1.2 km main straight, one 70 m-radius braking corner and sweepers of "
        "110-260 m radius; 4 m wide, flat",
    )


def city_track() -> Track:
    """Return the city loop: about 1.44 km around blocks with 90° corners of 12-20 m radius."""
    return Track(
        _rounded(rounded_polygon(CITY_VERTICES_M, CITY_RADII_M, spacing_m=10.0)),
        DEFAULT_WIDTH_M,
        "city",
        "designed here for hev-gym in the spirit of urban driving: a 1.44 km loop around "
        "blocks, edges of 60-480 m joined by ten 90° left and right corners of 12-20 m "
        "radius; 4 m wide, flat",
    )


BUILDERS = {"reference": reference_track, "fast": fast_track, "city": city_track}


def main(argv: list[str] | None = None) -> int:
    """Return the exit status after writing (or, with --check, comparing) the track files."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    args = parser.parse_args(argv)
    stale = []
    for name, build in BUILDERS.items():
        track = build()
        path = TRACK_DIR / f"{name}.json"
        if args.check:
            on_disk = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None
            if on_disk != track.to_dict():
                stale.append(name)
        else:
            track.save(path)
        print(f"{name:10s} {track.length_m:9.2f} m  min radius {track.min_turn_radius_m:6.2f} m  "
              f"{len(track.checkpoints_m):4d} check-points")
    if stale:
        print(f"out of date: {', '.join(stale)} (run python -m tracks.make_tracks)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
