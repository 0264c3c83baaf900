// The shellspace command-line tool. Each subcommand lives in its own file under
// apps/commands/ and registers itself here; this file only parses and reports errors.
//
// Exit codes: 0 success, 1 a shellspace error (bad input, failed computation),
// 2 a command-line usage error, 3 a solve that did not converge (nothing is written
// into --out unless --keep-unconverged: OutputFolder in commands/commands.h). Errors
// are one line on stderr.
#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "commands/commands.h"
#include "shellspace/types.h"

int main(int argc, char** argv) {
  CLI::App app{"shellspace: geodesic calculus in the space of thin shells"};
  app.require_subcommand(1);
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
  try {
    std::string names;
    bool known = false;
    for (const CLI::App* command : app.get_subcommands({})) {
      names += (names.empty() ? "" : ", ") + command->get_name();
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
  } catch (const CLI::ParseError& e) {
    std::cerr << "shellspace: error: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const shellspace::cli::CommandFailed& e) {
    return e.exit_code;
  } catch (const shellspace::Error& e) {
    std::cerr << "shellspace: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "shellspace: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
