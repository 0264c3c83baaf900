// Internal: the ItemSource (shellspace/item_source.h) of the tool's collection
// commands: the items handed out dynamically over the ranks of a Communicator (one
// rank: all in this process), the finished ones recorded in a journal, and progress.
//
// Rank 0 holds the items not yet done, in index order, and hands the next one to
// whichever worker asks, its own workers or another rank's (one request message and
// one reply per item); each result goes to rank 0 (one message), which appends it to
// the journal, prints progress and, at the end, gives every record to the computation,
// which builds and writes the result there. A dispatcher thread on rank 0 answers the
// other ranks (it polls for messages every millisecond or so); their workers
// communicate under one lock per rank (MPI_THREAD_SERIALIZED). The items' results do
// not depend on which rank computed them, so neither does the result.
//
// Stopping: once `cancelled` returns true on rank 0 (or an item failed), rank 0 hands
// out nothing more and tells the other ranks to stop (their StopRequested() turns
// true; the commands add it to their cancellation, so their running solves stop too);
// what finished before is in the journal. Begin is collective: every rank calls it
// (the computation does), rank 0 opens the journal and every rank throws the same
// error if it refuses the run or the ranks' inputs differ.
#ifndef SHELLSPACE_SRC_DISTRIBUTED_DISTRIBUTED_ITEMS_H_
#define SHELLSPACE_SRC_DISTRIBUTED_DISTRIBUTED_ITEMS_H_

#include <atomic>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "distributed/communicator.h"
#include "distributed/journal.h"
#include "shellspace/item_source.h"

namespace shellspace {
namespace distributed {

struct DistributedItemsOptions {
  std::string task;     // "distances", "pga": the journal's header, messages
  std::string journal;  // the journal's path ("": none); rank 0 writes it
  bool resume = false;  // continue the journal there (if there is none: start one)
  // Rank 0, in Begin, before the journal is opened (after the computation checked its
  // input, so that bad input writes nothing): e.g. creates the journal's folder.
  std::function<void()> prepare;
  // The run's stop request (e.g. SIGTERM), asked on rank 0 (nullptr: never).
  std::function<bool()> cancelled;
  // Rank 0, after every finished item: items done (those from the journal included),
  // of them not converged, the total, and the item's outcome (nullptr: silent).
  std::function<void(int done, int failed, int total, const ItemOutcome& outcome)> progress;
  // Rank 0: one-line notes (items resumed from the journal, a damaged end dropped).
  std::function<void(const std::string&)> note;
};

class DistributedItems : public ItemSource {
 public:
  DistributedItems(const Communicator& communicator, DistributedItemsOptions options);
  ~DistributedItems() override;

  void Begin(int total, const ItemFingerprint& fingerprint) override;
  int Next() override;
  void Finished(int item, std::string record, const ItemOutcome& outcome) override;
  bool Close(const std::string& failure, bool cancelled, std::vector<std::string>* records) override;

  // On ranks other than 0: whether rank 0 asked this rank to stop (checks for its
  // message; never blocks). Thread-safe. Rank 0: false.
  bool StopRequested();
  // Rank 0, after Begin: the items read back from the journal.
  int resumed() const { return resumed_; }
  // Rank 0: the items done so far (those read back included), of `total`.
  int done() const { return done_; }
  int total() const { return total_; }

 private:
  void Record(int item, std::string record, const ItemOutcome& outcome);  // rank 0, under mutex_
  int TakeNext();                                                          // rank 0, under mutex_
  void Dispatch();                                                         // rank 0's dispatcher thread

  const Communicator& communicator_;
  DistributedItemsOptions options_;
  int total_ = 0, resumed_ = 0, done_ = 0, failed_ = 0;
  std::optional<Journal> journal_;
  std::mutex mutex_;  // rank 0: the items' state and the journal
  std::deque<int> pending_;
  std::map<int, std::string> records_;
  bool halted_ = false;  // rank 0: nothing more is handed out
  bool closing_ = false;
  std::string remote_failure_;
  bool remote_cancelled_ = false;
  std::thread dispatcher_;
  std::mutex communication_;  // other ranks: one thread communicates at a time
  std::atomic<bool> stop_requested_{false};
};

}  // namespace distributed
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_DISTRIBUTED_DISTRIBUTED_ITEMS_H_
