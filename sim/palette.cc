#include "sim/palette.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace armbench::sim {
namespace {

// The paper's three laws first (blue, vermillion, bluish green: the most apart in hue and in
// grey level), then the baselines. No law is black: black is the reference q_d.
const std::vector<LawStyle> kStyles = {
    {"proposed", "#0072b2", "solid"},
    {"proposed_known", "#d55e00", "(8,4)"},
    {"song_huang", "#009e73", "(6,2,1.5,2)"},
    {"pd", "#cc79a7", "(2,2)"},
    {"computed_torque", "#e69f00", "(4,4)"},
    {"open_loop", "#56b4e9", "(12,4,2,4,2,4)"},
    {"sliding_mode", "#8c564b", "(16,6)"},
};

// The dashes of a law's second, third, … run in one figure (a variant: proposed:k=50).
constexpr std::array<absl::string_view, 4> kVariantDashes = {"(6,2,1,2)", "(1,3)", "(10,2)",
                                                            "(3,2,3,6)"};

constexpr LawStyle kUnknownLaw = {"", "#666666", "solid"};

// Viridis (van der Walt and Smith, matplotlib) sampled at 0, 0.2, 0.4, 0.6 and 0.8 of its length.
constexpr std::array<std::array<int, 3>, 5> kRamp = {{{0x44, 0x01, 0x54},
                                                      {0x41, 0x44, 0x87},
                                                      {0x2a, 0x78, 0x8e},
                                                      {0x22, 0xa8, 0x84},
                                                      {0x7a, 0xd1, 0x51}}};

std::string RampColor(double f) {
  const double x = std::clamp(f, 0.0, 1.0) * static_cast<double>(kRamp.size() - 1);
  const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(x), kRamp.size() - 2);
  const double w = x - static_cast<double>(i);
  std::string out = "#";
  for (std::size_t c = 0; c < 3; ++c) {
    const int v = static_cast<int>(std::lround((1 - w) * kRamp[i][c] + w * kRamp[i + 1][c]));
    absl::StrAppend(&out, absl::Hex(v, absl::kZeroPad2));
  }
  return out;
}

}  // namespace

const std::vector<LawStyle>& LawStyles() { return kStyles; }

LawStyle StyleOf(absl::string_view law, int variant) {
  const auto it = std::find_if(kStyles.begin(), kStyles.end(),
                               [&](const LawStyle& s) { return s.law == law; });
  LawStyle style = it == kStyles.end() ? kUnknownLaw : *it;
  style.law = law;
  if (variant > 0) style.dash = kVariantDashes[(variant - 1) % kVariantDashes.size()];
  return style;
}

std::string SequentialColor(std::size_t index, std::size_t count) {
  if (count <= 1) return RampColor(0.5);
  return RampColor(static_cast<double>(index) / static_cast<double>(count - 1));
}

std::string SequentialPalette() {
  std::vector<std::string> stops;
  for (std::size_t i = 0; i < kRamp.size(); ++i) {
    stops.push_back(absl::StrCat(i, " '", SequentialColor(i, kRamp.size()), "'"));
  }
  return absl::StrCat("set palette defined (", absl::StrJoin(stops, ", "), ")");
}

std::string GnuplotStyle(const LawStyle& style) {
  return absl::StrCat("lc rgb '", style.color, "' dt ", style.dash);
}

}  // namespace armbench::sim
