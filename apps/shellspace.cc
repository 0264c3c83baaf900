// The shellspace command-line tool. Each subcommand lives in its own file under
// apps/commands/ and registers itself here; this file only parses and reports errors.
//
// Exit codes: 0 success, 1 a shellspace error (bad input, failed computation, not
// enough memory), 2 a command-line usage error, 3 a solve that did not converge
// (nothing is written into --out unless --keep-unconverged: OutputFolder in
// commands/commands.h). Errors are one line on stderr.
//
// --max-input-size SIZE (any subcommand; default: the environment variable
// SHELLSPACE_MAX_INPUT_SIZE, else 1 GiB) sets the input file limit of
// shellspace/input_files.h.
#include <cstdlib>
#include <exception>
#include <iostream>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands/commands.h"
#include "distributed/communicator.h"
#include "shellspace/input_files.h"
#include "shellspace/types.h"

namespace {

// Prints the error line and returns the exit code. Under MPI every rank exits with the
// same code, rank 0's (or, where it succeeded, the first other rank's that did not),
// and an error line is printed by rank 0, or by another rank whose error differs, so
// that an error every rank meets (bad input) is printed once.
int FinalExitCode(int code, const std::string& error) {
  const shellspace::distributed::Communicator& world = shellspace::distributed::Communicator::World();
  if (world.size() == 1) {
    if (!error.empty()) std::cerr << error << "\n";
    return code;
  }
  const std::vector<std::string> codes = world.AllGather(std::to_string(code) + " " + error);
  if (!error.empty() && (world.is_root() || codes[world.rank()] != codes[0]))
    std::cerr << (world.is_root() ? "" : "(rank " + std::to_string(world.rank()) + ") ") << error << "\n";
  for (const std::string& c : codes)
    if (std::stoi(codes[0]) != 0 || std::stoi(c) != 0) return std::stoi(std::stoi(codes[0]) != 0 ? codes[0] : c);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // MPI, where mpirun (or another MPI launcher) started the tool: initialized once for
  // the whole run, finalized when main returns (src/distributed/communicator.h).
  std::optional<shellspace::distributed::MpiSession> mpi;
  try {
    mpi.emplace(&argc, &argv);
  } catch (const shellspace::Error& e) {
    std::cerr << "shellspace: error: " << e.what() << "\n";
    return 1;
  }
  // Named here, not after argv[0], so that --help (and the man page made from it) reads
  // "shellspace" wherever the tool lies.
  CLI::App app{"shellspace: geodesic calculus in the space of thin shells", "shellspace"};
  app.set_version_flag("--version", "shellspace " SHELLSPACE_VERSION);
  app.require_subcommand(1);
  // Subcommands inherit fallthrough, so the one global flag works after any of them.
  app.fallthrough();
  std::string max_input_size;
  app.add_option("--max-input-size", max_input_size,
                 "largest input file read, in bytes or with K, M, G (default: $SHELLSPACE_MAX_INPUT_SIZE, else 1G)")
      ->type_name("SIZE");
  // Applied before any subcommand's callback runs (they read the files).
  app.parse_complete_callback([&max_input_size]() {
    const char* from_environment = std::getenv("SHELLSPACE_MAX_INPUT_SIZE");
    std::string size = max_input_size;
    std::string source = "--max-input-size";
    if (size.empty() && from_environment != nullptr && *from_environment != '\0') {
      size = from_environment;
      source = "SHELLSPACE_MAX_INPUT_SIZE";
    }
    if (size.empty()) return;
    try {
      shellspace::SetMaxInputFileSize(shellspace::ParseByteSize(size));
    } catch (const shellspace::Error& e) {
      throw CLI::ValidationError(source, e.what());
    }
  });
  shellspace::cli::RegisterEnergyCommand(&app);
  shellspace::cli::RegisterInterpolateCommand(&app);
  shellspace::cli::RegisterExtrapolateCommand(&app);
  shellspace::cli::RegisterRunCommand(&app);
  shellspace::cli::RegisterTransportCommands(&app);
  shellspace::cli::RegisterModesCommand(&app);
  shellspace::cli::RegisterMeanCommand(&app);
  shellspace::cli::RegisterSplineCommand(&app);
  shellspace::cli::RegisterRenderCommand(&app);
  shellspace::cli::RegisterPgaCommand(&app);
  shellspace::cli::RegisterProjectCommand(&app);
  shellspace::cli::RegisterDistancesCommand(&app);
  shellspace::cli::RegisterCompletionCommand(&app);  // last: it lists the others
  int code = 0;
  std::string error;  // the one error line
  try {
    std::string names;
    bool known = false;
    for (const CLI::App* command : app.get_subcommands({})) {
      if (!command->get_group().empty()) names += (names.empty() ? "" : ", ") + command->get_name();
      known = known || (argc > 1 && command->get_name() == argv[1]);
    }
    if (argc > 1 && argv[1][0] != '-' && !known) {
      throw CLI::ParseError("unknown command '" + std::string(argv[1]) + "' (commands: " + names + ")",
                            CLI::ExitCodes::ExtrasError);
    }
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    error = std::string("shellspace: error: ") + e.what() + " (see --help)";
    code = 2;
  } catch (const shellspace::cli::CommandFailed& e) {
    code = e.exit_code;
  } catch (const shellspace::Error& e) {
    error = std::string("shellspace: error: ") + e.what();
    code = 1;
  } catch (const std::bad_alloc&) {
    error = "shellspace: error: out of memory (the inputs need more memory than this machine gives the process)";
    code = 1;
  } catch (const std::exception& e) {
    error = std::string("shellspace: internal error: ") + e.what();
    code = 1;
  }
  return FinalExitCode(code, error);
}
