#include "sim/palette.h"

#include <algorithm>
#include <array>

#include "absl/strings/str_cat.h"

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

std::string GnuplotStyle(const LawStyle& style) {
  return absl::StrCat("lc rgb '", style.color, "' dt ", style.dash);
}

}  // namespace armbench::sim
