#include "client/request_flags.h"

#include <utility>

#include "absl/strings/str_cat.h"

#include "client/command.h"
#include "client/figures/plots.h"

namespace armbench::client {

void RequestFlags::Add(CLI::App* command) {
  command->add_option("--preset", spec_.preset,
                      "preset to run (armbench list presets); give this or --scenario");
  command->add_option("--scenario", spec_.scenario_file,
                      "scenario file: the request in YAML, naming its own preset or none (see "
                      "armbench show-preset); give this or --preset")
      ->check(CLI::ExistingFile);
  command->add_option("--set", spec_.sets,
                      "override any request field, PATH=VALUE (e.g. controller.proposed.k=50, "
                      "options.duration=5); repeatable")
      ->allow_extra_args(false);
  command->add_option("--out", output_.out_dir,
                      "output directory; what its manifest.json lists (a previous run) is removed")
      ->required();
  command->add_option("--sample-rate", output_.sample_rate_hz,
                      "record samples at about this rate [Hz] (sets options.decimation from dt; "
                      "an error when the file or --set also sets it; default: the preset's "
                      "decimation)")
      ->check(PositiveNumber());
  command->add_flag("--no-plots", no_plots_, "do not draw figures");
  command->add_flag("--no-progress", no_progress_, "no progress bar");
}

void RequestFlags::AddFormats(CLI::App* command) {
  command->add_option("--formats", formats_, kFormatsHelp)->capture_default_str();
  command->add_option("--figure-size", figure_size_, kFigureSizeHelp)->capture_default_str();
}

void RequestFlags::AddWindow(CLI::App* command) {
  command->add_option("--window", window_, kWindowHelp);
}

void RequestFlags::AddExport(CLI::App* command) {
  command->add_option("--export", exports_,
                      "also write the trajectory as: mat (trajectory.mat beside trajectory.csv: "
                      "a variable per signal, the metrics and the scenario as structs)")
      ->delimiter(',');
}

absl::Status RequestFlags::CheckUsage() {
  output_.plots = !no_plots_;
  output_.progress = !no_progress_;
  for (const std::string& format : exports_) {
    if (format != "mat") {
      return absl::InvalidArgumentError(
          absl::StrCat("--export: unknown format '", format, "' (known: mat)"));
    }
    output_.export_mat = true;
  }
  auto formats = ParseFigureFormats(formats_, "--formats");
  if (!formats.ok()) return formats.status();
  output_.formats = *std::move(formats);
  auto size = ParseFigureSize(figure_size_, "--figure-size");
  if (!size.ok()) return size.status();
  output_.figure_size = *size;
  if (!window_.empty()) {
    auto window = ParseTimeWindow(window_, "--window");
    if (!window.ok()) return window.status();
    output_.window = *window;
  }
  return absl::OkStatus();
}

}  // namespace armbench::client
