"""Shared fixtures of the biax Python tests (run by ctest: PYTHONPATH=build/python, BIAX_BINARY
and BIAX_SOURCE_DIR set by python/CMakeLists.txt)."""
import os
import pathlib
import subprocess

import pytest

SOURCE = pathlib.Path(os.environ.get("BIAX_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BINARY = os.environ.get("BIAX_BINARY", str(SOURCE / "build" / "biax"))


def run_cli(*args, check=True):
    """Runs the biax executable; returns the CompletedProcess (text)."""
    p = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"biax {' '.join(map(str, args))} failed ({p.returncode}): {p.stderr}")
    return p


def cli_error(*args):
    """The one-line message of a failing biax command, without the "biax: " prefix."""
    p = run_cli(*args, check=False)
    assert p.returncode != 0, f"biax {' '.join(map(str, args))} succeeded"
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("biax: "), line
    return line[len("biax: "):]


@pytest.fixture
def source():
    return SOURCE
