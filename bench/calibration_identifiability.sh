#!/usr/bin/env bash
# Which part of a biaxial test carries the shear modulus G, and how well one experiment of another
# packing can pin it: the study behind the demo's calibration grid (docs/guide/calibrate.md, "Which part of the test
# carries G"). Runs the full-size circular-rod test (2686 disks, 39.2 kPa, to eps_s = 10 %) on
# PACKINGS sample seeds x 3 values of G (10, 18, 30 GPa; loads logged every 0.02 % of eps_s), then
# prints, with python3's standard library only:
#   1. per quantity and strain, the packings' spread expressed as the change of G that would move
#      the curve as much (spread / |d curve / d ln G|): where the curves say something about G;
#   2. for several comparison grids, each packing taken as the experiment (at 18 GPa) and
#      calibrated against the mean of the others (G from a quadratic in ln G through the three
#      runs per packing): the RMS and largest error, as the calibrator would see them.
#
#   bench/calibration_identifiability.sh [OUT]      (after a build; ~2.5 min for 6 packings here)
#   env: BIAX (default build/biax), PACKINGS (sample seeds, default "21 121 11 8040 31 41"),
#        EXTRA (more --set overrides, e.g. "--set sample.particle_count=700" for the reduced demo)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
BIAX="${BIAX:-$root/build/biax}"
OUT="${1:-$(mktemp -d /tmp/biax_identifiability.XXXXXX)}"
PACKINGS="${PACKINGS:-21 121 11 8040 31 41}"
mkdir -p "$OUT"
for seed in $PACKINGS; do
  for G in 10e9 18e9 30e9; do
    d="$OUT/s${seed}_G${G}"
    [ -f "$d/history.csv" ] && continue
    "$BIAX" -q simulate "$root/examples/biaxial_circle.toml" --out "$d" \
      --set sample.seed="$seed" --set sample.generation_shear_modulus=26e9 --set material.shear_modulus="$G" \
      --set loading.final_shear_strain=0.1 --set output.cs_window_start=0.05 --set output.cs_window_end=0.1 \
      --set output.history_interval=0.0002 --set "output.snapshot_strains=[]" --set output.vtk=false \
      --set output.figures=false ${EXTRA:-} > "$d.log" 2>&1 || { echo "simulation failed: $d.log" >&2; exit 1; }
  done
done
OUT="$OUT" PACKINGS="$PACKINGS" python3 - <<'EOF'
import csv, math, os, statistics as st
out = os.environ["OUT"]; seeds = [int(s) for s in os.environ["PACKINGS"].split()]
Gs = [10e9, 18e9, 30e9]; names = ["10e9", "18e9", "30e9"]
COL = {"q": "q_over_p", "v": "eps_v", "r": "r_m"}
SIG = {"q": 0.02, "v": 0.002, "r": 0.5}  # the calibration's default measurement sigmas

def interp(x, xs, ys):
    for i in range(1, len(xs)):
        if xs[i] >= x:
            t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]) if xs[i] > xs[i - 1] else 0
            return ys[i - 1] + t * (ys[i] - ys[i - 1])
    return ys[-1]

data = {}
for s in seeds:
    for g, n in zip(Gs, names):
        rows = list(csv.DictReader(open(f"{out}/s{s}_G{n}/history.csv")))
        data[(s, g)] = {k: [float(r[k]) for r in rows] for k in ["eps_s", "q_over_p", "eps_v", "r_m"]}

def value(s, g, c, x):
    d = data[(s, g)]
    return interp(x, d["eps_s"], d[COL[c]])

print("1. packings' spread as a change of G (smaller: the curve pins G better)")
strains = [0.0004, 0.0008, 0.001, 0.0015, 0.002, 0.003, 0.005, 0.01, 0.02, 0.03, 0.05, 0.1]
print("   eps_s  " + " ".join(f"{x:>7.4f}" for x in strains))
for c, label in [("q", "q/p"), ("v", "eps_v"), ("r", "r_m")]:
    cells = []
    for x in strains:
        slope = st.mean((value(s, 30e9, c, x) - value(s, 10e9, c, x)) / math.log(3) for s in seeds)
        spread = st.mean(st.stdev(value(s, g, c, x) for s in seeds) for g in Gs)
        cells.append(f"{100 * spread / abs(slope):6.0f}%" if slope else "    inf")
    print(f"   {label:6s} " + " ".join(cells))

def sqrt_grid(a, b, n):
    return [(math.sqrt(a) + (math.sqrt(b) - math.sqrt(a)) * i / (n - 1)) ** 2 for i in range(n)]

us = [math.log(g) for g in Gs]
def lagrange(u):
    L = [1.0, 1.0, 1.0]
    for i in range(3):
        for j in range(3):
            if i != j: L[i] *= (u - us[j]) / (us[i] - us[j])
    return L

print("2. each packing as the experiment (18 GPa), calibrated on the mean of the others")
for start, end, comps, n in [(0.0002, 0.002, "qv", 19), (0.0002, 0.002, "q", 19), (0.0002, 0.03, "qv", 30),
                             (0.0002, 0.1, "qvr", 60), (0.002, 0.1, "qvr", 60)]:
    grid = sqrt_grid(start, end, n)
    errors = []
    for e in seeds:
        others = [s for s in seeds if s != e]
        exp = [value(e, 18e9, c, x) for c in comps for x in grid]
        sig = [SIG[c] for c in comps for x in grid]
        mean = [[st.mean(value(s, g, c, x) for s in others) for c in comps for x in grid] for g in Gs]
        best = None
        for t in range(801):
            u = math.log(6e9) + t * (math.log(50e9) - math.log(6e9)) / 800
            L = lagrange(u)
            cost = sum(((sum(L[i] * mean[i][k] for i in range(3)) - exp[k]) / sig[k]) ** 2 for k in range(len(exp)))
            if best is None or cost < best[0]: best = (cost, math.exp(u))
        errors.append(best[1] / 18e9 - 1)
    rms = math.sqrt(sum(x * x for x in errors) / len(errors))
    print(f"   eps_s {start}-{end}, {comps:3s}: RMS error {100 * rms:5.1f} %, largest {100 * max(map(abs, errors)):5.1f} %  "
          f"({' '.join(f'{100 * x:+.0f}' for x in errors)})")
EOF
echo "runs in $OUT"
