"""spline against the tool, bit for bit, and its bad input."""
import re

import pytest

import shellspace as ss
from conftest import DATA, mesh, same_shapes, same_summary

KEYS = ["key_0_flat.obj", "key_1_bent_up.obj", "key_2_bent_down.obj"]


def test_spline_equals_the_tool(cli):
    tool, out = cli("spline", *[DATA / "spline" / k for k in KEYS], "--steps-per-segment", 2)
    shapes = [mesh(f"spline/{k}") for k in KEYS]
    path, report = ss.spline([V for V, _ in shapes], shapes[0][1], 2)
    same_summary(report, tool, ignore=("file", "seconds_initialization", "seconds_direction", "seconds_line_search",
                                       "seconds_gradient"))
    assert [k["index"] for k in report["key_frames"]] == [0, 2, 4]
    same_shapes(path, sorted(out.glob("shape_*.obj")))


def test_spline_accuracy_preset_equals_the_tool(cli):
    tool, out = cli("spline", *[DATA / "spline" / k for k in KEYS], "--steps-per-segment", 2, "--accuracy", "preview")
    shapes = [mesh(f"spline/{k}") for k in KEYS]
    path, report = ss.spline([V for V, _ in shapes], shapes[0][1], 2, accuracy="preview")
    same_summary(report, tool, ignore=("file", "seconds_initialization", "seconds_direction", "seconds_line_search",
                                       "seconds_gradient"))
    assert report["accuracy"] == "preview"
    same_shapes(path, sorted(out.glob("shape_*.obj")))


def test_spline_times_place_the_key_frames():
    shapes = [mesh(f"spline/{k}")[0] for k in KEYS]
    F = mesh("spline/key_0_flat.obj")[1]
    path, report = ss.spline(shapes, F, times=[0, 1, 3], max_iterations=2)
    assert len(path) == 4 and report["steps_K"] == 3
    assert (path[1] == shapes[1]).all()


@pytest.mark.parametrize("kwargs, message", [
    ({"steps_per_segment": 0}, "steps_per_segment: expected >= 1, got 0"),
    ({"times": [0, 2]}, "times: 2 times for 3 key frames (one each)"),
    ({"hessian": "nope"}, "hessian"),
    ({"accuracy": "fast"}, "accuracy"),
    ({"threads": 0}, "threads: expected >= 1, got 0"),
])
def test_spline_bad_input_raises_value_error(kwargs, message):
    shapes = [mesh(f"spline/{k}")[0] for k in KEYS]
    F = mesh("spline/key_0_flat.obj")[1]
    with pytest.raises(ValueError, match=re.escape(message)):
        ss.spline(shapes, F, **kwargs)
