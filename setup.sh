#!/usr/bin/env bash
# Installs biax's dependencies from Debian 12 packages and builds it into ./build.
#   bash setup.sh               install what is missing, configure, build (Release)
#   bash setup.sh --deps-only   install only
#   BIAX_WITH_PEERS=1 bash setup.sh   also install LAMMPS, the peer used by bench/ comparisons
#   bash setup.sh --with-sanitizers   also install clang with its sanitizer runtimes and libFuzzer
#                                     (libclang-rt-14-dev), libomp (clang's OpenMP, and Archer for
#                                     ThreadSanitizer) and llvm-symbolizer, for .ci/sanitizers,
#                                     fuzz/ and bench/tsan_openmp.sh (or BIAX_WITH_SANITIZERS=1)
# python3-dev, pybind11-dev and the python3-* packages are for `import biax` (python/), its tests
# and examples/quickstart.py; zlib1g-dev for the compressed VTK snapshots. slurm-wlm and munge are
# for the tests of `biax study --backend slurm`, which start a one-node Slurm cluster on this
# machine (tests/study/slurm_test.cpp); nothing else needs them. The documentation site (docs/,
# ctest -L docs): Sphinx with Breathe, Doxygen, MyST, nbsphinx (and pandoc, which it converts the
# notebooks' text with), numpydoc and the furo theme; the notebooks (examples/notebooks, ctest -L
# notebooks): jupyter-core, jupyter-nbconvert and python3-ipykernel; `pip install .` (ctest -L
# pip): python3-venv, -pip, -setuptools, -wheel; python3-pil for docs/make_figures.py.
# Safe to run again: it installs only what is missing and rebuilds only what changed.
set -euo pipefail
cd "$(dirname "$0")"
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
packages=(
  build-essential cmake ninja-build pkg-config
  libopencv-dev libjpeg-dev libpng-dev libeigen3-dev libceres-dev libcgal-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libspdlog-dev libfmt-dev
  gnuplot-nox chromium
  python3-dev pybind11-dev python3-numpy python3-pandas python3-pytest python3-matplotlib zlib1g-dev
  slurm-wlm munge
  python3-sphinx python3-breathe doxygen python3-myst-parser python3-nbsphinx pandoc python3-numpydoc furo
  jupyter-core jupyter-nbconvert python3-nbconvert python3-ipykernel python3-pil
  python3-venv python3-pip python3-setuptools python3-wheel
)
deps_only=0
for arg in "$@"; do
  case "$arg" in
    --deps-only) deps_only=1 ;;
    --with-peers) BIAX_WITH_PEERS=1 ;;
    --with-sanitizers) BIAX_WITH_SANITIZERS=1 ;;
    *) echo "setup.sh: unknown option '$arg' (expected --deps-only, --with-peers or --with-sanitizers)" >&2; exit 2 ;;
  esac
done
if [ "${BIAX_WITH_PEERS:-0}" = 1 ]; then packages+=(lammps); fi
if [ "${BIAX_WITH_SANITIZERS:-0}" = 1 ]; then packages+=(clang libclang-rt-14-dev libomp-14-dev llvm-14); fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
else
  echo "setup: all Debian packages present"
fi
[ "$deps_only" = 1 ] && exit 0

jobs=$(nproc 2>/dev/null || echo 2)
if [ ! -f build/CMakeCache.txt ]; then
  # BIAX_WERROR=ON (CI sets it): compiler warnings are errors.
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DBIAX_WERROR="${BIAX_WERROR:-OFF}"
fi
cmake --build build -j "$jobs"
echo "setup: built build/biax"
