#!/usr/bin/env bash
# Regenerate the README's gallery from the package's own plotting (`hev-gym demo`, SPEC §8).
#
#   bash docs/gallery/make_gallery.sh          # from the repository root, after `make install`
#
# `hev-gym demo` runs the A-ECMS laps of `make demo` (MuJoCo chassis, reference track) and
# writes the figures of its first vehicle (thesis_neutral); four of them are copied here;
# docs/make_driver.py draws the pedal and kv figures.
set -euo pipefail
cd "$(dirname "$0")/../.."
HEV_GYM=${HEV_GYM:-.venv/bin/hev-gym}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
MPLBACKEND=Agg "$HEV_GYM" demo --plots "$tmp" > "$tmp/demo.log"
for fig in speed_gear track_map bsfc_points etm_points; do
    cp "$tmp/thesis_neutral_reference_${fig}.png" "docs/gallery/${fig}.png"
done
# the driver's pedal and the kv sweep (docs/results/driver.json too)
"${PYTHON:-.venv/bin/python}" docs/make_driver.py
ls -l docs/gallery/*.png
