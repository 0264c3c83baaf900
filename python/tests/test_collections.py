"""modes, mean, distances, pga and project against the tool, bit for bit."""
import os
import re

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


DIST_NAMES = ["flat.obj", "bent_x.obj", "twisted.obj"]


def test_distances_equal_the_tool(cli):
    tool, out = cli("distances", *[C / n for n in DIST_NAMES], "--steps", 2, "--both-directions", "--workers", 2)
    shapes = [mesh(f"collection/{n}") for n in DIST_NAMES]
    D, E, report = ss.distances([V for V, _ in shapes], shapes[0][1], steps=2, both_directions=True, workers=2)
    same_summary(report, tool, ignore=("shapes",))
    assert report["shapes"] == ["shapes[0]", "shapes[1]", "shapes[2]"]
    np.testing.assert_array_equal(D, np.array(tool["distances"]))
    np.testing.assert_array_equal(E, np.array(tool["energies"]))
    assert D.dtype == np.float64 and D.shape == (3, 3)


def test_distances_levels_equal_the_tool_and_the_single_level_energies(cli):
    tool, _ = cli("distances", *[C / n for n in DIST_NAMES], "--steps", 2, "--levels", 2, "--workers", 2)
    shapes = [mesh(f"collection/{n}") for n in DIST_NAMES]
    V = [V for V, _ in shapes]
    D, E, report = ss.distances(V, shapes[0][1], steps=2, levels=2, workers=2)
    same_summary(report, tool, ignore=("shapes",))
    np.testing.assert_array_equal(E, np.array(tool["energies"]))
    _, E1, _ = ss.distances(V, shapes[0][1], steps=2, levels=1, workers=2)
    np.testing.assert_allclose(E, E1, rtol=1e-9, atol=0)


def test_distances_do_not_depend_on_the_workers_and_report_progress():
    shapes = [mesh(f"collection/{n}") for n in DIST_NAMES]
    lines = []
    # (Two workers and more: one worker may leave OpenBLAS threaded, which changes the last bits.)
    D1, _, _ = ss.distances([V for V, _ in shapes], shapes[0][1], steps=2, workers=2, progress=lines.append)
    D3, _, r = ss.distances([V for V, _ in shapes], shapes[0][1], steps=2, workers=3)
    np.testing.assert_array_equal(D1, D3)
    assert r["workers"] == 3
    assert len(lines) == 3 and lines[-1].startswith("distances: pair 3 of 3")


def test_pga_equals_the_tool(cli, tmp_path):
    names = ["flat.obj", "bent_x.obj", "twisted.obj", "bent_y.obj"]
    tool, out = cli("pga", *[C / n for n in names], "--steps", 2)
    shapes = [mesh(f"collection/{n}") for n in names]
    F = shapes[0][1]
    model, report = ss.pga([V for V, _ in shapes], F, steps=2, save_model=tmp_path / "model")
    same_summary(report, tool, ignore=("shape",))
    V, _ = ss.read_mesh(str(out / "mean.obj"))
    np.testing.assert_array_equal(model["mean"], V)
    np.testing.assert_array_equal(model["variances"], np.array(tool["variances"]))
    assert len(model["modes"]) == tool["rank"]
    # The principal geodesics' concurrent shots differ between two runs of the tool itself
    # in the last bits, so these agree to rounding only.
    for j, entry in enumerate(tool["principal_geodesics"]):
        assert len(entry["files"]) == len(model["principal_geodesics"][j])
        for shape, file in zip(model["principal_geodesics"][j], entry["files"]):
            W, _ = ss.read_mesh(str(out / file) if not os.path.isabs(file) else file)
            np.testing.assert_allclose(shape, W, rtol=0, atol=1e-12)
    # The saved model projects as the tool's.
    T, _ = mesh("collection/twisted_back.obj")
    c_py, _, _ = ss.project(T, F, str(tmp_path / "model"), 2)
    c_tool, _, _ = ss.project(T, F, str(out / "model"), 2)
    np.testing.assert_array_equal(c_py, c_tool)


def test_pga_at_a_base_point_with_fewer_modes():
    shapes = [mesh(f"collection/{n}")[0] for n in DIST_NAMES]
    F = mesh("collection/flat.obj")[1]
    model, report = ss.pga(shapes, F, steps=2, base=shapes[0], modes=1, sigmas=[1.0], threads=2)
    assert report["base"] == "base" and "mean" not in report
    assert len(model["principal_geodesics"]) == 1 and len(model["principal_geodesics"][0]) == 1
    assert report["principal_geodesics"][0]["sigma_multiples"] == [1.0]


@pytest.mark.parametrize("call, message", [
    (lambda S, F: ss.distances(S[:1], F), "distances: give at least 2 shapes"),
    (lambda S, F: ss.distances(S, F, steps=0), "distances: the number of steps K must be >= 1, got 0"),
    (lambda S, F: ss.distances(S, F, workers=-1), "distances: num_workers must be >= 0"),
    (lambda S, F: ss.distances([S[0], S[1][:-1]], F), "shapes[1]"),
    (lambda S, F: ss.pga(S, F, steps=0), "steps: expected >= 1, got 0"),
    (lambda S, F: ss.pga(S, F, modes=3), "modes: expected 0 .. 2, got 3"),
    (lambda S, F: ss.pga(S, F, sigmas=[]), "sigmas: give at least one"),
    (lambda S, F: ss.pga(S, F, weights=[1.0]), "weights"),
    (lambda S, F: ss.pga(S, F, levels=0), "levels: must be in [1, 12] or auto, got 0"),
    (lambda S, F: ss.distances(S, F, levels="many"), "levels: expected an integer in [1, 12] or auto, got many"),
])
def test_collections_bad_input_raises_value_error(call, message):
    S = [mesh(f"collection/{n}")[0] for n in DIST_NAMES]
    F = mesh("collection/flat.obj")[1]
    with pytest.raises(ValueError, match=re.escape(message)):
        call(S, F)
