"""interpolate, extrapolate, exp and log against the tool, bit for bit."""
import re

import numpy as np
import pytest

import shellspace as ss
from conftest import DATA, mesh, same_shapes, same_summary


def test_interpolate_equals_the_tool(cli):
    A, F = mesh("plate.obj")
    B, _ = mesh("plate_bent.obj")
    tool, _ = cli("interpolate", DATA / "plate.obj", DATA / "plate_bent.obj", "--steps", 4)
    path, report = ss.interpolate(A, B, F, 4)
    assert len(path) == 5 and all(s.dtype == np.float64 and s.shape == A.shape for s in path)
    same_summary(report, tool)
    same_shapes(path, tool["files"])
    assert report["files"] == [] and report["converged"]


def test_interpolate_options_and_fixed_equal_the_tool(cli, tmp_path):
    A, F = mesh("hexagon.obj")
    B, _ = mesh("hexagon_bump.obj")
    fixed = np.arange(0, A.shape[0], 7)
    (tmp_path / "fixed.txt").write_text("\n".join(map(str, fixed)) + "\n")
    tool, _ = cli("interpolate", DATA / "hexagon.obj", DATA / "hexagon_bump.obj", "--steps", 2, "--fixed",
                  tmp_path / "fixed.txt", "--accuracy", "preview", "--bending-weight", 0.01, "--linear-solver",
                  "cholesky", "--no-coarse-to-fine", "--init", "paper")
    kwargs = dict(accuracy="preview", bending_weight=0.01, linear_solver="cholesky", coarse_to_fine=False,
                  init="paper")
    path, report = ss.interpolate(A, B, F, 2, fixed=fixed, **kwargs)
    same_summary(report, tool)
    same_shapes(path, tool["files"])
    mask = np.zeros(A.shape[0], dtype=bool)
    mask[fixed] = True
    path2, report2 = ss.interpolate(A, B, F, 2, fixed=mask, **kwargs)
    for a, b in zip(path, path2):
        np.testing.assert_array_equal(a, b)
    assert report2["fixed_vertices"] == len(fixed)


def test_extrapolate_equals_the_tool(cli):
    S0, F = mesh("hexagon.obj")
    S1, _ = mesh("hexagon_bump.obj")
    S1 = S0 + 0.1 * (S1 - S0)
    import tempfile, os
    with tempfile.TemporaryDirectory() as folder:
        s1_file = os.path.join(folder, "s1.obj")
        ss.write_mesh(s1_file, S1, F)
        tool, _ = cli("extrapolate", DATA / "hexagon.obj", s1_file, "--steps", 3)
    path, report = ss.extrapolate(S0, S1, F, 3)
    assert len(path) == 5
    same_summary(report, tool)
    same_shapes(path, tool["files"])


def test_exp_is_the_shot_from_s0_plus_v_over_k():
    S0, F = mesh("hexagon.obj")
    B, _ = mesh("hexagon_bump.obj")
    v = 0.3 * (B - S0)
    path, report = ss.exp(S0, v, F, 3)
    shot, shot_report = ss.extrapolate(S0, S0 + v / 3, F, 2)
    assert len(path) == 4 and report["converged"]
    for a, b in zip(path, shot):
        np.testing.assert_array_equal(a, b)
    assert [s["total"] for s in report["steps"]] == [s["total"] for s in shot_report["steps"]]


def test_log_is_k_times_the_geodesics_first_step_and_exp_inverts_it():
    A, F = mesh("collection/flat.obj")
    B, _ = mesh("collection/bent_x.obj")
    v, path, report = ss.log(A, B, F, 4)
    geodesic, geodesic_report = ss.interpolate(A, B, F, 4)
    for a, b in zip(path, geodesic):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(v, 4 * (path[1] - path[0]))
    assert report["path_energy"] == geodesic_report["path_energy"]
    shot, _ = ss.exp(A, v, F, 4)
    # Exp(Log) returns B up to the solvers' tolerances and a rigid motion (extrapolation.h).
    assert np.abs(rigidly_aligned(shot[-1], B) - B).max() < 1e-6 * np.abs(B - A).max()


def rigidly_aligned(moving, target):
    """The rotation and translation of `moving` closest to `target` (Kabsch), applied."""
    p, q = moving - moving.mean(axis=0), target - target.mean(axis=0)
    u, _, vt = np.linalg.svd(p.T @ q)
    d = np.sign(np.linalg.det(u @ vt))
    rotation = u @ np.diag([1.0, 1.0, d]) @ vt
    return p @ rotation + target.mean(axis=0)


def test_bad_names_raise_the_librarys_message():
    A, F = mesh("collection/flat.obj")
    with pytest.raises(ValueError, match="solver: expected newton or ceres, got 'bfgs'"):
        ss.interpolate(A, A, F, 2, solver="bfgs")
    with pytest.raises(ValueError, match="accuracy: expected preview, default or reference, got 'high'"):
        ss.extrapolate(A, A, F, 1, accuracy="high")
    with pytest.raises(ValueError, match="steps: expected >= 1"):
        ss.interpolate(A, A, F, 0)


def test_levels_equal_the_tool_and_give_the_single_level_geodesic(cli):
    A, F = mesh("plate.obj")
    B, _ = mesh("plate_bent.obj")
    tool, _ = cli("interpolate", DATA / "plate.obj", DATA / "plate_bent.obj", "--steps", 2, "--levels", 2)
    path, report = ss.interpolate(A, B, F, 2, levels=2)
    same_summary(report, tool)
    same_shapes(path, tool["files"])
    assert [level["vertices"] for level in report["levels"]][0] == A.shape[0]
    assert len(report["levels"]) == 2 and report["levels"][1]["vertices"] < A.shape[0]
    # The fine solve meets the single-level stopping rule, so the two geodesics differ by
    # about |H^-1| times the tolerance (tests/test_multires.cc): far below 1e-6 here.
    single, single_report = ss.interpolate(A, B, F, 2, levels=1)
    assert "levels" not in single_report and report["converged"] and single_report["converged"]
    assert np.abs(rigidly_aligned(path[1], single[1]) - single[1]).max() < 1e-6
    assert abs(report["path_energy"] - single_report["path_energy"]) < 1e-9 * single_report["path_energy"]
    # 'auto' is one level below 20000 vertices, and numpy integers are integers.
    _, auto_report = ss.interpolate(A, B, F, 2, levels="auto")
    assert auto_report["path_energy"] == single_report["path_energy"]
    _, _, numpy_report = ss.log(A, B, F, 2, levels=np.int64(2))
    assert numpy_report["path_energy"] == report["path_energy"]


@pytest.mark.parametrize("levels, message", [
    (0, "levels: must be in [1, 12] or auto, got 0"),
    (13, "levels: must be in [1, 12] or auto, got 13"),
    ("two", "levels: expected an integer in [1, 12] or auto, got two"),
    (2.5, "levels: expected an integer in [1, 12] or auto, got 2.5"),
    (True, "levels: expected an integer in [1, 12] or auto, got True"),
    (None, "levels: expected an integer in [1, 12] or auto, got None"),
])
def test_bad_levels_raise_the_tools_message(levels, message):
    A, F = mesh("collection/flat.obj")
    with pytest.raises(ValueError, match=re.escape(message)):
        ss.interpolate(A, A, F, 2, levels=levels)
    with pytest.raises(ValueError, match=re.escape(message)):
        ss.extrapolate(A, A, F, 1, levels=levels)


def test_extrapolation_levels_give_the_single_level_shot():
    A, F = mesh("plate.obj")
    B, _ = mesh("plate_bump.obj")
    S1 = A + 0.1 * (B - A)
    path, report = ss.extrapolate(A, S1, F, 2, levels=2)
    single, single_report = ss.extrapolate(A, S1, F, 2, levels=1)
    assert report["converged"] and single_report["converged"]
    for step, alone in zip(report["steps"], single_report["steps"]):
        assert "levels" not in alone
        assert [level["vertices"] for level in step["levels"]][0] == A.shape[0]
        assert len(step["levels"]) == 2 and step["levels"][1]["vertices"] < A.shape[0]
        assert step["residual"] <= step["tolerance"]
    # The fine step's stopping rule is the single-level one (tests/test_multires.cc).
    assert max(np.abs(p - q).max() for p, q in zip(path, single)) < 1e-7
    # 'auto' is one level.
    auto, auto_report = ss.extrapolate(A, S1, F, 2)
    assert "levels" not in auto_report["steps"][0]
    assert all((p == q).all() for p, q in zip(auto, single))


def test_time_limit_stops_the_solve_and_says_so():
    A, F = mesh("plate.obj")
    B, _ = mesh("plate_bent.obj")
    path, report = ss.interpolate(A, B, F, 2, time_limit=1e-9)
    assert not report["converged"] and report["termination"] == "time_limit" and report["iterations"] == 0
    np.testing.assert_array_equal(path[0], A)
    _, generous = ss.interpolate(A, B, F, 2, time_limit=1e6)
    assert generous["converged"]
    with pytest.raises(ValueError, match="time limit"):
        ss.interpolate(A, B, F, 2, time_limit=-1.0)
