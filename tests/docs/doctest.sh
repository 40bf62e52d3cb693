#!/usr/bin/env bash
# doctest.sh SOURCE PYTHON: runs the Examples of the biax module's docstrings (the Python
# reference shows them) with doctest, in a scratch folder that sees the repository's examples/ and
# sample_frames/ as the docstrings expect (paths relative to the repository). Fails if any example
# fails, or if there are none.
set -euo pipefail
source=$1 python=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
ln -s "$source/examples" "$work/examples"
ln -s "$source/sample_frames" "$work/sample_frames"
cd "$work"
"$python" - <<'PY'
import doctest, sys
import biax
result = doctest.testmod(biax, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
print(f"doctest: {result.attempted} examples of biax ({biax.__file__}), {result.failed} failed")
sys.exit(1 if result.failed or result.attempted < 10 else 0)
PY
