#include "dashboard/api.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <initializer_list>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "base/check.h"
#include "config/scenario_file.h"
#include "config/translate.h"
#include "controllers/registry.h"
#include "nlohmann/json.hpp"
#include "scenarios/presets.h"
#include "sim/m4.h"
#include "sim/metrics.h"
#include "sim/palette.h"
#include "store/run_queries.h"

namespace armbench::dashboard {
namespace {

using base::Check;
using base::FieldPath;
using nlohmann::json;

// The parameters every run filter takes (v1::RunFilter's fields, tag repeatable as KEY=VALUE,
// and the end reason).
constexpr std::string_view kFilterParams[] = {"preset", "controller", "label", "commit", "group",
                                              "since",  "until",      "tag",   "reason"};

Answer JsonAnswer(const json& body, int status = 200) { return {status, body.dump()}; }

// An error answer: {"error": {"status", "parameter", "message"}}. A status from the checks
// below or from the store's (store/run_queries.h) says "PATH: what"; PATH's first field, without
// the ListRuns request's "filter." and with a tag's path as the "tag" parameter, is the query
// parameter at fault.
Answer ErrorAnswer(const absl::Status& status) {
  const std::string message(status.message());
  int code = 500;
  if (absl::IsInvalidArgument(status)) code = 400;
  if (absl::IsNotFound(status)) code = 404;
  json error = {{"status", code}, {"message", message}};
  if (code == 400) {
    std::string path = message.substr(0, message.find(':'));
    if (path.starts_with("filter.")) path = path.substr(std::string_view("filter.").size());
    path = path.substr(0, path.find_first_of(".["));
    if (path == "tags") path = "tag";
    error["parameter"] = path;
  }
  return JsonAnswer({{"error", error}}, code);
}

absl::Status Invalid(std::string_view parameter, std::string_view what) {
  return Check::Invalid(FieldPath().Field(parameter), what);
}

// OK when every parameter is one of `known`.
absl::Status OnlyKnown(const Params& params, std::initializer_list<std::span<const std::string_view>> known) {
  for (const auto& [key, value] : params) {
    bool found = false;
    std::vector<std::string> names;
    for (std::span<const std::string_view> group : known) {
      for (std::string_view name : group) {
        found = found || name == key;
        names.emplace_back(name);
      }
    }
    if (!found) {
      return Invalid(key, absl::StrCat("no such parameter (known: ", absl::StrJoin(names, ", "),
                                       ")"));
    }
  }
  return absl::OkStatus();
}

// The one value of `key`, or nullopt; given twice is an error.
absl::StatusOr<std::optional<std::string>> Single(const Params& params, std::string_view key) {
  const auto [begin, end] = params.equal_range(std::string(key));
  if (begin == end) return std::optional<std::string>();
  if (std::next(begin) != end) return Invalid(key, "must be given once");
  return std::optional<std::string>(begin->second);
}

absl::StatusOr<std::optional<long long>> Integer(const Params& params, std::string_view key) {
  auto text = Single(params, key);
  if (!text.ok()) return text.status();
  if (!text->has_value()) return std::optional<long long>();
  long long value = 0;
  const std::string& s = **text;
  const auto [end, error] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (error != std::errc() || end != s.data() + s.size()) {
    return Invalid(key, absl::StrCat("must be an integer, got '", s, "'"));
  }
  return std::optional<long long>(value);
}

absl::StatusOr<std::optional<double>> Real(const Params& params, std::string_view key) {
  auto text = Single(params, key);
  if (!text.ok()) return text.status();
  if (!text->has_value()) return std::optional<double>();
  double value = 0;
  if (!absl::SimpleAtod(**text, &value)) {
    return Invalid(key, absl::StrCat("must be a number, got '", **text, "'"));
  }
  if (!std::isfinite(value)) return Invalid(key, absl::StrCat("must be finite, got ", **text));
  return std::optional<double>(value);
}

// A run filter from the query, unchecked beyond its form (store::ListRuns checks its bounds).
struct RunQuery {
  v1::RunFilter filter;
  std::optional<v1::EndReason> reason;  ///< runs that ended so; nullopt: any
};

absl::StatusOr<RunQuery> ParseRunQuery(const Params& params) {
  RunQuery query;
  v1::RunFilter& f = query.filter;
  const std::pair<std::string_view, std::string*> texts[] = {
      {"preset", f.mutable_preset()}, {"controller", f.mutable_controller()},
      {"label", f.mutable_label()},   {"commit", f.mutable_commit()},
      {"group", f.mutable_group()},   {"since", f.mutable_since()},
      {"until", f.mutable_until()}};
  for (const auto& [name, field] : texts) {
    auto value = Single(params, name);
    if (!value.ok()) return value.status();
    if (value->has_value()) *field = **value;
  }
  const auto [begin, end] = params.equal_range("tag");
  for (auto it = begin; it != end; ++it) {
    const auto equals = it->second.find('=');
    if (equals == std::string::npos || equals == 0) {
      return Invalid("tag", absl::StrCat("must be KEY=VALUE, got '", it->second, "'"));
    }
    (*f.mutable_tags())[it->second.substr(0, equals)] = it->second.substr(equals + 1);
  }
  auto reason = Single(params, "reason");
  if (!reason.ok()) return reason.status();
  if (reason->has_value()) {
    v1::EndReason parsed{};
    if (!v1::EndReason_Parse(absl::StrCat("END_REASON_", absl::AsciiStrToUpper(**reason)),
                             &parsed) ||
        parsed == v1::END_REASON_UNSPECIFIED) {
      return Invalid("reason", absl::StrCat("must be completed, diverged or cancelled, got '",
                                            **reason, "'"));
    }
    query.reason = parsed;
  }
  return query;
}

bool Matches(const RunQuery& query, const v1::StoredRunEntry& entry) {
  return !query.reason || entry.reason() == *query.reason;
}

json ProtoJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string text;
  // Printing a valid message cannot fail: its status carries nothing to report.
  (void)google::protobuf::util::MessageToJsonString(message, &text, options);
  return json::parse(text);
}

json EntryJson(const v1::StoredRunEntry& entry) {
  json out = ProtoJson(entry);
  out["commit"] = store::CommitOf(entry);
  out["reason"] = config::EndReasonName(entry.reason());
  return out;
}

// A page of the runs the query matches, newest first: `size` of them (fewer on the last page),
// after `page_token`. The end reason is not a store filter: the pages are read until `size`
// runs match (at most kMaxScannedRuns read).
struct Page {
  std::vector<v1::StoredRunEntry> runs;
  std::string next_page_token;
  bool truncated{false};  ///< stopped after kMaxScannedRuns runs read
};

absl::StatusOr<Page> ReadPage(store::Store& store, const RunQuery& query, std::size_t size,
                              std::string page_token) {
  Page page;
  std::size_t read = 0;
  while (page.runs.size() < size) {
    v1::ListRunsRequest request;
    *request.mutable_filter() = query.filter;
    request.set_page_size(static_cast<int>(
        std::min<std::size_t>(size - page.runs.size(), store::kMaxPageSize)));
    request.set_page_token(page_token);
    auto listed = store::ListRuns(store, request);
    if (!listed.ok()) return listed.status();
    for (v1::StoredRunEntry& entry : *listed->mutable_runs()) {
      if (Matches(query, entry)) page.runs.push_back(std::move(entry));
    }
    read += static_cast<std::size_t>(listed->runs_size());
    page_token = listed->next_page_token();
    if (page_token.empty()) break;
    if (read >= kMaxScannedRuns) {
      page.truncated = true;
      break;
    }
  }
  page.next_page_token = page_token;
  return page;
}

// Every run the query matches, newest first, up to kMaxScannedRuns (`limit`: fewer).
absl::StatusOr<Page> ReadAll(store::Store& store, const RunQuery& query,
                             std::size_t limit = kMaxScannedRuns) {
  auto page = ReadPage(store, query, limit, "");
  if (page.ok() && !page->next_page_token.empty()) page->truncated = true;
  return page;
}

// The run `run_id`, checked as GetRun checks it (NOT_FOUND naming it when absent).
absl::StatusOr<v1::GetRunResponse> GetStored(store::Store& store, const std::string& run_id) {
  v1::GetRunRequest request;
  request.set_run_id(run_id);
  return store::GetRun(store, request);
}

// The resolved scenario, flattened to JSON pointers ("/faults/actuators/0/segments/1/t_start").
json FlatScenario(const v1::Scenario& scenario) { return ProtoJson(scenario).flatten(); }

// The scenario flattened for comparing a study's runs: each key a field's path as a study spec
// writes it ("options.duration", "faults.actuators.0.segments.1.t_start"), the controller's own
// fields under "controller.*." whichever law the variant runs (a spec's `controller.*.k`).
json StudyFields(const v1::Scenario& scenario) {
  json out = json::object();
  const json flat = FlatScenario(scenario);  // not a temporary of the loop: it would dangle
  for (const auto& [pointer, value] : flat.items()) {
    std::vector<std::string> parts = absl::StrSplit(pointer.substr(1), '/');
    if (parts.size() > 2 && parts[0] == "controller") parts[1] = "*";
    out[absl::StrJoin(parts, ".")] = value;
  }
  return out;
}

// Fault switch times of a run: its summary's first fault time and every segment boundary of
// its actuator faults, within (0, end_time].
std::vector<double> FaultTimes(const v1::GetRunResponse& run) {
  std::set<double> times;
  if (run.summary().has_fault_time()) times.insert(run.summary().fault_time());
  const json flat = FlatScenario(run.header().scenario());
  for (const auto& [key, value] : flat.items()) {
    if (!key.starts_with("/faults/") || !value.is_number()) continue;
    if (!key.ends_with("/t_start") && !key.ends_with("/t_end")) continue;
    const double t = value.get<double>();
    if (t > 0 && t <= run.summary().end_time()) times.insert(t);
  }
  return {times.begin(), times.end()};
}

json MetricInfoJson(const v1::MetricInfo& info) {
  return {{"name", info.name()},
          {"unit", info.unit()},
          {"lower_is_better", info.lower_is_better()},
          {"definition", info.definition()}};
}

// A run's samples as columns: per signal, sample-major values (RunHeader.signals' widths), the
// regular samples only (a diverged run's tail chunks repeat a window at full rate).
struct Columns {
  std::vector<v1::SignalInfo> signals;
  std::vector<std::vector<double>> values;  ///< per signal
  std::size_t samples{0};

  int Find(std::string_view name) const {
    for (std::size_t i = 0; i < signals.size(); ++i) {
      if (signals[i].name() == name) return static_cast<int>(i);
    }
    return -1;
  }
  // Component `joint` of signal `index`.
  std::vector<double> Component(int index, int joint) const {
    const int width = signals[static_cast<std::size_t>(index)].width();
    const std::vector<double>& all = values[static_cast<std::size_t>(index)];
    std::vector<double> out(samples);
    for (std::size_t k = 0; k < samples; ++k) {
      out[k] = all[k * static_cast<std::size_t>(width) + static_cast<std::size_t>(joint)];
    }
    return out;
  }
};

absl::StatusOr<Columns> ColumnsOf(const v1::GetRunResponse& run) {
  Columns c;
  c.signals.assign(run.header().signals().begin(), run.header().signals().end());
  c.values.resize(c.signals.size());
  for (const v1::SampleChunk& chunk : run.chunks()) {
    if (chunk.divergence_tail()) continue;
    for (const v1::SignalColumn& column : chunk.columns()) {
      const int index = c.Find(column.name());
      if (index < 0) continue;
      std::vector<double>& into = c.values[static_cast<std::size_t>(index)];
      into.insert(into.end(), column.values().begin(), column.values().end());
    }
    c.samples += static_cast<std::size_t>(chunk.sample_count());
  }
  for (std::size_t i = 0; i < c.signals.size(); ++i) {
    if (c.values[i].size() != c.samples * static_cast<std::size_t>(c.signals[i].width())) {
      return absl::DataLossError(absl::StrCat("run ", run.entry().run_id(), ": signal ",
                                              c.signals[i].name(), " has ", c.values[i].size(),
                                              " values for ", c.samples, " samples"));
    }
  }
  return c;
}

// Values rounded to single precision: a pixel needs no more, and the answer halves.
json Floats(const std::vector<double>& values, std::span<const std::size_t> rows) {
  json out = json::array();
  for (std::size_t row : rows) out.push_back(static_cast<float>(values[row]));
  return out;
}

// "(8,4)" (a gnuplot dash, in line widths) as [8, 4]; "solid" as [].
json DashArray(absl::string_view dash) {
  json out = json::array();
  if (dash == "solid") return out;
  dash.remove_prefix(std::min<std::size_t>(1, dash.size()));
  if (!dash.empty()) dash.remove_suffix(1);
  for (absl::string_view part : absl::StrSplit(dash, ',')) {
    double v = 0;
    if (absl::SimpleAtod(part, &v)) out.push_back(v);
  }
  return out;
}

// Parses a run's path below /api/runs/: "ID" or "ID/samples".
struct RunPath {
  std::string run_id;
  bool samples{false};
};

std::optional<RunPath> ParseRunPath(std::string_view rest) {
  const auto slash = rest.find('/');
  if (slash == std::string_view::npos) return RunPath{std::string(rest), false};
  if (rest.substr(slash) != "/samples") return std::nullopt;
  return RunPath{std::string(rest.substr(0, slash)), true};
}

}  // namespace

Api::LoadedRun Api::Load(const std::string& run_id) const {
  std::promise<LoadedRun> reading;
  std::shared_future<LoadedRun> loaded;
  bool reading_here = false;
  {
    std::lock_guard lock(cache_mu_);
    for (const auto& [id, run] : cache_) {
      if (id == run_id) loaded = run;
    }
    if (loaded.valid()) {
      // Another call reads it, or read it: wait for its answer outside the lock.
    } else {
      loaded = reading.get_future().share();
      cache_.emplace_back(run_id, loaded);
      if (cache_.size() > kCachedRuns) cache_.erase(cache_.begin());
      reading_here = true;
    }
  }
  if (!reading_here) return loaded.get();
  // Read outside the lock: two pages may read two runs at once.
  auto run = GetStored(store_, run_id);
  if (run.ok()) {
    reading.set_value(std::make_shared<const v1::GetRunResponse>(*std::move(run)));
  } else {
    reading.set_value(run.status());
    // A run not there now may be stored later: not cached.
    std::lock_guard lock(cache_mu_);
    std::erase_if(cache_, [&](const auto& entry) { return entry.first == run_id; });
  }
  return loaded.get();
}

Answer Api::Get(std::string_view path, const Params& params) const {
  constexpr std::string_view kRuns = "/api/runs/";
  if (path == "/api/runs") return Runs(params);
  if (path.starts_with(kRuns)) {
    const std::optional<RunPath> run = ParseRunPath(path.substr(kRuns.size()));
    if (run && !run->run_id.empty()) {
      return run->samples ? Samples(run->run_id, params) : Run(run->run_id, params);
    }
  }
  if (path == "/api/leaderboard") return Leaderboard(params);
  if (path == "/api/history") return History(params);
  if (path == "/api/studies") return Studies(params);
  if (path == "/api/study") return Study(params);
  if (path == "/api/tables") return Tables(params);
  return ErrorAnswer(absl::NotFoundError(absl::StrCat(
      "no such endpoint: ", std::string(path),
      " (docs/dashboard.md lists them: /api/runs, /api/runs/ID, /api/runs/ID/samples, "
      "/api/leaderboard, /api/history, /api/studies, /api/study, /api/tables)")));
}

Answer Api::Runs(const Params& params) const {
  constexpr std::string_view kPaging[] = {"page_size", "page_token"};
  if (absl::Status s = OnlyKnown(params, {kFilterParams, kPaging}); !s.ok()) return ErrorAnswer(s);
  auto query = ParseRunQuery(params);
  if (!query.ok()) return ErrorAnswer(query.status());
  auto size = Integer(params, "page_size");
  if (!size.ok()) return ErrorAnswer(size.status());
  auto token = Single(params, "page_token");
  if (!token.ok()) return ErrorAnswer(token.status());
  long long wanted = size->value_or(store::kDefaultPageSize);
  if (absl::Status s = Check::AtLeast(FieldPath().Field("page_size"), wanted, 1LL); !s.ok()) {
    return ErrorAnswer(s);
  }
  // A huge page is capped, and the answer says so.
  const bool capped = wanted > store::kMaxPageSize;
  wanted = std::min<long long>(wanted, store::kMaxPageSize);
  auto page = ReadPage(store_, *query, static_cast<std::size_t>(wanted), token->value_or(""));
  if (!page.ok()) return ErrorAnswer(page.status());
  json runs = json::array();
  for (const v1::StoredRunEntry& entry : page->runs) runs.push_back(EntryJson(entry));
  return JsonAnswer({{"runs", runs},
                     {"page_size", wanted},
                     {"page_size_capped", capped},
                     {"next_page_token", page->next_page_token}});
}

Answer Api::Run(const std::string& run_id, const Params& params) const {
  if (absl::Status s = OnlyKnown(params, {}); !s.ok()) return ErrorAnswer(s);
  auto loaded = Load(run_id);
  if (!loaded.ok()) return ErrorAnswer(loaded.status());
  const v1::GetRunResponse* run = loaded->get();
  const v1::RunHeader& h = run->header();
  auto yaml = config::MessageToYamlText(
      h.scenario(), absl::StrCat("The resolved request of run ", run_id,
                                 " (every default filled in): armbench run --scenario FILE "
                                 "replays it."));
  json signals = json::array();
  for (const v1::SignalInfo& s : h.signals()) signals.push_back(ProtoJson(s));
  json metrics = json::array();
  for (const v1::MetricInfo& m : h.metrics()) metrics.push_back(MetricInfoJson(m));
  std::int64_t samples = 0;
  for (const v1::SampleChunk& chunk : run->chunks()) {
    if (!chunk.divergence_tail()) samples += chunk.sample_count();
  }
  json header = {{"server_run_id", h.run_id()},
                 {"server_version", h.server_version()},
                 {"dof", h.dof()},
                 {"total_steps", h.total_steps()},
                 {"expected_samples", h.expected_samples()},
                 {"warnings", h.warnings()},
                 {"signals", signals},
                 {"metrics", metrics}};
  return JsonAnswer({{"entry", EntryJson(run->entry())},
                     {"provenance", ProtoJson(h.provenance())},
                     {"summary", ProtoJson(run->summary())},
                     {"header", header},
                     {"request_yaml", yaml.ok() ? *yaml : std::string(yaml.status().message())},
                     {"samples", samples},
                     {"fault_times", FaultTimes(*run)}});
}

Answer Api::Samples(const std::string& run_id, const Params& params) const {
  constexpr std::string_view kKnown[] = {"t0", "t1", "pixels", "signals"};
  if (absl::Status s = OnlyKnown(params, {kKnown}); !s.ok()) return ErrorAnswer(s);
  auto t0 = Real(params, "t0");
  if (!t0.ok()) return ErrorAnswer(t0.status());
  auto t1 = Real(params, "t1");
  if (!t1.ok()) return ErrorAnswer(t1.status());
  auto pixels = Integer(params, "pixels");
  if (!pixels.ok()) return ErrorAnswer(pixels.status());
  const long long columns = pixels->value_or(kDefaultPixels);
  const FieldPath pixels_path = FieldPath().Field("pixels");
  if (absl::Status s = Check::AtLeast(pixels_path, columns, 1LL); !s.ok()) return ErrorAnswer(s);
  if (absl::Status s = Check::AtMost(pixels_path, columns, static_cast<long long>(kMaxPixels));
      !s.ok()) {
    return ErrorAnswer(s);
  }
  auto wanted = Single(params, "signals");
  if (!wanted.ok()) return ErrorAnswer(wanted.status());

  auto run = Load(run_id);
  if (!run.ok()) return ErrorAnswer(run.status());
  auto columns_of = ColumnsOf(**run);
  if (!columns_of.ok()) return ErrorAnswer(columns_of.status());
  const Columns& c = *columns_of;
  const int t_index = c.Find("t");
  if (c.samples == 0 || t_index < 0) {
    return ErrorAnswer(absl::NotFoundError(absl::StrCat(
        "run ", run_id, " has no stored samples (the server keeps them with --store-samples)")));
  }
  const std::vector<double>& t = c.values[static_cast<std::size_t>(t_index)];
  const double begin = t0->value_or(t.front());
  const double end = t1->value_or(std::max(t.back(), begin));
  if (!(end > begin)) {
    return ErrorAnswer(Invalid(t1->has_value() ? "t1" : "t0",
                               absl::StrCat("the window must have t0 < t1, got t0 = ",
                                            base::Shortest(begin), ", t1 = ",
                                            base::Shortest(end))));
  }
  std::set<std::string> only;
  if (wanted->has_value()) {
    for (absl::string_view piece : absl::StrSplit(**wanted, ',', absl::SkipEmpty())) {
      const std::string name(piece);
      if (c.Find(name) < 0) {
        std::vector<std::string> names;
        for (const v1::SignalInfo& s : c.signals) names.push_back(s.name());
        return ErrorAnswer(Invalid("signals", absl::StrCat("this run has no signal '",
                                                           name, "' (it has: ",
                                                           absl::StrJoin(names, ", "), ")")));
      }
      only.emplace(name);
    }
  }
  const sim::PixelColumns area{begin, end, static_cast<int>(columns)};
  // The samples inside the window and one each side (the lines entering and leaving it): M4
  // reduces whatever lies outside to one column each, here just those two.
  const std::size_t first = static_cast<std::size_t>(
      std::max<std::ptrdiff_t>(0, std::lower_bound(t.begin(), t.end(), begin) - t.begin() - 1));
  const std::size_t last = static_cast<std::size_t>(std::min<std::ptrdiff_t>(
      static_cast<std::ptrdiff_t>(t.size()),
      std::upper_bound(t.begin(), t.end(), end) - t.begin() + 1));
  const std::span<const double> window_t(t.data() + first, last - first);
  // M4's rows of the window's slice of `v`, as rows of the run.
  const auto reduce = [&](const std::vector<double>& v) {
    std::vector<std::size_t> rows =
        sim::M4Rows(window_t, std::span<const double>(v.data() + first, last - first), area);
    for (std::size_t& row : rows) row += first;
    return rows;
  };
  const auto reduce_band = [&](const std::vector<double>& lo, const std::vector<double>& hi) {
    std::vector<std::size_t> rows = sim::M4BandRows(
        window_t, std::span<const double>(lo.data() + first, last - first),
        std::span<const double>(hi.data() + first, last - first), area);
    for (std::size_t& row : rows) row += first;
    return rows;
  };
  json series = json::array();
  json bands = json::array();
  for (std::size_t i = 0; i < c.signals.size(); ++i) {
    const v1::SignalInfo& info = c.signals[i];
    const std::string& name = info.name();
    if (static_cast<int>(i) == t_index || (!only.empty() && !only.contains(name))) continue;
    // An envelope pair X_min, X_max is X's band; the pair itself is not a line.
    if (name.ends_with("_min") || name.ends_with("_max")) continue;
    const bool per_joint = info.shape() == v1::SIGNAL_SHAPE_PER_JOINT;
    const int low = c.Find(name + "_min");
    const int high = c.Find(name + "_max");
    for (int joint = 0; joint < info.width(); ++joint) {
      const json joint_json = per_joint ? json(joint) : json(nullptr);
      const std::vector<double> v = c.Component(static_cast<int>(i), joint);
      const std::vector<std::size_t> rows = reduce(v);
      series.push_back({{"signal", name}, {"joint", joint_json}, {"t", Floats(t, rows)},
                        {"v", Floats(v, rows)}});
      if (low >= 0 && high >= 0) {
        const std::vector<double> lo = c.Component(low, joint);
        const std::vector<double> hi = c.Component(high, joint);
        const std::vector<std::size_t> band_rows = reduce_band(lo, hi);
        bands.push_back({{"signal", name}, {"joint", joint_json}, {"t", Floats(t, band_rows)},
                         {"low", Floats(lo, band_rows)}, {"high", Floats(hi, band_rows)}});
      }
    }
  }
  json signals = json::array();
  for (const v1::SignalInfo& s : c.signals) signals.push_back(ProtoJson(s));
  return JsonAnswer({{"run_id", run_id},
                     {"t0", begin},
                     {"t1", end},
                     {"pixels", columns},
                     {"run_t0", t.front()},
                     {"run_t1", t.back()},
                     {"samples", c.samples},
                     {"signals", signals},
                     {"series", series},
                     {"bands", bands}});
}

Answer Api::Leaderboard(const Params& params) const {
  if (absl::Status s = OnlyKnown(params, {kFilterParams}); !s.ok()) return ErrorAnswer(s);
  auto query = ParseRunQuery(params);
  if (!query.ok()) return ErrorAnswer(query.status());
  // The latest run of each law on each preset: one query per (preset, law) of the catalogue
  // and the registry (an inline scene's preset is ""), each the store's index walk to its
  // newest match, instead of reading every stored run (10,000 runs: 0.4 s). A study's runs vary
  // the request on purpose: they rank only when the filter asks for their group.
  std::vector<std::string> preset_names, law_names;
  if (!query->filter.preset().empty()) {
    preset_names.push_back(query->filter.preset());
  } else {
    preset_names.push_back("");
    for (const scenarios::Scenario& preset : scenarios::Presets()) {
      preset_names.push_back(preset.name);
    }
  }
  if (!query->filter.controller().empty()) {
    law_names.push_back(query->filter.controller());
  } else {
    for (const controllers::ControllerRow& row : controllers::Controllers()) {
      law_names.push_back(row.name);
    }
  }
  std::vector<v1::StoredRunEntry> newest;
  for (const std::string& preset : preset_names) {
    for (const std::string& law : law_names) {
      RunQuery pair = *query;
      pair.filter.set_preset(preset);
      pair.filter.set_controller(law);
      std::string token;
      for (bool more = true; more;) {
        auto page = ReadPage(store_, pair, 8, token);
        if (!page.ok()) return ErrorAnswer(page.status());
        const auto ranked = std::find_if(page->runs.begin(), page->runs.end(), [&](const auto& e) {
          return !query->filter.group().empty() || !e.group().starts_with("study:");
        });
        if (ranked != page->runs.end()) {
          newest.push_back(*ranked);
          break;
        }
        token = page->next_page_token;
        more = !token.empty();
      }
    }
  }
  std::map<std::string, std::map<std::string, const v1::StoredRunEntry*>> latest;
  for (const v1::StoredRunEntry& entry : newest) latest[entry.preset()][entry.controller()] = &entry;
  const auto rank = [](const std::string& law) {
    const auto& styles = sim::LawStyles();
    const auto it = std::find_if(styles.begin(), styles.end(),
                                 [&](const sim::LawStyle& s) { return s.law == law; });
    return std::make_pair(it - styles.begin(), law);
  };
  json presets = json::array();
  for (const auto& [preset, by_law] : latest) {
    std::vector<const v1::StoredRunEntry*> laws;
    for (const auto& [law, entry] : by_law) laws.push_back(entry);
    std::sort(laws.begin(), laws.end(), [&](const auto* a, const auto* b) {
      return rank(a->controller()) < rank(b->controller());
    });
    // The metrics, their units for this preset's plant and their direction: from the runs'
    // headers (the metric table as the server resolved it), in table order.
    std::vector<v1::MetricInfo> infos;
    json law_rows = json::array();
    for (const v1::StoredRunEntry* entry : laws) {
      auto run = GetStored(store_, entry->run_id());
      if (!run.ok()) return ErrorAnswer(run.status());
      for (const v1::MetricInfo& info : run->header().metrics()) {
        const bool known = std::any_of(infos.begin(), infos.end(), [&](const auto& i) {
          return i.name() == info.name();
        });
        if (!known) infos.push_back(info);
      }
      law_rows.push_back({{"law", entry->controller()},
                          {"run_id", entry->run_id()},
                          {"label", entry->label()},
                          {"start_time", entry->start_time()},
                          {"commit", store::CommitOf(*entry)},
                          {"reason", config::EndReasonName(entry->reason())}});
    }
    json metrics = json::array();
    for (const v1::MetricInfo& info : infos) {
      json values = json::array();
      std::optional<std::size_t> best;
      bool any = false;
      for (std::size_t i = 0; i < laws.size(); ++i) {
        const auto it = laws[i]->metrics().find(info.name());
        if (it == laws[i]->metrics().end()) {
          values.push_back(nullptr);
          continue;
        }
        any = true;
        values.push_back(it->second);
        // Only completed runs compete: a stopped run's metrics cover part of the horizon.
        if (!info.lower_is_better() || laws[i]->reason() != v1::END_REASON_COMPLETED) continue;
        if (!best || it->second < laws[*best]->metrics().at(info.name())) best = i;
      }
      if (!any) continue;
      json row = MetricInfoJson(info);
      row["values"] = values;
      row["best"] = best ? json(*best) : json(nullptr);
      metrics.push_back(row);
    }
    presets.push_back({{"preset", preset}, {"laws", law_rows}, {"metrics", metrics}});
  }
  return JsonAnswer({{"presets", presets}});
}

Answer Api::History(const Params& params) const {
  constexpr std::string_view kKnown[] = {"metric", "x", "limit"};
  if (absl::Status s = OnlyKnown(params, {kFilterParams, kKnown}); !s.ok()) return ErrorAnswer(s);
  auto query = ParseRunQuery(params);
  if (!query.ok()) return ErrorAnswer(query.status());
  auto metric = Single(params, "metric");
  if (!metric.ok()) return ErrorAnswer(metric.status());
  const std::string name = metric->value_or("rms_e");
  if (!sim::IsKnownMetricName(name)) {
    return ErrorAnswer(Invalid("metric", absl::StrCat("unknown metric '", name, "' (known: ",
                                                      absl::StrJoin(sim::KnownMetricNames(), ", "),
                                                      ")")));
  }
  auto x = Single(params, "x");
  if (!x.ok()) return ErrorAnswer(x.status());
  const std::string axis = x->value_or("commit");
  if (axis != "commit" && axis != "time") {
    return ErrorAnswer(Invalid("x", absl::StrCat("must be commit or time, got '", axis, "'")));
  }
  auto limit = Integer(params, "limit");
  if (!limit.ok()) return ErrorAnswer(limit.status());
  const long long most = limit->value_or(100);
  const FieldPath limit_path = FieldPath().Field("limit");
  if (absl::Status s = Check::AtLeast(limit_path, most, 1LL); !s.ok()) return ErrorAnswer(s);
  if (absl::Status s = Check::AtMost(limit_path, most, static_cast<long long>(kMaxHistoryRuns));
      !s.ok()) {
    return ErrorAnswer(s);
  }
  auto page = ReadAll(store_, *query, static_cast<std::size_t>(most));
  if (!page.ok()) return ErrorAnswer(page.status());
  // Oldest first; the commits in the order they first appear.
  std::vector<std::string> commits;
  std::map<std::string, json> laws;
  std::optional<v1::MetricInfo> info;
  for (auto it = page->runs.rbegin(); it != page->runs.rend(); ++it) {
    // As on the leaderboard, a study's runs only when the filter names their group.
    if (query->filter.group().empty() && it->group().starts_with("study:")) continue;
    const auto value = it->metrics().find(name);
    if (value == it->metrics().end()) continue;
    const std::string commit = store::CommitOf(*it);
    if (std::find(commits.begin(), commits.end(), commit) == commits.end()) {
      commits.push_back(commit);
    }
    laws[it->controller()].push_back({{"x", axis == "commit" ? commit : it->start_time()},
                                      {"commit", commit},
                                      {"start_time", it->start_time()},
                                      {"run_id", it->run_id()},
                                      {"label", it->label()},
                                      {"reason", config::EndReasonName(it->reason())},
                                      {"value", value->second}});
  }
  if (!page->runs.empty()) {
    auto newest = GetStored(store_, page->runs.front().run_id());
    if (!newest.ok()) return ErrorAnswer(newest.status());
    for (const v1::MetricInfo& m : newest->header().metrics()) {
      if (m.name() == name) info = m;
    }
  }
  json lines = json::array();
  for (auto& [law, points] : laws) lines.push_back({{"law", law}, {"points", points}});
  json out = {{"metric", name},
              {"x", axis},
              {"commits", commits},
              {"laws", lines},
              {"runs_read", page->runs.size()},
              {"truncated", page->truncated}};
  if (info) out["info"] = MetricInfoJson(*info);
  return JsonAnswer(out);
}

Answer Api::Studies(const Params& params) const {
  if (absl::Status s = OnlyKnown(params, {kFilterParams}); !s.ok()) return ErrorAnswer(s);
  auto query = ParseRunQuery(params);
  if (!query.ok()) return ErrorAnswer(query.status());
  auto all = ReadAll(store_, *query);
  if (!all.ok()) return ErrorAnswer(all.status());
  struct Group {
    std::size_t runs{0};
    std::size_t failed{0};
    std::string newest;
    std::set<std::string> variants;
    std::string preset;
  };
  std::map<std::string, Group> groups;
  std::vector<std::string> order;  // newest first
  for (const v1::StoredRunEntry& e : all->runs) {
    if (e.group().empty()) continue;
    auto [it, added] = groups.try_emplace(e.group());
    if (added) {
      order.push_back(e.group());
      it->second.newest = e.start_time();
      it->second.preset = e.preset();
    }
    ++it->second.runs;
    if (e.reason() != v1::END_REASON_COMPLETED) ++it->second.failed;
    it->second.variants.insert(e.label());
  }
  json studies = json::array();
  for (const std::string& name : order) {
    const Group& g = groups.at(name);
    studies.push_back({{"group", name},
                       {"runs", g.runs},
                       {"failed", g.failed},
                       {"newest", g.newest},
                       {"preset", g.preset},
                       {"variants", g.variants}});
  }
  return JsonAnswer({{"studies", studies}, {"truncated", all->truncated}});
}

Answer Api::Study(const Params& params) const {
  constexpr std::string_view kKnown[] = {"group"};
  if (absl::Status s = OnlyKnown(params, {kKnown}); !s.ok()) return ErrorAnswer(s);
  auto group = Single(params, "group");
  if (!group.ok()) return ErrorAnswer(group.status());
  if (!group->has_value() || (*group)->empty()) {
    return ErrorAnswer(Invalid("group", "must name a study's group (study:NAME; /api/studies "
                                        "lists them)"));
  }
  RunQuery query;
  query.filter.set_group(**group);
  auto all = ReadAll(store_, query, kMaxStudyRuns);
  if (!all.ok()) return ErrorAnswer(all.status());
  if (all->runs.empty()) {
    return ErrorAnswer(absl::NotFoundError(absl::StrCat("no stored run of group ", **group)));
  }
  // A study's axes are what its points change: the fields of the resolved request that differ
  // between runs of one variant (what differs only between variants is the variant's own).
  std::vector<json> flats;
  std::vector<v1::MetricInfo> infos;
  for (const v1::StoredRunEntry& e : all->runs) {
    auto run = GetStored(store_, e.run_id());
    if (!run.ok()) return ErrorAnswer(run.status());
    flats.push_back(StudyFields(run->header().scenario()));
    for (const v1::MetricInfo& info : run->header().metrics()) {
      const bool known = std::any_of(infos.begin(), infos.end(),
                                     [&](const auto& i) { return i.name() == info.name(); });
      if (!known) infos.push_back(info);
    }
  }
  std::map<std::string, std::vector<std::size_t>> by_variant;
  for (std::size_t i = 0; i < all->runs.size(); ++i) {
    by_variant[all->runs[i].label()].push_back(i);
  }
  std::set<std::string> keys;
  for (const json& flat : flats) {
    for (const auto& [key, value] : flat.items()) keys.insert(key);
  }
  const auto value_at = [&](std::size_t run, const std::string& key) {
    return flats[run].contains(key) ? flats[run][key] : json(nullptr);
  };
  // Varying fields; fields that vary together (one axis moving several paths) are one axis.
  std::vector<std::string> axes;
  std::vector<std::vector<std::size_t>> partitions;  // per axis: each run's value's class
  for (const std::string& key : keys) {
    bool varies = false;
    for (const auto& [variant, runs] : by_variant) {
      for (std::size_t r : runs) varies = varies || value_at(r, key) != value_at(runs[0], key);
    }
    if (!varies) continue;
    std::vector<json> classes;
    std::vector<std::size_t> partition;
    for (std::size_t r = 0; r < flats.size(); ++r) {
      const json v = value_at(r, key);
      const auto it = std::find(classes.begin(), classes.end(), v);
      partition.push_back(static_cast<std::size_t>(it - classes.begin()));
      if (it == classes.end()) classes.push_back(v);
    }
    if (std::find(partitions.begin(), partitions.end(), partition) != partitions.end()) continue;
    axes.push_back(key);
    partitions.push_back(partition);
  }
  // A grid: one or two numeric axes, each point's runs one per variant. Anything else (Monte
  // Carlo draws, many axes) is shown as samples: an ECDF per metric and variant.
  bool grid = !axes.empty() && axes.size() <= 2;
  json axes_json = json::array();
  for (const std::string& key : axes) {
    std::set<double> values;
    for (std::size_t r = 0; r < flats.size(); ++r) {
      const json v = value_at(r, key);
      if (!v.is_number()) grid = false;
      else values.insert(v.get<double>());
    }
    if (values.size() > 64) grid = false;
    axes_json.push_back({{"path", key}, {"values", values}});
  }
  json runs = json::array();
  for (std::size_t r = 0; r < all->runs.size(); ++r) {
    const v1::StoredRunEntry& e = all->runs[r];
    json point = json::array();
    for (const std::string& key : axes) point.push_back(value_at(r, key));
    runs.push_back({{"run_id", e.run_id()},
                    {"variant", e.label()},
                    {"reason", config::EndReasonName(e.reason())},
                    {"point", point},
                    {"metrics", e.metrics()}});
  }
  json metrics = json::array();
  for (const v1::MetricInfo& info : infos) metrics.push_back(MetricInfoJson(info));
  json variants = json::array();
  for (const auto& [variant, list] : by_variant) variants.push_back(variant);
  return JsonAnswer({{"group", **group},
                     {"kind", grid ? "grid" : "samples"},
                     {"axes", axes_json},
                     {"variants", variants},
                     {"metrics", metrics},
                     {"runs", runs},
                     {"truncated", all->truncated}});
}

Answer Api::Tables(const Params& params) const {
  if (absl::Status s = OnlyKnown(params, {}); !s.ok()) return ErrorAnswer(s);
  json laws = json::array();
  for (const sim::LawStyle& style : sim::LawStyles()) {
    laws.push_back({{"law", std::string(style.law)},
                    {"color", std::string(style.color)},
                    {"dash", DashArray(style.dash)}});
  }
  const sim::LawStyle unknown = sim::StyleOf("");
  json metrics = json::array();
  for (const sim::MetricSpec& spec : sim::kMetricTable) {
    metrics.push_back({{"name", std::string(spec.name)},
                       {"lower_is_better", spec.lower_is_better},
                       {"definition", std::string(spec.definition)}});
  }
  return JsonAnswer({{"laws", laws},
                     {"unknown_law", {{"color", std::string(unknown.color)},
                                      {"dash", DashArray(unknown.dash)}}},
                     {"reference", {{"color", std::string(sim::kReferenceColor)},
                                    {"dash", DashArray(sim::kReferenceDash)}}},
                     {"metrics", metrics}});
}

}  // namespace armbench::dashboard
