#include "sim/signals.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"

namespace armbench::sim {
namespace {

// A unit as base factors with powers, in first-seen order ("N·m" squared: N², m²).
using Factors = std::vector<std::pair<std::string, int>>;

void Multiply(Factors& out, std::string_view unit, int power) {
  if (power == 0 || unit.empty()) return;
  // A parenthesised unit ("(N·m|N)": a per-joint choice, scenes/bullet_arm.h) is one factor.
  const std::vector<absl::string_view> bases =
      unit.front() == '('
          ? std::vector<absl::string_view>{absl::string_view(unit.data(), unit.size())}
          : absl::StrSplit(absl::string_view(unit.data(), unit.size()), "·", absl::SkipEmpty());
  for (absl::string_view base : bases) {
    auto it = out.begin();
    while (it != out.end() && absl::string_view(it->first) != base) ++it;
    if (it == out.end()) {
      out.emplace_back(std::string(base), power);
    } else {
      it->second += power;
    }
  }
}

std::string Power(const std::string& base, int power) {
  static constexpr std::string_view kSuperscripts[] = {"", "", "²", "³", "⁴"};
  if (power == 1) return base;
  if (power < 5) return base + std::string(kSuperscripts[power]);
  return absl::StrCat(base, "^", power);
}

}  // namespace

std::string FormatUnit(Dimension d, const scenes::PlantUnits& units) {
  Factors factors;
  Multiply(factors, units.position, d.position);
  Multiply(factors, units.input, d.input);
  Multiply(factors, "s", d.time);
  std::vector<std::string> numerator, denominator;
  for (const auto& [base, power] : factors) {
    if (power > 0) numerator.push_back(Power(base, power));
    if (power < 0) denominator.push_back(Power(base, -power));
  }
  std::string out = numerator.empty() ? (denominator.empty() ? "" : "1")
                                      : absl::StrJoin(numerator, "·");
  if (denominator.size() == 1) absl::StrAppend(&out, "/", denominator.front());
  if (denominator.size() > 1) absl::StrAppend(&out, "/(", absl::StrJoin(denominator, "·"), ")");
  return out;
}

const SignalSpec* FindLoopSignal(std::string_view name) {
  for (const auto& table : {std::span<const SignalSpec>(kLoopSignals),
                            std::span<const SignalSpec>(kControllabilitySignals),
                            std::span<const SignalSpec>(kSensorSignals)}) {
    for (const SignalSpec& s : table) {
      if (s.name == name) return &s;
    }
  }
  return nullptr;
}

std::vector<SignalInfo> RunSignals(int m, const scenes::PlantUnits& units,
                                   std::span<const controllers::StateInfo> states,
                                   bool controllability, bool measured) {
  std::vector<SignalInfo> signals;
  const auto width = [m](Width w) { return w == Width::kScalar ? 1 : m; };
  for (const SignalSpec& s : kLoopSignals) {
    signals.push_back({std::string(s.name), s.width, width(s.width), FormatUnit(s.unit, units),
                       std::string(s.doc), SignalSource::kLoop});
  }
  if (controllability) {
    for (const SignalSpec& s : kControllabilitySignals) {
      signals.push_back({std::string(s.name), s.width, width(s.width), FormatUnit(s.unit, units),
                         std::string(s.doc), SignalSource::kLoop});
    }
  }
  if (measured) {
    for (const SignalSpec& s : kSensorSignals) {
      signals.push_back({std::string(s.name), s.width, width(s.width), FormatUnit(s.unit, units),
                         std::string(s.doc), SignalSource::kLoop});
    }
  }
  for (const controllers::StateInfo& s : states) {
    signals.push_back({std::string(s.name), s.width, width(s.width), FormatUnit(s.unit, units),
                       std::string(s.doc), SignalSource::kController});
  }
  return signals;
}

int SampleWidth(std::span<const SignalInfo> signals) {
  int width = 0;
  for (const SignalInfo& s : signals) width += s.width;
  return width;
}

}  // namespace armbench::sim
