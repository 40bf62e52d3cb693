#!/usr/bin/env bash
# Side-by-side speed of the biax DEM and LAMMPS on the same dense confined packings (~2700 disks,
# ~2400 hexagons at ~40 kPa), the same number of steps and the same number of threads / MPI ranks.
# Prints one line per system: "disks ratio X" and "hexagons ratio Y" (biax / LAMMPS particle-steps
# per second), after the two rates.
#
#   bench/lammps/run_lammps.sh [STEPS=2000] [THREADS=2]      (from the repository root, after a build)
#
# Environment: BUILD (default build), LMP (default lmp), BIAX_BENCH_CACHE (packing cache,
# default $BUILD/bench/dem_bench_cache). The machine should be quiet: both programs use every core.
set -euo pipefail
STEPS=${1:-2000}
NP=${2:-2}
BUILD=${BUILD:-build}
LMP=${LMP:-lmp}
HERE=$(cd "$(dirname "$0")" && pwd)
export BIAX_BENCH_CACHE=${BIAX_BENCH_CACHE:-$BUILD/bench/dem_bench_cache}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# OpenMP threads spin at a barrier before sleeping; on a machine shared with other work the spin
# keeps a core from the thread being waited for and 2-thread runs collapse (measured: 5x slower
# at load 10). On a busy machine run with GOMP_SPINCOUNT=0; the figures are then still noisy.
load=$(cut -d' ' -f1 /proc/loadavg)
if awk -v l="$load" -v n="$(nproc)" 'BEGIN { exit !(l > 0.5 * n) }'; then
  echo "warning: load average $load on $(nproc) cores: the machine is busy, rates are unreliable" >&2
fi
OUT=$(mktemp -d /tmp/biax_lammps.XXXXXX)
"$BUILD/bench/dem_bench" --export-lammps "$OUT" >/dev/null

lammps_rate() {  # system -> particle-steps/s from LAMMPS' "Loop time of T on P procs for S steps with N atoms"
  local sys=$1
  if [ "$NP" -gt 1 ]; then
    mpirun -np "$NP" "$LMP" -in "$HERE/in.$sys" -var data "$OUT/$sys.data" -var params "$OUT/$sys.params" \
      -var steps "$STEPS" -log "$OUT/$sys.log" -screen none
  else
    "$LMP" -in "$HERE/in.$sys" -var data "$OUT/$sys.data" -var params "$OUT/$sys.params" \
      -var steps "$STEPS" -log "$OUT/$sys.log" -screen none
  fi
  awk '/^Loop time of/ { t = $4; s = $9; n = $12 } END { if (t > 0) printf "%.6g\n", n * s / t; else print 0 }' "$OUT/$sys.log"
}

for sys in disks hexagons; do
  corners=0
  [ "$sys" = hexagons ] && corners=6
  ours=$("$BUILD/bench/dem_bench" --measure "$corners" "$NP" "$STEPS" 3)
  theirs=$(lammps_rate "$sys")
  echo "$sys biax $ours particle-steps/s, LAMMPS $theirs particle-steps/s ($NP threads/ranks, $STEPS steps; logs in $OUT)"
  awk -v a="$ours" -v b="$theirs" -v s="$sys" 'BEGIN { if (b > 0) printf "%s ratio %.2f\n", s, a / b; else printf "%s ratio n/a (LAMMPS failed, see log)\n", s }'
done
