#!/usr/bin/env python3
"""biax from Python in one page: track the shipped sample frames, plot r_m against eps_s, link a
feature table the way trackpy.link does. Run from anywhere:

    PYTHONPATH=build/python /usr/bin/python3 examples/quickstart.py --out quickstart_out

(with an installed biax, `python3 examples/quickstart.py --out quickstart_out`).
"""
import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt

import biax

here = pathlib.Path(__file__).resolve().parent
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--frames", default=str(here.parent / "sample_frames" / "disks"),
                    help="a folder of frames with a loads.csv (default: sample_frames/disks)")
parser.add_argument("--out", default="quickstart_out", help="output folder")
args = parser.parse_args()
out = pathlib.Path(args.out)
out.mkdir(parents=True, exist_ok=True)
frames = pathlib.Path(args.frames)

# 1. Track: trajectories (one row per sticker per frame) and rotation (one row per frame, joined
#    with the load log's strains).
trajectories, rotation = biax.track(frames, input_loads=str(frames / "loads.csv"))
print(f"biax {biax.__version__}: {trajectories['particle'].nunique()} particles in {len(rotation)} frames")
print(rotation[["frame", "eps_s", "r_m", "rotation_ratio"]].tail(3).to_string(index=False))

# 2. r_m against eps_s.
fig, ax = plt.subplots(figsize=(5, 3.5))
ax.plot(100 * rotation["eps_s"], rotation["r_m"], "o-", label="all")
ax.plot(100 * rotation["eps_s"], rotation["r_m_small"], ".--", label="small")
ax.plot(100 * rotation["eps_s"], rotation["r_m_big"], ".--", label="big")
ax.set_xlabel(r"$\varepsilon_s$ [%]")
ax.set_ylabel(r"$r_m$ [deg]")
ax.legend()
fig.tight_layout()
fig.savefig(out / "r_m.png", dpi=120)
print(f"wrote {out / 'r_m.png'}")

# 3. The stages on their own, trackpy style: locate in each frame, then link the table.
features = trajectories.attrs["features"]
linked = biax.link(features, search_range=8, memory=2)
print(f"linked {len(linked)} features into {linked['particle'].nunique()} particles "
      f"({100 * linked.attrs['link_summary']['linked_fraction']:.1f} % linked)")
assert linked["particle"].nunique() >= trajectories["particle"].nunique() * 0.9
linked.to_csv(out / "linked.csv", index=False)
