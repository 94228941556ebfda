// armbench_palette_json OUT.json: the figures' palette (sim/palette.h) as JSON, for
// the Python package's armbench.plot (client/python), so that both clients draw each law in the
// one table's colour and dash:
//   {"laws": {"proposed": {"color": "#0072b2", "dash": "solid"}, …},
//    "variant_dashes": ["(6,2,1,2)", …], "unknown": {…}, "reference": {…}}

#include <cstdio>
#include <fstream>
#include <string>

#include "sim/palette.h"
#include "nlohmann/json.hpp"

namespace {

nlohmann::json StyleJson(const armbench::sim::LawStyle& style) {
  return {{"color", std::string(style.color)}, {"dash", std::string(style.dash)}};
}

}  // namespace

int main(int argc, char** argv) {
  using armbench::sim::LawStyles;
  using armbench::sim::StyleOf;
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT.json\n", argv[0]);
    return 2;
  }
  nlohmann::json palette;
  for (const auto& style : LawStyles()) palette["laws"][std::string(style.law)] = StyleJson(style);
  // StyleOf's variant dashes, for as many variants as it has before it cycles.
  nlohmann::json dashes = nlohmann::json::array();
  const std::string first = std::string(StyleOf("proposed", 1).dash);
  for (int variant = 1;; ++variant) {
    const std::string dash(StyleOf("proposed", variant).dash);
    if (variant > 1 && dash == first) break;
    dashes.push_back(dash);
  }
  palette["variant_dashes"] = dashes;
  palette["unknown"] = StyleJson(StyleOf(""));
  palette["reference"] = {{"color", std::string(armbench::sim::kReferenceColor)},
                          {"dash", std::string(armbench::sim::kReferenceDash)}};
  std::ofstream out(argv[1], std::ios::trunc);
  out << palette.dump(2) << '\n';
  out.close();
  if (!out) {
    std::fprintf(stderr, "%s: cannot write %s\n", argv[0], argv[1]);
    return 1;
  }
  return 0;
}
