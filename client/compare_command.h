#pragma once
// `armbench compare`: several controllers (or variants of one) on one scenario, concurrently,
// streamed into DIR/<label>/; summary.json ranks them, one set of figures overlays them.

#include <CLI/CLI.hpp>

#include <memory>

#include "client/command.h"

namespace armbench::client {

std::unique_ptr<Command> AddCompareCommand(CLI::App& app);

}  // namespace armbench::client
