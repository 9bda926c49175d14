"""examples/python/paper_figures.py runs S1-S4 (short, Rotne-Prager), writes
the three figures and prints numbers that are the runs' own."""
import os
import subprocess
import sys

import pytest

import hydrofiber as hf
from conftest import SCENES, SRC

SCRIPT = os.path.join(SRC, "examples", "python", "paper_figures.py")


def test_paper_figures(tmp_path):
    pytest.importorskip("matplotlib", reason="Debian: apt-get install python3-matplotlib")
    out = tmp_path / "figs"
    args = [sys.executable, SCRIPT, "--out", os.fspath(out), "--t-end", "8", "--mobility", "rp"]
    p = subprocess.run(args, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    for f in ("dH.png", "dZ.png", "thetat.png"):
        assert (out / f).stat().st_size > 10_000  # a real plot, not an empty canvas
    lines = p.stdout.splitlines()
    for name, line in zip(("S1", "S2", "S3", "S4"), lines):
        ref = hf.run_scene(os.path.join(SCENES, name + ".scene"), t_end=8, mobility="rp")
        assert line.startswith(f"{name}: t_final 8 (t_end), {ref['stats']['steps']} steps, ")
        assert f"-> {ref['dH'][-1]:.6g}, dZ" in line and f"theta~2 {ref['thetat2'][-1]:.6g} deg" in line
    again = subprocess.run(args, capture_output=True, text=True)  # the runs are not overwritten
    assert again.returncode == 2 and "--overwrite" in again.stderr
