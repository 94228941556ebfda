#include "client/output_options.h"

#include <cmath>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "base/check.h"
#include "client/figures/plots.h"
#include "client/manifest.h"
#include "client/progress.h"
#include "client/request.h"

namespace armbench::client {
namespace {

// The decimation the request sets, by a field of the file or a --set (which the server applies);
// empty when none.
std::string RequestedDecimation(const google::protobuf::RepeatedPtrField<std::string>& sets,
                                const v1::RunOptions& options) {
  constexpr absl::string_view kSet = "options.decimation=";
  std::string decimation;
  if (options.has_decimation()) decimation = absl::StrCat(options.decimation());
  for (const std::string& set : sets) {
    if (absl::StartsWith(set, kSet)) decimation = set.substr(kSet.size());
  }
  return decimation;
}

}  // namespace

absl::Status OutputOptions::Validate() const {
  const base::FieldPath root;
  if (out_dir.empty()) return base::Check::Invalid(root.Field("--out"), "must not be empty");
  if (absl::Status s = base::Check::NonNegative(root.Field("--sample-rate"), sample_rate_hz);
      !s.ok()) {
    return s;
  }
  return ParseFigureFormats(absl::StrJoin(formats, ","), "--formats").status();
}

absl::StatusOr<StreamOptions> PrepareStream(
    PresetCatalog& presets, const std::string& preset,
    const google::protobuf::RepeatedPtrField<std::string>& sets, v1::RunOptions* options,
    const OutputOptions& output, const std::string& label) {
  if (absl::Status s = output.Validate(); !s.ok()) return s;
  const v1::Preset* found = nullptr;
  if (!preset.empty()) {
    auto known = presets.Find(preset);
    if (!known.ok()) return known.status();
    found = *known;
  }
  if (output.sample_rate_hz > 0) {
    // A flag and a field of the file (or a --set) never fight silently.
    if (const std::string decimation = RequestedDecimation(sets, *options); !decimation.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--sample-rate conflicts with options.decimation = ", decimation,
          " (set by the scenario file or --set); give one of them"));
    }
    const double dt = options->has_dt() ? options->dt()
                      : found           ? found->scenario().options().dt()
                                        : 1e-4;
    ApplySampleRate(output.sample_rate_hz, dt, options);
  }
  if (absl::Status s = ClearForNewRun(output.out_dir); !s.ok()) return s;
  StreamOptions stream;
  stream.out_dir = output.out_dir;
  stream.export_mat = output.export_mat;
  stream.progress = output.progress && Progress::StderrIsTerminal();
  stream.progress_label = label;
  return stream;
}

}  // namespace armbench::client
