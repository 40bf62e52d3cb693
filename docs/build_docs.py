#!/usr/bin/env python3
"""Builds biax's documentation site: OUT/html/index.html.

    docs/build_docs.py --build build [--out build/docs] [--notebooks build/docs/notebooks]

1. stages docs/ into OUT/src with the executed notebooks (OUT/notebooks, written by the
   notebook tests, tests/docs/run_notebook.py) and one C++ reference page per module, generated
   from the headers there are (so a new header cannot be left out);
2. runs Doxygen on the public headers (docs/Doxyfile.in, through docs/doxygen_filter.py) into
   OUT/doxygen/xml;
3. runs sphinx-build -W (every warning an error) into OUT/html, with the biax executable of the
   build (the configuration and command-line references are generated from it) and its Python
   package (autodoc).

Nothing is fetched from the network. Prints the time of each step. ctest docs.build runs it;
`cmake --build build --target docs` runs the notebooks and then it.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)

# The C++ reference's modules, in the order of the pipeline, with what each holds. A module folder
# with an include/ that is not here stops the build (add it here).
MODULES = {
    "common": "errors, atomic output files, CSV tables, TOML option schemas, gnuplot figures, the progress bar, the particle state file",
    "imageio": "JPEG and PNG through libjpeg-turbo and libpng; other formats and videos through OpenCV in a plugin loaded only when needed",
    "camera": "a camera's geometry: the lens model, plane poses and homographies, the checkerboard, and the calibration of a real camera",
    "tracking": "detection and refinement of the stickers, dots, linking, rotations, kinematics, the frame pipeline",
    "synthetic": "synthetic data with exact truth: the synthetic and supersampled cameras, the built-in scenario, ground truth and its score",
    "dem": "the 2D DEM engine: shapes, broad and narrow phase, the contact law, integrator, walls, servo, measures, checkpoints, VTK",
    "biaxial": "the biaxial test on the engine: generation, compression, shear, histories, maps",
    "calibrate": "calibration of G against experiments and validation",
    "analysis": "local strains and shear bands (Delaunay), Wadell roundness, curve fits, orthogonal distance regression",
    "study": "the roundness study: study files, the run table, executors, collect, the report",
}


def exported_modules():
    """The modules cmake/BiaxInstall.cmake exports as biax::<module>."""
    with open(os.path.join(SOURCE, "cmake", "BiaxInstall.cmake"), encoding="utf-8") as f:
        m = re.search(r"set\(BIAX_EXPORTED ([^)]*)\)", f.read())
    return set(m.group(1).split()) if m else set()


EXPORTED = exported_modules()


def step(name, start):
    print(f"build_docs: {name}: {time.monotonic() - start:.1f} s", flush=True)


def stage(out, notebooks):
    src = os.path.join(out, "src")
    shutil.rmtree(src, ignore_errors=True)
    shutil.copytree(HERE, src, ignore=shutil.ignore_patterns("_build", "__pycache__", "*.pyc"))
    # literalinclude of source files (the study file's documentation in study_config.h).
    os.symlink(SOURCE, os.path.join(src, "_source"))
    # The notebooks, executed.
    os.makedirs(os.path.join(src, "notebooks"))
    nb_source = os.path.join(SOURCE, "examples", "notebooks")
    for name in sorted(os.listdir(nb_source)):
        if not name.endswith(".ipynb"):
            continue
        executed = os.path.join(notebooks, name)
        if not os.path.exists(executed):
            sys.exit(f"build_docs: {executed}: the executed notebook is missing: run the notebook tests first "
                     f"(ctest --test-dir BUILD -L notebooks), or build the docs with cmake --build BUILD --target docs")
        if os.path.getmtime(executed) < os.path.getmtime(os.path.join(nb_source, name)):
            sys.exit(f"build_docs: {executed} is older than examples/notebooks/{name}: run the notebook tests again")
        shutil.copy(executed, os.path.join(src, "notebooks", name))
    return src


# Namespaces of the public headers that are implementation details, left out of the reference.
DETAIL_NAMESPACES = {"biax::dem::detail", "biax::dem::trig_detail", "std"}


def namespace_of(module):
    return "biax" if module == "common" else "biax::" + module


def cpp_pages(src, xml):
    """The C++ reference: a page per module, with each public header's description and then the
    module's namespace, every member once (Breathe's doxygenfile would declare the namespace
    again for every header). A namespace that is neither a module's nor a known detail stops the
    build, so nothing public can be left out."""
    import xml.etree.ElementTree as ET
    namespaces = {c.findtext("name") for c in ET.parse(os.path.join(xml, "index.xml")).getroot()
                  if c.get("kind") == "namespace"}
    modules = sorted(d for d in os.listdir(SOURCE) if os.path.isdir(os.path.join(SOURCE, d, "include", "biax", d)))
    unknown = [m for m in modules if m not in MODULES]
    if unknown:
        sys.exit(f"build_docs: modules {', '.join(unknown)} have public headers but no entry in MODULES (docs/build_docs.py)")
    orphans = namespaces - {namespace_of(m) for m in MODULES} - DETAIL_NAMESPACES
    if orphans:
        sys.exit(f"build_docs: namespaces {', '.join(sorted(orphans))} belong to no module page (docs/build_docs.py)")
    cpp = os.path.join(src, "reference", "cpp")
    os.makedirs(cpp, exist_ok=True)
    for i, m in enumerate(MODULES):
        headers = sorted(h for h in os.listdir(os.path.join(SOURCE, m, "include", "biax", m)) if h.endswith(".h"))
        target = (f"CMake target `biax::{m}`." if m in EXPORTED else
                  "Linked by the `biax` command; not exported to CMake (cmake/BiaxInstall.cmake).")
        ns = namespace_of(m)
        lines = [f"# {m}", "", MODULES[m][0].upper() + MODULES[m][1:] + ".", "",
                 f"Headers in `{m}/include/biax/{m}/`, namespace `{ns}`. {target}", "",
                 "## Headers", ""]
        for h in headers:
            lines += [f"### `biax/{m}/{h}`", "", "```{eval-rst}", f".. doxygenfile:: biax/{m}/{h}", "   :project: biax",
                      "   :sections: briefdescription detaileddescription", "```", ""]
        lines += [f"## Namespace `{ns}`", ""]
        if ns in namespaces:
            lines += ["```{eval-rst}", f".. doxygennamespace:: {ns}", "   :project: biax", "   :content-only:",
                      "   :members:", "   :undoc-members:", "```", ""]
        else:
            lines += ["(No declarations.)", ""]
        # Numbered so that the glob of reference/cpp.md lists them in the order of MODULES.
        with open(os.path.join(cpp, f"{i + 1:02d}-{m}.md"), "w", encoding="utf-8") as f:
            f.write("\n".join(lines))


def doxygen(out, python):
    xml_dir = os.path.join(out, "doxygen")
    shutil.rmtree(xml_dir, ignore_errors=True)
    os.makedirs(xml_dir)
    with open(os.path.join(HERE, "Doxyfile.in"), encoding="utf-8") as f:
        text = f.read().replace("@SOURCE@", SOURCE).replace("@OUTPUT@", xml_dir).replace("@PYTHON@", python)
    doxyfile = os.path.join(xml_dir, "Doxyfile")
    with open(doxyfile, "w", encoding="utf-8") as f:
        f.write(text)
    subprocess.run(["doxygen", doxyfile], check=True, cwd=xml_dir)
    return os.path.join(xml_dir, "xml")


def version(build):
    with open(os.path.join(SOURCE, "CMakeLists.txt"), encoding="utf-8") as f:
        m = re.search(r"project\(biax VERSION ([0-9.]+)", f.read())
    return m.group(1) if m else ""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", required=True, help="the CMake build folder (biax and python/biax in it)")
    parser.add_argument("--out", help="output folder (default BUILD/docs)")
    parser.add_argument("--notebooks", help="executed notebooks (default OUT/notebooks)")
    parser.add_argument("--python", default=sys.executable, help="interpreter for the Doxygen filter")
    args = parser.parse_args()
    build = os.path.abspath(args.build)
    out = os.path.abspath(args.out or os.path.join(build, "docs"))
    notebooks = os.path.abspath(args.notebooks or os.path.join(out, "notebooks"))
    binary = os.path.join(build, "biax")
    if not os.path.exists(binary):
        sys.exit(f"build_docs: {binary}: no biax executable in the build folder")
    t0 = time.monotonic()
    src = stage(out, notebooks)
    step("staged", t0)
    t = time.monotonic()
    xml = doxygen(out, args.python)
    cpp_pages(src, xml)
    step("doxygen", t)
    html = os.path.join(out, "html")
    doctrees = os.path.join(out, "doctrees")
    shutil.rmtree(html, ignore_errors=True)
    shutil.rmtree(doctrees, ignore_errors=True)
    env = dict(os.environ)
    env.update({"BIAX_BINARY": binary, "BIAX_DOXYGEN_XML": xml, "BIAX_VERSION": version(build),
                "PYTHONPATH": os.path.join(build, "python") + os.pathsep + env.get("PYTHONPATH", ""),
                "PYTHONDONTWRITEBYTECODE": "1", "MPLBACKEND": "Agg"})
    t = time.monotonic()
    subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", "-d", doctrees, src, html],
                   check=True, env=env)
    step("sphinx-build -W", t)
    pages = sum(1 for root, _, files in os.walk(html) for f in files
                if f.endswith(".html") and not root.startswith(os.path.join(html, "_")) and f not in ("genindex.html", "search.html"))
    step(f"done, {pages} pages in {html}", t0)


if __name__ == "__main__":
    main()
