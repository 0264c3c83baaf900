#include "shellspace/eigenmodes.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <Spectra/SymEigsShiftSolver.h>

#include "core/parallel.h"
#include "linalg/supernodal_cholesky.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/metric.h"
#include "shellspace/reference.h"

namespace shellspace {
namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;

// y = M^{1/2} (G - sigma M)^{-1} M^{1/2} x: the shift-invert operator of the standard
// problem M^{-1/2} G M^{-1/2} in Spectra's interface. One factorization per shift, on
// the symbolic analysis of the first.
class ShiftInvertOperator {
 public:
  using Scalar = double;
  ShiftInvertOperator(const SparseMatrix& g, const Eigen::VectorXd& mass) : g_(g), sqrt_mass_(mass.cwiseSqrt()) {}
  Eigen::Index rows() const { return g_.rows(); }
  Eigen::Index cols() const { return g_.cols(); }
  void set_shift(double sigma) {
    shifted_ = g_;
    for (Eigen::Index i = 0; i < shifted_.rows(); ++i) shifted_.coeffRef(i, i) -= sigma * sqrt_mass_[i] * sqrt_mass_[i];
    const cholmod_sparse a = internal::SymmetricView(shifted_, internal::StoredTriangle::kLower);
    if ((!cholesky_.analyzed() && !cholesky_.Analyze(a)) || !cholesky_.Factorize(a))
      throw Error("eigenmodes: G - sigma M is not positive definite (sigma " + std::to_string(sigma) +
                  "; a degenerate triangle?)");
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<Eigen::VectorXd> y(y_out, rows());
    y = sqrt_mass_.cwiseProduct(Eigen::Map<const Eigen::VectorXd>(x_in, rows()));
    cholesky_.Solve(y.data(), y.data());
    y = sqrt_mass_.cwiseProduct(y);
    ++operations_;
  }
  int operations() const { return operations_; }

 private:
  const SparseMatrix& g_;
  Eigen::VectorXd sqrt_mass_;
  SparseMatrix shifted_;  // G - sigma M, viewed by the factorization
  internal::SupernodalCholesky cholesky_;
  mutable int operations_ = 0;
};

}  // namespace

Eigen::VectorXd LumpedVertexAreas(const Topology& topology, const Positions& shape) {
  if (shape.rows() != topology.num_vertices)
    throw Error("vertex areas: the shape has " + std::to_string(shape.rows()) + " vertices, the topology " +
                std::to_string(topology.num_vertices));
  Eigen::VectorXd areas = Eigen::VectorXd::Zero(topology.num_vertices);
  for (int f = 0; f < topology.num_faces(); ++f) {
    const Eigen::Vector3d p0 = shape.row(topology.faces(f, 0)), p1 = shape.row(topology.faces(f, 1)),
                          p2 = shape.row(topology.faces(f, 2));
    const double third = (p1 - p0).cross(p2 - p0).norm() / 6.0;
    for (int j = 0; j < 3; ++j) areas[topology.faces(f, j)] += third;
  }
  return areas;
}

SparseMatrix MetricMatrix(const Topology& topology, const Positions& shape, const Material& material,
                          HessianSource source) {
  // Autodiff: J^T J of the functors' residuals at rest (first-order Jets), exactly
  // the Hessian there, ~100x cheaper than nested Jets.
  if (source == HessianSource::kAutodiff) return 0.5 * RestHessian(topology, shape, material, 2);
  reference::Selection selection;
  selection.gradients = false;
  return 0.5 * reference::ElasticEnergyDerivatives(topology, shape, shape, material, selection).hess_deformed;
}

Eigenmodes MetricEigenmodes(const Topology& topology, const Positions& shape, const Material& material,
                            const EigenmodeOptions& options) {
  const internal::Clock::time_point start = internal::Clock::now();
  material.Validate();
  if (shape.rows() != topology.num_vertices || !shape.allFinite())
    throw Error("eigenmodes: the shape must have " + std::to_string(topology.num_vertices) +
                " finite vertices");
  if (options.num_modes < 1) throw Error("eigenmodes: the number of modes must be >= 1");
  const int n = 3 * topology.num_vertices;
  const int num_rigid = 6 * topology.num_components;
  const int nev = num_rigid + options.num_modes;
  if (nev >= n) throw Error("eigenmodes: " + std::to_string(options.num_modes) + " modes asked for, the mesh has " +
                            std::to_string(n - num_rigid) + " non-rigid degrees of freedom");
  Eigenmodes result;
  result.mass = Eigen::VectorXd::Ones(n);
  if (options.generalized) {
    const Eigen::VectorXd areas = LumpedVertexAreas(topology, shape);
    if (!(areas.minCoeff() > 0)) throw Error("eigenmodes: a vertex has zero lumped area (isolated or degenerate)");
    for (int v = 0; v < topology.num_vertices; ++v) result.mass.segment<3>(3 * v).setConstant(areas[v]);
  }
  const SparseMatrix g = MetricMatrix(topology, shape, material, options.hessian);
  result.shift = -options.shift_scale * g.diagonal().sum() / result.mass.sum();
  ShiftInvertOperator op(g, result.mass);
  const int ncv = std::min(n, std::max(3 * nev, nev + 30));
  Spectra::SymEigsShiftSolver<ShiftInvertOperator> eigs(op, nev, ncv, result.shift);
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestMagn, options.max_iterations, options.tolerance,
               Spectra::SortRule::SmallestAlge);
  if (eigs.info() != Spectra::CompInfo::Successful)
    throw Error("eigenmodes: Spectra did not converge in " + std::to_string(options.max_iterations) +
                " restarts (" + std::to_string(eigs.num_iterations()) + " done)");
  const Eigen::VectorXd values = eigs.eigenvalues();   // ascending (SmallestAlge)
  const Eigen::MatrixXd vectors = eigs.eigenvectors();
  result.rigid_values = values.head(num_rigid);
  result.values = values.tail(options.num_modes);
  const Eigen::VectorXd inv_sqrt_mass = result.mass.cwiseSqrt().cwiseInverse();
  for (int i = num_rigid; i < nev; ++i) {
    const Eigen::VectorXd v = inv_sqrt_mass.cwiseProduct(vectors.col(i));
    result.modes.push_back(Eigen::Map<const Positions>(v.data(), topology.num_vertices, 3));
  }
  result.iterations = static_cast<int>(eigs.num_iterations());
  result.operations = op.operations();
  result.seconds = internal::SecondsSince(start);
  return result;
}

}  // namespace shellspace
