# Type stubs of the shellspace module (python/src/*.cc): what editors complete and
# type checkers check. Defaults shown as ... are the C++ option structs' (the
# docstrings and docs/python.md give their values).
from typing import Any, Callable, Dict, List, Literal, Optional, Sequence, Tuple, Union

import os

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
# n x 3 floats in any layout (C, Fortran, strided views; float32 is widened exactly).
Shape = npt.ArrayLike
# m x 3 integers (int32, int64, unsigned).
FacesLike = npt.ArrayLike
# Vertex indices or a boolean mask of n entries.
Fixed = Optional[npt.ArrayLike]
Report = Dict[str, Any]
Progress = Optional[Callable[[str], None]]
Terms = Literal["both", "membrane"]
Accuracy = Literal["preview", "default", "reference"]
InterpolationSolver = Literal["newton", "ceres"]
HessianSource = Literal["hand", "autodiff"]
NewtonLinearSolver = Literal["cholesky", "pcg"]
FillOrdering = Literal["auto", "amd", "metis", "nesdis"]
InitialPath = Literal["linear", "paper", "elastic", "rigid"]
ExtrapolationSolver = Literal["quasi-newton", "lu", "ceres"]
FixedMotion = Literal["hold", "linear"]
CombineMethod = Literal["A", "B", "C"]
# An integer in [1, 12] or "auto".
Levels = Union[int, Literal["auto"]]

def read_mesh(path: str) -> Tuple[Array, npt.NDArray[np.int32]]: ...
def write_mesh(path: str, V: Shape, F: FacesLike) -> None: ...
def energy(V_undeformed: Shape, V_deformed: Shape, F: FacesLike, *, mu: float = ..., lambda_: float = ...,
           bending_weight: Optional[float] = None, thickness: Optional[float] = None,
           terms: Literal["both", "membrane", "bending"] = "both") -> Report: ...
def gradients(V_undeformed: Shape, V_deformed: Shape, F: FacesLike, *, mu: float = ..., lambda_: float = ...,
              bending_weight: Optional[float] = None, thickness: Optional[float] = None,
              terms: Literal["both", "membrane", "bending"] = "both") -> Tuple[Array, Array]: ...
def dissipation(V_undeformed: Shape, V_deformed: Shape, F: FacesLike, *, mu: float = ..., lambda_: float = ...,
                bending_weight: Optional[float] = None, thickness: Optional[float] = None, terms: Terms = "both",
                per: Literal["face", "vertex"] = "face") -> Dict[str, Array]: ...
def interpolate(A: Shape, B: Shape, F: FacesLike, steps: int, *, mu: float = ..., lambda_: float = ...,
                bending_weight: Optional[float] = None, thickness: Optional[float] = None, terms: Terms = "both",
                fixed: Fixed = None, accuracy: Accuracy = "default", solver: InterpolationSolver = ...,
                hessian: HessianSource = ..., linear_solver: NewtonLinearSolver = ..., ordering: FillOrdering = ...,
                init: InitialPath = ..., coarse_to_fine: bool = ..., continuation: int = ..., levels: Levels = "auto",
                tolerance: Optional[float] = None, absolute_tolerance: Optional[float] = None,
                max_iterations: Optional[int] = None, time_limit: float = 0.0, threads: int = ...,
                reduce_model: bool = ..., progress: Progress = None) -> Tuple[List[Array], Report]: ...
def log(A: Shape, B: Shape, F: FacesLike, steps: int, *, mu: float = ..., lambda_: float = ...,
        bending_weight: Optional[float] = None, thickness: Optional[float] = None, terms: Terms = "both",
        fixed: Fixed = None, accuracy: Accuracy = "default", solver: InterpolationSolver = ...,
        hessian: HessianSource = ..., linear_solver: NewtonLinearSolver = ..., ordering: FillOrdering = ...,
        init: InitialPath = ..., coarse_to_fine: bool = ..., continuation: int = ..., levels: Levels = "auto",
        tolerance: Optional[float] = None, absolute_tolerance: Optional[float] = None,
        max_iterations: Optional[int] = None, time_limit: float = 0.0, threads: int = ...,
        reduce_model: bool = ..., progress: Progress = None) -> Tuple[Array, List[Array], Report]: ...
def extrapolate(S0: Shape, S1: Shape, F: FacesLike, steps: int, *, mu: float = ..., lambda_: float = ...,
                bending_weight: Optional[float] = None, thickness: Optional[float] = None, terms: Terms = "both",
                fixed: Fixed = None, fixed_motion: FixedMotion = ..., accuracy: Accuracy = "default",
                solver: ExtrapolationSolver = ..., reuse_factorization: bool = ...,
                tolerance: Optional[float] = None, absolute_tolerance: Optional[float] = None,
                max_iterations: Optional[int] = None, max_quasi_newton_iterations: Optional[int] = None,
                threads: int = ..., levels: Levels = "auto", progress: Progress = None) -> Tuple[List[Array], Report]: ...
def exp(S0: Shape, velocity: Shape, F: FacesLike, steps: int, *, mu: float = ..., lambda_: float = ...,
        bending_weight: Optional[float] = None, thickness: Optional[float] = None, terms: Terms = "both",
        fixed: Fixed = None, fixed_motion: FixedMotion = ..., accuracy: Accuracy = "default",
        solver: ExtrapolationSolver = ..., reuse_factorization: bool = ...,
        tolerance: Optional[float] = None, absolute_tolerance: Optional[float] = None,
        max_iterations: Optional[int] = None, max_quasi_newton_iterations: Optional[int] = None,
        threads: int = ..., levels: Levels = "auto", progress: Progress = None) -> Tuple[List[Array], Report]: ...
def transport(base: Shape, target: Shape, variation: Shape, F: FacesLike, rungs: int, *, mu: float = ...,
              lambda_: float = ..., bending_weight: Optional[float] = None, thickness: Optional[float] = None,
              terms: Terms = "both", steps: int = ..., epsilon: Optional[float] = None, fixed: Fixed = None,
              solver: InterpolationSolver = ..., accuracy: Accuracy = "default",
              absolute_tolerance: Optional[float] = None, warm_start: bool = ..., reuse_factorization: bool = ...,
              progress: Progress = None) -> Tuple[Array, List[Array], Report]: ...
def combine(S: Shape, S1: Shape, S2: Shape, F: FacesLike, method: CombineMethod, rungs: int, *, mu: float = ...,
            lambda_: float = ..., bending_weight: Optional[float] = None, thickness: Optional[float] = None,
            terms: Terms = "both", steps: int = ..., epsilon: Optional[float] = None, fixed: Fixed = None,
            solver: InterpolationSolver = ..., accuracy: Accuracy = "default",
            absolute_tolerance: Optional[float] = None, warm_start: bool = ..., reuse_factorization: bool = ...,
            progress: Progress = None) -> Tuple[Array, List[Array], Report]: ...
def holonomy(V0: Shape, V1: Shape, V2: Shape, variation: Shape, F: FacesLike, edge_steps: int, *,
             mu: float = ..., lambda_: float = ..., bending_weight: Optional[float] = None,
             thickness: Optional[float] = None, terms: Terms = "both", steps: int = ..., epsilon: Optional[float] = None,
             fixed: Fixed = None, solver: InterpolationSolver = ..., accuracy: Accuracy = "default",
             absolute_tolerance: Optional[float] = None, warm_start: bool = ..., reuse_factorization: bool = ...,
             progress: Progress = None) -> Tuple[Array, List[Array], Report]: ...
def triangle(V0: Shape, V1: Shape, V2: Shape, F: FacesLike, edge_steps: int, spoke_steps: int, *,
             mu: float = ..., lambda_: float = ..., bending_weight: Optional[float] = None,
             thickness: Optional[float] = None, terms: Terms = "both", fixed: Fixed = None,
             solver: InterpolationSolver = ..., accuracy: Accuracy = "default",
             absolute_tolerance: Optional[float] = None,
             progress: Progress = None) -> Tuple[Array, List[List[Array]], List[List[Array]], Report]: ...
def modes(V: Shape, F: FacesLike, num_modes: int = ..., *, mu: float = ..., lambda_: float = ...,
          bending_weight: Optional[float] = None, thickness: Optional[float] = None, terms: Terms = "both",
          generalized: bool = ..., hessian: HessianSource = ..., accuracy: Accuracy = "default",
          tolerance: Optional[float] = None, max_iterations: Optional[int] = None) -> Tuple[Array, List[Array], Report]: ...
def mean(shapes: Union[Sequence[Shape], npt.ArrayLike], F: FacesLike, steps: Optional[int] = None, *,
         weights: Optional[Sequence[float]] = None, mu: float = ..., lambda_: float = ...,
         bending_weight: Optional[float] = None, thickness: Optional[float] = None, terms: Terms = "both",
         fixed: Fixed = None, initial_mean: Optional[Shape] = None, accuracy: Accuracy = "default",
         hessian: HessianSource = ..., linear_solver: NewtonLinearSolver = ..., ordering: FillOrdering = ...,
         coarse_to_fine: bool = ..., tolerance: Optional[float] = None, absolute_tolerance: Optional[float] = None,
         max_iterations: Optional[int] = None, threads: int = ..., reduce_model: bool = ...,
         progress: Progress = None) -> Tuple[Array, List[List[Array]], Report]: ...
def distances(shapes: Union[Sequence[Shape], npt.ArrayLike], F: FacesLike, steps: int = 4, *,
              both_directions: bool = False, mu: float = ..., lambda_: float = ...,
              bending_weight: Optional[float] = None, thickness: Optional[float] = None, terms: Terms = "both",
              fixed: Fixed = None, accuracy: Accuracy = "default", tolerance: Optional[float] = None,
              absolute_tolerance: Optional[float] = None, max_iterations: Optional[int] = None,
              levels: Levels = "auto", threads: int = 1, workers: int = 0,
              progress: Progress = None) -> Tuple[Array, Array, Report]: ...
def pga(shapes: Union[Sequence[Shape], npt.ArrayLike], F: FacesLike, steps: int = 4, *,
        base: Optional[Shape] = None, modes: int = 0, weights: Optional[Sequence[float]] = None,
        sigmas: Optional[Sequence[float]] = None, mu: float = ..., lambda_: float = ...,
        bending_weight: Optional[float] = None, thickness: Optional[float] = None, terms: Terms = "both",
        fixed: Fixed = None, accuracy: Accuracy = "default", tolerance: Optional[float] = None,
        absolute_tolerance: Optional[float] = None, max_iterations: Optional[int] = None,
        levels: Levels = "auto", threads: int = ..., save_model: Optional[Union[str, "os.PathLike[str]"]] = None,
        progress: Progress = None) -> Tuple[Dict[str, Any], Report]: ...
def project(V: Shape, F: FacesLike, model: str, num_modes: int = 0, *, accuracy: Accuracy = "default",
            tolerance: Optional[float] = None, absolute_tolerance: Optional[float] = None,
            max_iterations: Optional[int] = None, threads: int = ...,
            progress: Progress = None) -> Tuple[Array, Array, Report]: ...
def spline(shapes: Union[Sequence[Shape], npt.ArrayLike], F: FacesLike, steps_per_segment: int = 4, *,
           times: Optional[Sequence[int]] = None, periodic: bool = False, mu: float = ..., lambda_: float = ...,
           bending_weight: Optional[float] = None, thickness: Optional[float] = None, terms: Terms = "both",
           fixed: Fixed = None, accuracy: Accuracy = "default", hessian: HessianSource = ...,
           ordering: FillOrdering = ..., tolerance: Optional[float] = None,
           absolute_tolerance: Optional[float] = None, max_iterations: Optional[int] = None, threads: int = ...,
           reduce_model: bool = ..., progress: Progress = None) -> Tuple[List[Array], Report]: ...
