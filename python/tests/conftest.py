"""Shared fixtures of the Python tests (run by ctest through run.py, with
PYTHONPATH pointing at the build tree's copy of the package)."""
import os
import shutil
import subprocess

import numpy as np
import pytest

import hydrofiber as hf

SRC = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENES = os.path.join(SRC, "examples", "scenes")
# The paper's material in its units (d = 2a = 1, N m g = 1, pi eta = 1): docs/model.md §4.
A_RADIUS, ETA = 0.5, 0.3183098861837907
K, BEND, L0, DELTA, WEIGHT = 14.544, 0.91809, 1.01, 0.01, 0.25


@pytest.fixture
def cli():
    """Path of the hydrofiber command-line tool of the same build (HF_CLI)."""
    exe = os.environ.get("HF_CLI") or shutil.which("hydrofiber")
    if not exe:
        pytest.skip("HF_CLI not set and no hydrofiber on PATH")
    return exe


def run_cli(exe, *args, input_text=None):
    """Run the CLI; returns stdout (fails the test on a nonzero exit)."""
    p = subprocess.run([exe, *args], input=input_text, capture_output=True, text=True,
                       env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    assert p.returncode == 0, p.stderr
    return p.stdout


def s1_positions():
    """The bead centres of scene S1 at t = 0, built by the library itself."""
    with hf.Scene(os.path.join(SCENES, "S1.scene")) as sc, sc.build_system() as s:
        return s.positions


def paper_fiber(system, centre=(0.0, 0.0, 0.0), theta=1.92, phi=0.0):
    """One N = 4 fiber of the paper's material, with gravity."""
    system.add_straight_fiber(centre, theta, phi, 4, L0)
    return system


def paper_system():
    s = hf.System(A_RADIUS, ETA)
    paper_fiber(s)
    s.add(hf.Fene(K, L0, DELTA)).add(hf.Bending(BEND, L0)).add(hf.ConstantForce((0, 0, -WEIGHT)))
    return s
