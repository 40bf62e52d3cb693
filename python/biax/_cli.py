"""The `biax` command of a pip-installed biax (pyproject.toml's console entry point).

The command is the C++ executable, installed inside the package as biax/_biax beside the OpenCV
I/O plugin it loads; this runs it in place of the Python process, with the arguments as given.
"""
import os
import sys


def main():
    """Run the biax executable installed in this package with the command line's arguments.

    Returns
    -------
    int
        Only when the executable cannot be started (exec replaces this process otherwise): 3.

    Examples
    --------
    From a shell, after ``pip install .``::

        biax --version
    """
    here = os.path.dirname(os.path.abspath(__file__))
    exe = os.path.join(here, "_biax")
    if not os.access(exe, os.X_OK):
        print(f"biax: {exe}: the biax executable is not installed with this package "
              "(pip install . installs it; a build tree's package has none: run build/biax)", file=sys.stderr)
        return 3
    os.environ.setdefault("BIAX_OPENCV_IO_PLUGIN", os.path.join(here, "libbiax_opencv_io.so"))
    os.execv(exe, ["biax"] + sys.argv[1:])
    return 3


if __name__ == "__main__":
    sys.exit(main())
