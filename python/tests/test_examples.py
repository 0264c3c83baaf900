"""The examples in examples/python run and write what they say."""
import os
import pathlib
import subprocess
import sys

import numpy as np

import shellspace as ss
from conftest import DATA

EXAMPLES = pathlib.Path(os.environ.get("SHELLSPACE_EXAMPLES",
                                       pathlib.Path(__file__).resolve().parents[2] / "examples" / "python"))


def run(script, *args):
    return subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)], check=True,
                          capture_output=True, text=True).stdout


def test_geodesic_plot_writes_a_png(tmp_path):
    png = tmp_path / "geodesic.png"
    output = run("geodesic_plot.py", png, DATA)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "path energy" in output


def test_meshio_example_reads_what_read_mesh_reads(tmp_path):
    import meshio

    output = run("meshio_shapes.py", DATA, tmp_path)
    A, F = ss.read_mesh(str(DATA / "plate.obj"))
    B, _ = ss.read_mesh(str(DATA / "plate_rolled.obj"))
    assert f"{ss.energy(A, B, F)['total']:.12g}" in output
    midpoint = meshio.read(tmp_path / "midpoint.vtu")
    path, _ = ss.interpolate(A, ss.read_mesh(str(DATA / "plate_bent.obj"))[0], F, 2)
    np.testing.assert_array_equal(midpoint.points, path[1])
