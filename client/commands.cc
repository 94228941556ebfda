#include "client/commands.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/exit_code.h"
#include "client/interrupt.h"
#include "client/manifest.h"
#include "client/plots.h"
#include "client/study_command.h"
#include "client/study_output.h"
#include "client/study_spec.h"
#include "client/progress.h"
#include "client/runner.h"
#include "client/suite.h"
#include "client/summary.h"
#include "client/table.h"
#include "client/trajectory_csv.h"
#include "config/scenario_file.h"

namespace armbench::client {
namespace {

using config::MessageToYamlText;
using config::MessageToJson;

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The server's presets, fetched on first use and reused for the rest of the command (one
// ListPresets call however many times a command asks).
class PresetCatalog {
 public:
  explicit PresetCatalog(Connection& connection) : connection_(connection) {}

  absl::StatusOr<const v1::ListPresetsResponse*> All() {
    if (!fetched_) fetched_ = Fetch();
    if (!fetched_->ok()) return fetched_->status();
    return &**fetched_;
  }

  /// The preset, or an error naming the known ones.
  absl::StatusOr<const v1::Preset*> Find(const std::string& name) {
    auto all = All();
    if (!all.ok()) return all.status();
    std::vector<std::string> names;
    for (const v1::Preset& preset : (*all)->presets()) {
      if (preset.name() == name) return &preset;
      names.push_back(preset.name());
    }
    return absl::InvalidArgumentError(absl::StrCat("unknown preset '", name, "' (known: ",
                                                   absl::StrJoin(names, ", "), ")"));
  }

 private:
  absl::StatusOr<v1::ListPresetsResponse> Fetch() {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    v1::ListPresetsResponse response;
    const grpc::Status status =
        connection_.stub().ListPresets(&context, v1::ListPresetsRequest(), &response);
    if (!status.ok()) return RpcError(status, connection_.target());
    return response;
  }

  Connection& connection_;
  std::optional<absl::StatusOr<v1::ListPresetsResponse>> fetched_;
};

absl::Status MakeDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return absl::PermissionDeniedError(absl::StrCat(dir, ": ", ec.message()));
  return absl::OkStatus();
}

// What run and compare do between building the request and streaming it: a clear error for
// an unknown preset before anything is written, --sample-rate at the request's physics step (its
// own, else its preset's, else the default), the output directory.
template <typename Request>
absl::StatusOr<StreamOptions> Prepare(PresetCatalog& presets, Request& request,
                                      const OutputOptions& output, const std::string& label) {
  const v1::Preset* preset = nullptr;
  if (!request.preset().empty()) {
    auto found = presets.Find(request.preset());
    if (!found.ok()) return found.status();
    preset = *found;
  }
  if (output.sample_rate_hz > 0) {
    // A flag and a field of the file (or a --set, which the server applies) never fight
    // silently.
    std::string decimation;
    if (request.options().has_decimation()) decimation = absl::StrCat(request.options().decimation());
    for (const std::string& set : request.set()) {
      if (absl::StartsWith(set, "options.decimation=")) {
        decimation = set.substr(std::string("options.decimation=").size());
      }
    }
    if (!decimation.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--sample-rate conflicts with options.decimation = ", decimation,
          " (set by the scenario file or --set); give one of them"));
    }
  }
  if (output.sample_rate_hz > 0) {
    const v1::RunOptions& options = request.options();
    const double dt = options.has_dt() ? options.dt()
                      : preset        ? preset->scenario().options().dt()
                                      : 1e-4;
    ApplySampleRate(output.sample_rate_hz, dt, request.mutable_options());
  }
  if (auto status = MakeDir(output.out_dir); !status.ok()) return status;
  if (auto status = RemovePreviousRun(output.out_dir); !status.ok()) return status;
  StreamOptions stream;
  stream.out_dir = output.out_dir;
  stream.progress = output.progress && Progress::StderrIsTerminal();
  stream.progress_label = label;
  return stream;
}

namespace pb = google::protobuf;

// An enum value as a scenario file writes it: its name without the enum's common prefix,
// lower case (POLARITY_NEGATIVE: "negative").
std::string EnumText(const pb::EnumValueDescriptor* value) {
  const pb::EnumDescriptor* type = value->type();
  std::string prefix = type->value(0)->name();
  for (int i = 1; i < type->value_count(); ++i) {
    const std::string& name = type->value(i)->name();
    std::size_t n = 0;
    while (n < prefix.size() && n < name.size() && prefix[n] == name[n]) ++n;
    prefix.resize(n);
  }
  const std::size_t cut = prefix.rfind('_');
  prefix = cut == std::string::npos ? "" : prefix.substr(0, cut + 1);
  return absl::AsciiStrToLower(value->name().substr(std::min(prefix.size(), value->name().size())));
}

// A scalar field's value (element `index` of a repeated one, -1 for a singular one).
std::string ScalarText(const pb::Message& message, const pb::FieldDescriptor* field, int index) {
  const pb::Reflection* r = message.GetReflection();
  const bool rep = index >= 0;
  switch (field->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_INT32:
      return absl::StrCat(rep ? r->GetRepeatedInt32(message, field, index) : r->GetInt32(message, field));
    case pb::FieldDescriptor::CPPTYPE_INT64:
      return absl::StrCat(rep ? r->GetRepeatedInt64(message, field, index) : r->GetInt64(message, field));
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      return absl::StrCat(rep ? r->GetRepeatedUInt32(message, field, index) : r->GetUInt32(message, field));
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      return absl::StrCat(rep ? r->GetRepeatedUInt64(message, field, index) : r->GetUInt64(message, field));
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      return absl::StrCat(rep ? r->GetRepeatedDouble(message, field, index) : r->GetDouble(message, field));
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      return absl::StrCat(rep ? r->GetRepeatedFloat(message, field, index) : r->GetFloat(message, field));
    case pb::FieldDescriptor::CPPTYPE_BOOL:
      return (rep ? r->GetRepeatedBool(message, field, index) : r->GetBool(message, field)) ? "true" : "false";
    case pb::FieldDescriptor::CPPTYPE_ENUM:
      return EnumText(rep ? r->GetRepeatedEnum(message, field, index) : r->GetEnum(message, field));
    case pb::FieldDescriptor::CPPTYPE_STRING: {
      const std::string text = rep ? r->GetRepeatedString(message, field, index) : r->GetString(message, field);
      return text.size() > 40 ? absl::StrCat("'", text.substr(0, 37), "...'") : absl::StrCat("'", text, "'");
    }
    case pb::FieldDescriptor::CPPTYPE_MESSAGE:
      break;
  }
  return "?";
}

// Every field of `run` that differs from `base`, as PATH=VALUE in --set's syntax
// ("faults.polarity=negative", "faults.saturation_limits=[50,50,50]"), in field order.
void Differences(const pb::Message& base, const pb::Message& run, const std::string& prefix,
                 const std::vector<std::string>& skip, std::vector<std::string>& out) {
  const pb::Descriptor* d = run.GetDescriptor();
  const pb::Reflection* rb = base.GetReflection();
  const pb::Reflection* rr = run.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    const std::string path = absl::StrCat(prefix, f->name());
    if (std::find(skip.begin(), skip.end(), path) != skip.end()) continue;
    // The clear_* flags say how a request edits its preset's lists, not what was run: the lists
    // themselves are compared.
    if (absl::StartsWith(f->name(), "clear_")) continue;
    if (f->is_repeated()) {
      const int nb = rb->FieldSize(base, f), nr = rr->FieldSize(run, f);
      if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
        if (nb == nr) {
          for (int j = 0; j < nr; ++j) {
            Differences(rb->GetRepeatedMessage(base, f, j), rr->GetRepeatedMessage(run, f, j),
                        absl::StrCat(path, ".", j, "."), skip, out);
          }
        } else {
          out.push_back(nr == 0 ? absl::StrCat(path, "=[]")
                                : absl::StrCat(path, "=(", nr, " entries; the preset has ", nb, ")"));
        }
        continue;
      }
      std::vector<std::string> vb, vr;
      for (int j = 0; j < nb; ++j) vb.push_back(ScalarText(base, f, j));
      for (int j = 0; j < nr; ++j) vr.push_back(ScalarText(run, f, j));
      if (vb != vr) out.push_back(absl::StrCat(path, "=[", absl::StrJoin(vr, ","), "]"));
      continue;
    }
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      if (!rb->HasField(base, f) && !rr->HasField(run, f)) continue;
      if (rb->HasField(base, f) != rr->HasField(run, f) && f->containing_oneof() != nullptr) {
        // Another kind of the oneof (another plant, another reference): the kind is what differs.
        if (rr->HasField(run, f)) out.push_back(absl::StrCat(path, "=(set)"));
        continue;
      }
      Differences(rb->GetMessage(base, f), rr->GetMessage(run, f), absl::StrCat(path, "."), skip,
                  out);
      continue;
    }
    const bool has_b = !f->has_presence() || rb->HasField(base, f);
    const bool has_r = !f->has_presence() || rr->HasField(run, f);
    const std::string tb = ScalarText(base, f, -1), tr = ScalarText(run, f, -1);
    if (has_b != has_r || tb != tr) out.push_back(absl::StrCat(path, "=", has_r ? tr : "unset"));
  }
}

// The preset's tuning of the run's controller kind; null when it has none.
const v1::Controller* PresetTuning(const v1::Preset& preset, const v1::Controller& controller) {
  for (const v1::Controller& c : preset.controllers()) {
    if (ControllerName(c) == ControllerName(controller)) return &c;
  }
  return nullptr;
}

// The controller parameters of `run` that differ from the preset's tuning of its kind.
std::vector<std::string> ControllerDifferences(const v1::Preset* preset, const RunRecord& run) {
  std::vector<std::string> out;
  const v1::Controller& controller = run.header.scenario().controller();
  const v1::Controller* tuning = preset ? PresetTuning(*preset, controller) : nullptr;
  if (tuning != nullptr) Differences(*tuning, controller, "controller.", {}, out);
  return out;
}

// What the figures show was run: the preset and every field of the run that differs from it
// (PATH=VALUE in --set's syntax), or that it is a standalone scenario. `label_notes` gets, per
// run, the controller parameters of its own that neither the title nor its label says.
std::string FigureTitle(const v1::Preset* preset, const std::string& scenario_file,
                        const std::vector<RunRecord>& runs, std::vector<std::string>* label_notes) {
  std::vector<std::string> parts;
  const std::string file = std::filesystem::path(scenario_file).filename().string();
  if (preset == nullptr) {
    parts.push_back(file.empty() ? "standalone scenario (no preset)"
                                 : absl::StrCat("standalone scenario ", file, " (no preset)"));
  } else {
    parts.push_back(file.empty() ? preset->name()
                                 : absl::StrCat(preset->name(), " (scenario file ", file, ")"));
    if (!runs.empty()) {
      Differences(preset->scenario(), runs.front().header.scenario(), "",
                  {"preset", "description", "controller"}, parts);
    }
  }
  // A controller parameter every run of that kind has (a --set, the file's) goes in the title;
  // the others (variants) in the runs' legend entries unless their labels say them.
  std::map<std::string, std::vector<std::vector<std::string>>> by_kind;
  std::vector<std::vector<std::string>> per_run;
  for (const RunRecord& run : runs) {
    per_run.push_back(ControllerDifferences(preset, run));
    by_kind[ControllerName(run.header.scenario().controller())].push_back(per_run.back());
  }
  std::vector<std::string> common;
  for (const auto& [kind, lists] : by_kind) {
    for (const std::string& d : lists.front()) {
      if (std::all_of(lists.begin(), lists.end(), [&](const std::vector<std::string>& l) {
            return std::find(l.begin(), l.end(), d) != l.end();
          })) {
        common.push_back(d);
      }
    }
  }
  parts.insert(parts.end(), common.begin(), common.end());
  if (label_notes != nullptr) {
    label_notes->clear();
    for (std::size_t k = 0; k < runs.size(); ++k) {
      std::vector<std::string> own;
      for (const std::string& d : per_run[k]) {
        if (std::find(common.begin(), common.end(), d) != common.end()) continue;
        // "controller.proposed.k=50" is said by the label "proposed:k=50".
        const std::string leaf = d.substr(d.rfind('.', d.find('=')) + 1);
        if (!absl::StrContains(runs[k].label, leaf)) own.push_back(leaf);
      }
      label_notes->push_back(absl::StrJoin(own, ", "));
    }
  }
  return absl::StrJoin(parts, ", ");
}

// Draws the figures; returns the files written (figures, plot.gp, gnuplot.log) for the manifest.
std::vector<std::string> Figures(const OutputOptions& output, const RequestSpec& spec,
                                 const v1::Preset* preset, const std::vector<RunRecord>& runs) {
  const std::string& out_dir = output.out_dir;
  FigureSet set;
  set.out_dir = out_dir;
  set.formats = output.formats;
  std::vector<std::string> notes;
  set.title = FigureTitle(preset, spec.scenario_file, runs, &notes);
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const RunRecord& run = runs[k];
    if (run.csv_path.empty() || run.rows == 0) continue;
    if (set.series.empty()) {
      set.dof = run.header.dof();
      const double duration = run.header.scenario().options().duration();
      if (duration >= 4.0) set.clip_before = 0.025 * duration;
    }
    if (!set.fault_time && run.summary.has_fault_time()) set.fault_time = run.summary.fault_time();
    PlotSeries series;
    const std::string label =
        notes[k].empty() ? run.label : absl::StrCat(run.label, " (", notes[k], ")");
    series.label = run.summary.reason() == v1::END_REASON_COMPLETED
                       ? label
                       : absl::StrFormat("%s (%s at t = %.3g s)", label,
                                         EndReasonName(run.summary.reason()),
                                         run.summary.end_time());
    series.csv_path = run.csv_path;
    series.tail_csv_path = run.tail_csv_path;
    series.columns = CsvColumns(run.header);
    for (const v1::SignalInfo& signal : run.header.signals()) {
      series.signals.push_back({signal.name(), signal.unit(), signal.width(),
                                signal.shape() == v1::SIGNAL_SHAPE_PER_JOINT,
                                signal.source() == v1::SIGNAL_SOURCE_CONTROLLER});
    }
    series.end_time = run.summary.end_time();
    series.diverged = run.summary.reason() == v1::END_REASON_DIVERGED;
    set.series.push_back(series);
  }
  if (set.series.empty()) {
    std::fprintf(stderr, "armbench: note: no samples were recorded, so no figures\n");
    return {};
  }
  auto figures = WriteFigures(set);
  const std::vector<std::string> scripts = {(std::filesystem::path(out_dir) / "plot.gp").string(),
                                            (std::filesystem::path(out_dir) / "gnuplot.log").string()};
  if (absl::IsNotFound(figures.status())) {
    std::fprintf(stderr,
                 "armbench: note: gnuplot not found (Debian: apt-get install gnuplot-nox); "
                 "no figures, data written to %s\n",
                 out_dir.c_str());
    return scripts;
  }
  if (!figures.ok()) {
    std::fprintf(stderr, "armbench: figures: %s\n", std::string(figures.status().message()).c_str());
    return scripts;
  }
  for (const std::string& failure : figures->failures) {
    std::fprintf(stderr, "armbench: figure %s\n", failure.c_str());
  }
  std::vector<std::string> stems;
  for (const std::string& f : figures->files) {
    const std::string stem = std::filesystem::path(f).stem().string();
    if (std::find(stems.begin(), stems.end(), stem) == stems.end()) stems.push_back(stem);
  }
  if (!stems.empty()) {
    std::printf("figures: %s/{%s}.{%s} (redraw: cd %s && gnuplot plot.gp)\n", out_dir.c_str(),
                absl::StrJoin(stems, ",").c_str(), absl::StrJoin(set.formats, ",").c_str(),
                out_dir.c_str());
  }
  std::vector<std::string> files = figures->files;
  files.insert(files.end(), scripts.begin(), scripts.end());
  return files;
}

// The preset a run started from; null for a standalone scenario.
const v1::Preset* FindRunPreset(PresetCatalog& presets, const RunRecord& run) {
  const std::string& name = run.header.scenario().preset();
  if (name.empty()) return nullptr;
  auto found = presets.Find(name);
  return found.ok() ? *found : nullptr;
}

// Decimation can alias a law's step-rate chattering away (issue 8): when the full-rate u_tv_rate
// exceeds what the written samples show by more than 10×, says so and what to do. A diverged
// run's tail is written at full rate, so only what lies before it can be hidden: there the
// metric's variation less the tail's is compared with the samples' up to the tail.
void WarnIfDecimationHidesVariation(const std::vector<RunRecord>& runs) {
  for (const RunRecord& run : runs) {
    const auto metric = run.summary.metrics().find("u_tv_rate");
    const double end = run.summary.end_time();
    if (metric == run.summary.metrics().end() || !std::isfinite(metric->second) || !(end > 0) ||
        run.rows < 2) {
      continue;
    }
    const bool has_tail = run.tail_rows > 1;
    const double span = has_tail ? run.tail_start : end;  // [0, span) is written decimated
    if (!(span > 0)) continue;                             // the tail holds every step
    const double full_tv = metric->second * end - (has_tail ? run.tail_u_tv : 0.0);
    // Round-off of the subtraction when the tail holds (nearly) all of the variation.
    if (!(full_tv > 1e-9 * metric->second * end)) continue;
    const double full = full_tv / span;
    const double sampled = (has_tail ? run.sampled_u_tv_before_tail : run.sampled_u_tv) / span;
    if (!(full > 10 * sampled)) continue;
    std::string unit;
    for (const v1::MetricInfo& info : run.header.metrics()) {
      if (info.name() == "u_tv_rate") unit = info.unit().empty() ? "" : " " + info.unit();
    }
    const std::string what =
        has_tail ? absl::StrFormat("before its full-rate divergence tail (t < %g s), u varies "
                                   "at %.3g%s at full rate",
                                   span, full, unit)
                 : absl::StrFormat("u_tv_rate = %.3g%s at full rate", full, unit);
    std::fprintf(stderr,
                 "warning: %s: %s, but the written samples' u varies at %.3g%s (%s): "
                 "options.decimation = %lld hides the step-rate variation of u; the figures' u "
                 "band (u_min..u_max per sample) shows its true width, and --set "
                 "options.decimation=1 records every step\n",
                 run.label.c_str(), what.c_str(), sampled, unit.c_str(),
                 sampled > 0 ? absl::StrFormat("%.0f× less", full / sampled).c_str()
                             : "none at all",
                 static_cast<long long>(run.header.scenario().options().decimation()));
  }
}

std::string Describe(const RunRecord& run) {
  const v1::RunSummary& s = run.summary;
  return absl::StrFormat("%s: %s at t = %g s, %d steps, %d samples, %.2f s wall%s", run.label,
                         EndReasonName(s.reason()), s.end_time(), s.steps(), s.samples(),
                         s.wall_time_s(), s.detail().empty() ? "" : absl::StrCat(" (", s.detail(), ")"));
}

// A diverged run is not a success: its own exit status, said on stderr.
int ExitStatusOf(const RunRecord& run) {
  if (run.summary.reason() != v1::END_REASON_DIVERGED) return 0;
  std::fprintf(stderr, "armbench: the run diverged at t = %g s%s (exit status %d)\n",
               run.summary.end_time(),
               run.summary.detail().empty() ? "" : absl::StrCat(": ", run.summary.detail()).c_str(),
               kExitRunDiverged);
  return kExitRunDiverged;
}

// After Ctrl-C: the data and a summary marked cancelled are written, no figures.
int InterruptedExit(const std::string& out_dir) {
  std::fprintf(stderr,
               "armbench: interrupted: what was recorded is in %s (summary marked cancelled, "
               "no figures) (exit status %d)\n",
               out_dir.c_str(), kExitInterrupted);
  return kExitInterrupted;
}

// Ctrl-C before any run's header came (the server was still building the runs: a long run's
// pre-run check takes seconds): nothing ran and nothing is recorded; DIR keeps an empty manifest.
absl::StatusOr<int> InterruptedBeforeAnyRun(const std::string& out_dir, const char* command) {
  if (auto status = WriteManifest(out_dir, command, {}); !status.ok()) return status;
  std::fprintf(stderr,
               "armbench: interrupted before the run started: nothing was recorded in %s (exit "
               "status %d)\n",
               out_dir.c_str(), kExitInterrupted);
  return kExitInterrupted;
}

// A stream that did not complete, once what arrived is written: the command fails with its error
// (the call's code, or DATA_LOSS "the server sent …"), saying what is kept.
absl::Status StreamFailure(const StreamOutcome& outcome, const std::string& out_dir) {
  std::int64_t rows = 0;
  bool servers_summaries = true;
  for (const RunRecord& run : outcome.runs) {
    rows += run.rows;
    servers_summaries = servers_summaries && run.stream_end == StreamEnd::kComplete;
  }
  return Annotated(outcome.error,
                   servers_summaries
                       ? absl::StrCat("; what arrived is in ", out_dir, " (", rows,
                                      " samples and the server's summary)")
                       : absl::StrCat("; what arrived is in ", out_dir, " (", rows,
                                      " samples; summary.json says the stream was ",
                                      StreamEndName(outcome.end), ")"));
}

// No run's header arrived (or the first was refused): a rejected stream leaves a summary.json
// that says so, a call refused before it started (a bad request, a busy server) leaves nothing.
absl::Status NothingArrived(const StreamOutcome& outcome, const std::string& out_dir,
                            const char* command) {
  if (outcome.end != StreamEnd::kRejected) return outcome.error;
  const std::string path = out_dir + "/summary.json";
  if (auto status = WriteStreamFailureSummary(path, outcome.end,
                                              std::string(outcome.error.message()));
      !status.ok()) {
    return status;
  }
  if (auto status = WriteManifest(out_dir, command, {path}); !status.ok()) return status;
  return Annotated(outcome.error, absl::StrCat("; no run was recorded (", path,
                                               " says the stream was rejected)"));
}

}  // namespace

absl::StatusOr<int> ListPresets(Connection& connection) {
  PresetCatalog catalog(connection);
  auto presets = catalog.All();
  if (!presets.ok()) return presets.status();
  std::vector<std::vector<std::string>> rows = {{"NAME", "DOF", "CONTROLLER", "DURATION", "DESCRIPTION"}};
  for (const v1::Preset& p : (*presets)->presets()) {
    rows.push_back({p.name(), absl::StrCat(p.scenario().scene().q0_size()),
                    ControllerName(p.scenario().controller()),
                    absl::StrCat(p.scenario().options().duration(), " s"), p.description()});
  }
  std::fputs(FormatTable(rows).c_str(), stdout);
  return 0;
}

absl::StatusOr<int> ListControllers(Connection& connection, const std::string& preset) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  v1::ListControllersRequest request;
  request.set_preset(preset);
  v1::ListControllersResponse response;
  const grpc::Status status = connection.stub().ListControllers(&context, request, &response);
  if (!status.ok()) return RpcError(status, connection.target());
  std::string out;
  for (const v1::ControllerInfo& c : response.controllers()) {
    absl::StrAppend(&out, c.name(), " — ", c.description(), "\n");
    std::vector<std::vector<std::string>> rows = {{"PARAMETER", "DEFAULT", "BOUNDS", "UNIT", "DOC"}};
    for (const v1::ParamInfo& p : c.params()) {
      rows.push_back({p.name(), p.default_value().empty() ? "\"\"" : p.default_value(),
                      p.bounds(), p.unit().empty() ? "-" : p.unit(), p.doc()});
    }
    if (c.params_size() > 0) out += FormatTable(rows, {.indent = "  "});
    out += "\n";
  }
  std::fputs(out.c_str(), stdout);
  return 0;
}

absl::StatusOr<int> ListModels(Connection& connection) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  v1::ListModelsResponse response;
  const grpc::Status status =
      connection.stub().ListModels(&context, v1::ListModelsRequest(), &response);
  if (!status.ok()) return RpcError(status, connection.target());
  // Infinite limits are "none" (continuous joints, missing <limit> attributes).
  const auto limit = [](double v) {
    return std::isfinite(v) ? absl::StrCat(v) : std::string("none");
  };
  std::string out;
  for (const v1::ModelInfo& m : response.models()) {
    absl::StrAppend(&out, m.name(), " (", m.dof(), " DOF) — ", m.description(), "\n");
    std::vector<std::vector<std::string>> rows = {
        {"JOINT", "TYPE", "LOWER", "UPPER", "VELOCITY", "EFFORT", "DAMPING", "FRICTION"}};
    for (const v1::JointInfo& j : m.joints()) {
      rows.push_back({j.name(), j.type(), limit(j.lower()), limit(j.upper()),
                      limit(j.velocity_limit()), limit(j.effort_limit()),
                      absl::StrCat(j.damping()), absl::StrCat(j.friction())});
    }
    out += FormatTable(rows, {.indent = "  "});
    out += "\n";
  }
  std::fputs(out.c_str(), stdout);
  return 0;
}

absl::StatusOr<int> ShowPreset(Connection& connection, const std::string& name,
                               const std::string& controller, const ShowOptions& options) {
  PresetCatalog presets(connection);
  auto found = presets.Find(name);
  if (!found.ok()) return found.status();
  const v1::Preset& preset = **found;
  const v1::Scenario& s = preset.scenario();
  v1::SimulateRequest request;
  request.set_preset(preset.name());
  *request.mutable_scene() = s.scene();
  *request.mutable_faults() = s.faults();
  *request.mutable_reference() = s.reference();
  *request.mutable_options() = s.options();
  *request.mutable_controller() = s.controller();
  if (!controller.empty()) {
    if (auto status = CheckControllerName(controller); !status.ok()) return status;
    bool have = false;
    for (const v1::Controller& c : preset.controllers()) {
      if (ControllerName(c) == controller) {
        *request.mutable_controller() = c;
        have = true;
      }
    }
    if (!have) {
      return absl::InvalidArgumentError(
          absl::StrCat("preset '", name, "' has no tuning of controller '", controller, "'"));
    }
  }
  if (options.standalone) {
    // Means what it says: no preset to fall back to, so no clear_* flags are needed (an absent
    // or empty list is empty) and the sample rate is the run's to choose.
    request.clear_preset();
    request.mutable_faults()->clear_clear_actuators();
    request.mutable_faults()->clear_clear_disturbances();
    request.mutable_faults()->clear_clear_saturation_limits();
    request.mutable_options()->clear_decimation();
  }
  if (options.sample_rate_hz > 0) {
    request.mutable_options()->clear_decimation();
    ApplySampleRate(options.sample_rate_hz, request.options().dt(), request.mutable_options());
  }
  auto text = MessageToYamlText(
      request,
      options.standalone
          ? absl::StrCat("armbench scenario: standalone copy of preset ", preset.name(),
                         " (no preset fallback: a deleted list is empty; options.decimation ",
                         options.sample_rate_hz > 0 ? "from --sample-rate" : "unset: every step",
                         ")\n", preset.description(),
                         "\nRun it: armbench run --scenario THIS.yaml --out DIR [--sample-rate HZ]")
          : absl::StrCat("armbench scenario: preset ", preset.name(), ", fully resolved\n",
                         preset.description(),
                         "\nRun it: armbench run --scenario THIS.yaml --out DIR"));
  if (!text.ok()) return text.status();
  std::fputs(text->c_str(), stdout);
  return 0;
}

absl::StatusOr<int> RunCommand(Connection& connection, const RequestSpec& spec,
                               const OutputOptions& output) {
  const auto start = Clock::now();
  PresetCatalog presets(connection);
  auto tree = BuildRequestTree(spec);
  if (!tree.ok()) return tree.status();
  auto request = ToSimulateRequest(*tree, TreeSource(spec), spec.sets);
  if (!request.ok()) return request.status();
  auto stream = Prepare(presets, *request, output, "run");
  if (!stream.ok()) return stream.status();
  auto outcome = RunSimulate(connection, *request, *stream);
  if (!outcome.ok()) return outcome.status();
  const std::vector<RunRecord>& runs = outcome->runs;
  if (runs.empty()) {
    // Ctrl-C before its header, or a call that failed or was rejected before it.
    if (outcome->end == StreamEnd::kInterrupted) {
      return InterruptedBeforeAnyRun(output.out_dir, "run");
    }
    return NothingArrived(*outcome, output.out_dir, "run");
  }
  const RunRecord& run = runs.front();
  const std::string summary_path = output.out_dir + "/summary.json";
  if (auto status = WriteRunSummary(summary_path, run, Since(start)); !status.ok()) return status;

  std::printf("%s\n\n%s", Describe(run).c_str(), FormatMetricsTable(runs).c_str());
  std::printf("\nwrote %s (%lld rows), %s\n", run.csv_path.c_str(),
              static_cast<long long>(run.rows), summary_path.c_str());
  std::vector<std::string> written = {summary_path, run.csv_path};
  if (!run.tail_csv_path.empty()) {
    std::printf("wrote %s (%lld rows: the last steps before the divergence at full rate)\n",
                run.tail_csv_path.c_str(), static_cast<long long>(run.tail_rows));
    written.push_back(run.tail_csv_path);
  }
  WarnIfDecimationHidesVariation(runs);
  // Figures of a whole stream only (not of what a failed or interrupted one left).
  if (output.plots && outcome->end == StreamEnd::kComplete && !Interrupted()) {
    const auto figures = Figures(output, spec, FindRunPreset(presets, run), runs);
    written.insert(written.end(), figures.begin(), figures.end());
  }
  if (auto status = WriteManifest(output.out_dir, "run", written); !status.ok()) return status;
  if (Interrupted()) return InterruptedExit(output.out_dir);
  if (!outcome->error.ok()) return StreamFailure(*outcome, output.out_dir);
  return ExitStatusOf(run);
}

absl::StatusOr<int> StabilityCommand(Connection& connection, const RequestSpec& spec,
                                     const std::vector<std::string>& controllers,
                                     const StabilitySettings& settings,
                                     const OutputOptions& output) {
  const auto start = Clock::now();
  PresetCatalog presets(connection);
  auto tree = BuildRequestTree(spec);
  if (!tree.ok()) return tree.status();
  auto compare = ToCompareRequest(*tree, controllers, TreeSource(spec), spec.sets);
  if (!compare.ok()) return compare.status();
  const v1::StabilityRequest request = ToStabilityRequest(*compare, settings);
  // The directory holds one run, as for run and compare: the previous one's files go first.
  if (auto status = MakeDir(output.out_dir); !status.ok()) return status;
  if (auto status = RemovePreviousRun(output.out_dir); !status.ok()) return status;
  grpc::ClientContext context;  // no deadline: a study takes as long as its runs
  v1::StabilityResponse response;
  const grpc::Status rpc = connection.stub().Stability(&context, request, &response);
  if (!rpc.ok()) return RpcError(rpc, connection.target());
  std::printf("stability %s: %s (%.2f s wall)\n\n%s",
              request.preset().empty() ? "scenario" : request.preset().c_str(),
              absl::StrJoin(controllers, ", ").c_str(), Since(start),
              FormatStabilityTable(response).c_str());
  std::vector<std::string> written;
  if (output.plots) {
    auto files = WriteStabilityFigures(response, output.out_dir, output.formats, &written);
    if (files.ok()) {
      std::printf("\nfigures: %s\n", absl::StrJoin(*files, ", ").c_str());
    } else {
      std::fprintf(stderr, "armbench: no figure: %s\n", std::string(files.status().message()).c_str());
    }
  }
  if (auto status = WriteManifest(output.out_dir, "stability", written); !status.ok()) {
    return status;
  }
  return 0;
}

absl::StatusOr<int> CompareCommand(Connection& connection, const RequestSpec& spec,
                                   const std::vector<std::string>& controllers,
                                   const OutputOptions& output) {
  const auto start = Clock::now();
  PresetCatalog presets(connection);
  auto tree = BuildRequestTree(spec);
  if (!tree.ok()) return tree.status();
  auto request = ToCompareRequest(*tree, controllers, TreeSource(spec), spec.sets);
  if (!request.ok()) return request.status();
  auto stream = Prepare(presets, *request, output, "compare");
  if (!stream.ok()) return stream.status();
  auto outcome = RunCompare(connection, *request, *stream);
  if (!outcome.ok()) return outcome.status();
  const std::vector<RunRecord>& runs = outcome->runs;
  if (runs.empty()) {
    if (outcome->end == StreamEnd::kInterrupted) {
      return InterruptedBeforeAnyRun(output.out_dir, "compare");
    }
    return NothingArrived(*outcome, output.out_dir, "compare");
  }
  const std::string summary_path = output.out_dir + "/summary.json";
  const std::string preset = runs.front().header.scenario().preset();
  if (auto status = WriteCompareSummary(summary_path, preset, runs, Since(start), outcome->end,
                                        std::string(outcome->error.message()));
      !status.ok()) {
    return status;
  }
  std::vector<std::string> labels;
  for (const v1::ComparedRun& run : request->runs()) labels.push_back(run.label());
  std::printf("compare %s: %s (%.2f s wall)\n\n%s", preset.empty() ? "scenario" : preset.c_str(),
              absl::StrJoin(labels, ", ").c_str(), Since(start),
              FormatMetricsTable(runs).c_str());
  std::printf("\nwrote %s/{%s}/trajectory.csv, %s\n", output.out_dir.c_str(),
              absl::StrJoin(labels, ",").c_str(), summary_path.c_str());
  std::vector<std::string> written = {summary_path};
  for (const RunRecord& run : runs) {
    written.push_back(run.csv_path);
    if (!run.tail_csv_path.empty()) written.push_back(run.tail_csv_path);
  }
  WarnIfDecimationHidesVariation(runs);
  if (output.plots && outcome->end == StreamEnd::kComplete && !Interrupted()) {
    const auto figures = Figures(output, spec, FindRunPreset(presets, runs.front()), runs);
    written.insert(written.end(), figures.begin(), figures.end());
  }
  if (auto status = WriteManifest(output.out_dir, "compare", written); !status.ok()) return status;
  if (Interrupted()) return InterruptedExit(output.out_dir);
  if (!outcome->error.ok()) return StreamFailure(*outcome, output.out_dir);
  return 0;
}

namespace {

namespace pb = google::protobuf;

// A bench summary.json (of `bench --out`): case → label → the run's end and metrics.
using BenchRuns = std::map<std::string, std::map<std::string, RunRecord>>;

absl::StatusOr<BenchRuns> LoadBenchSummary(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("--baseline ", path, ": cannot read"));
  std::ostringstream text;
  text << in.rdbuf();
  pb::Struct root;
  if (!pb::util::JsonStringToMessage(text.str(), &root).ok() ||
      !root.fields().contains("cases")) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--baseline ", path, ": not a summary.json of `armbench bench --out` (no 'cases')"));
  }
  BenchRuns out;
  for (const auto& [name, c] : root.fields().at("cases").struct_value().fields()) {
    if (!c.struct_value().fields().contains("runs")) continue;
    for (const auto& [label, run] : c.struct_value().fields().at("runs").struct_value().fields()) {
      RunRecord record;
      record.label = label;
      const auto& f = run.struct_value().fields();
      v1::EndReason reason = v1::END_REASON_UNSPECIFIED;
      if (f.contains("end_reason")) {
        v1::EndReason_Parse("END_REASON_" + absl::AsciiStrToUpper(f.at("end_reason").string_value()),
                            &reason);
      }
      record.summary.set_reason(reason);
      if (f.contains("metrics")) {
        for (const auto& [metric, value] : f.at("metrics").struct_value().fields()) {
          if (value.has_number_value()) (*record.summary.mutable_metrics())[metric] = value.number_value();
        }
      }
      out[name][label] = std::move(record);
    }
  }
  return out;
}

pb::Value RunValue(const RunRecord& run) {
  pb::Value v;
  auto& f = *v.mutable_struct_value()->mutable_fields();
  f["end_reason"].set_string_value(EndReasonName(run.summary.reason()));
  f["end_time"].set_number_value(run.summary.end_time());
  f["detail"].set_string_value(run.summary.detail());
  auto& metrics = *f["metrics"].mutable_struct_value()->mutable_fields();
  for (const auto& [name, value] : run.summary.metrics()) {
    if (std::isfinite(value)) metrics[name].set_number_value(value);
  }
  return v;
}

// A study case's per-variant statistics (suite.h): failure_rate, completed, diverged, runs and
// METRIC_mean, _std, ... over the completed runs.
StudyStats VariantStats(const StudyOutcome& outcome) {
  StudyStats stats;
  std::map<std::string, std::map<std::string, std::vector<double>>> values;
  for (const v1::SweepRun& run : outcome.runs) stats[run.variant()]["runs"] += 1;
  for (const v1::SweepResponse& r : outcome.results) {
    auto& s = stats[r.variant()];
    s["finished"] += 1;
    if (r.summary().reason() == v1::END_REASON_DIVERGED) s["diverged"] += 1;
    if (r.summary().reason() != v1::END_REASON_COMPLETED) continue;
    s["completed"] += 1;
    for (const auto& [metric, value] : r.summary().metrics()) values[r.variant()][metric].push_back(value);
  }
  for (auto& [label, s] : stats) {
    s.try_emplace("completed", 0);
    s.try_emplace("diverged", 0);
    s["failure_rate"] = s["finished"] > 0 ? (s["finished"] - s["completed"]) / s["finished"] : NAN;
    for (const auto& [metric, list] : values[label]) {
      const Aggregate a = Aggregated(list);
      s[metric + "_mean"] = a.mean;
      s[metric + "_std"] = a.std;
      s[metric + "_median"] = a.median;
      s[metric + "_p5"] = a.p5;
      s[metric + "_p95"] = a.p95;
      s[metric + "_min"] = a.min;
      s[metric + "_max"] = a.max;
    }
  }
  return stats;
}

}  // namespace

absl::StatusOr<int> BenchCommand(Connection& connection, const BenchOptions& options) {
  const std::string& suite_path = options.suite_path;
  auto suite = LoadSuite(suite_path);
  if (!suite.ok()) return suite.status();
  std::vector<const SuiteCase*> selected;
  std::vector<std::string> names;
  for (const SuiteCase& c : suite->cases) {
    names.push_back(c.name);
    if (options.case_name.empty() || c.name == options.case_name) selected.push_back(&c);
  }
  if (selected.empty()) {
    return absl::NotFoundError(absl::StrCat("--case ", options.case_name, ": no such case in ",
                                            suite_path, " (cases: ", absl::StrJoin(names, ", "),
                                            ")"));
  }
  BenchRuns baseline;
  if (!options.baseline_path.empty()) {
    auto loaded = LoadBenchSummary(options.baseline_path);
    if (!loaded.ok()) return loaded.status();
    baseline = *std::move(loaded);
  }
  std::printf("bench %s: %zu cases\n", suite->name.c_str(), selected.size());
  std::vector<CaseResult> results;
  int checks = 0, passed = 0, errors = 0;
  absl::Status first_error;  // of the first case that could not run: the suite's exit status
  PresetCatalog presets(connection);
  pb::Struct bench_summary;
  (*bench_summary.mutable_fields())["suite"].set_string_value(suite->name);
  auto& case_values = *(*bench_summary.mutable_fields())["cases"].mutable_struct_value()->mutable_fields();
  for (const SuiteCase* cp : selected) {
    if (Interrupted()) break;  // Ctrl-C during the previous case's rerun with samples
    const SuiteCase& c = *cp;
    const auto start = Clock::now();
    CaseResult result;
    result.name = c.name;
    std::fflush(stdout);
    const auto report = [&](std::vector<CheckResult> found) {
      for (CheckResult& r : found) {
        ++checks;
        passed += r.passed ? 1 : 0;
        std::printf("  %s  %s   (%s)\n", r.passed ? "PASS" : "FAIL", r.text.c_str(),
                    r.measured.c_str());
        result.checks.push_back(std::move(r));
      }
    };
    if (!c.study.empty()) {
      // A study case: its statistics per variant.
      const std::string dir =
          options.out_dir.empty()
              ? (std::filesystem::temp_directory_path() /
                 absl::StrCat("armbench-bench-", ::getpid(), "-", c.name))
                    .string()
              : (std::filesystem::path(options.out_dir) / c.name).string();
      absl::StatusOr<StudyOutcome> outcome = [&]() -> absl::StatusOr<StudyOutcome> {
        auto spec = LoadStudySpec(c.study, c.sets);
        if (!spec.ok()) return spec.status();
        StudyOptions study;
        study.out_dir = dir;
        study.plots = !options.out_dir.empty();
        study.progress = options.progress;
        return RunStudy(connection, *std::move(spec), study);
      }();
      if (options.out_dir.empty()) std::filesystem::remove_all(dir);
      result.time_s = Since(start);
      std::printf("\n[%s] study %s  (%.1f s)\n", c.name.c_str(), c.study.c_str(), result.time_s);
      if (!outcome.ok() || outcome->interrupted) {
        result.error = outcome.ok() ? "interrupted" : std::string(outcome.status().message());
        std::printf("  ERROR %s\n", result.error.c_str());
        ++errors;
        if (first_error.ok() && !outcome.ok()) first_error = outcome.status();
      } else {
        const StudyStats stats = VariantStats(*outcome);
        for (const Expectation& e : c.expect) report(EvaluateStudy(e, stats));
      }
      results.push_back(std::move(result));
      continue;
    }
    RequestSpec spec;
    spec.scenario_tree = c.scenario;
    spec.preset = c.preset;
    spec.sets = c.sets;
    std::optional<v1::CompareRequest> request_used;
    absl::StatusOr<std::vector<RunRecord>> runs = [&]() -> absl::StatusOr<std::vector<RunRecord>> {
      auto tree = BuildRequestTree(spec);
      if (!tree.ok()) return tree.status();
      auto request = ToCompareRequest(*tree, c.controllers,
                                      absl::StrCat(suite_path, " case ", c.name), spec.sets);
      if (!request.ok()) return request.status();
      request->set_summary_only(true);
      request_used = *request;
      StreamOptions stream;
      stream.progress = options.progress && Progress::StderrIsTerminal();
      stream.progress_label = c.name;
      auto outcome = RunCompare(connection, *request, stream);
      if (!outcome.ok()) return outcome.status();
      if (!outcome->error.ok()) return outcome->error;  // a case cut off or rejected
      return std::move(outcome->runs);
    }();
    result.time_s = Since(start);
    std::printf("\n[%s] %s: %s  (%.1f s)\n", c.name.c_str(), c.preset.c_str(),
                absl::StrJoin(c.controllers, ", ").c_str(), result.time_s);
    if (!runs.ok()) {
      result.error = std::string(runs.status().message());
      std::printf("  ERROR %s\n", result.error.c_str());
      ++errors;
      if (first_error.ok()) first_error = runs.status();
      results.push_back(std::move(result));
      continue;
    }
    if (Interrupted()) {
      // Ctrl-C: this case's runs were cancelled part way, so its checks are not judged (their
      // metrics cover [0, t_end) only), and no later case starts.
      std::printf("  interrupted: not judged; the suite stops here\n");
      break;
    }
    pb::Value& values = case_values[c.name];
    auto& run_values = *(*values.mutable_struct_value()->mutable_fields())["runs"].mutable_struct_value()->mutable_fields();
    for (const RunRecord& run : *runs) {
      run_values[run.label] = RunValue(run);
      if (run.summary.reason() != v1::END_REASON_COMPLETED) {
        std::printf("  note  %s\n", Describe(run).c_str());
      }
    }
    for (const Expectation& e : c.expect) report(Evaluate(e, *runs));
    if (baseline.contains(c.name)) {
      report(CompareWithBaseline(*runs, baseline.at(c.name), options.tolerance));
    }
    const bool failed = std::any_of(result.checks.begin(), result.checks.end(),
                                    [](const CheckResult& r) { return !r.passed; });
    if (failed && !options.out_dir.empty() && request_used) {
      // The failing case again with its samples, for a look at what went wrong.
      request_used->set_summary_only(false);
      StreamOptions stream;
      stream.out_dir = (std::filesystem::path(options.out_dir) / c.name).string();
      if (MakeDir(stream.out_dir).ok()) {
        auto kept = RunCompare(connection, *request_used, stream);
        if (kept.ok() && kept->error.ok()) {
          std::printf("  trajectories of the failing case: %s/\n", stream.out_dir.c_str());
        }
      }
    }
    results.push_back(std::move(result));
  }
  const bool ok = passed == checks && errors == 0;
  const bool interrupted = Interrupted();
  std::printf("\n%s %s: %d of %d checks passed%s%s\n",
              interrupted ? "INTERRUPTED" : (ok ? "PASS" : "FAIL"), suite->name.c_str(), passed,
              checks, errors ? absl::StrCat(", ", errors, " cases did not run").c_str() : "",
              interrupted ? absl::StrCat(" in the ", results.size(), " of ", selected.size(),
                                         " cases judged before Ctrl-C")
                                .c_str()
                          : "");
  if (!options.out_dir.empty()) {
    if (auto status = MakeDir(options.out_dir); !status.ok()) return status;
    auto json = MessageToJson(bench_summary);
    if (!json.ok()) return json.status();
    const std::string path = options.out_dir + "/summary.json";
    std::ofstream(path, std::ios::trunc) << *json;
    std::printf("summary: %s\n", path.c_str());
  }
  if (!options.junit_path.empty()) {
    const auto dir = std::filesystem::path(options.junit_path).parent_path();
    std::error_code ec;
    if (!dir.empty()) std::filesystem::create_directories(dir, ec);
    std::ofstream out(options.junit_path, std::ios::trunc);
    out << JUnitXml(suite->name, results);
    if (!out) return absl::PermissionDeniedError(absl::StrCat(options.junit_path, ": cannot write"));
    std::printf("junit: %s\n", options.junit_path.c_str());
  }
  if (interrupted) return kExitInterrupted;
  // A case that could not run is no verdict: the suite exits as that case's failure did.
  if (!first_error.ok()) return ExitCodeFor(first_error);
  return ok ? kExitSuccess : kExitClaimFailed;
}

}  // namespace armbench::client
