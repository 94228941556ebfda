#include "client/study_spec.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include <charconv>
#include <filesystem>
#include <cmath>
#include <algorithm>
#include <set>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/runner.h"
#include "client/study_random.h"
#include "config/overrides.h"
#include "config/scenario_file.h"

namespace armbench::client {

using config::LoadYamlFile;
using config::YamlToMessage;
using config::ApplySetOverride;
using config::ParseSetOverride;
using config::SetOverride;
namespace {

absl::Status Bad(const std::string& path, const std::string& message) {
  return absl::InvalidArgumentError(absl::StrCat(path, ": ", message));
}

absl::Status CheckPaths(const google::protobuf::RepeatedPtrField<std::string>& paths,
                        const std::string& where) {
  if (paths.empty()) return Bad(where + ".paths", "must name at least one field path");
  for (int i = 0; i < paths.size(); ++i) {
    const std::string& p = paths[i];
    if (p.empty() || p.find('=') != std::string::npos || absl::StartsWith(p, ".") ||
        absl::EndsWith(p, ".")) {
      return Bad(absl::StrCat(where, ".paths.", i),
                 absl::StrCat("expected a field path as for --set (e.g. controller.proposed.k), "
                              "got '", p, "'"));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckRange(const v1::StudyRange& r, const std::string& where, bool log) {
  if (r.count() < 1) return Bad(where + ".count", absl::StrCat("must be >= 1, got ", r.count()));
  if (!std::isfinite(r.start()) || !std::isfinite(r.stop())) {
    return Bad(where, "start and stop must be finite");
  }
  if (log && !(r.start() > 0 && r.stop() > 0)) {
    return Bad(where, absl::StrCat("start and stop must be > 0, got ", r.start(), " and ",
                                   r.stop()));
  }
  return absl::OkStatus();
}

absl::Status CheckBounds(const v1::StudyBounds& b, const std::string& where, bool log) {
  if (!std::isfinite(b.low()) || !std::isfinite(b.high())) {
    return Bad(where, "low and high must be finite");
  }
  if (!(b.low() < b.high())) {
    return Bad(where, absl::StrCat("must have low < high, got ", b.low(), " and ", b.high()));
  }
  if (log && !(b.low() > 0)) return Bad(where + ".low", absl::StrCat("must be > 0, got ", b.low()));
  return absl::OkStatus();
}

std::string CoordinateName(const std::string& name,
                           const google::protobuf::RepeatedPtrField<std::string>& paths) {
  return name.empty() && !paths.empty() ? paths[0] : name;
}

void AddValue(const google::protobuf::RepeatedPtrField<std::string>& paths, const std::string& name,
              const std::string& value, StudyPoint* point) {
  v1::StudyCoordinate* c = &point->coordinates.emplace_back();
  c->set_name(CoordinateName(name, paths));
  c->set_value(value);
  for (const std::string& path : paths) point->sets.push_back(absl::StrCat(path, "=", value));
}

std::string Draw(const v1::StudyDistribution& d, SplitMix64& rng) {
  if (d.has_uniform()) return FormatNumber(rng.Uniform(d.uniform().low(), d.uniform().high()));
  if (d.has_normal()) return FormatNumber(rng.Normal(d.normal().mean(), d.normal().std()));
  if (d.has_log_uniform()) {
    return FormatNumber(rng.LogUniform(d.log_uniform().low(), d.log_uniform().high()));
  }
  return d.choice(static_cast<int>(rng.Index(static_cast<std::size_t>(d.choice_size()))));
}

// `controller.*.` → `controller.<law>.`.
absl::StatusOr<std::string> ResolveWildcard(const std::string& set, const std::string& law,
                                            const std::string& label) {
  static constexpr absl::string_view kWildcard = "controller.*.";
  if (!absl::StartsWith(set, kWildcard)) return set;
  if (law.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "variant '", label, "': '", set.substr(0, set.find('=')),
        "' needs the variant's controller (give the variant a controller, or the base one)"));
  }
  return absl::StrCat("controller.", law, ".", set.substr(kWildcard.size()));
}

}  // namespace

std::string FormatNumber(double value) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return ec == std::errc() ? std::string(buffer, end) : absl::StrFormat("%.17g", value);
}

absl::StatusOr<std::vector<std::string>> AxisValues(const v1::StudyAxis& axis) {
  std::vector<std::string> out;
  if (axis.values_size() > 0) {
    out.assign(axis.values().begin(), axis.values().end());
    return out;
  }
  // As numpy's linspace and logspace: start + i·step, step = (stop − start)/(n − 1); logspace
  // is 10^ of the linspace of the decimal logarithms (so decades land on exact powers of ten).
  const bool log = axis.has_logspace();
  const v1::StudyRange& r = log ? axis.logspace() : axis.linspace();
  const int n = r.count();
  const double a = log ? std::log10(r.start()) : r.start();
  const double b = log ? std::log10(r.stop()) : r.stop();
  const double step = n > 1 ? (b - a) / (n - 1) : 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = i == n - 1 && n > 1 ? b : a + i * step;
    double v = log ? std::pow(10.0, x) : x;
    if (i == 0) v = r.start();
    if (i == n - 1 && n > 1) v = r.stop();  // the end points exactly as given
    out.push_back(FormatNumber(v));
  }
  return out;
}

namespace {

// The coordinates' names seen so far: each unique and none a column of results.csv.
class CoordinateNameSet {
 public:
  absl::Status Add(const std::string& name, const std::string& where) {
    if (std::find(kResultColumns.begin(), kResultColumns.end(), name) != kResultColumns.end()) {
      return Bad(where + ".name", absl::StrCat("'", name, "' is a column of results.csv "
                                               "already; give the coordinate another name"));
    }
    if (!names_.insert(name).second) {
      return Bad(where + ".name", absl::StrCat("coordinate '", name, "' given twice"));
    }
    return absl::OkStatus();
  }

 private:
  std::set<std::string> names_;
};

absl::Status CheckAxes(const v1::StudySpec& spec, CoordinateNameSet& names) {
  std::size_t zip_length = 0;
  for (int i = 0; i < spec.axes_size(); ++i) {
    const v1::StudyAxis& a = spec.axes(i);
    const std::string where = absl::StrCat("axes.", i);
    if (auto s = CheckPaths(a.paths(), where); !s.ok()) return s;
    const int given = (a.values_size() > 0) + a.has_linspace() + a.has_logspace();
    if (given != 1) {
      return Bad(where, absl::StrCat("give exactly one of values, linspace, logspace (got ",
                                     given, ")"));
    }
    if (a.has_linspace()) {
      if (auto s = CheckRange(a.linspace(), where + ".linspace", false); !s.ok()) return s;
    }
    if (a.has_logspace()) {
      if (auto s = CheckRange(a.logspace(), where + ".logspace", true); !s.ok()) return s;
    }
    if (auto s = names.Add(CoordinateName(a.name(), a.paths()), where); !s.ok()) return s;
    auto values = AxisValues(a);
    if (!values.ok()) return values.status();
    if (spec.combine() == v1::STUDY_COMBINE_ZIP) {
      if (i > 0 && values->size() != zip_length) {
        return Bad(where, absl::StrCat("zipped axes must have the same length: axes.0 has ",
                                       zip_length, " values, this one ", values->size()));
      }
      zip_length = values->size();
    }
  }
  return absl::OkStatus();
}

absl::Status CheckDistribution(const v1::StudyDistribution& d, const std::string& where,
                               CoordinateNameSet& names) {
  if (auto s = CheckPaths(d.paths(), where); !s.ok()) return s;
  const int given = d.has_uniform() + d.has_normal() + d.has_log_uniform() +
                    (d.choice_size() > 0);
  if (given != 1) {
    return Bad(where, absl::StrCat("give exactly one of uniform, normal, log_uniform, choice "
                                   "(got ", given, ")"));
  }
  if (d.has_uniform()) {
    if (auto s = CheckBounds(d.uniform(), where + ".uniform", false); !s.ok()) return s;
  }
  if (d.has_log_uniform()) {
    if (auto s = CheckBounds(d.log_uniform(), where + ".log_uniform", true); !s.ok()) return s;
  }
  if (d.has_normal() && !(std::isfinite(d.normal().mean()) && d.normal().std() >= 0 &&
                          std::isfinite(d.normal().std()))) {
    return Bad(where + ".normal", "mean must be finite and std finite and >= 0");
  }
  return names.Add(CoordinateName(d.name(), d.paths()), where);
}

absl::Status CheckMonteCarlo(const v1::StudySpec& spec, CoordinateNameSet& names) {
  if (!spec.has_monte_carlo()) return absl::OkStatus();
  const v1::StudyMonteCarlo& mc = spec.monte_carlo();
  if (mc.samples() < 1) {
    return Bad("monte_carlo.samples", absl::StrCat("must be >= 1, got ", mc.samples()));
  }
  for (int i = 0; i < mc.distributions_size(); ++i) {
    const std::string where = absl::StrCat("monte_carlo.distributions.", i);
    if (auto s = CheckDistribution(mc.distributions(i), where, names); !s.ok()) return s;
  }
  return absl::OkStatus();
}

// The variants' labels: unique and none empty. Their number.
absl::StatusOr<std::size_t> CheckVariants(const v1::StudySpec& spec) {
  std::set<std::string> labels;
  for (const v1::StudyVariant& v : StudyVariants(spec)) {
    if (!labels.insert(v.label()).second) {
      return Bad("variants", absl::StrCat("label '", v.label(), "' given twice"));
    }
  }
  for (int i = 0; i < spec.variants_size(); ++i) {
    if (spec.variants(i).label().empty()) {
      return Bad(absl::StrCat("variants.", i, ".label"), "must not be empty");
    }
  }
  return labels.size();
}

// The study's size, before anything is expanded.
absl::Status CheckSize(const v1::StudySpec& spec, std::size_t variants) {
  double grid = 1;
  for (const v1::StudyAxis& a : spec.axes()) {
    const double n = a.values_size() > 0 ? a.values_size()
                     : a.has_linspace()  ? a.linspace().count()
                                         : a.logspace().count();
    grid = spec.combine() == v1::STUDY_COMBINE_ZIP ? n : grid * n;
  }
  const double runs = grid * (spec.has_monte_carlo() ? spec.monte_carlo().samples() : 1) *
                      static_cast<double>(variants);
  if (runs > static_cast<double>(kMaxStudyRuns)) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "the study has ", runs, " runs (points × variants); at most ", kMaxStudyRuns));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status CheckStudySpec(const v1::StudySpec& spec) {
  CoordinateNameSet names;
  if (absl::Status s = CheckAxes(spec, names); !s.ok()) return s;
  if (absl::Status s = CheckMonteCarlo(spec, names); !s.ok()) return s;
  auto variants = CheckVariants(spec);
  if (!variants.ok()) return variants.status();
  return CheckSize(spec, *variants);
}

absl::StatusOr<v1::StudySpec> LoadStudySpec(const std::string& path,
                                            const std::vector<std::string>& sets) {
  auto tree = LoadYamlFile(path);
  if (!tree.ok()) return tree.status();
  for (const std::string& flag : sets) {
    auto set = ParseSetOverride(flag);
    if (!set.ok()) return set.status();
    if (auto s = ApplySetOverride(*tree, *set); !s.ok()) return s;
  }
  v1::StudySpec spec;
  if (auto s = YamlToMessage(*tree, &spec, path); !s.ok()) return s;
  if (auto s = CheckStudySpec(spec); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat(path, ": ", s.message()));
  }
  if (spec.name().empty()) spec.set_name(std::filesystem::path(path).stem().string());
  return spec;
}

std::vector<std::string> CoordinateNames(const v1::StudySpec& spec) {
  std::vector<std::string> names;
  for (const v1::StudyAxis& a : spec.axes()) names.push_back(CoordinateName(a.name(), a.paths()));
  for (const v1::StudyDistribution& d : spec.monte_carlo().distributions()) {
    names.push_back(CoordinateName(d.name(), d.paths()));
  }
  return names;
}

absl::StatusOr<std::vector<StudyPoint>> ExpandPoints(const v1::StudySpec& spec) {
  if (auto s = CheckStudySpec(spec); !s.ok()) return s;
  std::vector<std::vector<std::string>> values;
  for (const v1::StudyAxis& a : spec.axes()) {
    auto v = AxisValues(a);
    if (!v.ok()) return v.status();
    values.push_back(*std::move(v));
  }
  // The grid: product (last axis fastest) or zip.
  std::vector<StudyPoint> grid(1);
  if (spec.combine() == v1::STUDY_COMBINE_ZIP && !values.empty()) {
    grid.assign(values[0].size(), StudyPoint());
    for (std::size_t k = 0; k < grid.size(); ++k) {
      for (int a = 0; a < spec.axes_size(); ++a) {
        AddValue(spec.axes(a).paths(), spec.axes(a).name(), values[a][k], &grid[k]);
      }
    }
  } else {
    for (int a = 0; a < spec.axes_size(); ++a) {
      std::vector<StudyPoint> next;
      for (const StudyPoint& p : grid) {
        for (const std::string& v : values[a]) {
          StudyPoint q = p;
          AddValue(spec.axes(a).paths(), spec.axes(a).name(), v, &q);
          next.push_back(std::move(q));
        }
      }
      grid = std::move(next);
    }
  }
  // Each grid point × the Monte Carlo samples, drawn in order from one generator.
  const int samples = spec.has_monte_carlo() ? spec.monte_carlo().samples() : 1;
  SplitMix64 rng(spec.monte_carlo().seed());
  std::vector<std::vector<std::string>> draws(samples);
  for (int s = 0; s < samples; ++s) {
    for (const v1::StudyDistribution& d : spec.monte_carlo().distributions()) {
      draws[s].push_back(Draw(d, rng));
    }
  }
  std::vector<StudyPoint> points;
  points.reserve(grid.size() * samples);
  for (const StudyPoint& g : grid) {
    for (int s = 0; s < samples; ++s) {
      StudyPoint p = g;
      p.index = static_cast<std::int64_t>(points.size());
      for (int d = 0; d < spec.monte_carlo().distributions_size(); ++d) {
        const v1::StudyDistribution& dist = spec.monte_carlo().distributions(d);
        AddValue(dist.paths(), dist.name(), draws[s][d], &p);
      }
      points.push_back(std::move(p));
    }
  }
  return points;
}

std::vector<v1::StudyVariant> StudyVariants(const v1::StudySpec& spec) {
  if (spec.variants_size() > 0) return {spec.variants().begin(), spec.variants().end()};
  v1::StudyVariant v;
  const std::string law = ControllerName(spec.base().controller());
  v.set_label(law.empty() ? "default" : law);
  return {v};
}

std::string RunKey(const std::string& variant, const v1::SimulateRequest& request) {
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream stream(&bytes);
    google::protobuf::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    request.SerializeToCodedStream(&coded);
  }
  std::uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a offset basis and prime (64 bit)
  const auto mix = [&h](const std::string& text) {
    for (const unsigned char c : text) {
      h ^= c;
      h *= 0x100000001b3ULL;
    }
  };
  mix(variant);
  mix(std::string(1, '\0'));
  mix(bytes);
  return absl::StrFormat("%016x", h);
}

absl::StatusOr<std::vector<v1::SweepRun>> StudyRuns(const v1::StudySpec& spec,
                                                    const std::vector<StudyPoint>& points,
                                                    const PointRequestFn& point_request) {
  std::vector<v1::SweepRun> runs;
  const std::vector<v1::StudyVariant> variants = StudyVariants(spec);
  for (const StudyPoint& point : points) {
    for (const v1::StudyVariant& variant : variants) {
      v1::SimulateRequest base = spec.base();
      if (variant.controller().params_case() != v1::Controller::PARAMS_NOT_SET) *base.mutable_controller() = variant.controller();
      const std::string law = ControllerName(base.controller());
      std::vector<std::string> sets;
      for (const auto* list : {&spec.set(), &variant.set()}) {
        for (const std::string& s : *list) sets.push_back(s);
      }
      sets.insert(sets.end(), point.sets.begin(), point.sets.end());
      for (std::string& s : sets) {
        auto resolved = ResolveWildcard(s, law, variant.label());
        if (!resolved.ok()) return resolved.status();
        s = *std::move(resolved);
      }
      auto request = point_request(base, sets);
      if (!request.ok()) {
        return absl::Status(request.status().code(),
                            absl::StrCat("point ", point.index, ", variant '", variant.label(),
                                         "': ", request.status().message()));
      }
      request->set_summary_only(true);
      v1::SweepRun& run = runs.emplace_back();
      run.set_point(point.index);
      run.set_variant(variant.label());
      for (const v1::StudyCoordinate& c : point.coordinates) *run.add_coordinates() = c;
      run.set_key(RunKey(variant.label(), *request));
      *run.mutable_request() = *std::move(request);
    }
  }
  return runs;
}

}  // namespace armbench::client
