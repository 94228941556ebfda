// What a URDF of the largest size accepted (1 MiB, kMaxUrdfBytes) costs to accept or refuse
// (ChainFromUrdf: the pre-scan, the loop check, urdfdom's parse, the walk), in each of the shapes
// known to be costly (deep nesting, many attributes, many elements, long values, a kinematic
// loop), and in the costliest shapes the bounds of urdf_arm.h still let through to urdfdom (as
// many nodes, attributes and vector entries as they allow). Each should cost ≤ 100 ms; the
// bundled Panda is the reference of an ordinary arm.
//
//   build/bench/armbench_bench --benchmark_filter=BM_UrdfIntake
#include <benchmark/benchmark.h>

#include <string>

#include "absl/strings/str_cat.h"
#include "scenes/model_catalogue.h"
#include "scenes/urdf_arm.h"

namespace armbench::scenes {
namespace {

constexpr std::size_t kBytes = kMaxUrdfBytes;

// `piece` repeated after `head` until the text (with `tail`) would pass kBytes.
std::string Fill(const std::string& head, const std::string& piece, const std::string& tail) {
  std::string text = head;
  while (text.size() + piece.size() + tail.size() <= kBytes) text += piece;
  return text + tail;
}

const std::string kInertial =
    "<inertial><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" "
    "izz=\"0.1\"/></inertial>";

std::string Joint(const std::string& name, const std::string& parent, const std::string& child) {
  return absl::StrCat("<joint name=\"", name, "\" type=\"revolute\"><parent link=\"", parent,
                      "\"/><child link=\"", child,
                      "\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" "
                      "velocity=\"1\"/></joint>\n");
}

// Elements nested as deep as 1 MiB allows (~150,000 levels).
std::string DeepNesting() {
  const std::size_t levels = (kBytes - 40) / 7;
  std::string text = "<robot name=\"r\">";
  for (std::size_t i = 0; i < levels; ++i) text += "<a>";
  for (std::size_t i = 0; i < levels; ++i) text += "</a>";
  return text + "</robot>";
}

// One element with as many attributes as 1 MiB holds (~95,000).
std::string ManyAttributes() {
  std::string text = "<robot name=\"r\"><link name=\"a\"";
  for (int i = 0; text.size() + 40 < kBytes; ++i) absl::StrAppend(&text, " a", i, "=\"\"");
  return text + "/></robot>";
}

// 1 MiB of empty elements (~260,000).
std::string ManyElements() { return Fill("<robot name=\"r\">", "<a/>", "</robot>"); }

// 1 MiB of comments (~150,000 nodes).
std::string ManyComments() { return Fill("<robot name=\"r\">", "<!---->", "</robot>"); }

// Attribute values of 1 MiB in all (a link's name, twice), in a valid one-joint arm.
std::string LongValue() {
  const std::string name((kBytes - 1000) / 2, 'x');
  return absl::StrCat("<robot name=\"r\"><link name=\"base\"/><link name=\"", name, "\">",
                      kInertial, "</link>", Joint("j", "base", name), "</robot>");
}

// A kinematic loop at 1 MiB: joints a→b, b→c, c→b after a chain of 61 (64 in all), their links'
// names long enough to fill the text.
std::string Loop() {
  const auto name = [](int i) { return absl::StrCat(std::string((kBytes - 1000) / 130, 'n'), i); };
  std::string joints;
  for (int i = 0; i < 63; ++i) joints += Joint(absl::StrCat("j", i), name(i), name(i + 1));
  joints += Joint("back", name(63), name(62));
  return "<robot name=\"loop\">" + joints + "</robot>";
}

// Within every bound, for urdfdom: as many links as the node bound allows, each with an
// <inertial><origin> whose xyz has kMaxUrdfValueEntries numbers (urdfdom parses each before it
// counts them). Refused by urdfdom (no joints: many roots), after its whole parse.
std::string ManyNumbers() {
  std::string xyz;
  for (int i = 0; i < kMaxUrdfValueEntries; ++i) absl::StrAppend(&xyz, i == 0 ? "" : " ", "0.5");
  std::string text = "<robot name=\"r\">";
  for (int i = 0; 3 * i + 4 < kMaxUrdfNodes; ++i) {
    absl::StrAppend(&text, "<link name=\"l", i, "\"><inertial><origin xyz=\"", xyz,
                    "\"/></inertial></link>");
  }
  return text + "</robot>";
}

// Within every bound, for TinyXML: elements with kMaxUrdfAttributes attributes each (its
// quadratic attribute lookup at its largest), kMaxUrdfAllAttributes in all.
std::string WideElements() {
  std::string element = "<a";
  for (int i = 0; i < kMaxUrdfAttributes; ++i) absl::StrAppend(&element, " a", i, "=\"\"");
  element += "/>";
  std::string text = "<robot>";
  for (int i = 0; i < kMaxUrdfAllAttributes / kMaxUrdfAttributes; ++i) text += element;
  return text + "</robot>";
}

// 1 MiB of attributes, 32 on each element: refused at the 20,001st.
std::string ManyWideElements() {
  std::string element = "<a";
  for (int i = 0; i < kMaxUrdfAttributes; ++i) absl::StrAppend(&element, " a", i, "=\"\"");
  return Fill("<robot name=\"r\">", element + "/>", "</robot>");
}

// Within every bound, accepted: a 64-joint arm (kMaxUrdfJoints) whose links carry as many visuals
// and collisions as the node bound allows: urdfdom parses all of them.
std::string LargestArm() {
  const std::string visual =
      "<visual><origin xyz=\"0.1 0.2 0.3\" rpy=\"0.1 0.2 0.3\"/><geometry><box size=\"0.1 0.2 "
      "0.3\"/></geometry></visual><collision><origin xyz=\"0.1 0.2 0.3\" rpy=\"0 0 0\"/><geometry>"
      "<cylinder radius=\"0.05\" length=\"0.2\"/></geometry></collision>\n";  // 8 nodes
  const int per_link = (kMaxUrdfNodes - 1 - 64 * 5 - 65 * 3) / (65 * 8);
  std::string text = "<robot name=\"big\">\n<link name=\"l0\"/>\n";
  for (int i = 1; i <= 64; ++i) {
    std::string link = absl::StrCat("<link name=\"l", i, "\">", kInertial);
    for (int k = 0; k < per_link; ++k) link += visual;
    text += link + "</link>\n" + Joint(absl::StrCat("j", i), absl::StrCat("l", i - 1),
                                       absl::StrCat("l", i));
  }
  return text + "</robot>\n";
}

void BM_UrdfIntake(benchmark::State& state, std::string (*make)(), bool accepted) {
  const std::string text = make();
  std::string outcome;
  for (auto _ : state) {
    auto chain = ChainFromUrdf(text);
    benchmark::DoNotOptimize(chain);
    if (chain.ok() != accepted) {
      state.SkipWithError(chain.ok() ? "accepted" : std::string(chain.status().message()).c_str());
      return;
    }
  }
  state.counters["bytes"] = static_cast<double>(text.size());
  state.SetLabel(accepted ? "accepted" : std::string(ChainFromUrdf(text).status().message())
                                             .substr(0, 60));
}

std::string Panda() { return std::string(FindBundledModel("panda")->urdf); }

BENCHMARK_CAPTURE(BM_UrdfIntake, panda, Panda, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UrdfIntake, deep_nesting, DeepNesting, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UrdfIntake, many_attributes, ManyAttributes, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UrdfIntake, many_wide_elements, ManyWideElements, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UrdfIntake, many_elements, ManyElements, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UrdfIntake, many_comments, ManyComments, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UrdfIntake, long_value, LongValue, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UrdfIntake, loop, Loop, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UrdfIntake, bounded_many_numbers, ManyNumbers, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UrdfIntake, bounded_wide_elements, WideElements, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UrdfIntake, bounded_largest_arm, LargestArm, true)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace armbench::scenes
