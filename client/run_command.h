#pragma once
// `armbench run`: one run streamed into DIR: trajectory.csv (and divergence_tail.csv),
// summary.json, figures, manifest.json. A diverged run ends kRunDiverged.

#include <CLI/CLI.hpp>

#include <memory>

#include "client/command.h"

namespace armbench::client {

std::unique_ptr<Command> AddRunCommand(CLI::App& app);

}  // namespace armbench::client
