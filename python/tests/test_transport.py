"""transport, combine, holonomy and triangle against the tool, bit for bit, on the
16 x 16 plates of data/collection."""
import numpy as np

import shellspace as ss
from conftest import DATA, mesh, same_shapes, same_summary

C = DATA / "collection"


def test_transport_equals_the_tool(cli):
    base, F = mesh("collection/flat.obj")
    target, _ = mesh("collection/bent_x.obj")
    variation, _ = mesh("collection/twisted.obj")
    tool, _ = cli("transport", C / "flat.obj", C / "bent_x.obj", C / "twisted.obj", "--rungs", 2)
    shape, path, report = ss.transport(base, target, variation, F, 2)
    same_summary(report, tool)
    same_shapes(path + [shape, variation], tool["files"])  # the tool writes the variation too


def test_combine_equals_the_tools_method(cli):
    s, F = mesh("collection/flat.obj")
    first, _ = mesh("collection/bent_x.obj")
    second, _ = mesh("collection/bent_y.obj")
    tool, _ = cli("combine", C / "flat.obj", C / "bent_x.obj", C / "bent_y.obj", "--method", "B", "--rungs", 2)
    shape, base, report = ss.combine(s, first, second, F, "B", 2)
    same_summary(report, tool["methods"]["B"])
    same_shapes([shape], [tool["methods"]["B"]["file"]])
    assert len(base) == 3


def test_holonomy_equals_the_tool(cli):
    V0, F = mesh("collection/flat.obj")
    V1, _ = mesh("collection/bent_x.obj")
    V2, _ = mesh("collection/bent_y.obj")
    variation, _ = mesh("collection/twisted.obj")
    tool, _ = cli("holonomy", C / "flat.obj", C / "bent_x.obj", C / "bent_y.obj", C / "twisted.obj",
                  "--edge-steps", 1, "--steps", 2, "--epsilon", 0.1)
    returned, loop, report = ss.holonomy(V0, V1, V2, variation, F, 1, steps=2, epsilon=0.1)
    same_summary(report, tool)
    same_shapes(loop + [returned, variation], tool["files"])  # the tool writes the variation too
    assert report["relative_holonomy"] == report["holonomy_l2"] / report["variation_l2"]


def test_triangle_equals_the_tool(cli):
    V0, F = mesh("collection/flat.obj")
    V1, _ = mesh("collection/bent_x.obj")
    V2, _ = mesh("collection/twisted.obj")
    tool, _ = cli("triangle", C / "flat.obj", C / "bent_x.obj", C / "twisted.obj", "--edge-steps", 2, "--steps", 2)
    barycenter, edges, spokes, report = ss.triangle(V0, V1, V2, F, 2, 2)
    same_summary(report, tool)
    shapes = [s for e in range(3) for s in edges[e] + spokes[e]] + [barycenter]
    same_shapes(shapes, tool["files"])
    np.testing.assert_array_equal(edges[0][0], V0)
