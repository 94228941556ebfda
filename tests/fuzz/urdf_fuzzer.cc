// libFuzzer target: bytes → scene.arm.urdf's intake (scenes::ChainFromUrdf: the pre-scan, the
// loop check, urdfdom, the walk), differential against TinyXML itself. Whenever the pre-scan
// (scenes/urdf_scan.h) accepts a text, the document TinyXML builds of it must be within every
// bound of urdf_arm.h (what the scan counts is what TinyXML builds: an undercount lets a text
// through that recurses or allocates without bound), and the joints it noted must be urdfdom's;
// when it refuses a text as nested too deep, TinyXML must have built that deep. A chain accepted
// has at most kMaxUrdfJoints links of positive finite mass; an error says "urdf: …". Findings
// are reported by abort(), as are ASan/UBSan reports, leaks (urdfdom leaks a looped model it
// refuses), hangs and memory blow-ups.
//
//   make fuzz                                                    # builds build-sanitize/, runs it
//   build-sanitize/tests/fuzz/armbench_urdf_fuzzer tests/fuzz/corpus/urdf       # by hand

#include <tinyxml.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "absl/strings/match.h"
#include "scenes/urdf_arm.h"
#include "scenes/urdf_scan.h"

namespace {

using armbench::scenes::kMaxUrdfAllAttributes;
using armbench::scenes::kMaxUrdfAttributes;
using armbench::scenes::kMaxUrdfDepth;
using armbench::scenes::kMaxUrdfJoints;
using armbench::scenes::kMaxUrdfNodes;
using armbench::scenes::kMaxUrdfValueEntries;

// Long enough for every bound but the node and attribute totals (those are the unit tests').
constexpr std::size_t kMaxText = 64 * 1024;

[[noreturn]] void Finding(const std::string& text, const std::string& what) {
  std::fprintf(stderr, "finding: %s\n(%zu bytes of input)\n", what.c_str(), text.size());
  std::abort();
}

// What TinyXML built: the largest depth, nodes, attributes on one element and in all, and
// entries (non-empty space-separated pieces) of one value.
struct Built {
  int depth{0};
  int nodes{0};
  int attributes{0};
  int all_attributes{0};
  int entries{0};
};

int Entries(std::string_view value) {
  int entries = 0;
  bool in_entry = false;
  for (char c : value) {
    if (c != ' ' && !in_entry) ++entries;
    in_entry = c != ' ';
  }
  return entries;
}

void Walk(const TiXmlNode* node, int depth, Built* built) {
  for (const TiXmlNode* c = node->FirstChild(); c != nullptr; c = c->NextSibling()) {
    ++built->nodes;
    const TiXmlElement* e = c->ToElement();
    if (e == nullptr) continue;
    built->depth = std::max(built->depth, depth + 1);
    int n = 0;
    for (const TiXmlAttribute* a = e->FirstAttribute(); a != nullptr; a = a->Next()) {
      ++n;
      built->entries = std::max(built->entries, Entries(a->Value()));
    }
    built->attributes = std::max(built->attributes, n);
    built->all_attributes += n;
    Walk(e, depth + 1, built);
  }
}

// The joints urdfdom reads (model.cpp, joint.cpp): the first <robot>'s <joint> children, each
// one's first <parent>'s and first <child>'s link.
std::string Joints(const TiXmlDocument& document) {
  std::string out;
  const TiXmlElement* robot = document.FirstChildElement("robot");
  if (robot == nullptr) return out;
  const auto link = [](const TiXmlElement* joint, const char* which) {
    const TiXmlElement* end = joint->FirstChildElement(which);
    const char* name = end != nullptr ? end->Attribute("link") : nullptr;
    return std::string(name != nullptr ? name : "");
  };
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j != nullptr;
       j = j->NextSiblingElement("joint")) {
    out += link(j, "parent") + '\n' + link(j, "child") + '\n';
  }
  return out;
}

// Inputs refused as nested too deep are checked up to this size: TinyXML's recursion on one of
// 64 KiB (up to 21,000 levels) would overflow the fuzzer's own stack.
constexpr std::size_t kMaxDeepText = 8 * 1024;

void CheckScanAgainstTinyxml(const std::string& text) {
  const auto scan = armbench::scenes::ScanUrdf(text);
  if (!scan.ok() && (text.size() > kMaxDeepText ||
                     scan.status().message().find("nested deeper") == std::string_view::npos)) {
    return;  // the other refusals are not checked against TinyXML (see the unit tests)
  }
  // Where TinyXML 2.6.2 reads past the end of its text (the scan refuses those texts), it reads
  // at most 3 bytes past it: padded, those reads stay in the buffer.
  const std::string padded = text + std::string(8, '\0');
  TiXmlDocument document;
  document.Parse(padded.c_str());
  Built built;
  Walk(&document, 0, &built);
  if (!scan.ok()) {
    if (built.depth <= kMaxUrdfDepth) {
      Finding(text, "refused as nested deeper than " + std::to_string(kMaxUrdfDepth) +
                        " levels, but TinyXML built " + std::to_string(built.depth));
    }
    return;
  }
  if (built.depth > kMaxUrdfDepth || built.nodes > kMaxUrdfNodes ||
      built.attributes > kMaxUrdfAttributes || built.all_attributes > kMaxUrdfAllAttributes ||
      built.entries > kMaxUrdfValueEntries) {
    Finding(text, "accepted, but TinyXML built depth " + std::to_string(built.depth) + ", " +
                      std::to_string(built.nodes) + " nodes, " + std::to_string(built.attributes) +
                      " attributes on one element, " + std::to_string(built.all_attributes) +
                      " in all, " + std::to_string(built.entries) + " entries in one value");
  }
  // Compared where TinyXML read the whole document (after an error its tree holds what it had
  // read, a repeated attribute's value in place of the first's).
  if (!scan->link_names_have_entities && !document.Error()) {
    std::string noted;
    for (const auto& j : scan->joints) {
      noted += std::string(j.parent) + '\n' + std::string(j.child) + '\n';
    }
    if (noted != Joints(document)) Finding(text, "the joints noted are not urdfdom's");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > kMaxText) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  CheckScanAgainstTinyxml(text);
  const auto chain = armbench::scenes::ChainFromUrdf(text);
  if (!chain.ok()) {
    if (!absl::StartsWith(chain.status().message(), "urdf: ")) {
      Finding(text, "an error not naming urdf: " + std::string(chain.status().message()));
    }
    return 0;
  }
  if (chain->links.empty() || chain->links.size() > static_cast<std::size_t>(kMaxUrdfJoints)) {
    Finding(text, "accepted with " + std::to_string(chain->links.size()) + " links");
  }
  for (const auto& link : chain->links) {
    if (!(std::isfinite(link.mass) && link.mass > 0) || !link.inertia.allFinite()) {
      Finding(text, "accepted a link of mass " + std::to_string(link.mass));
    }
  }
  return 0;
}
