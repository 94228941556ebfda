#include "config/overrides.h"

#include <algorithm>
#include <charconv>
#include <map>
#include <optional>
#include <string>
#include <type_traits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "config/scenario_file.h"
#include "config/translate.h"
#include "scenarios/presets.h"

namespace armbench::config {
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

// `map[key]`, or an undefined node when `map` is not a mapping or lacks `key`. yaml-cpp's const
// operator[] gives an invalid node for a missing key, and asking an invalid node its kind
// throws: a request tree is looked into only through this.
YAML::Node Child(const YAML::Node& map, const std::string& key) {
  const YAML::Node absent(YAML::NodeType::Undefined);
  if (!map.IsDefined() || !map.IsMap()) return absent;
  const YAML::Node child = map[key];
  return child.IsDefined() ? child : absent;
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
  const std::string where = absl::StrCat(set.label, ": ", JoinPath(set.path));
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
        base.IsSequence() && index < base.size() ? base[index] : YAML::Node();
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
  const YAML::Node base_child = Child(base, key);
  if (!node[key].IsDefined() || node[key].IsNull()) {
    node[key] = next_is_index && base_child.IsSequence() ? YAML::Clone(base_child) : fresh();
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

absl::StatusOr<SetOverride> ParseSetOverride(const std::string& flag, const std::string& label) {
  const std::size_t eq = flag.find('=');
  if (eq == std::string::npos || eq == 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        label, ": expected PATH=VALUE (e.g. controller.proposed.k=50), got '", flag, "'"));
  }
  SetOverride set;
  set.label = label;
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
          absl::StrCat(label, ": empty component in the path '", flag.substr(0, eq), "'"));
    }
    set.path.emplace_back(part);
  }
  set.value_text = flag.substr(eq + 1);
  if (!set.value_text.empty()) {
    auto value = ParseYaml(set.value_text, absl::StrCat(label, ": ", flag.substr(0, eq)));
    if (!value.ok()) return value.status();
    set.value = Unmarked(*value);
  }
  return set;
}

absl::Status ApplySetOverride(YAML::Node& root, const SetOverride& set, const YAML::Node& base) {
  if (root.IsNull() || !root.IsDefined()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) {
    return absl::InvalidArgumentError(absl::StrCat(set.label, ": the request is not a mapping"));
  }
  return ApplyAt(root, base, set, 0);
}

namespace {

// The preset's resolved scenario as a tree; null when the preset is unknown (the request then
// reports it by its own field).
YAML::Node PresetTree(const YAML::Node& tree) {
  const YAML::Node name = Child(tree, "preset");
  if (!name.IsScalar()) return YAML::Node();
  auto preset = scenarios::FindPreset(name.Scalar());
  if (!preset.ok()) return YAML::Node();
  auto base = MessageToYaml(ScenarioToProto(*preset, kDefaultChunkSamples));
  return base.ok() ? *base : YAML::Node();
}

// `controller.NAME.REST` of a Compare: the same override on every run comparing NAME.
absl::Status ApplyToComparedRuns(YAML::Node& tree, const SetOverride& set) {
  if (set.path.size() < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat(set.label, ": ", JoinPath(set.path),
                     ": a Compare takes controller.NAME[.FIELD] (the runs comparing NAME), or "
                     "runs.I.controller…"));
  }
  const std::string& name = set.path[1];
  std::vector<std::size_t> comparing;
  const YAML::Node runs = Child(tree, "runs");  // (a request without runs compares none)
  for (std::size_t i = 0; runs.IsSequence() && i < runs.size(); ++i) {
    if (Child(Child(runs[i], "controller"), name).IsDefined()) comparing.push_back(i);
  }
  int applied = 0;
  for (const std::size_t i : comparing) {
    SetOverride one = set;
    one.path = {"runs", std::to_string(i)};
    one.path.insert(one.path.end(), set.path.begin(), set.path.end());
    if (absl::Status s = ApplySetOverride(tree, one); !s.ok()) return s;
    ++applied;
  }
  if (applied == 0) {
    return absl::InvalidArgumentError(absl::StrCat(set.label, ": ", JoinPath(set.path),
                                                   ": no compared run uses controller '", name,
                                                   "'"));
  }
  return absl::OkStatus();
}

// The law a Simulate request runs: its own controller's, else its preset's; empty when
// it names neither (an override of controller.NAME then chooses NAME).
std::string LawBeingRun(const YAML::Node& tree) {
  const YAML::Node own = Child(tree, "controller");
  if (own.IsMap() && own.size() > 0) return own.begin()->first.Scalar();
  const YAML::Node preset = Child(PresetTree(tree), "controller");
  if (preset.IsMap() && preset.size() > 0) return preset.begin()->first.Scalar();
  return "";
}

// `controller.NAME…` on a request that runs another law would switch the law silently (the
// proto's oneof takes the last one set): refused, naming the law being run and how to choose one.
absl::Status CheckOverridesTheLawBeingRun(const SetOverride& set, const std::string& law) {
  if (law.empty() || set.path.size() < 2 || set.path[0] != "controller" || set.path[1] == law) {
    return absl::OkStatus();
  }
  return absl::InvalidArgumentError(absl::StrCat(
      set.label, ": ", JoinPath(set.path), ": the request runs controller '", law,
      "', not '", set.path[1], "'; to run ", set.path[1], ", choose it (the CLI's --controller ",
      set.path[1], ", or controller: {", set.path[1], ": {}} in the request) and override its "
      "fields as controller.", set.path[1], ".FIELD=VALUE"));
}

// The parameters a request may set and the fields it must not: its preset's params and bindings
// with its own merged on (an empty binding removes one, as in translate.cc).
struct ScenarioParams {
  std::vector<std::string> declared;                    // parameter names
  std::vector<std::pair<SetOverride, std::string>> bound;  // a bound path and its expression
};

ScenarioParams ParamsOf(const YAML::Node& tree, const YAML::Node& preset) {
  ScenarioParams out;
  std::map<std::string, std::string> bindings;
  for (const YAML::Node& from : {preset, tree}) {
    const YAML::Node params = Child(from, "params");
    if (params.IsMap()) {
      for (const auto& entry : params) out.declared.push_back(entry.first.Scalar());
    }
    const YAML::Node given = Child(from, "bindings");
    if (!given.IsMap()) continue;
    for (const auto& entry : given) {
      const std::string value = entry.second.IsScalar() ? entry.second.Scalar() : "";
      if (value.empty()) {
        bindings.erase(entry.first.Scalar());
      } else {
        bindings[entry.first.Scalar()] = value;
      }
    }
  }
  std::sort(out.declared.begin(), out.declared.end());
  out.declared.erase(std::unique(out.declared.begin(), out.declared.end()), out.declared.end());
  for (const auto& [path, expression] : bindings) {
    auto parsed = ParseSetOverride(absl::StrCat(path, "="), "bindings");
    if (parsed.ok()) out.bound.emplace_back(*std::move(parsed), expression);
  }
  return out;
}

// A `set` of an undeclared parameter is a typo that would change nothing; one of a bound field (or
// inside one) would be overwritten by the binding: both refused, saying what to do instead.
absl::Status CheckAgainstParams(const SetOverride& set, const ScenarioParams& params) {
  if (set.path.size() == 2 && set.path[0] == "params") {
    const std::string& name = set.path[1];
    if (std::find(params.declared.begin(), params.declared.end(), name) !=
        params.declared.end()) {
      return absl::OkStatus();
    }
    return absl::InvalidArgumentError(absl::StrCat(
        set.label, ": ", JoinPath(set.path), ": the scenario declares no parameter '", name,
        "' (declared: ", params.declared.empty() ? "none" : absl::StrJoin(params.declared, ", "),
        "; a request declares one in its own params)"));
  }
  for (const auto& [bound, expression] : params.bound) {
    const bool inside = set.path.size() >= bound.path.size() &&
                        std::equal(bound.path.begin(), bound.path.end(), set.path.begin());
    if (!inside) continue;
    return absl::InvalidArgumentError(absl::StrCat(
        set.label, ": ", JoinPath(set.path), ": the field is bound to '", expression,
        "' by the scenario's bindings (its value is computed from the params); set the "
        "parameter instead (params.NAME=VALUE), or rebind the field in the request's bindings"));
  }
  return absl::OkStatus();
}

// Applies entries [0, n) onto the request's tree; parses the result after each of them when
// `parse_each` (to name the entry a failure belongs to), else once at the end.
template <class Request>
absl::Status ApplyEntries(const YAML::Node& original, const std::vector<std::string>& texts,
                          std::size_t n, bool compare, bool parse_each, Request* request) {
  YAML::Node tree = YAML::Clone(original);
  YAML::Node base;
  bool have_base = false;
  std::optional<std::string> law;  // of a Simulate or Control request, read at its first need
  std::optional<ScenarioParams> params;  // of a Simulate or Compare request, read when needed
  for (std::size_t i = 0; i < n; ++i) {
    const std::string label = absl::StrCat("set[", i, "]");
    auto set = ParseSetOverride(texts[i], label);
    if (!set.ok()) return set.status();
    // (A ControlStart has no controller: its law is the client's, and such a path is no field.)
    if constexpr (std::is_same_v<Request, v1::SimulateRequest>) {
      if (set->path.front() == "controller") {
        if (!law) law = LawBeingRun(tree);
        if (absl::Status s = CheckOverridesTheLawBeingRun(*set, *law); !s.ok()) return s;
      }
    }
    if constexpr (std::is_same_v<Request, v1::SimulateRequest> ||
                  std::is_same_v<Request, v1::CompareRequest>) {
      if (!params) params = ParamsOf(tree, PresetTree(tree));
      if (absl::Status s = CheckAgainstParams(*set, *params); !s.ok()) return s;
    }
    if (!have_base && IndexesIntoList(*set)) {
      base = PresetTree(tree);
      have_base = true;
    }
    const absl::Status applied = compare && set->path.front() == "controller"
                                     ? ApplyToComparedRuns(tree, *set)
                                     : ApplySetOverride(tree, *set, base);
    if (!applied.ok()) return applied;
    // Another preset (a study's axis over presets), or other params or bindings: read again.
    const std::string& changed = set->path.front();
    if (changed == "preset" || changed == "bindings" ||
        (changed == "params" && set->path.size() == 1)) {
      params.reset();
    }
    if (changed == "preset") have_base = false;  // the lists a later index starts from
    if (parse_each || i + 1 == n) {
      if (absl::Status parsed = YamlToMessage(tree, request, label); !parsed.ok()) return parsed;
    }
  }
  return absl::OkStatus();
}

template <class Request>
absl::Status ApplyAll(Request* request, bool compare) {
  if (request->set_size() == 0) return absl::OkStatus();
  if (request->set_size() > kMaxSetEntries) {
    return absl::ResourceExhaustedError(absl::StrCat("set: must have <= ", kMaxSetEntries,
                                                     " entries (server limit), got ",
                                                     request->set_size()));
  }
  const std::vector<std::string> texts(request->set().begin(), request->set().end());
  request->clear_set();
  auto tree = MessageToYaml(*request);
  if (!tree.ok()) return tree.status();
  // One parse when every entry is good; a failure is replayed entry by entry, so that it is
  // reported as the first entry the request cannot take.
  const absl::Status status =
      ApplyEntries(*tree, texts, texts.size(), compare, /*parse_each=*/false, request);
  if (status.ok() || !absl::IsInvalidArgument(status)) return status;
  Request scratch;
  const absl::Status located =
      ApplyEntries(*tree, texts, texts.size(), compare, /*parse_each=*/true, &scratch);
  return located.ok() ? status : located;
}

}  // namespace

absl::Status ApplySets(v1::SimulateRequest* request) { return ApplyAll(request, false); }
absl::Status ApplySets(v1::CompareRequest* request) { return ApplyAll(request, true); }
absl::Status ApplySets(v1::ControlStart* request) { return ApplyAll(request, false); }
absl::Status ApplySets(v1::StabilityRequest* request) { return ApplyAll(request, true); }

}  // namespace armbench::config
