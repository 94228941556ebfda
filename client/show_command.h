#pragma once
// `armbench show-preset NAME`: a preset's resolved request as a scenario file (YAML), by default
// naming the preset; --standalone: the same values without the preset name, clear_* flags or
// options.decimation.

#include <CLI/CLI.hpp>

#include <memory>

#include "client/command.h"

namespace armbench::client {

std::unique_ptr<Command> AddShowCommand(CLI::App& app);

}  // namespace armbench::client
