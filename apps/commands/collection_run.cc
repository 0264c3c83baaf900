#include "commands/collection_run.h"

#include <algorithm>
#include <filesystem>
#include <iostream>

namespace shellspace {
namespace cli {

void AddResumeFlag(CLI::App* command, bool* resume, const std::string& task) {
  command->add_flag("--resume", *resume,
                    "continue the run journaled in --out DIR (DIR/" + task +
                        ".journal): items it holds are not computed again (none there: start one)");
}

CollectionRun::CollectionRun(const std::string& task, const std::string& item, const OutputSettings& output)
    : task_(task), item_(item) {
  const distributed::Communicator& world = distributed::Communicator::World();
  if (output.resume && output.dir.empty())
    throw Error("--resume needs --out DIR (the journal is DIR/" + task + ".journal)");
  quiet_ = output.quiet || output.json || !world.is_root();
  if (!output.dir.empty()) journal_ = output.dir + "/" + task + ".journal";
  progress_ = std::make_shared<ProgressWithTimeLeft>(task + ": " + item, quiet_);
  distributed::DistributedItemsOptions options;
  options.task = task;
  options.journal = journal_;
  options.resume = output.resume;
  dir_ = output.dir;
  if (!output.dir.empty()) {
    options.prepare = [dir = output.dir, created = created_dir_] {
      *created = !std::filesystem::exists(dir);
      CreateOutputFolder(dir);
    };
  }
  options.cancelled = &StopOnSignals::Requested;
  if (!quiet_) {
    // Counted from this run's first item, so that the time left is this run's rate.
    options.progress = [this](int done, int failed, int total, const ItemOutcome& outcome) {
      const int resumed = items_->resumed();
      (*progress_)(done - resumed, total - resumed,
                           outcome.detail + (failed ? ", " + std::to_string(failed) + " not converged so far" : ""));
    };
    options.note = [](const std::string& line) { std::cerr << "shellspace: note: " << line << "\n"; };
  }
  items_ = std::make_shared<distributed::DistributedItems>(world, options);
}

std::function<bool()> CollectionRun::cancelled() const {
  auto items = items_;
  return [items] { return StopOnSignals::Requested() || items->StopRequested(); };
}

bool CollectionRun::root() const { return distributed::Communicator::World().is_root(); }

int CollectionRun::WorkersPerRank(int requested, int threads_per_item) const {
  if (requested > 0) return requested;
  const int node_size = distributed::Communicator::World().node_size();
  return std::max(1, DefaultNumThreads() / (std::max(1, threads_per_item) * node_size));
}

void CollectionRun::Finished() const {
  if (!root() || journal_.empty()) return;
  std::error_code error;
  std::filesystem::remove(journal_, error);
  if (*created_dir_ && std::filesystem::is_empty(dir_, error)) std::filesystem::remove(dir_, error);
}

int CollectionRun::Stopped(const Cancelled& stop) const {
  if (root()) {
    std::cerr << "shellspace: stopped (" << stop.what() << ") after " << items_->done() << " of " << items_->total()
              << " " << item_ << "s";
    if (!journal_.empty()) std::cerr << "; they are in " << journal_ << " (rerun with --resume to continue)";
    std::cerr << "\n";
  }
  return 4;
}

}  // namespace cli
}  // namespace shellspace
