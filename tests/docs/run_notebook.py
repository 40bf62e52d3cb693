#!/usr/bin/env python3
"""Executes one notebook of examples/notebooks with `jupyter nbconvert --execute` and checks its
outputs: no cell failed, it drew at least the figures it should, and every number it reports on
its `BIAX_CHECK {json}` line lies in the range tests/docs/notebook_checks.json gives.

    run_notebook.py NOTEBOOK --out DIR [--checks FILE]

The executed notebook is written to DIR/<name>.ipynb (the documentation includes it from there:
docs/build_docs.py), the files the notebook makes to DIR/<name>_outputs/. The environment gives
the notebook the biax package (PYTHONPATH), the biax command (BIAX_BINARY) and the repository
(BIAX_SOURCE_DIR).
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def fail(message):
    print(f"run_notebook: {message}", file=sys.stderr)
    sys.exit(1)


def outputs(notebook):
    for cell in notebook["cells"]:
        if cell["cell_type"] == "code":
            for output in cell.get("outputs", []):
                yield cell, output


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("notebook")
    parser.add_argument("--out", required=True)
    parser.add_argument("--checks", default=os.path.join(HERE, "notebook_checks.json"))
    parser.add_argument("--jupyter", default=shutil.which("jupyter") or "/usr/bin/jupyter")
    args = parser.parse_args()
    name = os.path.splitext(os.path.basename(args.notebook))[0]
    with open(args.checks, encoding="utf-8") as f:
        checks = json.load(f)
    if name not in checks:
        fail(f"{name}: no entry in {args.checks}: every notebook's outputs are checked")
    spec = checks[name]

    os.makedirs(args.out, exist_ok=True)
    executed = os.path.join(args.out, name + ".ipynb")
    if os.path.exists(executed):
        os.remove(executed)
    files = os.path.join(args.out, name + "_outputs")
    shutil.rmtree(files, ignore_errors=True)
    with tempfile.TemporaryDirectory(prefix="biax_jupyter_") as tmp:
        env = dict(os.environ)
        env.update({"BIAX_NOTEBOOK_OUT": files, "JUPYTER_RUNTIME_DIR": os.path.join(tmp, "runtime"),
                    "IPYTHONDIR": os.path.join(tmp, "ipython"), "MPLCONFIGDIR": os.path.join(tmp, "mpl"),
                    "PYTHONDONTWRITEBYTECODE": "1"})
        env.pop("MPLBACKEND", None)  # the notebook draws inline
        start = time.monotonic()
        run = subprocess.run([args.jupyter, "nbconvert", "--to", "notebook", "--execute",
                              "--ExecutePreprocessor.timeout=300", "--ExecutePreprocessor.kernel_name=python3",
                              "--output-dir", args.out, "--output", name + ".ipynb", args.notebook], env=env)
        seconds = time.monotonic() - start
    if run.returncode != 0:
        fail(f"{name}: jupyter nbconvert --execute failed (exit {run.returncode}); the failing cell is above")
    with open(executed, encoding="utf-8") as f:
        notebook = json.load(f)

    errors = [o for _, o in outputs(notebook) if o.get("output_type") == "error"]
    if errors:
        fail(f"{name}: a cell raised {errors[0].get('ename')}: {errors[0].get('evalue')}")
    figures = sum(1 for _, o in outputs(notebook) if "image/png" in o.get("data", {}))
    if figures < spec["figures"]:
        fail(f"{name}: {figures} figures drawn, expected at least {spec['figures']}")
    reported = None
    for _, o in outputs(notebook):
        if o.get("output_type") == "stream":
            for line in "".join(o.get("text", "")).splitlines():
                if line.startswith("BIAX_CHECK "):
                    reported = json.loads(line[len("BIAX_CHECK "):])
    if reported is None:
        fail(f"{name}: no BIAX_CHECK line in the outputs")
    bad = []
    for key, (lo, hi) in spec["ranges"].items():
        if key not in reported:
            bad.append(f"{key}: not reported")
        elif not (isinstance(reported[key], (int, float)) and lo <= reported[key] <= hi):
            bad.append(f"{key} = {reported[key]!r}, expected within [{lo}, {hi}]")
    unchecked = sorted(set(reported) - set(spec["ranges"]))
    if unchecked:
        bad.append(f"reported but given no range: {', '.join(unchecked)}")
    if bad:
        fail(f"{name}: " + "; ".join(bad))
    print(f"run_notebook: {name}: executed in {seconds:.1f} s, {figures} figures, "
          + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in reported.items()))


if __name__ == "__main__":
    main()
