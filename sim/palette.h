#pragma once
// One look for every figure: a fixed colour and dash per control law, keyed by the controller
// registry's names (controllers/registry.h), the same in compare, study and stability figures and
// on every preset. The colours are Okabe and Ito's colour-blind-safe set; each law also has its
// own dash pattern, so that the laws stay apart in greyscale (docs/figures.md shows the table).

#include <string>
#include "absl/strings/string_view.h"
#include <vector>

namespace armbench::sim {

struct LawStyle {
  absl::string_view law;    ///< the registry's name ("proposed")
  absl::string_view color;  ///< "#0072b2"
  absl::string_view dash;   ///< a gnuplot dash pattern: "solid" or "(8,4)" (on/off in line widths)
};

/// Every law's style, one row per registry row; a law missing here is drawn grey (and fails
/// palette_test.cc).
const std::vector<LawStyle>& LawStyles();

/// The style of `law`'s `variant`-th run in a figure (0: the first run of that law): the law's
/// colour, and its dash for the first, another dash of kVariantDashes for each further variant.
LawStyle StyleOf(absl::string_view law, int variant = 0);

/// The reference q_d: black, thin, dashed, drawn over the runs.
inline constexpr absl::string_view kReferenceColor = "#000000";
inline constexpr absl::string_view kReferenceDash = "(5,3)";

/// The colour of the `index`-th of `count` ordered values (a study's other axes, 0: the
/// lowest): a stretch of the viridis ramp (dark blue through green to yellow-green; its light end
/// left out, being unreadable on white), whose lightness rises monotonically, so that the order
/// survives greyscale. One colour alone is the ramp's middle.
std::string SequentialColor(std::size_t index, std::size_t count);

/// The same ramp for gnuplot's palette (a heatmap's colour box): "set palette defined (…)".
std::string SequentialPalette();

/// gnuplot's words for a style: "lc rgb '#0072b2' dt (8,4)" ("dt solid" for a solid line).
std::string GnuplotStyle(const LawStyle& style);

}  // namespace armbench::sim
