// shellspace/process_group.h
//
// The processes that share one computation (MeanOptions::processes, mean.h), as the
// caller's message layer presents them: this process' rank, their number, and an
// all-gather of doubles. The library itself needs no MPI: the tool makes one from its
// MPI communicator (src/distributed/communicator.h, AsProcessGroup). Every process calls
// the computation with the same arguments, and all_gather in the same order.
#ifndef SHELLSPACE_PROCESS_GROUP_H_
#define SHELLSPACE_PROCESS_GROUP_H_

#include <functional>
#include <vector>

namespace shellspace {

struct ProcessGroup {
  int rank = 0;
  int size = 1;
  // Every process' `values` (of any lengths), indexed by rank, on every process.
  // Unset (one process): the computation runs alone.
  std::function<std::vector<std::vector<double>>(const std::vector<double>& values)> all_gather;

  bool distributed() const { return size > 1 && all_gather != nullptr; }
  // Gathers as all_gather, or, for one process, returns {values}.
  std::vector<std::vector<double>> AllGather(const std::vector<double>& values) const {
    return all_gather ? all_gather(values) : std::vector<std::vector<double>>{values};
  }
  // Whether `mine` holds on every process.
  bool AllOf(bool mine) const {
    if (!all_gather) return mine;
    for (const std::vector<double>& v : all_gather({mine ? 1.0 : 0.0}))
      if (v.empty() || v[0] == 0.0) return false;
    return true;
  }
};

}  // namespace shellspace

#endif  // SHELLSPACE_PROCESS_GROUP_H_
