// SIGINT and SIGTERM (Ctrl-C; what a batch scheduler such as Slurm sends at the time
// limit, and what mpirun passes on to its ranks) as a stop request that the collection
// commands poll through their `cancelled` predicates: no new item starts, the running
// solves stop at their next iteration, what finished is in the journal, and the command
// exits 4 (ReportStopped in commands.h). A second signal ends the process at once (the
// default action).
#ifndef SHELLSPACE_APPS_COMMANDS_STOP_SIGNALS_H_
#define SHELLSPACE_APPS_COMMANDS_STOP_SIGNALS_H_

#include <csignal>

namespace shellspace {
namespace cli {

// Installs the handlers for its lifetime (one at a time), restores the previous ones
// at destruction.
class StopOnSignals {
 public:
  StopOnSignals();
  ~StopOnSignals();
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;

  // Whether a signal arrived since construction (async-signal-safe flag; any thread).
  static bool Requested();

 private:
  struct sigaction previous_int_, previous_term_;
};

}  // namespace cli
}  // namespace shellspace

#endif  // SHELLSPACE_APPS_COMMANDS_STOP_SIGNALS_H_
