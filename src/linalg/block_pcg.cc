#include "linalg/block_pcg.h"

#include <algorithm>
#include <atomic>
#include <thread>

#include "core/parallel.h"

namespace shellspace {
namespace internal {

BlockPcg::BlockPcg(std::vector<int> offsets, int num_threads)
    : offsets_(std::move(offsets)), num_threads_(num_threads) {
  for (int b = 0; b < num_blocks(); ++b) solved_.push_back(b);
}

void BlockPcg::SetSolvedBlocks(std::vector<int> blocks, std::function<void(double* z)> share) {
  solved_ = std::move(blocks);
  share_ = std::move(share);
}

Eigen::VectorXd PreconditionedCg(const Eigen::VectorXd& b, double forcing, int max_iterations,
                                 const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& multiply,
                                 const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& precondition,
                                 CgResult* result) {
  *result = CgResult();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(b.size());
  Eigen::VectorXd r = b;
  Eigen::VectorXd z = precondition(r);
  Eigen::VectorXd p = z;
  double rz = r.dot(z);
  const double target = forcing * b.norm();
  result->reached = false;
  for (int i = 0; i < max_iterations; ++i) {
    const Eigen::VectorXd ap = multiply(p);
    const double curvature = p.dot(ap);
    ++result->iterations;
    if (curvature <= 0.0) {
      if (i == 0) x = z;  // preconditioned steepest descent, a descent direction
      result->negative_curvature = true;
      break;
    }
    const double alpha = rz / curvature;
    x += alpha * p;
    r -= alpha * ap;
    if (r.norm() <= target) {
      result->reached = true;
      break;
    }
    z = precondition(r);
    const double rz_next = r.dot(z);
    p = z + (rz_next / rz) * p;
    rz = rz_next;
  }
  return x;
}

Eigen::VectorXd BlockPcg::Solve(const Eigen::SparseMatrix<double>& upper, const Eigen::VectorXd& b, double forcing,
                                int max_iterations, const HalfSolve& forward, const HalfSolve& backward,
                                CgResult* result) const {
  return PreconditionedCg(
      b, forcing, max_iterations, [&](const Eigen::VectorXd& p) { return Multiply(upper, p); },
      [&](const Eigen::VectorXd& r) { return Precondition(r, forward, backward); }, result);
}

const Eigen::VectorXd& BlockPcg::Multiply(const Eigen::SparseMatrix<double>& h, const Eigen::VectorXd& p) const {
  const int n = static_cast<int>(h.cols());
  const int threads = std::max(1, std::min(num_threads_, n / 1024));
  products_.resize(threads);
  const int* outer = h.outerIndexPtr();
  const int* inner = h.innerIndexPtr();
  const double* values = h.valuePtr();
  auto first_column = [&](int t) {
    const int target = static_cast<int>(static_cast<long long>(h.nonZeros()) * t / threads);
    return static_cast<int>(std::lower_bound(outer, outer + n, target) - outer);
  };
  RunOnThreads(threads, [&](int t) {
    Eigen::VectorXd& y = products_[t];
    y.setZero(n);
    const int end = t + 1 == threads ? n : first_column(t + 1);
    for (int j = first_column(t); j < end; ++j) {
      const double pj = p[j];
      double sum = 0.0;
      for (int k = outer[j]; k < outer[j + 1]; ++k) {
        const int i = inner[k];
        const double v = values[k];
        if (i == j) {
          sum += v * pj;
        } else {
          y[i] += v * pj;
          sum += v * p[i];
        }
      }
      y[j] += sum;
    }
  });
  for (int t = 1; t < threads; ++t) products_[0] += products_[t];
  return products_[0];
}

// The blocks' solves are independent and run on the threads, whole blocks dealt
// round-robin. Where the blocks do not divide evenly (three blocks on two threads),
// each of the last B mod T blocks is solved in halves on two threads, its forward half
// first on one and its backward half last on another: two threads then do 1.5 solves
// each instead of 2 and 1.
Eigen::VectorXd BlockPcg::Precondition(const Eigen::VectorXd& r, const HalfSolve& forward,
                                       const HalfSolve& backward) const {
  Eigen::VectorXd z = r;
  const int blocks = static_cast<int>(solved_.size());
  const int threads = std::max(1, std::min(num_threads_, blocks));
  const int whole = blocks - blocks % threads;  // blocks [0, whole) solved whole
  std::vector<std::atomic<bool>> forward_done(blocks);
  for (auto& flag : forward_done) flag = false;
  auto data = [&](int i) { return z.data() + offsets_[solved_[i]]; };
  auto block = [&](int i) { return solved_[i]; };
  RunOnThreads(threads, [&](int t) {
    for (int i = whole; i < blocks; ++i)  // forward halves first
      if ((threads - 1 - (i - whole)) % threads == t) {
        forward(block(i), data(i));
        forward_done[i] = true;
      }
    for (int i = t; i < whole; i += threads) {
      forward(block(i), data(i));
      backward(block(i), data(i));
    }
    for (int i = whole; i < blocks; ++i)  // backward halves last
      if ((i - whole) % threads == t) {
        while (!forward_done[i]) std::this_thread::yield();
        backward(block(i), data(i));
      }
  });
  if (share_) share_(z.data());
  return z;
}

}  // namespace internal
}  // namespace shellspace
