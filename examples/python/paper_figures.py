#!/usr/bin/python3
"""The paper's figures from Python: run scenes S1-S4 and plot the horizontal
and vertical centre distances dH, dZ and the projected angles theta~ of the
two fibers against time, as a user of the `hydrofiber` package would.

    /usr/bin/python3 examples/python/paper_figures.py [--out DIR] [--t-end T]
                                                      [--mobility multipole|rp|free]

Writes DIR/S1 ... DIR/S4 (observables.csv, run.txt, final.scene: the runs'
files, refused if DIR holds earlier runs unless --overwrite) and the figures
DIR/dH.png, DIR/dZ.png, DIR/thetat.png; prints one summary line a scene.
Needs Debian's python3-matplotlib. The full paper runs (t_end 1600,
multipole) take a few minutes on one core; --t-end 100 --mobility rp is quick.
"""
from __future__ import annotations

import argparse
import os
import sys
from typing import Dict, List

import numpy as np

import hydrofiber as hf

SCENES = ("S1", "S2", "S3", "S4")


def scene_path(name: str) -> str:
    """The scene file: the installed copy, else the repository's examples/scenes."""
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scenes")
    for d in (hf.scenes_dir(), here):
        if d and os.path.exists(os.path.join(d, name + ".scene")):
            return os.path.join(d, name + ".scene")
    sys.exit(f"paper_figures: cannot find {name}.scene (installed scenes or examples/scenes)")


def run_all(out: str, t_end: float, mobility: str, overwrite: bool) -> Dict[str, Dict[str, np.ndarray]]:
    runs = {}
    for name in SCENES:
        res = hf.run_scene(scene_path(name), os.path.join(out, name), overwrite=overwrite,
                           t_end=t_end, mobility=mobility)
        st = res["stats"]
        print(f"{name}: t_final {st['t_final']:g} ({st['stop_reason']}), {st['steps']} steps, "
              f"dH {res['dH'][0]:.6g} -> {res['dH'][-1]:.6g}, dZ {res['dZ'][0]:.6g} -> "
              f"{res['dZ'][-1]:.6g}, theta~1 {res['thetat1'][-1]:.6g} deg, "
              f"theta~2 {res['thetat2'][-1]:.6g} deg")
        runs[name] = res
    return runs


def plot(runs: Dict[str, Dict[str, np.ndarray]], out: str, title: str) -> List[str]:
    import matplotlib
    matplotlib.use("Agg")  # files only, no display needed
    import matplotlib.pyplot as plt

    written = []
    for key, label in (("dH", r"$\Delta H / d$"), ("dZ", r"$\Delta Z / d$")):
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for name, res in runs.items():
            ax.plot(res["t"], res[key], label=name)
        ax.set(xlabel=r"$t / \tau$", ylabel=label, title=title)
        ax.grid(True, alpha=0.3)
        ax.legend()
        path = os.path.join(out, key + ".png")
        fig.savefig(path, dpi=120, bbox_inches="tight")
        plt.close(fig)
        written.append(path)
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for ax, (name, res) in zip(axes.flat, runs.items()):
        ax.plot(res["t"], res["thetat1"], label="fiber 1")
        ax.plot(res["t"], res["thetat2"], "--", label="fiber 2")
        ax.set(title=name, ylabel=r"$\tilde\theta$ / deg")
        ax.grid(True, alpha=0.3)
        ax.legend()
    for ax in axes[-1]:
        ax.set_xlabel(r"$t / \tau$")
    fig.suptitle(title)
    path = os.path.join(out, "thetat.png")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    written.append(path)
    return written


def main(argv: List[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="hydrofiber-figures", help="output folder (default %(default)s)")
    ap.add_argument("--t-end", type=float, default=1600.0, help="end time in tau (default 1600)")
    ap.add_argument("--mobility", default="multipole", choices=("multipole", "rp", "free"))
    ap.add_argument("--overwrite", action="store_true", help="replace the runs of an earlier call")
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    try:
        runs = run_all(a.out, a.t_end, a.mobility, a.overwrite)
    except hf.OutputExistsError as e:
        print(f"paper_figures: {e.message} (here: --overwrite)", file=sys.stderr)
        return 2
    for path in plot(runs, a.out, f"hydrofiber {hf.__version__}, {a.mobility}"):
        print("wrote", path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
