#!/usr/bin/env bash
# pip_install_test.sh SOURCE BUILD PYTHON (ctest pip.install): `pip install .` as the install guide
# gives it, in a fresh venv with the system's site packages, no index and no build isolation,
# reusing the CMake build tree BUILD (BIAX_BUILD_DIR; it is up to date, so only the install and
# the copy cost time). Then, from a folder outside both trees, `biax --version` (the console entry
# point) and `import biax; biax.track(...)` from the venv; then `pip uninstall biax`, after which
# the venv holds exactly the files it held before the install, and the source tree is as it was.
set -euo pipefail
source=$1 build=$2 python=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
start=$(date +%s)
"$python" -m venv --system-site-packages "$work/v"
(cd "$work/v" && find . | sort) >"$work/before.txt"
git_status() { git -C "$source" status --porcelain --untracked-files=all 2>/dev/null || true; }
git_status >"$work/source_before.txt"

cd "$source"
BIAX_BUILD_DIR="$build" CMAKE_BUILD_PARALLEL_LEVEL=1 "$work/v/bin/pip" install --no-build-isolation --no-index -q . \
  >"$work/pip.log" 2>&1 || { cat "$work/pip.log"; exit 1; }
echo "pip install: $(( $(date +%s) - start )) s"

mkdir "$work/elsewhere"
cd "$work/elsewhere"
version=$("$work/v/bin/biax" --version)
echo "$version"
[[ "$version" =~ ^biax\ [0-9]+\.[0-9]+\.[0-9]+\ \(git\ [0-9a-f]{7,}(-dirty)?\)$ ]] || { echo "unexpected --version: $version" >&2; exit 1; }
# The command's help names it `biax`, not the executable inside the package.
"$work/v/bin/biax" --help | grep -q '^Usage: biax ' || { echo "biax --help: the usage line does not name biax" >&2; exit 1; }
"$work/v/bin/biax" -q track "$source/sample_frames/disks/frame_0000[0-1].jpg" --out tracked
[ "$(tail -n +2 tracked/trajectories.csv | wc -l)" -gt 4000 ]
env -u PYTHONPATH "$work/v/bin/python" - "$source" "$work/v" <<'PY'
import os, sys
import biax
source, venv = sys.argv[1], sys.argv[2]
assert biax.__file__.startswith(venv), f"biax imported from {biax.__file__}, not from the venv {venv}"
t, r = biax.track(source + "/sample_frames/disks/frame_0000[0-1].jpg")
assert t["particle"].nunique() > 2000, t["particle"].nunique()
plugin = os.environ["BIAX_OPENCV_IO_PLUGIN"]
assert plugin.startswith(venv) and os.path.exists(plugin), plugin
# A BMP goes through the OpenCV plugin installed in the package.
import numpy as np
from PIL import Image
Image.fromarray(biax.read_image(source + "/sample_frames/disks/frame_00000.jpg")).save("frame.bmp")
assert biax.read_image("frame.bmp").shape == (2048, 2048, 3)
print("pip-installed module", biax.__version__, biax.__file__, len(t), "rows")
PY

cd "$work"
"$work/v/bin/pip" uninstall -y -q biax
(cd "$work/v" && find . | sort) >"$work/after.txt"
if ! diff -u "$work/before.txt" "$work/after.txt"; then
  echo "pip uninstall biax left the files above (+) behind, or removed those (-)" >&2
  exit 1
fi
git_status >"$work/source_after.txt"
if ! diff -u "$work/source_before.txt" "$work/source_after.txt"; then
  echo "pip install . left files in the source tree (above)" >&2
  exit 1
fi
echo "pip install test: ok ($(( $(date +%s) - start )) s)"
