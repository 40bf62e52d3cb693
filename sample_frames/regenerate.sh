#!/usr/bin/env bash
# Regenerates the sample sequences from the built-in kinematic scenario of `biax render`.
# Usage: sample_frames/regenerate.sh [path/to/biax]   (default: build/biax)
# Each sequence: 2048 x 2048 px for the whole 350 mm box, JPEG quality 80 (4:2:0), with
# groundtruth.csv, loads.csv and meta.json (seed and every setting used). See README.md here.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
biax="${1:-$here/../build/biax}"
common=(--set scenario.frames=10 --set scenario.axial_strain_per_frame=0.004
        --set render.jpeg_quality=80 --set render.noise_sigma=1.5 --set render.blur_sigma_px=0.8)
rm -rf "$here/disks" "$here/hexagons"
"$biax" render --out "$here/disks" --scenario disk --set seed=2026 "${common[@]}"
"$biax" render --out "$here/hexagons" --scenario hexagon --set seed=2027 "${common[@]}"
du -sh "$here/disks" "$here/hexagons"
