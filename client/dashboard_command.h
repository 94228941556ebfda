#pragma once
// armbench dashboard: the web dashboard (docs/dashboard.md) over the CLI's own results store,
// on loopback by default, until interrupted.

#include <memory>

#include "client/command.h"

namespace armbench::client {

std::unique_ptr<Command> AddDashboardCommand(CLI::App& app);

}  // namespace armbench::client
