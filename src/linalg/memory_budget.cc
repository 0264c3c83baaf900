#include "linalg/memory_budget.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "shellspace/types.h"

namespace shellspace {
namespace internal {

namespace {

std::atomic<double> limit_bytes{0.0};

// MemAvailable counts the page cache the kernel can drop, which MemFree does not.
double AvailableBytes() {
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  double kilobytes = 0.0;
  std::string unit;
  while (meminfo >> key >> kilobytes >> unit)
    if (key == "MemAvailable:") return kilobytes * 1024.0;
  const long pages = sysconf(_SC_AVPHYS_PAGES), page_size = sysconf(_SC_PAGESIZE);
  return pages > 0 && page_size > 0 ? static_cast<double>(pages) * page_size : 0.0;
}

std::string Gigabytes(double bytes) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3g GB", bytes / 1e9);
  return buffer;
}

}  // namespace

double MemoryBudgetBytes() {
  const double limit = limit_bytes.load();
  return limit > 0.0 ? limit : AvailableBytes();
}

void SetMemoryBudgetLimit(double bytes) { limit_bytes.store(bytes > 0.0 ? bytes : 0.0); }

void CheckFitsInMemory(double bytes, const std::string& what) {
  const double budget = MemoryBudgetBytes();
  // No figure from the system (budget 0): nothing to compare against.
  if (budget <= 0.0 || bytes <= budget) return;
  throw Error(what + " needs an estimated " + Gigabytes(bytes) + ", more than the " + Gigabytes(budget) +
              " of memory available: use fewer steps, a coarser mesh or fixed vertices, or a machine with more memory");
}

}  // namespace internal
}  // namespace shellspace
