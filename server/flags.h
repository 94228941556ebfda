#pragma once
// armbench-server's command line: its flags (CLI11), each numeric one checked by its row of
// server/options.h, and the same declaration as docs/operations.md's flags table.

#include <cstdint>
#include <string>

#include "CLI/CLI.hpp"
#include "server/options.h"

namespace armbench::server {

/// Declares every flag of armbench-server on `app`, bound to `options`; `log_level` and
/// `max_open_files` are the process's own (main.cc applies them).
void AddServerFlags(CLI::App& app, ServerOptions& options, std::string& log_level,
                    std::int64_t& max_open_files);

/// The flags of `app` as a Markdown table: flag, value (type and bound), default, help text.
/// docs/operations.md holds it between its "flags:" markers (tests/server/flags_doc_test.cc).
std::string FlagsMarkdown(const CLI::App& app);

}  // namespace armbench::server
