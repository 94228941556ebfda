#pragma once
// `armbench history`: the stored runs a filter matches (the server's store: --server's, or the
// in-process server's file), newest first as a table with the chosen metrics, and one trend
// figure per metric (x: the runs' commits, or their start times), oldest to newest.

#include <CLI/CLI.hpp>

#include <memory>

#include "client/command.h"

namespace armbench::client {

std::unique_ptr<Command> AddHistoryCommand(CLI::App& app);

}  // namespace armbench::client
