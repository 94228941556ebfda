#include "client/study_axes.h"

#include <algorithm>
#include <charconv>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "client/study_spec.h"

namespace armbench::client {
namespace {

std::optional<double> ParseNumber(const std::string& text) {
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return v;
}

}  // namespace

std::optional<double> RunMetric(const v1::SweepResponse& r, const std::string& name) {
  const auto it = r.summary().metrics().find(name);
  if (it == r.summary().metrics().end()) return std::nullopt;
  return it->second;
}

std::string CoordinateText(const v1::SweepResponse& r, const std::string& name) {
  for (const v1::StudyCoordinate& c : r.coordinates()) {
    if (c.name() == name) return c.value();
  }
  return "";
}

std::optional<double> CoordinateValue(const v1::SweepResponse& r, const std::string& name) {
  return ParseNumber(CoordinateText(r, name));
}

std::string AxisName(const v1::StudyAxis& axis) {
  return axis.name().empty() ? axis.paths(0) : axis.name();
}

std::vector<std::string> VaryingAxes(const v1::StudySpec& spec,
                                     const std::vector<v1::SweepResponse>& results) {
  std::vector<std::string> varying;
  for (const v1::StudyAxis& axis : spec.axes()) {
    std::set<std::string> values;
    for (const v1::SweepResponse& r : results) values.insert(CoordinateText(r, AxisName(axis)));
    if (values.size() > 1) varying.push_back(AxisName(axis));
  }
  return varying;
}

std::string GridPoint(const v1::SweepResponse& r, const std::vector<std::string>& varying) {
  std::vector<std::string> parts;
  for (const std::string& name : varying) {
    parts.push_back(absl::StrCat(name, "=", CoordinateText(r, name)));
  }
  return absl::StrJoin(parts, ", ");
}

std::vector<std::string> GridPoints(const std::vector<v1::SweepResponse>& results,
                                    const std::vector<std::string>& varying) {
  std::vector<std::string> points;
  for (const v1::SweepResponse& r : results) {
    const std::string point = GridPoint(r, varying);
    if (std::find(points.begin(), points.end(), point) == points.end()) points.push_back(point);
  }
  return points;
}

bool IsMonteCarlo(const v1::StudySpec& spec) {
  return spec.has_monte_carlo() && spec.monte_carlo().samples() > 1;
}

std::vector<std::string> VariantLabels(const v1::StudySpec& spec) {
  std::vector<std::string> labels;
  for (const v1::StudyVariant& v : StudyVariants(spec)) labels.push_back(v.label());
  return labels;
}

}  // namespace armbench::client
