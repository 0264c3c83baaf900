#include "distributed/distributed_items.h"

#include <chrono>
#include <filesystem>
#include <utility>

#include "core/bytes.h"
#include "shellspace/types.h"

namespace shellspace {
namespace distributed {
namespace {

// The messages between rank 0 and the others.
enum Tag : int {
  kRequest = 1,  // -> 0: the next item, please (empty)
  kAssign = 2,   // 0 ->: the item (int32; ItemSource::kNone: no more)
  kResult = 3,   // -> 0: int32 item, outcome, record
  kDone = 4,     // -> 0: this rank's workers have returned (bool cancelled, failure)
  kStop = 5,     // 0 ->: stop (empty)
};

// An item's outcome and record: a journal record, and a kResult message after its item.
void PutResult(const ItemOutcome& outcome, const std::string& record, internal::ByteWriter* out) {
  out->Put(outcome.converged).Put(outcome.residual).PutString(outcome.detail).PutString(record);
}

void GetResult(internal::ByteReader* in, ItemOutcome* outcome, std::string* record) {
  outcome->converged = in->GetBool();
  outcome->residual = in->Get<double>();
  outcome->detail = in->GetString();
  *record = in->GetString();
}

std::string FingerprintBytes(const ItemFingerprint& f) {
  internal::ByteWriter out;
  out.Put(f.inputs).Put(f.settings);
  return out.Take();
}

}  // namespace

DistributedItems::DistributedItems(const Communicator& communicator, DistributedItemsOptions options)
    : communicator_(communicator), options_(std::move(options)) {}

DistributedItems::~DistributedItems() {
  if (dispatcher_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      halted_ = true;
    }
    dispatcher_.join();
  }
}

void DistributedItems::Begin(int total, const ItemFingerprint& fingerprint) {
  total_ = total;
  const std::vector<std::string> fingerprints = communicator_.AllGather(FingerprintBytes(fingerprint));
  std::string refusal;
  if (communicator_.is_root()) {
    for (size_t r = 1; r < fingerprints.size() && refusal.empty(); ++r)
      if (fingerprints[r] != fingerprints[0])
        refusal = options_.task + ": rank " + std::to_string(r) + " has other inputs or settings than rank 0";
    try {
      if (refusal.empty() && options_.prepare) options_.prepare();
      if (refusal.empty() && !options_.journal.empty()) {
        const JournalHeader header{options_.task, total, fingerprint};
        std::map<int, std::string> entries;
        if (options_.resume && std::filesystem::exists(options_.journal)) {
          long long dropped = 0;
          journal_.emplace(Journal::Resume(options_.journal, header, &entries, &dropped));
          if (dropped > 0 && options_.note)
            options_.note(options_.journal + ": dropped its damaged end (" + std::to_string(dropped) +
                          " bytes, an item cut off when the run stopped); that item is computed again");
        } else {
          if (options_.resume && options_.note) options_.note(options_.journal + ": no journal yet, starting one");
          journal_.emplace(Journal::Create(options_.journal, header));
        }
        for (auto& [item, bytes] : entries) {
          internal::ByteReader in(bytes, options_.journal);
          ItemOutcome outcome;
          std::string record;
          GetResult(&in, &outcome, &record);
          records_.emplace(item, std::move(record));
          failed_ += outcome.converged ? 0 : 1;
        }
        resumed_ = done_ = static_cast<int>(records_.size());
        if (options_.resume && options_.note && journal_)
          options_.note(options_.journal + ": " + std::to_string(resumed_) + " of " + std::to_string(total) +
                        " items already done, " + std::to_string(total - resumed_) + " to compute");
      }
    } catch (const Error& e) {
      refusal = e.what();
    }
    for (int i = 0; i < total; ++i)
      if (!records_.count(i)) pending_.push_back(i);
  }
  communicator_.Broadcast(&refusal);
  if (!refusal.empty()) throw Error(refusal);
  if (communicator_.is_root() && communicator_.size() > 1) dispatcher_ = std::thread([this] { Dispatch(); });
}

int DistributedItems::TakeNext() {
  if (!halted_ && options_.cancelled && options_.cancelled()) halted_ = true;
  if (halted_ || pending_.empty()) return kNone;
  const int item = pending_.front();
  pending_.pop_front();
  return item;
}

int DistributedItems::Next() {
  if (communicator_.is_root()) {
    std::lock_guard<std::mutex> lock(mutex_);
    return TakeNext();
  }
  if (stop_requested_) return kNone;
  std::lock_guard<std::mutex> lock(communication_);
  communicator_.Send(0, kRequest, "");
  const Communicator::Message reply = communicator_.Receive(0, kAssign);
  internal::ByteReader in(reply.bytes, options_.task);
  return in.Get<int32_t>();
}

void DistributedItems::Record(int item, std::string record, const ItemOutcome& outcome) {
  if (records_.count(item)) return;
  if (journal_) {
    internal::ByteWriter entry;
    PutResult(outcome, record, &entry);
    journal_->Append(item, entry.bytes());
  }
  records_.emplace(item, std::move(record));
  ++done_;
  failed_ += outcome.converged ? 0 : 1;
  if (options_.progress) options_.progress(done_, failed_, total_, outcome);
}

void DistributedItems::Finished(int item, std::string record, const ItemOutcome& outcome) {
  if (communicator_.is_root()) {
    std::lock_guard<std::mutex> lock(mutex_);
    Record(item, std::move(record), outcome);
    return;
  }
  internal::ByteWriter message;
  message.Put<int32_t>(item);
  PutResult(outcome, record, &message);
  std::lock_guard<std::mutex> lock(communication_);
  communicator_.Send(0, kResult, message.bytes());
}

bool DistributedItems::StopRequested() {
  if (communicator_.is_root()) return false;
  if (stop_requested_) return true;
  std::unique_lock<std::mutex> lock(communication_, std::try_to_lock);
  if (!lock.owns_lock() || !communicator_.Probe(0, kStop)) return false;
  communicator_.Receive(0, kStop);
  stop_requested_ = true;
  return true;
}

void DistributedItems::Dispatch() {
  const int ranks = communicator_.size();
  std::vector<char> rank_done(ranks, 0);
  int ranks_done = 0;
  bool stop_sent = false;
  while (ranks_done < ranks - 1) {
    bool stop_others = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!halted_ && options_.cancelled && options_.cancelled()) halted_ = true;
      stop_others = halted_ && (closing_ || !remote_failure_.empty() || (options_.cancelled && options_.cancelled()));
    }
    try {
      if (stop_others && !stop_sent) {
        for (int r = 1; r < ranks; ++r)
          if (!rank_done[r]) communicator_.Send(r, kStop, "");
        stop_sent = true;
      }
      if (!communicator_.Probe()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      const Communicator::Message message = communicator_.Receive();
      internal::ByteReader in(message.bytes, options_.task);
      if (message.tag == kRequest) {
        int item;
        {
          std::lock_guard<std::mutex> lock(mutex_);
          item = TakeNext();
        }
        internal::ByteWriter reply;
        reply.Put<int32_t>(item);
        communicator_.Send(message.source, kAssign, reply.bytes());
      } else if (message.tag == kResult) {
        const int item = in.Get<int32_t>();
        ItemOutcome outcome;
        std::string record;
        GetResult(&in, &outcome, &record);
        std::lock_guard<std::mutex> lock(mutex_);
        if (item >= 0 && item < total_) Record(item, std::move(record), outcome);
      } else if (message.tag == kDone) {
        const bool cancelled = in.GetBool();
        const std::string what = in.GetString();
        rank_done[message.source] = 1;
        ++ranks_done;
        std::lock_guard<std::mutex> lock(mutex_);
        if (!what.empty() && remote_failure_.empty()) {
          remote_failure_ = "rank " + std::to_string(message.source) + ": " + what;
          remote_cancelled_ = cancelled;
          halted_ = true;
        }
      }
    } catch (const Error& e) {
      // A journal that cannot be written (or a garbled message): hand out nothing more,
      // stop the others, and report it from Close.
      std::lock_guard<std::mutex> lock(mutex_);
      halted_ = true;
      if (remote_failure_.empty()) remote_failure_ = e.what(), remote_cancelled_ = false;
    }
  }
}

bool DistributedItems::Close(const std::string& failure, bool cancelled, std::vector<std::string>* records) {
  if (!communicator_.is_root()) {
    internal::ByteWriter message;
    message.Put(cancelled).PutString(failure);
    std::lock_guard<std::mutex> lock(communication_);
    communicator_.Send(0, kDone, message.bytes());
    return false;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    halted_ = true;
    closing_ = !failure.empty();
  }
  if (dispatcher_.joinable()) dispatcher_.join();
  if (!remote_failure_.empty()) {
    if (remote_cancelled_) throw Cancelled(remote_failure_);
    throw Error(remote_failure_);
  }
  if (static_cast<int>(records_.size()) < total_)
    throw Cancelled(options_.task + ": stopped after " + std::to_string(records_.size()) + " of " +
                    std::to_string(total_) + " items");
  records->assign(total_, std::string());
  for (auto& [item, record] : records_) (*records)[item] = std::move(record);
  return true;
}

}  // namespace distributed
}  // namespace shellspace
