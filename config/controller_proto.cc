#include "config/controller_proto.h"

#include <algorithm>
#include <cctype>
#include <set>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "base/check.h"
#include "scenarios/presets.h"

namespace armbench::config {
namespace {

namespace pb = google::protobuf;
using controllers::ControllerRow;
using controllers::ParamField;
using controllers::ParamType;
using controllers::ParamValue;

const pb::OneofDescriptor* ParamsOneof() {
  return v1::Controller::descriptor()->FindOneofByName("params");
}

// The oneof field of a row (null when the proto has none of that name).
const pb::FieldDescriptor* LawField(const ControllerRow& row) {
  const pb::FieldDescriptor* f = v1::Controller::descriptor()->FindFieldByName(row.name);
  return f != nullptr && f->containing_oneof() == ParamsOneof() ? f : nullptr;
}

std::vector<std::string> PathParts(const std::string& path) {
  return absl::StrSplit(path, '.');
}

// "NUSSBAUM_KIND_" from NUSSBAUM_KIND_UNSPECIFIED (the value numbered 0).
std::string EnumPrefix(const pb::EnumDescriptor* e) {
  const std::string& zero = e->FindValueByNumber(0)->name();
  constexpr std::string_view kUnspecified = "UNSPECIFIED";
  return zero.substr(0, zero.size() - kUnspecified.size());
}

// Proto enum values are the library names, upper case, after the enum's prefix.
std::string LibraryName(const pb::EnumValueDescriptor* v) {
  std::string name = v->name().substr(EnumPrefix(v->type()).size());
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return name;
}
const pb::EnumValueDescriptor* ProtoValue(const pb::EnumDescriptor* e, const std::string& name) {
  std::string upper = EnumPrefix(e);
  for (char c : name) upper.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  return e->FindValueByName(upper);
}

// The proto type a schema field must have.
bool TypeMatches(const ParamField& field, const pb::FieldDescriptor* f) {
  switch (field.type) {
    case ParamType::kDouble: return !f->is_repeated() && f->type() == pb::FieldDescriptor::TYPE_DOUBLE;
    case ParamType::kBool: return !f->is_repeated() && f->type() == pb::FieldDescriptor::TYPE_BOOL;
    case ParamType::kChoice: return !f->is_repeated() && f->type() == pb::FieldDescriptor::TYPE_ENUM;
    case ParamType::kExpressionList:
      return f->is_repeated() && f->type() == pb::FieldDescriptor::TYPE_STRING;
  }
  return false;
}

bool Present(const pb::Message& m, const pb::FieldDescriptor* f) {
  return f->is_repeated() ? m.GetReflection()->FieldSize(m, f) > 0
                          : m.GetReflection()->HasField(m, f);
}

// Every leaf of `d`, as dotted paths under `prefix`.
void Leaves(const pb::Descriptor* d, const std::string& prefix, std::vector<std::string>* out) {
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    const std::string path = prefix.empty() ? f->name() : absl::StrCat(prefix, ".", f->name());
    if (f->type() == pb::FieldDescriptor::TYPE_MESSAGE && !f->is_repeated()) {
      Leaves(f->message_type(), path, out);
    } else {
      out->push_back(path);
    }
  }
}

// The leaf field at `path` under the message type `d`, or null.
const pb::FieldDescriptor* FindLeaf(const pb::Descriptor* d, const std::string& path) {
  const pb::FieldDescriptor* f = nullptr;
  for (const std::string& part : PathParts(path)) {
    if (d == nullptr) return nullptr;
    f = d->FindFieldByName(part);
    if (f == nullptr) return nullptr;
    d = f->type() == pb::FieldDescriptor::TYPE_MESSAGE ? f->message_type() : nullptr;
  }
  return f;
}

// "nussbaum.a" → path.Field("nussbaum").Field("a").
base::FieldPath Under(const base::FieldPath& path, const std::string& dotted) {
  base::FieldPath out = path;
  for (const std::string& part : PathParts(dotted)) out = out.Field(part);
  return out;
}

std::string ValueText(const ParamValue& v) {
  if (const double* d = std::get_if<double>(&v)) return absl::StrCat(*d);
  if (const bool* b = std::get_if<bool>(&v)) return *b ? "true" : "false";
  if (const std::string* s = std::get_if<std::string>(&v)) return *s;
  return absl::StrJoin(std::get<std::vector<std::string>>(v), ", ");
}

// Whether `field` means something under `params` (always, unless its condition's choice field
// holds another value, which goes to `choice`).
bool Applies(const ControllerRow& row, const ParamField& field, const controllers::Params& params,
             std::string* choice) {
  if (!field.applies_when) return true;
  const ParamField::Condition& when = *field.applies_when;
  const auto it = std::find_if(row.params.begin(), row.params.end(),
                               [&](const ParamField& f) { return f.path == when.choice; });
  if (it == row.params.end()) return true;  // CheckControllerSchemas() reports it
  *choice = ValueText(it->get(params));
  return std::find(when.values.begin(), when.values.end(), *choice) != when.values.end();
}

v1::ParamType ProtoType(ParamType type) {
  switch (type) {
    case ParamType::kDouble: return v1::PARAM_TYPE_DOUBLE;
    case ParamType::kBool: return v1::PARAM_TYPE_BOOL;
    case ParamType::kChoice: return v1::PARAM_TYPE_ENUM;
    case ParamType::kExpressionList: return v1::PARAM_TYPE_EXPRESSION_LIST;
  }
  return v1::PARAM_TYPE_UNSPECIFIED;
}

}  // namespace

absl::Status CheckExpressionSize(const base::FieldPath& path, const std::string& text) {
  if (text.size() <= kMaxExpressionBytes) return absl::OkStatus();
  return absl::ResourceExhaustedError(absl::StrCat(path.str(), ": must be <= ",
                                                   kMaxExpressionBytes,
                                                   " bytes (server limit), got ", text.size()));
}

absl::Status CheckControllerSchemas() {
  const base::FieldPath root = base::FieldPath().Field("controller");
  std::set<std::string> rows;
  for (const ControllerRow& row : controllers::Controllers()) {
    const base::FieldPath law = root.Field(row.name);
    rows.insert(row.name);
    const pb::FieldDescriptor* field = LawField(row);
    if (field == nullptr) return base::Check::Invalid(law, "no such field of the params oneof");
    const pb::Descriptor* message = field->message_type();
    std::set<std::string> bound;
    for (const ParamField& p : row.params) {
      const base::FieldPath at = Under(law, p.path);
      const pb::FieldDescriptor* leaf = FindLeaf(message, p.path);
      if (leaf == nullptr) return base::Check::Invalid(at, "no such proto field");
      if (!TypeMatches(p, leaf)) return base::Check::Invalid(at, "proto field of another type");
      if (!bound.insert(p.path).second) return base::Check::Invalid(at, "bound twice");
      if (p.applies_when) {
        const auto choice = std::find_if(row.params.begin(), row.params.end(), [&](const auto& f) {
          return f.path == p.applies_when->choice && f.type == ParamType::kChoice;
        });
        if (choice == row.params.end()) {
          return base::Check::Invalid(at, absl::StrCat("condition on ", p.applies_when->choice,
                                                       ", which is not a choice field"));
        }
        for (const std::string& v : p.applies_when->values) {
          if (std::find(choice->choices.begin(), choice->choices.end(), v) ==
              choice->choices.end()) {
            return base::Check::Invalid(at, absl::StrCat("condition value ", v, " is not a choice"));
          }
        }
      }
      if (p.type == ParamType::kChoice) {
        std::vector<std::string> proto_choices;
        for (int i = 0; i < leaf->enum_type()->value_count(); ++i) {
          if (leaf->enum_type()->value(i)->number() != 0) {
            proto_choices.push_back(LibraryName(leaf->enum_type()->value(i)));
          }
        }
        if (proto_choices != p.choices) {
          return base::Check::Invalid(
              at, absl::StrCat("choices differ: library ", absl::StrJoin(p.choices, ", "),
                               ", proto ", absl::StrJoin(proto_choices, ", ")));
        }
      }
    }
    std::vector<std::string> leaves;
    Leaves(message, "", &leaves);
    for (const std::string& leaf : leaves) {
      if (!bound.contains(leaf)) {
        return base::Check::Invalid(Under(law, leaf), "proto field without a registry field");
      }
    }
  }
  const pb::OneofDescriptor* oneof = ParamsOneof();
  for (int i = 0; i < oneof->field_count(); ++i) {
    if (!rows.contains(oneof->field(i)->name())) {
      return base::Check::Invalid(root.Field(oneof->field(i)->name()),
                                  "oneof field without a registry row");
    }
  }
  return absl::OkStatus();
}

absl::Status ApplyParams(const ControllerRow& row, const pb::Message& params,
                         const base::FieldPath& path, controllers::Params& out) {
  std::vector<const ParamField*> applied;
  for (const ParamField& p : row.params) {
    // Walk to the leaf through present messages only: an unset field keeps `out`'s value.
    const pb::Message* m = &params;
    const pb::FieldDescriptor* f = nullptr;
    const std::vector<std::string> parts = PathParts(p.path);
    for (std::size_t i = 0; i < parts.size() && m != nullptr; ++i) {
      f = m->GetDescriptor()->FindFieldByName(parts[i]);
      if (f == nullptr || !Present(*m, f)) {
        m = nullptr;
      } else if (i + 1 < parts.size()) {
        m = &m->GetReflection()->GetMessage(*m, f);
      }
    }
    if (m == nullptr || f == nullptr) continue;
    const base::FieldPath at = Under(path, p.path);
    const pb::Reflection* r = m->GetReflection();
    ParamValue value;
    switch (p.type) {
      case ParamType::kDouble: value = r->GetDouble(*m, f); break;
      case ParamType::kBool: value = r->GetBool(*m, f); break;
      case ParamType::kChoice: {
        const int number = r->GetEnumValue(*m, f);
        const pb::EnumValueDescriptor* v = f->enum_type()->FindValueByNumber(number);
        if (v == nullptr) return base::Check::Invalid(at, absl::StrCat("unknown value ", number));
        value = LibraryName(v);
        break;
      }
      case ParamType::kExpressionList: {
        std::vector<std::string> list;
        for (int i = 0; i < r->FieldSize(*m, f); ++i) {
          std::string text = r->GetRepeatedString(*m, f, i);
          if (absl::Status st = CheckExpressionSize(at.Index(static_cast<std::size_t>(i)), text);
              !st.ok()) {
            return st;
          }
          list.push_back(std::move(text));
        }
        value = std::move(list);
        break;
      }
    }
    if (absl::Status st = p.set(out, value, at); !st.ok()) return st;
    applied.push_back(&p);
  }
  // Only once every field is in: the condition reads the resolved choice (the request's, or the
  // preset's when the request leaves it).
  for (const ParamField* p : applied) {
    std::string choice;
    if (Applies(row, *p, out, &choice)) continue;
    const ParamField::Condition& when = *p->applies_when;
    return base::Check::Invalid(
        Under(path, p->path), absl::StrCat("applies only when ", when.choice, " is ",
                                           absl::StrJoin(when.values, " or "), ", got ", choice));
  }
  return absl::OkStatus();
}

v1::Controller ControllerToProto(const controllers::ControllerConfig& config) {
  v1::Controller out;
  auto row = controllers::FindController(config.name);
  if (!row.ok()) return out;
  const pb::FieldDescriptor* law = LawField(**row);
  if (law == nullptr) return out;  // CheckControllerSchemas() reports it
  pb::Message* params = out.GetReflection()->MutableMessage(&out, law);
  for (const ParamField& p : (*row)->params) {
    // A field that does not apply is not part of what runs: exporting it would make the export
    // a request that ApplyParams refuses.
    if (std::string choice; !Applies(**row, p, config.params, &choice)) continue;
    pb::Message* m = params;
    const pb::FieldDescriptor* f = nullptr;
    const std::vector<std::string> parts = PathParts(p.path);
    for (std::size_t i = 0; i < parts.size() && m != nullptr; ++i) {
      f = m->GetDescriptor()->FindFieldByName(parts[i]);
      if (f == nullptr) m = nullptr;
      else if (i + 1 < parts.size()) m = m->GetReflection()->MutableMessage(m, f);
    }
    if (m == nullptr || f == nullptr || !TypeMatches(p, f)) continue;  // as above
    const pb::Reflection* r = m->GetReflection();
    const ParamValue value = p.get(config.params);
    switch (p.type) {
      case ParamType::kDouble: r->SetDouble(m, f, std::get<double>(value)); break;
      case ParamType::kBool: r->SetBool(m, f, std::get<bool>(value)); break;
      case ParamType::kChoice:
        if (const auto* v = ProtoValue(f->enum_type(), std::get<std::string>(value))) {
          r->SetEnum(m, f, v);
        }
        break;
      case ParamType::kExpressionList:
        for (const std::string& x : std::get<std::vector<std::string>>(value)) {
          r->AddString(m, f, x);
        }
        break;
    }
  }
  return out;
}

v1::ListControllersResponse DescribeControllers(std::string_view preset) {
  v1::ListControllersResponse out;
  for (const ControllerRow& row : controllers::Controllers()) {
    v1::ControllerInfo* info = out.add_controllers();
    info->set_name(row.name);
    info->set_description(row.doc);
    const controllers::Params& tuning = scenarios::Tuning(row, preset);
    for (const ParamField& p : row.params) {
      v1::ParamInfo* param = info->add_params();
      param->set_name(p.path);
      param->set_type(ProtoType(p.type));
      param->set_default_value(ValueText(p.get(tuning)));
      param->set_bounds(p.BoundText());
      param->set_unit(p.unit);
      param->set_doc(p.doc);
      for (const std::string& c : p.choices) param->add_choices(c);
    }
  }
  return out;
}

}  // namespace armbench::config
