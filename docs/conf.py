# Sphinx configuration of biax's documentation site. Built by docs/build_docs.py (ctest docs.build,
# or `cmake --build build --target docs`), which stages this folder with the executed notebooks,
# runs Doxygen for the C++ headers and then sphinx-build -W on the staged copy. It needs, from the
# environment that script sets:
#   BIAX_BINARY       the biax executable: the configuration reference is generated from its
#                     `--print-schema` output (docs/_ext/biax_config.py);
#   BIAX_DOXYGEN_XML  Doxygen's XML of the public headers, for Breathe;
#   PYTHONPATH        the built Python package (build/python), for autodoc.
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "_ext"))

project = "biax"
author = "the biax authors"
copyright = "the biax authors"
release = os.environ.get("BIAX_VERSION", "")
version = release

extensions = [
    "myst_parser",
    "nbsphinx",
    "breathe",
    "numpydoc",
    "sphinx.ext.autodoc",
    "biax_config",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_source", "**.ipynb_checkpoints", "results", "README.md"]
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

# The notebooks come executed (ctest docs.notebook.*, outputs checked there); never run here.
nbsphinx_execute = "never"
nbsphinx_allow_errors = False

# Python API: numpydoc docstrings, validated so that a public function without its parameters,
# returns or example fails the build (-W turns these warnings into errors).
numpydoc_show_class_members = False
numpydoc_validation_checks = {"PR01", "PR02", "PR03", "RT01", "EX01", "SS01", "GL08"}
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True}

# C++ API: Doxygen's XML of the public headers (docs/Doxyfile.in, docs/doxygen_filter.py).
breathe_projects = {"biax": os.environ.get("BIAX_DOXYGEN_XML", "")}
breathe_default_project = "biax"
breathe_default_members = ("members",)
breathe_show_include = True
cpp_index_common_prefix = ["biax::"]
# GCC's restrict qualifier (dem/trig.h), which the C++ domain does not know.
cpp_id_attributes = ["__restrict"]

html_theme = "furo"
html_title = "biax"
html_static_path = []
html_show_sourcelink = False
html_copy_source = False
# Nothing is loaded from the network: formulas are written in text (ε_s, q/p), and nbsphinx's
# require.js is not needed (no widgets). tests/docs/check_site.py fails a page that loads a
# script, style sheet or image from elsewhere.
nbsphinx_requirejs_path = ""
nbsphinx_assume_equations = False  # MathJax (from a CDN) only on a page with equations: none has
