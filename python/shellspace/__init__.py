"""Geodesic calculus in the space of thin shells, on numpy arrays.

Meshes are numpy arrays: vertices V (n x 3 float64) and faces F (m x 3 integers), one
connectivity F shared by every shape of a computation. Every function takes its shapes
positionally in the command-line tool's order, the faces last, and the C++ options as
keyword arguments with the library's defaults; reports are dicts with the keys of the
tool's summary.json (docs/python.md). The library's errors are raised as ValueError
with its one-line message. Long solves release the GIL, and Ctrl-C stops them between
iterations with KeyboardInterrupt.
"""
from ._shellspace import (
    combine,
    dissipation,
    distances,
    energy,
    exp,
    extrapolate,
    gradients,
    holonomy,
    interpolate,
    log,
    mean,
    modes,
    pga,
    project,
    read_mesh,
    spline,
    transport,
    triangle,
    write_mesh,
)

__all__ = [
    "read_mesh",
    "write_mesh",
    "energy",
    "gradients",
    "dissipation",
    "distances",
    "interpolate",
    "extrapolate",
    "exp",
    "log",
    "transport",
    "combine",
    "holonomy",
    "triangle",
    "modes",
    "pga",
    "mean",
    "project",
    "spline",
]
