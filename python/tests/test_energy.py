"""Meshes, the energy, its gradients and the dissipation against the tool and the library."""
import numpy as np
import pytest

import shellspace as ss
from conftest import DATA, mesh, same_summary


def test_read_mesh_types():
    V, F = mesh("plate.obj")
    assert V.dtype == np.float64 and V.shape == (441, 3) and V.flags.c_contiguous
    assert F.dtype == np.int32 and F.shape[1] == 3


@pytest.mark.parametrize("extension", ["obj", "ply"])
def test_write_mesh_reads_back_bit_for_bit(tmp_path, extension):
    V, F = mesh("plate_bent.obj")
    V = V + 1e-3 * np.sin(np.arange(V.size)).reshape(V.shape)  # 17 significant digits needed
    path = str(tmp_path / f"shape.{extension}")
    ss.write_mesh(path, V, F)
    V2, F2 = ss.read_mesh(path)
    np.testing.assert_array_equal(V2, V)
    np.testing.assert_array_equal(F2, F)


def test_read_mesh_error_names_the_file(tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    with pytest.raises(ValueError, match="bad.obj"):
        ss.read_mesh(str(bad))


@pytest.mark.parametrize("terms", ["both", "membrane", "bending"])
def test_energy_equals_the_tool(cli, terms):
    A, F = mesh("plate.obj")
    B, _ = mesh("plate_rolled.obj")
    tool, _ = cli("energy", DATA / "plate.obj", DATA / "plate_rolled.obj", "--terms", terms, "--bending-weight", 0.01)
    same_summary(ss.energy(A, B, F, terms=terms, bending_weight=0.01), tool)


def test_energy_thickness_is_eta_delta_squared():
    A, F = mesh("plate.obj")
    B, _ = mesh("plate_bent.obj")
    assert ss.energy(A, B, F, thickness=0.1) == ss.energy(A, B, F, bending_weight=0.1 * 0.1)
    with pytest.raises(ValueError, match="not both"):
        ss.energy(A, B, F, thickness=0.1, bending_weight=0.01)


def test_gradients_match_central_differences():
    A, F = mesh("collection/flat.obj")
    B, _ = mesh("collection/twisted.obj")
    gu, gd = ss.gradients(A, B, F, bending_weight=0.01)
    assert gu.shape == A.shape and gd.shape == B.shape
    rng = np.random.default_rng(1)
    for which, grad in ((0, gu), (1, gd)):
        direction = rng.standard_normal(A.shape)
        h = 1e-7  # (the flat plate's hinges make the third derivative large)
        shapes = [A.copy(), B.copy()]
        shapes[which] += h * direction
        plus = ss.energy(*shapes, F, bending_weight=0.01)["total"]
        shapes[which] -= 2 * h * direction
        minus = ss.energy(*shapes, F, bending_weight=0.01)["total"]
        slope = (plus - minus) / (2 * h)
        assert abs(slope - np.sum(grad * direction)) <= 1e-6 * abs(slope)


def test_gradient_of_the_undeformed_identity_is_zero():
    # W[s, .] has its minimum W = 0 at s~ = s: the deformed gradient vanishes there.
    A, F = mesh("hexagon_bump.obj")
    _, gd = ss.gradients(A, A, F)
    assert np.abs(gd).max() < 1e-12


def test_dissipation_equals_the_tools_per_face_data(cli, tmp_path):
    import csv
    import subprocess
    import os

    A, F = mesh("plate.obj")
    B, _ = mesh("plate_bent.obj")
    summary, out = cli("interpolate", DATA / "plate.obj", DATA / "plate_bent.obj", "--steps", 2)
    subprocess.run([os.environ["SHELLSPACE_CLI"], "render", str(out), "--data-only"], check=True,
                   stdout=subprocess.DEVNULL)
    path = [ss.read_mesh(f)[0] for f in summary["files"]]
    rows = list(csv.DictReader(open(out / "dissipation.csv")))
    for k in (1, 2):
        d = ss.dissipation(path[k - 1], path[k], F)
        mine = [r for r in rows if int(r["step"]) == k]
        assert len(mine) == F.shape[0]
        # The tool scales by K^2 = 4, a power of two: exact.
        for key, scale in (("area", 1), ("membrane", 4), ("bending", 4), ("total", 4)):
            np.testing.assert_array_equal(d[key] * scale, [float(r[key]) for r in mine])
    per_vertex = ss.dissipation(A, B, F, per="vertex")
    per_face = ss.dissipation(A, B, F)
    assert per_vertex["total"].shape == (A.shape[0],)
    assert abs(per_vertex["total"].sum() - per_face["total"].sum()) <= 1e-12 * per_face["total"].sum()
    w = ss.energy(A, B, F)
    assert abs(per_face["membrane"].sum() - w["membrane"]) <= 1e-12 * w["membrane"]


def test_gradients_and_vertex_dissipation_equal_the_library():
    import json
    import os
    import subprocess

    tool = os.environ.get("SHELLSPACE_REFERENCE")
    if not tool or not os.path.exists(tool):
        pytest.skip("the reference program is not built (SHELLSPACE_REFERENCE)")
    library = json.loads(subprocess.run([tool, DATA / "plate.obj", DATA / "plate_rolled.obj"], check=True,
                                        capture_output=True, text=True).stdout)
    A, F = mesh("plate.obj")
    B, _ = mesh("plate_rolled.obj")
    gu, gd = ss.gradients(A, B, F)
    np.testing.assert_array_equal(gu.ravel(), library["grad_undeformed"])
    np.testing.assert_array_equal(gd.ravel(), library["grad_deformed"])
    d = ss.dissipation(A, B, F, per="vertex")
    np.testing.assert_array_equal(d["total"], library["vertex_total"])
    np.testing.assert_array_equal(d["area"], library["vertex_area"])
