#include "client/suite.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <tuple>

#include <muParser.h>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/strip.h"
#include "client/summary.h"
#include "config/scenario_file.h"
#include "config/scenario_file.h"

namespace armbench::client {

using config::LoadYamlFile;

using config::LoadYamlFile;
namespace {

std::string Where(const std::string& file, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.is_null() || mark.line < 0) return file;
  return absl::StrCat(file, ":", mark.line + 1, ":", mark.column + 1);
}

absl::Status Bad(const std::string& file, const YAML::Node& node, const std::string& message) {
  return absl::InvalidArgumentError(absl::StrCat(Where(file, node), ": ", message));
}

// muparser reads a reference LABEL.METRIC as one variable name ('.' is a name character);
// the wildcard "*." becomes this label first ('*' is muparser's multiplication).
constexpr char kNameChars[] = "0123456789_abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.";
constexpr std::string_view kEachLabel = "_each_";

bool IsNameChar(char c) {
  return absl::ascii_isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.';
}

// "*.diverged" → "_each_.diverged" where "*." starts a reference (not in "a*.5" or "x *.5").
std::string WithEachLabel(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '*' && i + 2 < text.size() && text[i + 1] == '.' &&
        !absl::ascii_isdigit(static_cast<unsigned char>(text[i + 2]))) {
      std::size_t j = out.size();
      while (j > 0 && out[j - 1] == ' ') --j;
      if (j == 0 || !(IsNameChar(out[j - 1]) || out[j - 1] == ')')) {
        out += kEachLabel;
        continue;
      }
    }
    out += text[i];
  }
  return out;
}

// A labelled variant's label ("proposed:k=300") holds characters muparser names may not (and
// '=', which reads as a comparison): in a reference it is spelled in name characters, "_L_"
// then each such character as _C_ (:), _E_ (=), _D_ (.), _K_ (,), _M_ (-), _P_ (+), before the
// expectation is parsed, and spelled back wherever a label is read or shown.
constexpr std::string_view kLabelMark = "_L_";
constexpr std::pair<char, std::string_view> kLabelSpelling[] = {
    {':', "_C_"}, {'=', "_E_"}, {'.', "_D_"}, {',', "_K_"}, {'-', "_M_"}, {'+', "_P_"}};

bool NeedsSpelling(std::string_view label) {
  return label.find_first_of(":=.,-+") != std::string_view::npos;
}

std::string SpelledLabel(std::string_view label) {
  if (!NeedsSpelling(label)) return std::string(label);
  std::string out(kLabelMark);
  for (char c : label) {
    const auto* it = std::find_if(std::begin(kLabelSpelling), std::end(kLabelSpelling),
                                  [c](const auto& s) { return s.first == c; });
    if (it != std::end(kLabelSpelling)) {
      out += it->second;
    } else {
      out += c;
    }
  }
  return out;
}

std::string UnspelledLabel(std::string_view label) {
  if (label.substr(0, kLabelMark.size()) != kLabelMark) return std::string(label);
  std::string out;
  for (std::size_t i = kLabelMark.size(); i < label.size();) {
    bool matched = false;
    for (const auto& [c, spelling] : kLabelSpelling) {
      if (label.substr(i, spelling.size()) == spelling) {
        out += c;
        i += spelling.size();
        matched = true;
        break;
      }
    }
    if (!matched) out += label[i++];
  }
  return out;
}

// Every labelled reference LABEL:SPEC.METRIC of `text` ("proposed:k=300.max_abs_e_tail") with
// its label spelled in name characters. The label's SPEC runs to the last '.' before the
// metric, through letters, digits, _ = . , and a sign right after an exponent's e ("k=1e-3").
std::string WithSpelledLabels(const std::string& text) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    const bool starts = (absl::ascii_isalpha(static_cast<unsigned char>(text[i])) || text[i] == '_') &&
                        (i == 0 || !IsNameChar(text[i - 1]));
    std::size_t colon = i;
    while (starts && colon < text.size() && IsNameChar(text[colon]) && text[colon] != '.') ++colon;
    if (!starts || colon >= text.size() || text[colon] != ':') {
      out += text[i++];
      continue;
    }
    std::size_t end = colon + 1;
    while (end < text.size()) {
      const char c = text[end];
      const bool exponent_sign = (c == '-' || c == '+') && end > 0 &&
                                 (text[end - 1] == 'e' || text[end - 1] == 'E') && end >= 2 &&
                                 absl::ascii_isdigit(static_cast<unsigned char>(text[end - 2]));
      if (!(IsNameChar(c) || c == '=' || c == ',' || exponent_sign)) break;
      ++end;
    }
    const std::size_t dot = text.rfind('.', end);
    if (dot == std::string::npos || dot <= colon || dot + 1 >= end) {
      out += text[i++];
      continue;
    }
    out += SpelledLabel(std::string_view(text).substr(i, dot - i));
    out += text.substr(dot, end - dot);
    i = end;
  }
  return out;
}

// One side, parsed by muparser; the references' values are given at evaluation.
class SideParser {
 public:
  explicit SideParser(const std::string& text) {
    parser_.DefineNameChars(kNameChars);
    parser_.SetExpr(text);
  }
  /// The referenced names, by muparser's own scan of the expression.
  absl::StatusOr<std::vector<std::string>> Names() {
    try {
      std::vector<std::string> names;
      for (const auto& entry : parser_.GetUsedVar()) names.push_back(entry.first);
      return names;
    } catch (const mu::Parser::exception_type& e) {
      return absl::InvalidArgumentError(e.GetMsg());
    }
  }
  /// A name without a value in `values` reads 1 (for checking the syntax).
  absl::StatusOr<double> Eval(const std::map<std::string, double>& values) {
    auto names = Names();
    if (!names.ok()) return names.status();
    try {
      storage_.assign(names->size(), 1.0);
      for (std::size_t i = 0; i < names->size(); ++i) {
        const auto it = values.find((*names)[i]);
        if (it != values.end()) storage_[i] = it->second;
        parser_.DefineVar((*names)[i], &storage_[i]);
      }
      return parser_.Eval();
    } catch (const mu::Parser::exception_type& e) {
      return absl::InvalidArgumentError(e.GetMsg());
    }
  }

 private:
  mu::Parser parser_;
  std::vector<double> storage_;
};

absl::StatusOr<Operand> ParseOperand(absl::string_view text, const std::string& whole) {
  Operand operand;
  operand.text = std::string(absl::StripAsciiWhitespace(text));
  if (operand.text.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("expectation '", whole, "': a side is empty"));
  }
  SideParser parser(WithEachLabel(operand.text));
  absl::StatusOr<std::vector<std::string>> names = parser.Names();
  if (names.ok()) {
    const auto checked = parser.Eval({});
    if (!checked.ok()) names = checked.status();
  }
  if (!names.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("expectation '", whole, "': '", operand.text,
                                                   "': ", names.status().message()));
  }
  for (std::string name : *names) {
    const std::size_t dot = name.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == name.size() ||
        name.find('.', dot + 1) != std::string::npos) {
      return absl::InvalidArgumentError(absl::StrCat(
          "expectation '", whole, "': '", name,
          "' is neither a number nor LABEL.METRIC (e.g. proposed.max_abs_e_tail)"));
    }
    if (name.substr(0, dot) == kEachLabel) name = absl::StrCat("*", name.substr(dot));
    operand.refs.push_back(name);
  }
  return operand;
}

std::pair<std::string, std::string> SplitRef(const std::string& ref) {
  const std::size_t dot = ref.find('.');
  return {UnspelledLabel(ref.substr(0, dot)), ref.substr(dot + 1)};
}

// `text` with every spelled label spelled back, for messages.
std::string Shown(const std::string& text) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    const std::size_t at = text.find(kLabelMark, i);
    if (at == std::string::npos) break;
    std::size_t end = at;
    while (end < text.size() && IsNameChar(text[end]) && text[end] != '.') ++end;
    out += text.substr(i, at - i);
    out += UnspelledLabel(std::string_view(text).substr(at, end - at));
    i = end;
  }
  return out + text.substr(std::min(i, text.size()));
}

// The operand's text with "*" resolved to `label` (unchanged when `label` is empty).
std::string Resolved(const Operand& o, const std::string& label) {
  if (label.empty()) return o.text;
  const std::string spelled = SpelledLabel(label);
  std::string out = WithEachLabel(o.text);
  for (std::size_t at = out.find(kEachLabel); at != std::string::npos;
       at = out.find(kEachLabel, at + spelled.size())) {
    out.replace(at, kEachLabel.size(), spelled);
  }
  return out;
}

// The value of LABEL.METRIC in `runs`; NOT_FOUND saying why when it has none.
absl::StatusOr<double> Lookup(const std::string& ref, const std::vector<RunRecord>& runs) {
  const auto [label, metric] = SplitRef(ref);
  const RunRecord* run = nullptr;
  std::vector<std::string> labels;
  for (const RunRecord& r : runs) {
    labels.push_back(r.label);
    if (r.label == label) run = &r;
  }
  if (run == nullptr) {
    return absl::NotFoundError(
        absl::StrCat("no run labelled '", label, "' (runs: ", absl::StrJoin(labels, ", "), ")"));
  }
  const v1::RunSummary& s = run->summary;
  if (metric == "completed") return s.reason() == v1::END_REASON_COMPLETED ? 1.0 : 0.0;
  if (metric == "diverged") return s.reason() == v1::END_REASON_DIVERGED ? 1.0 : 0.0;
  if (metric == "end_time") return s.end_time();
  if (metric == "steps") return static_cast<double>(s.steps());
  if (metric == "samples") return static_cast<double>(s.samples());
  if (metric == "wall_time_s") return s.wall_time_s();
  const auto it = s.metrics().find(metric);
  if (it == s.metrics().end()) {
    return absl::NotFoundError(absl::StrCat(label, ".", metric, " is undefined for this run (",
                                            EndReasonName(s.reason()), ")"));
  }
  return it->second;
}

// For a failing check: how each run it reads ended when it did not complete (the detail).
std::string EndNotes(const std::set<std::string>& labels, const std::vector<RunRecord>& runs) {
  std::vector<std::string> notes;
  for (const RunRecord& r : runs) {
    if (!labels.contains(r.label) || r.summary.reason() == v1::END_REASON_COMPLETED) continue;
    notes.push_back(absl::StrFormat("%s %s at t = %g s%s", r.label,
                                    EndReasonName(r.summary.reason()), r.summary.end_time(),
                                    r.summary.detail().empty()
                                        ? ""
                                        : absl::StrCat(": ", r.summary.detail())));
  }
  return absl::StrJoin(notes, "; ");
}

bool Compare(double a, const std::string& op, double b) {
  if (op == "<") return a < b;
  if (op == "<=") return a <= b;
  if (op == ">") return a > b;
  if (op == ">=") return a >= b;
  if (op == "==") return a == b;
  return a != b;
}

std::string XmlEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

absl::StatusOr<std::vector<std::string>> StringList(const std::string& file, const YAML::Node& node,
                                                    const std::string& what) {
  std::vector<std::string> out;
  if (node.IsScalar()) {
    out.push_back(node.Scalar());
    return out;
  }
  if (!node.IsSequence()) return Bad(file, node, absl::StrCat(what, ": expected a list"));
  for (const auto& item : node) {
    if (!item.IsScalar()) return Bad(file, item, absl::StrCat(what, ": expected text entries"));
    out.push_back(item.Scalar());
  }
  return out;
}

// One `key: value` of a case into `c`; `what` names the case ("cases.2").
absl::Status ReadCaseEntry(const std::string& file, const std::string& what,
                           const YAML::Node& key_node, const YAML::Node& value, SuiteCase& c) {
  const std::string key = key_node.as<std::string>();
  if (key == "name") {
    c.name = value.as<std::string>();
  } else if (key == "preset") {
    c.preset = value.as<std::string>();
  } else if (key == "controllers") {
    auto list = StringList(file, value, what + ".controllers");
    if (!list.ok()) return list.status();
    c.controllers = *list;
  } else if (key == "study") {
    c.study = value.as<std::string>();
  } else if (key == "scenario") {
    c.scenario = YAML::Clone(value);
  } else if (key == "set") {
    if (value.IsMap()) {
      for (const auto& kv : value) {
        c.sets.push_back(absl::StrCat(kv.first.as<std::string>(), "=",
                                      kv.second.IsScalar() ? kv.second.Scalar()
                                                           : YAML::Dump(kv.second)));
      }
    } else {
      auto list = StringList(file, value, what + ".set");
      if (!list.ok()) return list.status();
      c.sets = *list;
    }
  } else if (key == "expect") {
    auto list = StringList(file, value, what + ".expect");
    if (!list.ok()) return list.status();
    for (const std::string& text : *list) {
      auto e = ParseExpectation(text);
      if (!e.ok()) return Bad(file, value, absl::StrCat(what, ".expect: ", e.status().message()));
      c.expect.push_back(*e);
    }
  } else {
    return Bad(file, key_node,
               absl::StrCat(what, ": unknown key '", key,
                            "' (known: name, preset, controllers, study, scenario, set, expect)"));
  }
  return absl::OkStatus();
}

// Every reference of the case's expectations names a run (or a variant) of the case and a value
// it has, checked before anything runs; `where` names the case ("cases.2 (arm3)").
absl::Status CheckReferences(const std::string& file, const YAML::Node& node,
                             const std::string& where, const SuiteCase& c) {
  for (const Expectation& e : c.expect) {
    for (const Operand* o : {&e.lhs, &e.rhs}) {
      for (const std::string& ref : o->refs) {
        const auto [label, metric] = SplitRef(ref);
        const bool known = c.study.empty() ? IsKnownMetric(metric) ||
                                                 std::find(RunFieldNames().begin(),
                                                           RunFieldNames().end(),
                                                           metric) != RunFieldNames().end()
                                           : IsStudyStatName(metric);
        if (!known) {
          return Bad(file, node, absl::StrCat(where, ": expectation '", e.text, "': unknown ",
                                              c.study.empty() ? "metric" : "statistic", " '",
                                              metric, "' (known: ",
                                              c.study.empty()
                                                  ? absl::StrJoin(KnownMetrics(), ", ") + ", " +
                                                        absl::StrJoin(RunFieldNames(), ", ")
                                                  : "failure_rate, completed, diverged, runs, "
                                                    "and METRIC_mean/_std/_median/_p5/_p95/"
                                                    "_min/_max",
                                              ")"));
        }
        if (label == "*" || !c.study.empty()) continue;
        if (std::find(c.controllers.begin(), c.controllers.end(), label) == c.controllers.end()) {
          return Bad(file, node, absl::StrCat(where, ": expectation '", e.text, "' names '", label,
                                              "', which is not among its controllers (",
                                              absl::StrJoin(c.controllers, ", "), ")"));
        }
      }
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<SuiteCase> LoadCase(const std::string& file, const YAML::Node& node,
                                   std::size_t index) {
  const std::string what = absl::StrCat("cases.", index);
  if (!node.IsMap()) return Bad(file, node, absl::StrCat(what, ": expected a mapping"));
  SuiteCase c;
  for (const auto& entry : node) {
    if (absl::Status s = ReadCaseEntry(file, what, entry.first, entry.second, c); !s.ok()) {
      return s;
    }
  }
  if (c.name.empty()) c.name = !c.preset.empty() ? c.preset : !c.study.empty() ? c.study : what;
  const std::string where = absl::StrCat(what, " (", c.name, ")");
  if (c.study.empty() && c.controllers.empty()) return Bad(file, node, where + ": no controllers");
  if (!c.study.empty() && (!c.controllers.empty() || !c.preset.empty() ||
                            (c.scenario.IsDefined() && !c.scenario.IsNull()))) {
    return Bad(file, node, where + ": a study case takes study and set only (the study file "
                                   "names its base, its variants and its points)");
  }
  if (c.expect.empty()) return Bad(file, node, where + ": no expect");
  if (!c.study.empty()) {
    c.study = (std::filesystem::path(file).parent_path() / c.study).lexically_normal().string();
  }
  if (absl::Status s = CheckReferences(file, node, where, c); !s.ok()) return s;
  return c;
}

}  // namespace

absl::StatusOr<Expectation> ParseExpectation(const std::string& text) {
  Expectation e;
  e.text = std::string(absl::StripAsciiWhitespace(text));
  // Labelled variants' references first: their '=' is no comparison.
  const std::string spelled = WithSpelledLabels(e.text);
  std::size_t at = std::string::npos;
  for (std::size_t i = 0; i < spelled.size() && at == std::string::npos; ++i) {
    const char c = spelled[i];
    if (c == '<' || c == '>' || c == '=' || c == '!') at = i;
  }
  if (at == std::string::npos) {
    return absl::InvalidArgumentError(absl::StrCat(
        "expectation '", e.text, "': no comparison (expected one of <, <=, >, >=, ==, !=)"));
  }
  const bool two = at + 1 < spelled.size() && spelled[at + 1] == '=';
  e.op = spelled.substr(at, two ? 2 : 1);
  if (e.op == "=" || e.op == "!") {
    return absl::InvalidArgumentError(
        absl::StrCat("expectation '", e.text, "': '", e.op, "' is not a comparison"));
  }
  auto lhs = ParseOperand(absl::string_view(spelled).substr(0, at), e.text);
  if (!lhs.ok()) return lhs.status();
  auto rhs = ParseOperand(absl::string_view(spelled).substr(at + e.op.size()), e.text);
  if (!rhs.ok()) return rhs.status();
  e.lhs = *lhs;
  e.rhs = *rhs;
  return e;
}

absl::StatusOr<Suite> LoadSuite(const std::string& path) {
  auto root = LoadYamlFile(path);
  if (!root.ok()) return root.status();
  try {
    if (!root->IsMap()) return Bad(path, *root, "expected a mapping with 'cases'");
    Suite suite;
    for (const auto& entry : *root) {
      const std::string key = entry.first.as<std::string>();
      if (key == "name") {
        suite.name = entry.second.as<std::string>();
      } else if (key == "description") {
      } else if (key == "tolerance") {
        if (!entry.second.IsMap()) {
          return Bad(path, entry.second,
                     "tolerance: expected a map of metric: tolerance ({rms_e: 2%, "
                     "settling_time: 0.05})");
        }
        for (const auto& kv : entry.second) {
          const std::string metric = kv.first.as<std::string>();
          if (!IsKnownMetric(metric)) {
            return Bad(path, kv.first, absl::StrCat("tolerance: unknown metric '", metric,
                                                    "' (known: ", absl::StrJoin(KnownMetrics(), ", "),
                                                    ")"));
          }
          auto tolerance = ParseMetricTolerance(kv.second.as<std::string>(),
                                                absl::StrCat("tolerance.", metric));
          if (!tolerance.ok()) return Bad(path, kv.second, std::string(tolerance.status().message()));
          suite.tolerances[metric] = *tolerance;
        }
      } else if (key == "cases") {
        if (!entry.second.IsSequence()) return Bad(path, entry.second, "cases: expected a list");
        for (std::size_t i = 0; i < entry.second.size(); ++i) {
          auto c = LoadCase(path, entry.second[i], i);
          if (!c.ok()) return c.status();
          suite.cases.push_back(std::move(*c));
        }
      } else {
        return Bad(path, entry.first,
                   absl::StrCat("unknown key '", key,
                                "' (known: name, description, tolerance, cases)"));
      }
    }
    if (suite.cases.empty()) return Bad(path, *root, "no cases");
    if (suite.name.empty()) suite.name = "suite";
    return suite;
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ":", e.mark.line + 1, ":", e.mark.column + 1, ": ", e.msg));
  }
}

namespace {

bool HasWildcard(const Expectation& e) {
  for (const Operand* o : {&e.lhs, &e.rhs}) {
    for (const std::string& ref : o->refs) {
      if (SplitRef(ref).first == "*") return true;
    }
  }
  return false;
}

// Evaluates `e` with "*" as `label`, each reference's value from `lookup`.
CheckResult Check(const Expectation& e, const std::string& label,
                  const std::function<absl::StatusOr<double>(const std::string&)>& lookup,
                  std::set<std::string>* labels_read) {
  CheckResult r;
  const std::string lhs = Resolved(e.lhs, label), rhs = Resolved(e.rhs, label);
  r.text = Shown(absl::StrCat(lhs, " ", e.op, " ", rhs));
  std::map<std::string, double> values;
  std::vector<std::string> parts;
  for (const Operand* o : {&e.lhs, &e.rhs}) {
    for (std::string ref : o->refs) {
      if (SplitRef(ref).first == "*") {
        ref = absl::StrCat(SpelledLabel(label), ".", SplitRef(ref).second);
      }
      labels_read->insert(SplitRef(ref).first);
      if (values.contains(ref)) continue;
      const absl::StatusOr<double> v = lookup(ref);
      if (!v.ok()) {
        r.passed = false;
        r.measured = std::string(v.status().message());
        return r;
      }
      values[ref] = *v;
      parts.push_back(absl::StrFormat("%s = %.6g", Shown(ref), *v));
    }
  }
  SideParser a(lhs), b(rhs);
  const auto x = a.Eval(values), y = b.Eval(values);
  if (!x.ok() || !y.ok()) {
    r.passed = false;
    r.measured = std::string((x.ok() ? y : x).status().message());
    return r;
  }
  r.passed = Compare(*x, e.op, *y);
  // The sides' values too when they are arithmetic (not a number, not one reference).
  for (const auto& [text, value, o] : {std::tuple(lhs, *x, &e.lhs), std::tuple(rhs, *y, &e.rhs)}) {
    if (!o->refs.empty() && !values.contains(text)) {
      parts.push_back(absl::StrFormat("%s = %.6g", Shown(text), value));
    }
  }
  r.measured = absl::StrJoin(parts, ", ");
  return r;
}

}  // namespace

std::vector<CheckResult> Evaluate(const Expectation& expectation,
                                  const std::vector<RunRecord>& runs) {
  std::vector<std::string> labels;
  if (HasWildcard(expectation)) {
    for (const RunRecord& r : runs) labels.push_back(r.label);
  } else {
    labels.push_back("");
  }
  std::vector<CheckResult> results;
  for (const std::string& label : labels) {
    std::set<std::string> read;
    CheckResult r =
        Check(expectation, label, [&](const std::string& ref) { return Lookup(ref, runs); }, &read);
    if (!r.passed) {
      const std::string notes = EndNotes(read, runs);
      if (!notes.empty()) absl::StrAppend(&r.measured, r.measured.empty() ? "" : "; ", notes);
    }
    results.push_back(std::move(r));
  }
  return results;
}

std::vector<CheckResult> EvaluateStudy(const Expectation& expectation, const StudyStats& stats) {
  std::vector<std::string> labels;
  if (HasWildcard(expectation)) {
    for (const auto& [label, unused] : stats) labels.push_back(label);
  } else {
    labels.push_back("");
  }
  const auto lookup = [&](const std::string& ref) -> absl::StatusOr<double> {
    const auto [label, stat] = SplitRef(ref);
    const auto variant = stats.find(label);
    if (variant == stats.end()) {
      std::vector<std::string> known;
      for (const auto& [l, unused] : stats) known.push_back(l);
      return absl::NotFoundError(absl::StrCat("no variant labelled '", label, "' (variants: ",
                                              absl::StrJoin(known, ", "), ")"));
    }
    const auto it = variant->second.find(stat);
    if (it == variant->second.end() || !std::isfinite(it->second)) {
      return absl::NotFoundError(absl::StrCat(ref, " is undefined (no completed run defines it)"));
    }
    return it->second;
  };
  std::vector<CheckResult> results;
  for (const std::string& label : labels) {
    std::set<std::string> read;
    results.push_back(Check(expectation, label, lookup, &read));
  }
  return results;
}

const std::vector<std::string>& RunFieldNames() {
  static const std::vector<std::string> names = {"completed", "diverged", "end_time",
                                                 "steps",     "samples",  "wall_time_s"};
  return names;
}

bool IsStudyStatName(const std::string& name) {
  for (const char* s : {"failure_rate", "completed", "diverged", "runs"}) {
    if (name == s) return true;
  }
  for (const char* suffix : {"_mean", "_std", "_median", "_p5", "_p95", "_min", "_max"}) {
    if (absl::EndsWith(name, suffix) &&
        IsKnownMetric(name.substr(0, name.size() - std::strlen(suffix)))) {
      return true;
    }
  }
  return false;
}

std::optional<Tolerance> ReadTolerance(const std::string& text) {
  std::string t(absl::StripAsciiWhitespace(text));
  const bool percent = absl::EndsWith(t, "%");
  if (percent) t.pop_back();
  double v = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || end != t.data() + t.size() || !std::isfinite(v) || v < 0) {
    return std::nullopt;
  }
  return percent ? Tolerance{v / 100.0, true} : Tolerance{v, false};
}

absl::StatusOr<double> ParseTolerance(const std::string& text) {
  const std::optional<Tolerance> tolerance = ReadTolerance(text);
  if (!tolerance) {
    return absl::InvalidArgumentError(
        absl::StrCat("--tolerance: expected a number >= 0 or a percentage (5%), got '", text, "'"));
  }
  return tolerance->value;
}

double Tolerance::Bound(double baseline) const {
  return baseline + (relative ? value * std::abs(baseline) : value);
}

const Tolerance& Tolerances::For(const std::string& metric) const {
  const auto it = per_metric.find(metric);
  return it == per_metric.end() ? fallback : it->second;
}

absl::StatusOr<Tolerance> ParseMetricTolerance(const std::string& text, const std::string& what) {
  std::optional<Tolerance> tolerance = ReadTolerance(text);
  if (!tolerance) {
    return absl::InvalidArgumentError(absl::StrCat(
        what, ": expected a percentage (2%, relative) or a number >= 0 (absolute, in the "
        "metric's unit), got '", text, "'"));
  }
  return *tolerance;
}

std::vector<CheckResult> CompareWithBaseline(const std::vector<RunRecord>& runs,
                                             const std::map<std::string, RunRecord>& baseline,
                                             double tolerance) {
  return CompareWithBaseline(runs, baseline, Tolerances{{tolerance, true}, {}});
}

std::vector<CheckResult> CompareWithBaseline(const std::vector<RunRecord>& runs,
                                             const std::map<std::string, RunRecord>& baseline,
                                             const Tolerances& tolerances) {
  std::vector<CheckResult> results;
  for (const RunRecord& run : runs) {
    const auto base = baseline.find(run.label);
    if (base == baseline.end()) continue;
    CheckResult r;
    r.text = tolerances.per_metric.empty()
                 ? absl::StrFormat("%s within %g%% of the baseline", run.label,
                                   100 * tolerances.fallback.value)
                 : absl::StrFormat("%s within its tolerances of the baseline", run.label);
    std::vector<std::string> regressed, kept;
    const v1::RunSummary& now = run.summary;
    const v1::RunSummary& then = base->second.summary;
    if (then.reason() == v1::END_REASON_COMPLETED && now.reason() != v1::END_REASON_COMPLETED) {
      regressed.push_back(absl::StrFormat("%s now (completed in the baseline)%s",
                                          EndReasonName(now.reason()),
                                          now.detail().empty() ? "" : ": " + now.detail()));
    }
    for (const auto& [metric, old_value] : then.metrics()) {
      // The direction as the run's header defines it (the baseline's file has no header).
      if (!LowerIsBetter({run}, metric) || !std::isfinite(old_value)) continue;
      const auto it = now.metrics().find(metric);
      if (it == now.metrics().end()) continue;  // an undefined metric is the end reason's story
      const Tolerance& tolerance = tolerances.For(metric);
      const double bound = tolerance.Bound(old_value);
      const std::string line = absl::StrFormat(
          "%s.%s = %.6g (baseline %.6g, bound %.6g%s)", run.label, metric, it->second, old_value,
          bound,
          tolerance.relative && old_value == 0
              ? absl::StrCat(": a relative tolerance allows no rise over 0; give ", metric,
                             " an absolute one in the suite's tolerance map")
              : "");
      (it->second <= bound ? kept : regressed).push_back(line);
    }
    r.passed = regressed.empty();
    r.measured = r.passed ? absl::StrCat(kept.size(), " metrics within bounds")
                          : absl::StrJoin(regressed, "; ");
    results.push_back(std::move(r));
  }
  return results;
}

std::string JUnitXml(const std::string& suite_name, const std::vector<CaseResult>& cases) {
  int tests = 0, failures = 0, errors = 0;
  double time = 0;
  for (const CaseResult& c : cases) {
    time += c.time_s;
    if (!c.error.ok()) {
      ++tests;
      ++errors;
      continue;
    }
    for (const CheckResult& r : c.checks) {
      ++tests;
      failures += r.passed ? 0 : 1;
    }
  }
  std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  absl::StrAppendFormat(&x,
                        "<testsuites name=\"%s\" tests=\"%d\" failures=\"%d\" errors=\"%d\" "
                        "time=\"%.3f\">\n",
                        XmlEscape(suite_name), tests, failures, errors, time);
  for (const CaseResult& c : cases) {
    const int n = c.error.ok() ? static_cast<int>(c.checks.size()) : 1;
    int f = 0;
    for (const CheckResult& r : c.checks) f += r.passed ? 0 : 1;
    absl::StrAppendFormat(&x,
                          "  <testsuite name=\"%s\" tests=\"%d\" failures=\"%d\" errors=\"%d\" "
                          "time=\"%.3f\">\n",
                          XmlEscape(c.name), n, c.error.ok() ? f : 0, c.error.ok() ? 0 : 1,
                          c.time_s);
    const std::string classname = XmlEscape(absl::StrCat(suite_name, ".", c.name));
    if (!c.error.ok()) {
      absl::StrAppendFormat(&x,
                            "    <testcase classname=\"%s\" name=\"run\" time=\"%.3f\">\n"
                            "      <error message=\"%s\"/>\n    </testcase>\n",
                            classname, c.time_s, XmlEscape(std::string(c.error.message())));
    }
    for (const CheckResult& r : c.checks) {
      absl::StrAppendFormat(&x, "    <testcase classname=\"%s\" name=\"%s\" time=\"0\">\n",
                            classname, XmlEscape(r.text));
      if (!r.passed) {
        absl::StrAppendFormat(&x, "      <failure message=\"%s\"/>\n", XmlEscape(r.measured));
      } else {
        absl::StrAppendFormat(&x, "      <system-out>%s</system-out>\n", XmlEscape(r.measured));
      }
      x += "    </testcase>\n";
    }
    x += "  </testsuite>\n";
  }
  x += "</testsuites>\n";
  return x;
}

}  // namespace armbench::client
