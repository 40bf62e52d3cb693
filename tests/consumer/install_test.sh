#!/usr/bin/env bash
# install_test.sh BUILD PREFIX SOURCE PYTHON: installs BUILD into PREFIX (emptied first), then uses
# the installed biax from a folder outside both trees. Run by ctest (install.tree).
set -euo pipefail
build=$1 prefix=$2 source=$3 python=${4:-none}
rm -rf "$prefix"
mkdir -p "$prefix"
[ -z "$(ls -A "$prefix")" ]
cmake --install "$build" --prefix "$prefix" >/dev/null
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
version=$("$prefix/bin/biax" --version)
echo "$version"
[[ "$version" =~ ^biax\ [0-9]+\.[0-9]+\.[0-9]+\ \(git\ [0-9a-f]{7,}(-dirty)?\)$ ]] || { echo "unexpected --version: $version" >&2; exit 1; }
# The plugin must come from the install tree, not from the build tree the binary was built in.
[ -f "$prefix/lib/biax/libbiax_opencv_io.so" ]
"$prefix/bin/biax" -q track "$source/sample_frames/disks" --out tracked
[ "$(tail -n +2 tracked/trajectories.csv | wc -l)" -gt 20000 ]
head -1 tracked/trajectories.csv | grep -q '^frame,particle,x,y,r,size,angle,theta'
if [ "$python" != none ]; then
PYTHONPATH="$prefix/lib/python3/dist-packages" "$python" - "$source" "$prefix" <<'PY'
import sys, biax
t, r = biax.track(sys.argv[1] + "/sample_frames/disks/frame_0000[0-1].jpg")
assert t["particle"].nunique() > 2000, t["particle"].nunique()
assert biax.__file__.startswith(sys.argv[2]), biax.__file__
print("installed python module", biax.__version__, biax.__file__, len(t), "rows")
PY
fi
echo "install test: ok ($prefix)"
