"""Shared fixtures: the shipped meshes and the command-line tool to compare with."""
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import shellspace as ss

DATA = pathlib.Path(os.environ.get("SHELLSPACE_DATA", pathlib.Path(__file__).resolve().parents[2] / "data"))

# Keys whose values depend on the run, not on the computation.
RUN_KEYS = {"seconds", "seconds_logarithms", "seconds_split", "peak_memory_mb", "files", "file", "base_seconds",
            "seconds_hierarchy"}


def mesh(name):
    """(V, F) of a shipped mesh, data/NAME."""
    return ss.read_mesh(str(DATA / name))


@pytest.fixture
def cli(tmp_path):
    """Runs `shellspace ARGS... --out DIR --quiet` and returns (summary dict, DIR)."""
    tool = os.environ.get("SHELLSPACE_CLI")
    if not tool or not os.path.exists(tool):
        pytest.skip("the command-line tool is not built (SHELLSPACE_CLI)")
    runs = []

    def run(*args):
        out = tmp_path / f"cli{len(runs)}"
        out.mkdir()
        runs.append(out)
        quiet = [] if args[0] == "energy" else ["--quiet"]  # (energy prints no progress)
        subprocess.run([tool, *map(str, args), "--out", str(out), *quiet], check=True, stdout=subprocess.DEVNULL)
        return json.loads((out / "summary.json").read_text()), out

    return run


def same_summary(python, tool, ignore=()):
    """Asserts two summaries agree key by key and value by value (bit for bit), but for
    the keys that describe the run (times, memory, files)."""
    skip = RUN_KEYS | set(ignore)
    if isinstance(tool, dict):
        assert isinstance(python, dict)
        assert set(python) == set(tool), (sorted(python), sorted(tool))
        for key in tool:
            if key not in skip:
                same_summary(python[key], tool[key], ignore)
    elif isinstance(tool, list):
        assert isinstance(python, list) and len(python) == len(tool)
        for a, b in zip(python, tool):
            same_summary(a, b, ignore)
    else:
        assert python == tool and type(python) == type(tool), (python, tool)


def same_shapes(path, files):
    """Asserts the arrays of `path` equal the shapes the tool wrote, bit for bit."""
    assert len(path) == len(files)
    for shape, file in zip(path, files):
        V, _ = ss.read_mesh(str(file))
        np.testing.assert_array_equal(shape, V)
