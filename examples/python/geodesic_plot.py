"""A discrete geodesic between two shipped meshes, plotted with matplotlib.

    python3 examples/python/geodesic_plot.py [OUT.png] [DATA_DIR]

Interpolates the flat plate (data/plate.obj) into the bent one (data/plate_bent.obj)
with K = 4 steps and draws the K + 1 shapes side by side, each face coloured by the
dissipation of the step that ends there (the first shape by the first step's), next to
the dissipation K^2 W per step, which is constant along a geodesic.
"""
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt
import numpy as np
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

import shellspace as ss

out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "geodesic.png")
data = pathlib.Path(sys.argv[2] if len(sys.argv) > 2 else pathlib.Path(__file__).resolve().parents[2] / "data")

A, F = ss.read_mesh(str(data / "plate.obj"))
B, _ = ss.read_mesh(str(data / "plate_bent.obj"))
K = 4
path, report = ss.interpolate(A, B, F, K)
print(f"path energy {report['path_energy']:.6g}, length {report['length']:.6g}, {report['message']}")

per_face = [ss.dissipation(path[max(k - 1, 0)], path[max(k, 1)], F)["total"] * K * K for k in range(K + 1)]
top = max(d.max() for d in per_face)
figure = plt.figure(figsize=(3 * (K + 1), 4.5))
for k, shape in enumerate(path):
    axes = figure.add_subplot(2, K + 1, k + 1, projection="3d")
    faces = Poly3DCollection(shape[F], facecolors=plt.cm.viridis(per_face[k] / top), edgecolor="none")
    axes.add_collection3d(faces)
    low, high = np.vstack(path).min(axis=0), np.vstack(path).max(axis=0)
    axes.set(xlim=(low[0], high[0]), ylim=(low[1], high[1]), zlim=(low[2], high[2]), title=f"s_{k}")
    axes.set_axis_off()
steps = figure.add_subplot(2, 1, 2)
for key in ("membrane", "bending", "total"):
    steps.plot(range(1, K + 1), [s[key] for s in report["steps"]], marker="o", label=key)
steps.set(xlabel="step k", ylabel="dissipation K^2 W[s_{k-1}, s_k]", xticks=range(1, K + 1))
steps.legend()
figure.tight_layout()
figure.savefig(out, dpi=80)
print(f"wrote {out}")
