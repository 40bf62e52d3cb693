"""setuptools calling CMake, for `pip install .` (pyproject.toml): Debian has no scikit-build-core.

The extension biax._core is not compiled by setuptools. build_ext configures (when needed) and
builds the CMake targets biax, biax_python and biax_opencv_io, installs their `runtime` and
`python` components into a staging prefix (cmake --install --strip: no reference back to the build
tree), and copies into the package:

    biax/__init__.py, _cli.py, __main__.py        the Python side (python/biax/)
    biax/_core.<abi>.so                            the pybind11 module
    biax/libbiax_opencv_io.so                      the OpenCV I/O plugin (TIFF, BMP, video)
    biax/_biax                                     the biax executable, run by the `biax` entry point

The CMake build tree: $BIAX_BUILD_DIR if set; else build/ when it is a configured tree (what
setup.sh makes), so that an installed build is reused as it stands; else build-pip/, configured
here (Release, no tests or benchmarks). setuptools' own intermediate files go to
<build tree>/setuptools, so the source tree gets no build/lib.* or *.egg-info.
Jobs: $CMAKE_BUILD_PARALLEL_LEVEL (CMake's own variable), default all cores.
"""
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))


def cmake_version():
    with open(os.path.join(ROOT, "CMakeLists.txt"), encoding="utf-8") as f:
        m = re.search(r"project\(biax VERSION ([0-9.]+)", f.read())
    if not m:
        sys.exit("setup.py: no 'project(biax VERSION x.y.z)' in CMakeLists.txt")
    return m.group(1)


def cmake_build_dir():
    if os.environ.get("BIAX_BUILD_DIR"):
        return os.path.abspath(os.environ["BIAX_BUILD_DIR"])
    default = os.path.join(ROOT, "build")
    if os.path.exists(os.path.join(default, "CMakeCache.txt")):
        return default
    return os.path.join(ROOT, "build-pip")


BUILD_DIR = cmake_build_dir()


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def run(self):
        for ext in self.extensions:
            self.build_extension(ext)

    def build_extension(self, ext):
        build = BUILD_DIR
        if not os.path.exists(os.path.join(build, "CMakeCache.txt")):
            generator = ["-G", "Ninja"] if shutil.which("ninja") else []
            self.spawn(["cmake", "-S", ROOT, "-B", build, *generator, "-DCMAKE_BUILD_TYPE=Release",
                        "-DBIAX_BUILD_TESTS=OFF", "-DBIAX_BUILD_BENCH=OFF", "-DBIAX_BUILD_PYTHON=ON",
                        f"-DPython3_EXECUTABLE={sys.executable}"])
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL") or str(os.cpu_count() or 1)
        self.spawn(["cmake", "--build", build, "--target", "biax", "biax_python", "biax_opencv_io", "-j", jobs])

        suffix = sysconfig.get_config_var("EXT_SUFFIX")
        built = os.path.join(build, "python", "biax", "_core" + suffix)
        if not os.path.exists(built):
            found = [f for f in os.listdir(os.path.join(build, "python", "biax")) if f.startswith("_core")]
            sys.exit(f"setup.py: {build} built the module for another Python ({', '.join(found) or 'none'}), "
                     f"not this one ({sys.executable}, _core{suffix}): set BIAX_BUILD_DIR to a new folder")

        package = os.path.join(self.build_lib, "biax")
        os.makedirs(package, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix="biax_pip_stage_") as stage:
            for component in ("runtime", "python"):
                self.spawn(["cmake", "--install", build, "--prefix", stage, "--component", component, "--strip"])
            site = os.path.join(stage, "lib", "python3", "dist-packages", "biax")
            for name in os.listdir(site):
                if name.endswith(".py"):
                    continue  # build_py copies the sources
                target = self.get_ext_fullpath(ext.name) if name.startswith("_core") else os.path.join(package, name)
                shutil.copy2(os.path.join(site, name), target)
            shutil.copy2(os.path.join(stage, "bin", "biax"), os.path.join(package, "_biax"))
            os.chmod(os.path.join(package, "_biax"), 0o755)


setuptools_dir = os.path.join(BUILD_DIR, "setuptools")
os.makedirs(setuptools_dir, exist_ok=True)
setup(
    version=cmake_version(),
    packages=["biax"],
    package_dir={"": "python"},
    ext_modules=[CMakeExtension("biax._core")],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
    options={"build": {"build_base": setuptools_dir}, "egg_info": {"egg_base": setuptools_dir}},
)
