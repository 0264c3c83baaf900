"""modes and mean against the tool, bit for bit."""
import numpy as np
import pytest

import shellspace as ss
from conftest import DATA, mesh, same_summary

C = DATA / "collection"


def test_modes_equal_the_tool(cli):
    V, F = mesh("collection/bent_xy.obj")
    tool, _ = cli("modes", C / "bent_xy.obj", "--modes", 4)
    values, modes, report = ss.modes(V, F, 4)
    same_summary(report, tool)
    assert values.tolist() == [m["eigenvalue"] for m in tool["modes"]]
    assert len(modes) == 4 and modes[0].shape == V.shape
    # M-orthonormal: the lumped masses are a third of the face areas at each vertex.
    area = ss.dissipation(V, V, F)["area"]
    mass = np.zeros(V.shape[0])
    for c in range(3):
        np.add.at(mass, F[:, c], area / 3)
    gram = np.array([[np.sum(mass[:, None] * a * b) for b in modes] for a in modes])
    np.testing.assert_allclose(gram, np.eye(4), atol=1e-8)


def test_elastic_average_equals_the_tool(cli):
    names = ["flat.obj", "bent_x.obj", "twisted.obj"]
    shapes = [mesh("collection/" + n)[0] for n in names]
    F = mesh("collection/flat.obj")[1]
    tool, _ = cli("mean", *[C / n for n in names], "--weights", 1, 2, 1)
    mean, paths, report = ss.mean(shapes, F, weights=[1, 2, 1])
    same_summary(report, tool, ignore=("start",))
    assert paths == [] and report["mean"] == "elastic"
    np.testing.assert_array_equal(mean, ss.read_mesh(tool["files"][0])[0])


def test_geodesic_mean_equals_the_tool(cli):
    names = ["bent_x.obj", "bent_y.obj"]
    shapes = np.stack([mesh("collection/" + n)[0] for n in names])  # a k x n x 3 array works too
    F = mesh("collection/flat.obj")[1]
    tool, _ = cli("mean", *[C / n for n in names], "--geodesic", "--steps", 2)
    mean, paths, report = ss.mean(shapes, F, 2)
    same_summary(report, tool)
    np.testing.assert_array_equal(mean, ss.read_mesh(tool["files"][0])[0])
    assert len(paths) == 2 and len(paths[0]) == 3
    np.testing.assert_array_equal(paths[1][0], shapes[1])


def test_project_equals_the_tool(cli):
    names = ["flat.obj", "bent_x.obj", "twisted.obj", "bent_y.obj"]
    _, out = cli("pga", *[C / n for n in names], "--steps", 2)
    model = out / "model"
    tool, _ = cli("project", C / "twisted_more.obj", "--model", model, "--modes", 2)
    V, F = mesh("collection/twisted_more.obj")
    coefficients, reconstruction, report = ss.project(V, F, str(model), 2)
    same_summary(report, tool, ignore=("shape", "model"))
    assert coefficients.tolist() == tool["coefficients"]
    np.testing.assert_array_equal(reconstruction, ss.read_mesh(tool["files"][0])[0])
    with pytest.raises(ValueError, match="F: not the connectivity of the model"):
        ss.project(V, F[:, [1, 2, 0]][::-1], str(model), 2)
