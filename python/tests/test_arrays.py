"""Any layout of the same numbers gives the same result; bad input raises ValueError
with the library's message."""
import numpy as np
import pytest

import shellspace as ss
from conftest import mesh


@pytest.fixture(scope="module")
def plates():
    A, F = mesh("collection/flat.obj")
    B, _ = mesh("collection/bent_x.obj")
    return A, B, F


def layouts(V):
    """The same n x 3 values as C, Fortran, strided and reversed-view arrays."""
    wide = np.zeros((V.shape[0], 7))
    wide[:, 1:7:2] = V
    yield V
    yield np.asfortranarray(V)
    yield wide[:, 1:7:2]  # a strided view
    yield V[::-1][::-1]  # negative strides twice
    yield V.tolist()


def test_layouts_and_index_types_give_identical_results(plates):
    A, B, F = plates
    reference_energy = ss.energy(A, B, F)
    reference_path, reference_report = ss.interpolate(A, B, F, 2)
    faces = [F, F.astype(np.int64), F.astype(np.uint32), np.asfortranarray(F.astype(np.int64)), F.tolist()]
    for a, b, f in zip(layouts(A), layouts(B), faces):
        assert ss.energy(a, b, f) == reference_energy
        path, report = ss.interpolate(a, b, f, 2)
        for x, y in zip(path, reference_path):
            np.testing.assert_array_equal(x, y)
        assert report["path_energy"] == reference_report["path_energy"]


def test_float32_is_widened_exactly(plates):
    A, B, F = plates
    a32, b32 = A.astype(np.float32), B.astype(np.float32)
    assert ss.energy(a32, b32, F) == ss.energy(a32.astype(np.float64), b32.astype(np.float64), F)


def test_results_are_new_arrays(plates):
    A, B, F = plates
    path, _ = ss.interpolate(A, B, F, 2)
    assert not np.shares_memory(path[0], A)
    path[0][0, 0] = 123.0
    assert A[0, 0] != 123.0


@pytest.mark.parametrize(
    "bad, message",
    [
        (lambda A, F: (A[:, :2], F), "V_undeformed: expected an n x 3 array, got shape"),
        (lambda A, F: (A.astype(np.int64), F), "V_undeformed: expected float64 coordinates, got dtype int64"),
        (lambda A, F: (A, F.astype(np.float64)), "F: expected integer vertex indices, got dtype float64"),
        (lambda A, F: (A, F[:, :2]), "F: expected an m x 3 array of vertex indices"),
        (lambda A, F: (np.where(np.arange(A.size).reshape(A.shape) == 4, np.nan, A), F),
         "V_undeformed: non-finite coordinate at vertex 1"),
        (lambda A, F: (A, np.where(F == 0, A.shape[0] + 5, F)), "out of range"),
        (lambda A, F: (A, F[:, ::-1]), None),  # flipped orientation is fine for the energy
    ],
)
def test_bad_input_raises_value_error(plates, bad, message):
    A, B, F = plates
    a, f = bad(A, F)
    if message is None:
        ss.energy(a, B, f)
        return
    with pytest.raises(ValueError, match=message):
        ss.energy(a, B, f)


def test_mismatched_connectivity_raises(plates):
    A, B, F = plates
    n = A.shape[0]
    with pytest.raises(ValueError, match=f"B: {n - 1} vertices, but the first shape has {n}"):
        ss.interpolate(A, B[:-1], F, 2)
    with pytest.raises(ValueError, match="vertex 289 is not used by any face"):
        ss.energy(np.vstack([A, [[9.0, 9.0, 9.0]]]), np.vstack([B, [[9.0, 9.0, 9.0]]]), F)
    inconsistent = F.copy()
    inconsistent[0] = inconsistent[0, ::-1]
    with pytest.raises(ValueError, match="orient"):
        ss.energy(A, B, inconsistent)


def test_fixed_vertices_are_checked(plates):
    A, B, F = plates
    n = A.shape[0]
    with pytest.raises(ValueError, match=rf"fixed: vertex index {n} out of range \[0, {n}\)"):
        ss.interpolate(A, B, F, 2, fixed=[n])
    with pytest.raises(ValueError, match=f"fixed: a boolean mask needs {n} entries, got 3"):
        ss.interpolate(A, B, F, 2, fixed=np.ones(3, dtype=bool))
    with pytest.raises(ValueError, match="fixed: expected an index array"):
        ss.interpolate(A, B, F, 2, fixed=[0.5])


def test_material_is_validated(plates):
    A, B, F = plates
    with pytest.raises(ValueError, match="material: mu must be finite and > 0"):
        ss.energy(A, B, F, mu=-1.0)
    with pytest.raises(ValueError, match="terms: 'bending' alone"):
        ss.interpolate(A, B, F, 2, terms="bending")
