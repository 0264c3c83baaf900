// Internal: the processes of one run and the messages between them (MPI_COMM_WORLD,
// docs/scaling.md), or, where the tool is built without MPI or not started by an MPI
// launcher (mpirun, mpiexec, srun), a stand-in of one process (rank 0 of 1) behind the
// same interface, so that callers have one code path.
//
// Threads: MPI is initialized with MPI_THREAD_SERIALIZED, since the ranks run solver
// threads: any thread may call a Communicator, but never two at once (callers
// serialize with a mutex where several threads communicate). Collectives must be
// called by every rank, in the same order.
//
// Messages are byte strings with a tag (>= 0); between two ranks, messages of one tag
// arrive in the order they were sent. Cost: one MPI call each (a probe and a receive
// for Receive); on the stand-in, the collectives copy and the point-to-point calls
// throw (there is no other rank).
#ifndef SHELLSPACE_SRC_DISTRIBUTED_COMMUNICATOR_H_
#define SHELLSPACE_SRC_DISTRIBUTED_COMMUNICATOR_H_

#include <string>
#include <vector>

#include "shellspace/process_group.h"

namespace shellspace {
namespace distributed {

// MPI's lifetime in a program (the tool's main): MPI_Init_thread at construction where
// an MPI launcher started the process (its environment says so: OMPI_COMM_WORLD_SIZE,
// PMIX_RANK, PMI_RANK or PMI_SIZE), MPI_Finalize at destruction; nothing otherwise.
// At most one per program, constructed before any Communicator is used.
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
};

// Whether the tool was built with MPI.
bool BuiltWithMpi();

class Communicator {
 public:
  static constexpr int kAnySource = -1;
  static constexpr int kAnyTag = -1;

  // Every process of the run: MPI_COMM_WORLD inside an MpiSession that initialized MPI,
  // else the one-process stand-in.
  static const Communicator& World();

  int rank() const { return rank_; }
  int size() const { return size_; }
  // The ranks on this rank's machine (node), this one included; they share its cores.
  int node_size() const { return node_size_; }
  bool is_root() const { return rank_ == 0; }  // rank 0 gathers and writes

  struct Message {
    int source = 0;
    int tag = 0;
    std::string bytes;
  };
  // Point to point (blocking). Send: `bytes` to rank `to` with `tag`. Receive: the next
  // message from `from` with `tag` (kAnySource, kAnyTag: any). Probe: whether one is
  // waiting (never blocks). Errors (a bad rank or tag, MPI failures, the stand-in)
  // throw shellspace::Error.
  void Send(int to, int tag, const std::string& bytes) const;
  Message Receive(int from = kAnySource, int tag = kAnyTag) const;
  bool Probe(int from = kAnySource, int tag = kAnyTag) const;

  // Collectives. Barrier: returns once every rank has called it. Broadcast: root's bytes
  // (or values) on every rank. AllGather: every rank's bytes (values), indexed by
  // rank, on every rank. SumInRankOrder: the element-wise sum of every rank's values
  // (all of one size), added in rank order 0, 1, ..., so every rank gets the same bits;
  // callers that must match a one-process run bit for bit gather with AllGather and add
  // in their own item order instead. AllOf: whether `mine` is true on every rank.
  void Barrier() const;
  void Broadcast(std::string* bytes, int root = 0) const;
  void Broadcast(std::vector<double>* values, int root = 0) const;
  std::vector<std::string> AllGather(const std::string& bytes) const;
  std::vector<std::vector<double>> AllGather(const std::vector<double>& values) const;
  std::vector<double> SumInRankOrder(const std::vector<double>& values) const;
  bool AllOf(bool mine) const;

  // Ends every rank of the run with `exit_code` (MPI_Abort; the stand-in: std::exit).
  [[noreturn]] void Abort(int exit_code) const;

 private:
  Communicator(int rank, int size, int node_size) : rank_(rank), size_(size), node_size_(node_size) {}
  int rank_ = 0, size_ = 1, node_size_ = 1;
};

// The library's view of these processes (shellspace/process_group.h), for the
// computations that share one solve among them (MeanOptions::processes): AllGather.
inline ProcessGroup AsProcessGroup(const Communicator& communicator) {
  ProcessGroup group;
  group.rank = communicator.rank();
  group.size = communicator.size();
  if (communicator.size() > 1)
    group.all_gather = [&communicator](const std::vector<double>& values) { return communicator.AllGather(values); };
  return group;
}

}  // namespace distributed
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_DISTRIBUTED_COMMUNICATOR_H_
