#pragma once
// The flags run, compare and stability share: the request (--preset, --scenario, --set), what is
// written (--out, --sample-rate, --no-plots, --no-progress) and the figures' --formats (added
// apart: its place in each command's --help differs).

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/output_options.h"
#include "client/request.h"

namespace armbench::client {

class RequestFlags {
 public:
  /// --preset, --scenario, --set, --out, --sample-rate, --no-plots, --no-progress.
  void Add(CLI::App* command);
  /// --formats (png,svg by default), --figure-size (page).
  void AddFormats(CLI::App* command);
  /// --window (none): the time-series figures of a run or a comparison.
  void AddWindow(CLI::App* command);
  /// --export FORMAT[,…] (none): the trajectory in other file formats too (mat).
  void AddExport(CLI::App* command);
  /// Once parsed: --formats, --figure-size and --window read (a usage error naming the flag).
  absl::Status CheckUsage();

  RequestSpec& spec() { return spec_; }
  const RequestSpec& spec() const { return spec_; }
  /// What the flags say; its formats once CheckUsage passed.
  const OutputOptions& output() const { return output_; }

 private:
  RequestSpec spec_;
  OutputOptions output_;
  bool no_plots_{false};
  bool no_progress_{false};
  std::string formats_{"png,svg"};
  std::string figure_size_{"page"};
  std::string window_;
  std::vector<std::string> exports_;
};

}  // namespace armbench::client
