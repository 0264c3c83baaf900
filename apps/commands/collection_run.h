// What the collection commands with a journal (distances, pga and `run` of their
// scenes) share: their items handed out over the MPI ranks the tool runs on
// (src/distributed/distributed_items.h; one process without mpirun), the journal
// DIR/TASK.journal with --out DIR (--resume continues it), progress on rank 0, and the
// stop on SIGINT / SIGTERM (docs/scaling.md), with results that do not depend on the
// number of ranks.
#ifndef SHELLSPACE_APPS_COMMANDS_COLLECTION_RUN_H_
#define SHELLSPACE_APPS_COMMANDS_COLLECTION_RUN_H_

#include <functional>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "commands/scene.h"
#include "commands/stop_signals.h"
#include "distributed/distributed_items.h"
#include "linalg/serial_threads.h"

namespace shellspace {
namespace cli {

// --resume: continue the journal in --out DIR (`task`'s, DIR/TASK.journal).
void AddResumeFlag(CLI::App* command, bool* resume, const std::string& task);

class CollectionRun {
 public:
  // `task`: "distances" or "pga"; `item`: what progress lines call an item ("pair").
  // Checks --resume against --out and installs the signal handlers for the run's
  // lifetime. Rank 0 creates DIR when the items begin (the journal goes there before
  // any result; bad input, found before, writes nothing).
  CollectionRun(const std::string& task, const std::string& item, const OutputSettings& output);

  // The computation's ItemSource and `cancelled` predicate (a signal, or on ranks other
  // than 0 rank 0's stop).
  std::shared_ptr<ItemSource> items() const { return items_; }
  std::function<bool()> cancelled() const;
  // Rank 0 writes the outputs and prints; the other ranks only compute their share.
  bool root() const;
  // Concurrent items of a rank where `requested` is 0 (automatic): the hardware threads
  // over `threads_per_item` times the ranks on this machine, at least 1; else
  // `requested`. (Results do not depend on it.)
  int WorkersPerRank(int requested, int threads_per_item) const;
  // Whether progress and notes are silent (--quiet, --json, or not rank 0).
  bool quiet() const { return quiet_; }
  // After the outputs are written (or, on exit code 3, deliberately not): removes the
  // journal, which only an unfinished run keeps, and DIR if the run created it and
  // left it empty, so that a finished run leaves DIR as the output policy says
  // (commands.h, OutputFolder).
  void Finished() const;
  // The one line of a stopped run (what finished is in the journal; --resume
  // continues); returns exit code 4.
  int Stopped(const Cancelled& stop) const;

 private:
  std::string task_, item_, dir_, journal_;
  std::shared_ptr<bool> created_dir_ = std::make_shared<bool>(false);
  bool quiet_ = false;
  StopOnSignals signals_;
  // OpenBLAS on one thread for the whole run, whatever runs beside it: its default
  // thread count follows the cores the process may use, which mpirun restricts (it
  // binds ranks to cores), and the dense kernels' last bits follow the thread count.
  internal::SerialBlas serial_blas_{internal::SerialBlas::Always()};
  std::shared_ptr<ProgressWithTimeLeft> progress_;
  std::shared_ptr<distributed::DistributedItems> items_;
};

}  // namespace cli
}  // namespace shellspace

#endif  // SHELLSPACE_APPS_COMMANDS_COLLECTION_RUN_H_
