// Internal: a graph's segments (model/shape_graph.h) split into groups, and the groups
// dealt to the processes of a run (shellspace/process_group.h). The geodesic mean's
// groups are its paths, the elastic average's its inputs: the processes then share
// one Newton iteration (path_newton.h) and every one of them holds its whole state.
//
// What makes the result independent of the number of processes: each group's
// contribution to the energy, the gradient and the Hessian is summed on its own (in
// the order one process uses), and where several groups write the same entries (the
// blocks of shapes that segments of several groups touch: the mean's), the entries are
// the sum of the groups' contributions in group order, 0, 1, ..., on every process,
// whichever process evaluated a group. Entries of one group only are copied from the
// process that evaluated them. The blocks' factorizations and preconditioner solves
// are dealt the same way, each block whole to one process.
//
// Group g is evaluated by rank g mod size; block b is factorized and solved by the
// rank of its group, a shared block by rank (number of groups) mod size. Each
// exchange is one AllGather of doubles (costs: Pack, ShareBlocks).
#ifndef SHELLSPACE_SRC_SOLVERS_SEGMENT_GROUPS_H_
#define SHELLSPACE_SRC_SOLVERS_SEGMENT_GROUPS_H_

#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "shellspace/process_group.h"
#include "derivatives/path_hessian_assembly.h"
#include "model/shape_graph.h"

namespace shellspace {
namespace internal {

class SegmentGroups {
 public:
  // `segment_group[k]`: the group of segment k, non-decreasing from 0 without gaps.
  // `block_offset`: the reduced unknowns of block b are [block_offset[b],
  // block_offset[b + 1]) (one more entry than blocks); `pattern` the Hessian's upper
  // triangle; `m` the vertices of a shape. Throws shellspace::Error on bad groups.
  SegmentGroups(const ShapeGraph& graph, const std::vector<int>& segment_group, const std::vector<int>& block_offset,
                const SparsePattern& pattern, int m, ProcessGroup processes);

  const ProcessGroup& processes() const { return processes_; }
  int num_groups() const { return static_cast<int>(segment_begin_.size()) - 1; }
  // The segments of group g: [segment_begin(g), segment_begin(g + 1)).
  int segment_begin(int g) const { return segment_begin_[g]; }
  bool Evaluates(int g) const;
  // Whether this process factorizes and solves block b.
  bool Owns(int block) const { return block_owner_[block] == rank_; }
  int num_blocks() const { return static_cast<int>(block_owner_.size()); }

  // Evaluate's output, in full coordinates (3 m per block) and the pattern's values.
  struct Output {
    double* gradient;
    double* magnitude;
    double* values;  // null without a Hessian
  };
  // After group g's segments were scattered into `out` (which held only this process'
  // earlier groups' entries and zeros in the shared ones): appends g's energy, its
  // finiteness and its entries to `buffer`, and zeros the shared entries again.
  void Pack(int g, double energy, bool finite, const Output& out, std::vector<double>* buffer) const;
  // Exchanges every process' buffer and completes `out` on every process: the other
  // processes' groups' entries copied, the shared ones summed in group order; returns
  // the energy (the groups' in order) and sets `finite`.
  double Unpack(const std::vector<double>& buffer, const Output& out, bool* finite) const;

  // The energies of the groups this process evaluated (ascending g) exchanged and summed
  // in group order.
  double SumEnergies(const std::vector<double>& mine) const;

  // z (the unknowns): every block's entries from the process that owns it.
  void ShareBlocks(double* z) const;
  // Per block, each process' values for its own blocks (ascending): every block's.
  std::vector<double> GatherBlockValues(const std::vector<double>& own) const;

 private:
  ProcessGroup processes_;
  int rank_ = 0, size_ = 1;
  int block_size_ = 0;  // 3 m
  std::vector<int> segment_begin_;
  std::vector<int> block_owner_;
  std::vector<int> block_offset_;
  std::vector<std::vector<int>> group_blocks_;   // per group: the blocks only it touches
  std::vector<std::vector<int>> group_entries_;  // per group: the pattern values only it writes
  std::vector<int> shared_blocks_, shared_entries_;
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SOLVERS_SEGMENT_GROUPS_H_
