#include "commands/commands.h"

namespace shellspace {
namespace cli {

void RegisterInterpolateCommand(CLI::App*) {}

}  // namespace cli
}  // namespace shellspace
