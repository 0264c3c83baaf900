"""Reading meshes with meshio into shellspace, and writing a result with meshio.

    python3 examples/python/meshio_shapes.py [DATA_DIR] [OUT_DIR]

meshio reads many formats (OBJ, PLY, STL, VTK, ...) into points and cells; shellspace
takes the triangles as they are: V = points (n x 3 float64), F = the "triangle" cells.
This computes the elastic energy of rolling the shipped plate and the midpoint of the
geodesic from the plate to the bent plate, and writes the midpoint as VTU with its
per-face dissipation as cell data.
"""
import pathlib
import sys

import meshio
import numpy as np

import shellspace as ss

data = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[2] / "data")
out = pathlib.Path(sys.argv[2] if len(sys.argv) > 2 else ".")


def read(path):
    mesh = meshio.read(path)
    return mesh.points.astype(np.float64), mesh.cells_dict["triangle"]


A, F = read(data / "plate.obj")
rolled, _ = read(data / "plate_rolled.obj")
bent, _ = read(data / "plate_bent.obj")
w = ss.energy(A, rolled, F)
print(f"W[plate, rolled] = {w['total']:.12g} (membrane {w['membrane']:.6g}, bending {w['bending']:.6g})")

path, report = ss.interpolate(A, bent, F, 2)
midpoint = path[1]
d = ss.dissipation(A, midpoint, F)
out.mkdir(parents=True, exist_ok=True)
meshio.write(out / "midpoint.vtu", meshio.Mesh(midpoint, [("triangle", F)], cell_data={"dissipation": [d["total"]]}))
print(f"geodesic energy {report['path_energy']:.12g}; wrote {out / 'midpoint.vtu'}")
