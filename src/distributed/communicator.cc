#include "distributed/communicator.h"

#include <climits>
#include <cstdlib>
#include <algorithm>

#ifdef SHELLSPACE_WITH_MPI
#include <mpi.h>
#endif

#include "shellspace/types.h"

namespace shellspace {
namespace distributed {
namespace {

// Whether this process was started by an MPI launcher: Open MPI's mpirun, a PMIx or
// PMI launcher (srun, MPICH's hydra). A process started otherwise stays serial,
// without MPI's start-up.
bool LaunchedByMpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(name) != nullptr) return true;
  return false;
}

bool session_initialized = false;

#ifdef SHELLSPACE_WITH_MPI
void Check(int code, const char* what) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw Error(std::string("MPI: ") + what + " failed: " + std::string(text, length));
}

int Count(size_t size) {
  if (size > static_cast<size_t>(INT_MAX)) throw Error("MPI: a message of more than 2 GB");
  return static_cast<int>(size);
}
#endif

void NeedOtherRanks(const char* what) {
  throw Error(std::string("distributed: ") + what + " needs other ranks (a run of one process has none)");
}

}  // namespace

bool BuiltWithMpi() {
#ifdef SHELLSPACE_WITH_MPI
  return true;
#else
  return false;
#endif
}

MpiSession::MpiSession(int* argc, char*** argv) {
#ifdef SHELLSPACE_WITH_MPI
  if (!LaunchedByMpi()) return;
  int provided = 0;
  Check(MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided), "MPI_Init_thread");
  session_initialized = true;
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    session_initialized = false;
    throw Error("MPI: the library does not support MPI_THREAD_SERIALIZED (the ranks run solver threads)");
  }
#else
  (void)argc, (void)argv, (void)LaunchedByMpi;
#endif
}

MpiSession::~MpiSession() {
#ifdef SHELLSPACE_WITH_MPI
  if (session_initialized) MPI_Finalize();
#endif
}

const Communicator& Communicator::World() {
  static const Communicator world = [] {
#ifdef SHELLSPACE_WITH_MPI
    if (session_initialized) {
      int rank = 0, size = 1;
      MPI_Comm_rank(MPI_COMM_WORLD, &rank);
      MPI_Comm_size(MPI_COMM_WORLD, &size);
      MPI_Comm node;
      int node_size = 1;
      if (MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank, MPI_INFO_NULL, &node) == MPI_SUCCESS) {
        MPI_Comm_size(node, &node_size);
        MPI_Comm_free(&node);
      }
      return Communicator(rank, size, node_size);
    }
#endif
    return Communicator(0, 1, 1);
  }();
  return world;
}

void Communicator::Send(int to, int tag, const std::string& bytes) const {
  if (to < 0 || to >= size_ || to == rank_ || tag < 0)
    throw Error("distributed: bad message to rank " + std::to_string(to) + " tag " + std::to_string(tag));
#ifdef SHELLSPACE_WITH_MPI
  if (size_ > 1) {
    Check(MPI_Send(bytes.data(), Count(bytes.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD), "MPI_Send");
    return;
  }
#endif
  (void)bytes;
  NeedOtherRanks("Send");
}

Communicator::Message Communicator::Receive(int from, int tag) const {
#ifdef SHELLSPACE_WITH_MPI
  if (size_ > 1) {
    MPI_Status status;
    Check(MPI_Probe(from == kAnySource ? MPI_ANY_SOURCE : from, tag == kAnyTag ? MPI_ANY_TAG : tag, MPI_COMM_WORLD,
                    &status),
          "MPI_Probe");
    int count = 0;
    Check(MPI_Get_count(&status, MPI_BYTE, &count), "MPI_Get_count");
    Message message;
    message.source = status.MPI_SOURCE;
    message.tag = status.MPI_TAG;
    message.bytes.resize(count);
    Check(MPI_Recv(message.bytes.data(), count, MPI_BYTE, message.source, message.tag, MPI_COMM_WORLD,
                   MPI_STATUS_IGNORE),
          "MPI_Recv");
    return message;
  }
#endif
  (void)from, (void)tag;
  NeedOtherRanks("Receive");
  return {};
}

bool Communicator::Probe(int from, int tag) const {
#ifdef SHELLSPACE_WITH_MPI
  if (size_ > 1) {
    int flag = 0;
    Check(MPI_Iprobe(from == kAnySource ? MPI_ANY_SOURCE : from, tag == kAnyTag ? MPI_ANY_TAG : tag, MPI_COMM_WORLD,
                     &flag, MPI_STATUS_IGNORE),
          "MPI_Iprobe");
    return flag != 0;
  }
#endif
  (void)from, (void)tag;
  return false;
}

void Communicator::Barrier() const {
#ifdef SHELLSPACE_WITH_MPI
  if (size_ > 1) Check(MPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier");
#endif
}

void Communicator::Broadcast(std::string* bytes, int root) const {
#ifdef SHELLSPACE_WITH_MPI
  if (size_ > 1) {
    unsigned long long size = bytes->size();
    Check(MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG_LONG, root, MPI_COMM_WORLD), "MPI_Bcast");
    bytes->resize(size);
    Check(MPI_Bcast(bytes->data(), Count(size), MPI_BYTE, root, MPI_COMM_WORLD), "MPI_Bcast");
  }
#endif
  (void)bytes, (void)root;
}

void Communicator::Broadcast(std::vector<double>* values, int root) const {
  if (size_ == 1) return;
  std::string bytes(reinterpret_cast<const char*>(values->data()), values->size() * sizeof(double));
  Broadcast(&bytes, root);
  values->resize(bytes.size() / sizeof(double));
  std::copy(bytes.begin(), bytes.end(), reinterpret_cast<char*>(values->data()));
}

std::vector<std::string> Communicator::AllGather(const std::string& bytes) const {
#ifdef SHELLSPACE_WITH_MPI
  if (size_ > 1) {
    int mine = Count(bytes.size());
    std::vector<int> counts(size_), offsets(size_, 0);
    Check(MPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Allgather");
    long long total = 0;
    for (int r = 0; r < size_; ++r) offsets[r] = Count(total), total += counts[r];
    std::string all(Count(total), '\0');
    Check(MPI_Allgatherv(bytes.data(), mine, MPI_BYTE, all.data(), counts.data(), offsets.data(), MPI_BYTE,
                         MPI_COMM_WORLD),
          "MPI_Allgatherv");
    std::vector<std::string> gathered(size_);
    for (int r = 0; r < size_; ++r) gathered[r] = all.substr(offsets[r], counts[r]);
    return gathered;
  }
#endif
  return {bytes};
}

std::vector<std::vector<double>> Communicator::AllGather(const std::vector<double>& values) const {
  const std::vector<std::string> bytes =
      AllGather(std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(double)));
  std::vector<std::vector<double>> gathered(bytes.size());
  for (size_t r = 0; r < bytes.size(); ++r) {
    gathered[r].resize(bytes[r].size() / sizeof(double));
    std::copy(bytes[r].begin(), bytes[r].end(), reinterpret_cast<char*>(gathered[r].data()));
  }
  return gathered;
}

std::vector<double> Communicator::SumInRankOrder(const std::vector<double>& values) const {
  const std::vector<std::vector<double>> gathered = AllGather(values);
  std::vector<double> sum = gathered[0];
  for (size_t r = 1; r < gathered.size(); ++r) {
    if (gathered[r].size() != sum.size())
      throw Error("distributed: SumInRankOrder of " + std::to_string(gathered[r].size()) + " values on rank " +
                  std::to_string(r) + ", " + std::to_string(sum.size()) + " on rank 0");
    for (size_t i = 0; i < sum.size(); ++i) sum[i] += gathered[r][i];
  }
  return sum;
}

bool Communicator::AllOf(bool mine) const {
#ifdef SHELLSPACE_WITH_MPI
  if (size_ > 1) {
    int in = mine ? 1 : 0, out = 0;
    Check(MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LAND, MPI_COMM_WORLD), "MPI_Allreduce");
    return out != 0;
  }
#endif
  return mine;
}

void Communicator::Abort(int exit_code) const {
#ifdef SHELLSPACE_WITH_MPI
  if (size_ > 1) MPI_Abort(MPI_COMM_WORLD, exit_code);
#endif
  std::exit(exit_code);
}

}  // namespace distributed
}  // namespace shellspace
