#!/usr/bin/env bash
# Runs a peer implementation of Zheng & Hryciw's roundness on the rasters `biax roundness`
# measures (--write-shapes: the 8 orientations of each shape) and prints its R per shape beside
# biax's default and biax's variant for that peer.
#
#   bench/roundness/compare_peer.sh PEER_DIR [WORK_DIR]
#
# PEER_DIR, a checkout of one of (found by its files):
#   PaPieta/wadell_rs: run with smoothing_method="loess", span 0.07, max_dev_thresh 0.3,
#     circle_fit_thresh 0.98 (the reference port's setting: it gives the reference table);
#     biax's variant: --wadell-rs. Needs python3-skimage python3-sklearn python3-scipy
#     python3-opencv (the distance transform by scipy's distance_transform_edt, which is what
#     its README's `edt.edt` computes).
#   geosharma/sphericity_and_roundness (2017): its prog/sphericity_and_roundness.py with its
#     defaults (span 0.07, deviation 0.3 px, radius factor 1.02, 3 points), run unchanged but for
#     two API updates in WORK_DIR's copy (OpenCV >= 4's findContours returns two values;
#     matplotlib's savefig has no ext=) and on the rasters inverted (it thresholds dark particles
#     on a light background). It imports arokem/lowess as lowess_arokem, not in its repository:
#     set LOWESS_DIR to a checkout of arokem/lowess. Needs python3-numpy python3-scipy
#     python3-opencv python3-matplotlib python3-natsort.
# WORK_DIR: a scratch folder (default: a new temporary one); nothing is written elsewhere.
# BIAX=path/to/biax to use another binary than build/biax. Takes 2-4 minutes.
set -euo pipefail
if [[ $# -lt 1 ]]; then
  sed -n '2,26p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
PEER=$(cd "$1" && pwd)
WORK=${2:-}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BIAX=${BIAX:-$ROOT/build/biax}
PY=${PYTHON:-/usr/bin/python3}  # Debian's, with its packages (not a pyenv shim)
[[ -x $PY ]] || PY=python3
if [[ -f $PEER/wadell_rs/roundness.py ]]; then KIND=wadell_rs; VARIANT=--wadell-rs
elif [[ -f $PEER/prog/sph_rnd_func.py && -f $PEER/prog/sphericity_and_roundness.py ]]; then KIND=geosharma; VARIANT=
else echo "$PEER: expected a checkout of PaPieta/wadell_rs or geosharma/sphericity_and_roundness" >&2; exit 2; fi
if [[ -z $WORK ]]; then WORK=$(mktemp -d /tmp/roundness_peer.XXXXXX); fi
mkdir -p "$WORK"
WORK=$(cd "$WORK" && pwd)
rm -rf "$WORK/biax" "$WORK/biax_variant" "$WORK/peer"
mkdir -p "$WORK/peer/data" "$WORK/peer/plots" "$WORK/peer/prog"

"$BIAX" roundness --out "$WORK/biax" --write-shapes > "$WORK/biax.log"
if [[ -n $VARIANT ]]; then "$BIAX" roundness --out "$WORK/biax_variant" $VARIANT > "$WORK/biax_variant.log"; fi

if [[ $KIND == wadell_rs ]]; then
  "$PY" -W ignore - "$PEER" "$WORK" > "$WORK/peer.log" 2>&1 <<'PYEOF' ||
import glob, os, sys
import cv2
from scipy import ndimage
sys.path.insert(0, sys.argv[1])
from skimage.measure import label
from wadell_rs import common, roundness
work = sys.argv[2]
with open(os.path.join(work, "peer", "plots", "summary.txt"), "w") as out:
    print("name,R,circles,R_max", file=out)
    for f in sorted(glob.glob(os.path.join(work, "biax", "*_a*.png"))):
        img = cv2.imread(f, cv2.IMREAD_GRAYSCALE) > 127
        objs = common.characterize_objects(label(img), ndimage.distance_transform_edt(img))
        o = max(objs, key=lambda o: o["area"])
        r, info = roundness.calculate_roundness(o, 0.3, 0.98, verbose=True, smoothing_method="loess", span=0.07)
        print("%s,%d,%.2f,%.6f" % (os.path.basename(f)[:-4], len(info["corner_circle_radii"]), info["R_max"], r), file=out)
PYEOF
    { echo "the port failed, see $WORK/peer.log" >&2; tail -5 "$WORK/peer.log" >&2; exit 1; }
else
  [[ -n ${LOWESS_DIR:-} && -f $LOWESS_DIR/lowess/lowess.py ]] ||
    { echo "LOWESS_DIR: expected a checkout of arokem/lowess (lowess/lowess.py), which this port imports" >&2; exit 2; }
  LOWESS=$(cd "$LOWESS_DIR" && pwd)
  cp "$PEER/prog/sph_rnd_func.py" "$PEER/prog/sphericity_and_roundness.py" "$WORK/peer/prog/"
  sed -i 's/im2, cnts, heir = cv2.findContours/cnts, heir = cv2.findContours/; s/, ext="png")/)/' \
    "$WORK/peer/prog/sphericity_and_roundness.py"
  printf 'import sys\nsys.path.insert(0, "%s")\nfrom lowess.lowess import *\n' "$LOWESS" > "$WORK/peer/prog/lowess_arokem.py"
  "$PY" - "$WORK" <<'PYEOF'
import glob, os, sys
import cv2
work = sys.argv[1]
for f in sorted(glob.glob(os.path.join(work, "biax", "*_a*.png"))):
    img = cv2.imread(f, cv2.IMREAD_GRAYSCALE)
    cv2.imwrite(os.path.join(work, "peer", "data", os.path.basename(f)), 255 - img)
PYEOF
  (cd "$WORK/peer/prog" && MPLBACKEND=Agg "$PY" -W ignore sphericity_and_roundness.py > "$WORK/peer.log" 2>&1) ||
    { echo "the port failed, see $WORK/peer.log" >&2; tail -5 "$WORK/peer.log" >&2; exit 1; }
fi

"$PY" - "$WORK" <<'PYEOF'
import collections, csv, os, statistics, sys
work = sys.argv[1]
peer = collections.OrderedDict()
with open(os.path.join(work, "peer", "plots", "summary.txt")) as f:
    next(f)
    for row in f:
        cells = [c.strip() for c in row.split(",")]
        name, k = cells[0].rsplit("_a", 1)
        peer.setdefault(name, {})[int(k)] = float(cells[-1])
def table(folder):
    path = os.path.join(work, folder, "roundness.csv")
    return {r["name"]: r for r in csv.DictReader(open(path))} if os.path.exists(path) else {}
biax, variant = table("biax"), table("biax_variant")
print("%-11s %-17s %-15s %-17s %s" % ("shape", "peer R mean+-sd", "peer min..max", "biax default", "biax peer variant"))
for name, per in sorted(peer.items(), key=lambda kv: (kv[0] == "disk", kv[0])):
    v = [per[k] for k in sorted(per)]
    sd = statistics.stdev(v) if len(v) > 1 else 0.0
    fmt = lambda b: "%.3f +- %.3f" % (float(b["roundness"]), float(b["roundness_sd"])) if b else "-"
    print("%-11s %.3f +- %.3f   %.3f..%.3f    %-17s %s" % (name, statistics.mean(v), sd, min(v), max(v), fmt(biax.get(name)),
                                                      fmt(variant.get(name))))
print("orientations per shape: %d; per raster: %s" % (len(v), os.path.join(work, "peer", "plots", "summary.txt")))
PYEOF
