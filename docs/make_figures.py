#!/usr/bin/env python3
"""The pictures of docs/figures/ from the outputs docs/make_figures.sh made in WORK: crops and
reductions of biax's own figures, and q/p against ε_s of the demo's two DEM runs drawn here.

    make_figures.py WORK OUT
"""
import os
import shutil
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from PIL import Image  # noqa: E402


def png(image, path, width=None, colours=256):
    """A small PNG: reduced to `width` px and to a palette of `colours`."""
    image = image.convert("RGB")
    if width and image.width > width:
        image = image.resize((width, round(image.height * width / image.width)), Image.LANCZOS)
    # Octree keeps the few saturated colours of a map (median cut turns them grey).
    image.quantize(colours, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE).save(path, optimize=True)


def main():
    work, out = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    demo = os.path.join(work, "demo")
    disks = os.path.join(demo, "samples", "disks", "overlays")
    lab = os.path.join(demo, "laboratory")

    # A tracked frame with its overlay: a 500 x 350 px crop of the last sample frame, full scale.
    png(Image.open(os.path.join(disks, "frame_9_annotated.jpg")).crop((800, 800, 1300, 1150)),
        os.path.join(out, "tracked_frame.png"))
    png(Image.open(os.path.join(disks, "rotation_map_frame_9.png")), os.path.join(out, "tracked_rotation_map.png"), 560, 64)
    shutil.copy(os.path.join(disks, "r_m.svg"), os.path.join(out, "tracked_r_m.svg"))

    # The DEM: the demo's circular-rod run.
    png(Image.open(os.path.join(lab, "circles", "figures", "rotation_map.png")), os.path.join(out, "rotation_map.png"), 800, 64)
    png(Image.open(os.path.join(lab, "circles", "figures", "force_chains.png")), os.path.join(out, "force_chains.png"), 640, 64)
    png(Image.open(os.path.join(lab, "circles", "figures", "stress_strain.png")), os.path.join(out, "stress_strain.png"), None, 64)

    # q/p against eps_s, disks and hexagons.
    fig, ax = plt.subplots(figsize=(5.6, 3.6))
    for name, label in [("circles", "disks"), ("hexagons", "hexagons")]:
        h = pd.read_csv(os.path.join(lab, name, "history.csv"))
        ax.plot(100 * h.eps_s, h.q_over_p, label=label)
    ax.set(xlabel="ε_s [%]", ylabel="q/p", xlim=(0, None), ylim=(0, None))
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    plt.rcParams["svg.fonttype"] = "none"
    fig.savefig(os.path.join(out, "q_over_p.svg"))

    # Calibration and validation.
    png(Image.open(os.path.join(demo, "calibration", "figures", "fit_circles_q_over_p.png")), os.path.join(out, "calibration_fit.png"), None, 64)
    png(Image.open(os.path.join(demo, "validation", "figures", "validation_hexagons_q_over_p.png")), os.path.join(out, "validation.png"), None, 64)

    # The reduced study: M_cs against R, the study's own figure.
    shutil.copy(os.path.join(work, "study", "figures", "m_cs_vs_roundness_walls.svg"), os.path.join(out, "m_cs_vs_roundness.svg"))

    # A rendered checkerboard view.
    png(Image.open(os.path.join(work, "boards", "board_00.png")), os.path.join(out, "checkerboard.png"), 400, 16)

    for f in sorted(os.listdir(out)):
        print(f"make_figures: {out}/{f}: {os.path.getsize(os.path.join(out, f))} bytes")


if __name__ == "__main__":
    main()
