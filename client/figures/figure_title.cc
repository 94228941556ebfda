#include "client/figures/figure_title.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace armbench::client {
namespace {

namespace pb = google::protobuf;

// An enum value as a scenario file writes it: its name without the enum's common prefix,
// lower case (POLARITY_NEGATIVE: "negative").
std::string EnumText(const pb::EnumValueDescriptor* value) {
  const pb::EnumDescriptor* type = value->type();
  std::string prefix = type->value(0)->name();
  for (int i = 1; i < type->value_count(); ++i) {
    const std::string& name = type->value(i)->name();
    std::size_t n = 0;
    while (n < prefix.size() && n < name.size() && prefix[n] == name[n]) ++n;
    prefix.resize(n);
  }
  const std::size_t cut = prefix.rfind('_');
  prefix = cut == std::string::npos ? "" : prefix.substr(0, cut + 1);
  return absl::AsciiStrToLower(value->name().substr(std::min(prefix.size(), value->name().size())));
}

// A scalar field's value (element `index` of a repeated one, -1 for a singular one).
std::string ScalarText(const pb::Message& message, const pb::FieldDescriptor* field, int index) {
  const pb::Reflection* r = message.GetReflection();
  const bool rep = index >= 0;
  switch (field->cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_INT32:
      return absl::StrCat(rep ? r->GetRepeatedInt32(message, field, index)
                              : r->GetInt32(message, field));
    case pb::FieldDescriptor::CPPTYPE_INT64:
      return absl::StrCat(rep ? r->GetRepeatedInt64(message, field, index)
                              : r->GetInt64(message, field));
    case pb::FieldDescriptor::CPPTYPE_UINT32:
      return absl::StrCat(rep ? r->GetRepeatedUInt32(message, field, index)
                              : r->GetUInt32(message, field));
    case pb::FieldDescriptor::CPPTYPE_UINT64:
      return absl::StrCat(rep ? r->GetRepeatedUInt64(message, field, index)
                              : r->GetUInt64(message, field));
    case pb::FieldDescriptor::CPPTYPE_DOUBLE:
      return absl::StrCat(rep ? r->GetRepeatedDouble(message, field, index)
                              : r->GetDouble(message, field));
    case pb::FieldDescriptor::CPPTYPE_FLOAT:
      return absl::StrCat(rep ? r->GetRepeatedFloat(message, field, index)
                              : r->GetFloat(message, field));
    case pb::FieldDescriptor::CPPTYPE_BOOL:
      return (rep ? r->GetRepeatedBool(message, field, index) : r->GetBool(message, field))
                 ? "true"
                 : "false";
    case pb::FieldDescriptor::CPPTYPE_ENUM:
      return EnumText(rep ? r->GetRepeatedEnum(message, field, index) : r->GetEnum(message, field));
    case pb::FieldDescriptor::CPPTYPE_STRING: {
      const std::string text =
          rep ? r->GetRepeatedString(message, field, index) : r->GetString(message, field);
      return text.size() > 40 ? absl::StrCat("'", text.substr(0, 37), "...'")
                              : absl::StrCat("'", text, "'");
    }
    case pb::FieldDescriptor::CPPTYPE_MESSAGE:
      break;
  }
  return "?";
}

// Every field of `run` that differs from `base`, as PATH=VALUE in --set's syntax
// ("faults.polarity=negative", "faults.saturation_limits=[50,50,50]"), in field order.
void Differences(const pb::Message& base, const pb::Message& run, const std::string& prefix,
                 const std::vector<std::string>& skip, std::vector<std::string>& out) {
  const pb::Descriptor* d = run.GetDescriptor();
  const pb::Reflection* rb = base.GetReflection();
  const pb::Reflection* rr = run.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    const std::string path = absl::StrCat(prefix, f->name());
    if (std::find(skip.begin(), skip.end(), path) != skip.end()) continue;
    // The clear_* flags say how a request edits its preset's lists, not what was run: the lists
    // themselves are compared.
    if (absl::StartsWith(f->name(), "clear_")) continue;
    if (f->is_map()) {  // params, bindings: by key ("params.t_fault=7")
      const auto entries = [&](const pb::Message& m, const pb::Reflection* r) {
        std::map<std::string, std::string> out;
        for (int j = 0, n = r->FieldSize(m, f); j < n; ++j) {
          const pb::Message& entry = r->GetRepeatedMessage(m, f, j);
          const pb::Descriptor* e = entry.GetDescriptor();
          out[ScalarText(entry, e->map_key(), -1)] = ScalarText(entry, e->map_value(), -1);
        }
        return out;
      };
      const std::map<std::string, std::string> eb = entries(base, rb), er = entries(run, rr);
      // A text key is quoted by ScalarText: its bare name goes in the path.
      const auto bare = [](const std::string& key) {
        return key.size() > 1 && key.front() == '\'' ? key.substr(1, key.size() - 2) : key;
      };
      for (const auto& [key, value] : er) {
        const auto at = eb.find(key);
        if (at == eb.end() || at->second != value) {
          out.push_back(absl::StrCat(path, ".", bare(key), "=", value));
        }
      }
      for (const auto& [key, value] : eb) {
        if (!er.contains(key)) out.push_back(absl::StrCat(path, ".", bare(key), "=unset"));
      }
      continue;
    }
    if (f->is_repeated()) {
      const int nb = rb->FieldSize(base, f), nr = rr->FieldSize(run, f);
      if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
        if (nb == nr) {
          for (int j = 0; j < nr; ++j) {
            Differences(rb->GetRepeatedMessage(base, f, j), rr->GetRepeatedMessage(run, f, j),
                        absl::StrCat(path, ".", j, "."), skip, out);
          }
        } else {
          out.push_back(nr == 0
                            ? absl::StrCat(path, "=[]")
                            : absl::StrCat(path, "=(", nr, " entries; the preset has ", nb, ")"));
        }
        continue;
      }
      std::vector<std::string> vb, vr;
      for (int j = 0; j < nb; ++j) vb.push_back(ScalarText(base, f, j));
      for (int j = 0; j < nr; ++j) vr.push_back(ScalarText(run, f, j));
      if (vb != vr) out.push_back(absl::StrCat(path, "=[", absl::StrJoin(vr, ","), "]"));
      continue;
    }
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      if (!rb->HasField(base, f) && !rr->HasField(run, f)) continue;
      if (rb->HasField(base, f) != rr->HasField(run, f) && f->containing_oneof() != nullptr) {
        // Another kind of the oneof (another plant, another reference): the kind is what differs.
        if (rr->HasField(run, f)) out.push_back(absl::StrCat(path, "=(set)"));
        continue;
      }
      Differences(rb->GetMessage(base, f), rr->GetMessage(run, f), absl::StrCat(path, "."), skip,
                  out);
      continue;
    }
    const bool has_b = !f->has_presence() || rb->HasField(base, f);
    const bool has_r = !f->has_presence() || rr->HasField(run, f);
    const std::string tb = ScalarText(base, f, -1), tr = ScalarText(run, f, -1);
    if (has_b != has_r || tb != tr) out.push_back(absl::StrCat(path, "=", has_r ? tr : "unset"));
  }
}

// The preset's tuning of the run's controller kind; null when it has none.
const v1::Controller* PresetTuning(const v1::Preset& preset, const v1::Controller& controller) {
  for (const v1::Controller& c : preset.controllers()) {
    if (ControllerName(c) == ControllerName(controller)) return &c;
  }
  return nullptr;
}

// The controller parameters of `run` that differ from the preset's tuning of its kind.
std::vector<std::string> ControllerDifferences(const v1::Preset* preset, const RunRecord& run) {
  std::vector<std::string> out;
  const v1::Controller& controller = run.header.scenario().controller();
  const v1::Controller* tuning = preset ? PresetTuning(*preset, controller) : nullptr;
  if (tuning != nullptr) Differences(*tuning, controller, "controller.", {}, out);
  return out;
}

// A controller parameter every run of that kind has (a --set, the file's): in the title, not in
// the runs' legend entries.
std::vector<std::string> CommonToEachKind(const std::vector<RunRecord>& runs,
                                          const std::vector<std::vector<std::string>>& per_run) {
  std::map<std::string, std::vector<std::vector<std::string>>> by_kind;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    by_kind[ControllerName(runs[k].header.scenario().controller())].push_back(per_run[k]);
  }
  std::vector<std::string> common;
  for (const auto& [kind, lists] : by_kind) {
    for (const std::string& d : lists.front()) {
      if (std::all_of(lists.begin(), lists.end(), [&](const std::vector<std::string>& l) {
            return std::find(l.begin(), l.end(), d) != l.end();
          })) {
        common.push_back(d);
      }
    }
  }
  return common;
}

// A run's own controller parameters (not `common`) that its label does not say.
std::string LabelNote(const RunRecord& run, const std::vector<std::string>& differences,
                      const std::vector<std::string>& common) {
  std::vector<std::string> own;
  for (const std::string& d : differences) {
    if (std::find(common.begin(), common.end(), d) != common.end()) continue;
    // "controller.proposed.k=50" is said by the label "proposed:k=50".
    const std::string leaf = d.substr(d.rfind('.', d.find('=')) + 1);
    if (!absl::StrContains(run.label, leaf)) own.push_back(leaf);
  }
  return absl::StrJoin(own, ", ");
}

}  // namespace

std::vector<std::string> FieldsSet(const pb::Message& message, const std::vector<std::string>& skip) {
  std::unique_ptr<pb::Message> defaults(message.New());
  std::vector<std::string> out;
  Differences(*defaults, message, "", skip, out);
  return out;
}

FigureCaption CaptionFigures(const v1::Preset* preset, const std::string& scenario_file,
                             const std::vector<RunRecord>& runs) {
  std::vector<std::string> parts;
  const std::string file = std::filesystem::path(scenario_file).filename().string();
  if (preset == nullptr) {
    parts.push_back(file.empty() ? "standalone scenario (no preset)"
                                 : absl::StrCat("standalone scenario ", file, " (no preset)"));
  } else {
    parts.push_back(file.empty() ? preset->name()
                                 : absl::StrCat(preset->name(), " (scenario file ", file, ")"));
    if (!runs.empty()) {
      // A bound field's value follows from the params, which the title names instead
      // ("params.t_fault=7", not the six segment times bound to it).
      std::vector<std::string> skip = {"preset", "description", "controller"};
      for (const auto& [path, expression] : runs.front().header.scenario().bindings()) {
        std::string dotted;
        for (char c : path) {
          if (c != ']') dotted += c == '[' ? '.' : c;
        }
        skip.push_back(dotted);
      }
      Differences(preset->scenario(), runs.front().header.scenario(), "", skip, parts);
    }
  }
  // A controller parameter every run of that kind has goes in the title; the others (variants)
  // in the runs' legend entries unless their labels say them.
  std::vector<std::vector<std::string>> per_run;
  for (const RunRecord& run : runs) per_run.push_back(ControllerDifferences(preset, run));
  const std::vector<std::string> common = CommonToEachKind(runs, per_run);
  parts.insert(parts.end(), common.begin(), common.end());
  FigureCaption caption;
  caption.title = absl::StrJoin(parts, ", ");
  for (std::size_t k = 0; k < runs.size(); ++k) {
    caption.label_notes.push_back(LabelNote(runs[k], per_run[k], common));
  }
  return caption;
}

}  // namespace armbench::client
