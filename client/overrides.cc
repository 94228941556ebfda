#include "client/overrides.h"

#include <charconv>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "client/scenario_file.h"

namespace armbench::client {
namespace {

bool ParseIndex(const std::string& text, std::size_t* index) {
  if (text.empty()) return false;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), *index);
  return ec == std::errc() && end == text.data() + text.size();
}

// A copy without source marks: an error in a --set value must not point at "line 1" of a file.
YAML::Node Unmarked(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar: return YAML::Node(node.Scalar());
    case YAML::NodeType::Sequence: {
      YAML::Node out(YAML::NodeType::Sequence);
      for (const auto& item : node) out.push_back(Unmarked(item));
      return out;
    }
    case YAML::NodeType::Map: {
      YAML::Node out(YAML::NodeType::Map);
      for (const auto& entry : node) out[entry.first.Scalar()] = Unmarked(entry.second);
      return out;
    }
    default: return YAML::Node();
  }
}

std::string Prefix(const SetOverride& set, std::size_t n) {
  return JoinPath(std::vector<std::string>(set.path.begin(), set.path.begin() + n));
}

// `base` is the same place in the preset's resolved request (null when unknown): a list the
// override reaches into starts as the preset's list, since a non-empty list replaces it whole.
absl::Status ApplyAt(YAML::Node node, const YAML::Node& base, const SetOverride& set,
                     std::size_t i) {
  const std::string& key = set.path[i];
  const bool last = i + 1 == set.path.size();
  const std::string where = absl::StrCat("--set ", JoinPath(set.path));
  const bool next_is_index = !last && [&] {
    std::size_t unused = 0;
    return ParseIndex(set.path[i + 1], &unused);
  }();
  const auto fresh = [&] {
    return YAML::Node(next_is_index ? YAML::NodeType::Sequence : YAML::NodeType::Map);
  };

  if (node.IsScalar()) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": ", Prefix(set, i),
                                                   " is a value, not a mapping or a list"));
  }
  if (node.IsSequence()) {
    std::size_t index = 0;
    if (!ParseIndex(key, &index)) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": ", Prefix(set, i),
                                                     " is a list; expected an index, got '", key,
                                                     "'"));
    }
    if (index > node.size()) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": index ", index, " is out of range (",
                                                     Prefix(set, i), " has ", node.size(),
                                                     " elements)"));
    }
    if (index == node.size()) node.push_back(last ? YAML::Clone(set.value) : fresh());
    if (last) {
      node[index] = YAML::Clone(set.value);
      return absl::OkStatus();
    }
    if (!node[index].IsDefined() || node[index].IsNull()) node[index] = fresh();
    const YAML::Node base_child =
        base.IsDefined() && base.IsSequence() && index < base.size() ? base[index] : YAML::Node();
    return ApplyAt(node[index], base_child, set, i + 1);
  }
  // A mapping (or null, which becomes one).
  if (last) {
    if (set.value.IsNull()) {
      if (node.IsMap()) node.remove(key);
    } else {
      node[key] = YAML::Clone(set.value);
    }
    return absl::OkStatus();
  }
  // A key the base lacks gives yaml-cpp's invalid node, whose IsMap() throws: test IsDefined()
  // first (found by the scenario-file fuzzer: --set through a key the preset does not have).
  const YAML::Node base_child = base.IsDefined() && base.IsMap() ? base[key] : YAML::Node();
  if (!node[key].IsDefined() || node[key].IsNull()) {
    node[key] = next_is_index && base_child.IsDefined() && base_child.IsSequence()
                    ? YAML::Clone(base_child)
                    : fresh();
  }
  return ApplyAt(node[key], base_child, set, i + 1);
}

}  // namespace

bool IndexesIntoList(const SetOverride& set) {
  for (const std::string& part : set.path) {
    std::size_t index = 0;
    if (ParseIndex(part, &index)) return true;
  }
  return false;
}

std::string JoinPath(const std::vector<std::string>& path) { return absl::StrJoin(path, "."); }

absl::StatusOr<SetOverride> ParseSetOverride(const std::string& flag) {
  const std::size_t eq = flag.find('=');
  if (eq == std::string::npos || eq == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("--set '", flag, "': expected PATH=VALUE (e.g. controller.proposed.k=50)"));
  }
  SetOverride set;
  // "faults.actuators[0].rho" → faults, actuators, 0, rho.
  std::string path = flag.substr(0, eq);
  for (char& c : path) {
    if (c == '[') c = '.';
  }
  std::string cleaned;
  for (char c : path) {
    if (c != ']') cleaned += c;
  }
  for (absl::string_view part : absl::StrSplit(cleaned, '.')) {
    if (part.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--set '", flag, "': empty component in the path"));
    }
    set.path.emplace_back(part);
  }
  set.value_text = flag.substr(eq + 1);
  if (!set.value_text.empty()) {
    auto value = ParseYaml(set.value_text, absl::StrCat("--set ", flag.substr(0, eq)));
    if (!value.ok()) return value.status();
    set.value = Unmarked(*value);
  }
  return set;
}

absl::Status ApplySetOverride(YAML::Node& root, const SetOverride& set, const YAML::Node& base) {
  if (root.IsNull() || !root.IsDefined()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) {
    return absl::InvalidArgumentError("--set: the scenario is not a mapping");
  }
  return ApplyAt(root, base, set, 0);
}

}  // namespace armbench::client
