#pragma once
// `armbench show RUN_ID`: one stored run (GetRun): when, what and where it ran (its provenance
// and tags), how it ended and its metrics; --out DIR writes its summary.json and, when its
// samples were stored, its trajectory.csv.

#include <CLI/CLI.hpp>

#include <memory>

#include "client/command.h"

namespace armbench::client {

std::unique_ptr<Command> AddShowRunCommand(CLI::App& app);

}  // namespace armbench::client
