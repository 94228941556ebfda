#pragma once
// `armbench stability`: the step-size study of some controllers on a scenario (the largest dt
// and control period each tracks as at the reference): its table on stdout, its figure and data
// in DIR.

#include <CLI/CLI.hpp>

#include <memory>

#include "client/command.h"

namespace armbench::client {

std::unique_ptr<Command> AddStabilityCommand(CLI::App& app);

}  // namespace armbench::client
