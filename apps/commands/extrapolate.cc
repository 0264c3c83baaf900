#include "commands/commands.h"

namespace shellspace {
namespace cli {

void RegisterExtrapolateCommand(CLI::App*) {}

}  // namespace cli
}  // namespace shellspace
