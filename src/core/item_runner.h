// Internal: runs a collection computation's items from an ItemSource
// (shellspace/item_source.h) on a process's workers, the one loop of the distance
// matrix and of PGA's logarithms whether the items stay in this process or not.
#ifndef SHELLSPACE_SRC_CORE_ITEM_RUNNER_H_
#define SHELLSPACE_SRC_CORE_ITEM_RUNNER_H_

#include <atomic>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "core/parallel.h"
#include "shellspace/item_source.h"
#include "shellspace/types.h"

namespace shellspace {
namespace internal {

// Every item in this process, handed out in index order.
class LocalItemSource : public ItemSource {
 public:
  void Begin(int total, const ItemFingerprint&) override {
    total_ = total;
    records_.assign(total, std::string());
  }
  int Next() override {
    const int item = next_++;
    return item < total_ ? item : kNone;
  }
  void Finished(int item, std::string record, const ItemOutcome&) override {
    std::lock_guard<std::mutex> lock(mutex_);
    records_[item] = std::move(record);
    ++finished_;
  }
  bool Close(const std::string&, bool, std::vector<std::string>* records) override {
    if (finished_ < total_) throw Cancelled("stopped before the end");
    *records = std::move(records_);
    return true;
  }

 private:
  int total_ = 0, finished_ = 0;
  std::atomic<int> next_{0};
  std::mutex mutex_;
  std::vector<std::string> records_;
};

// What RunItems returns: every item's record where this process builds the result
// (`gathered`), none where another process does.
struct ItemRun {
  bool gathered = false;
  std::vector<std::string> records;
};

// Runs `source`'s items (a LocalItemSource where it is nullptr) on `workers` threads:
// task(item, worker) returns the item's {record, outcome}; `stop()` is asked before
// each item. As ForEachConcurrently: once a task has thrown or stop() returned true, no
// further item starts and the running ones finish; the first exception is rethrown
// after Close, and a stop throws Cancelled(cancelled_message()).
template <typename Task, typename Stop>
ItemRun RunItems(ItemSource* source, int total, const ItemFingerprint& fingerprint, int workers, const Task& task,
                 const Stop& stop, const std::function<std::string()>& cancelled_message) {
  LocalItemSource local;
  ItemSource& items = source ? *source : local;
  items.Begin(total, fingerprint);
  std::exception_ptr failure;
  std::string failure_message;
  bool failure_cancelled = false;
  std::mutex mutex;
  std::atomic<bool> halt{false}, stopped{false};
  RunOnThreads(workers, [&](int worker) {
    while (!halt) {
      if (stop()) {
        halt = stopped = true;
        break;
      }
      const int item = items.Next();
      if (item == ItemSource::kNone) break;
      try {
        std::pair<std::string, ItemOutcome> result = task(item, worker);
        items.Finished(item, std::move(result.first), result.second);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failure) {
          failure = std::current_exception(), failure_message = e.what();
          failure_cancelled = dynamic_cast<const Cancelled*>(&e) != nullptr;
        }
        halt = true;
      }
    }
  });
  if (stopped && !failure) failure_message = cancelled_message(), failure_cancelled = true;
  ItemRun run;
  try {
    run.gathered = items.Close(failure_message, failure_cancelled, &run.records);
  } catch (...) {
    if (!failure && !stopped) throw;
  }
  if (failure) std::rethrow_exception(failure);
  if (stopped) throw Cancelled(failure_message);
  return run;
}

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_CORE_ITEM_RUNNER_H_
