#pragma once
// What run, compare and stability write and show (--out, --sample-rate, --no-plots, --formats,
// --figure-size, --window, --no-progress), and what run and compare do between building a request and streaming it.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"
#include "client/figures/plots.h"
#include "client/preset_catalog.h"
#include "client/runner.h"

namespace armbench::client {

struct OutputOptions {
  std::string out_dir;         ///< --out; not empty
  double sample_rate_hz{0.0};  ///< > 0: CSV sample rate unless options.decimation is set; 0: none
  bool plots{true};
  std::vector<std::string> formats{"png", "svg"};  ///< --formats: of kFigureFormats, at least one
  FigureSize figure_size;                          ///< --figure-size (page by default)
  std::optional<std::pair<double, double>> window;  ///< --window T0,T1 [s]; unset: the whole run
  bool progress{true};            ///< still only when stderr is a terminal
  bool export_mat{false};         ///< --export mat: trajectory.mat beside trajectory.csv

  /// OK, or INVALID_ARGUMENT naming the flag of the first option out of its bounds ("--out: must
  /// not be empty", "--sample-rate: must be >= 0, got -1", "--formats: ...").
  absl::Status Validate() const;
};

/// Before a run's or a comparison's stream: a clear error for an unknown preset before anything
/// is written; --sample-rate turned into options.decimation at the request's physics step (its
/// own, else its preset's, else the default), an error when the request sets decimation too;
/// the output directory ready (ClearForNewRun). The stream's options.
absl::StatusOr<StreamOptions> PrepareStream(
    PresetCatalog& presets, const std::string& preset,
    const google::protobuf::RepeatedPtrField<std::string>& sets, v1::RunOptions* options,
    const OutputOptions& output, const std::string& label);

/// The same for a Simulate or Compare request.
template <class Request>
absl::StatusOr<StreamOptions> PrepareStream(PresetCatalog& presets, Request& request,
                                            const OutputOptions& output, const std::string& label) {
  return PrepareStream(presets, request.preset(), request.set(), request.mutable_options(), output,
                       label);
}

}  // namespace armbench::client
