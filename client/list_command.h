#pragma once
// `armbench list presets|controllers|models`: the server's presets, its controllers with their
// parameters (and a preset's tuning of them), or its bundled arm models with their joints.

#include <CLI/CLI.hpp>

#include <memory>

#include "client/command.h"

namespace armbench::client {

std::unique_ptr<Command> AddListCommand(CLI::App& app);

}  // namespace armbench::client
