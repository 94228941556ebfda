#include "config/scenario_file.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string_view>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "config/request_parsing.h"

namespace armbench::config {
namespace {

namespace pb = google::protobuf;

std::string StatusText(const pb::util::Status& status) {
  const auto message = status.message();
  return std::string(message.data(), message.size());
}

// "where:line:col" for a node that came from a file; "where" otherwise.
std::string Locate(const std::string& where, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  // Nodes made in code (--set values) carry 0:0, indistinguishable from a file's first byte.
  if (mark.is_null() || mark.line < 0 || (mark.line == 0 && mark.column == 0)) return where;
  return absl::StrCat(where, ":", mark.line + 1, ":", mark.column + 1);
}

std::string TypeName(const pb::FieldDescriptor& field) {
  switch (field.cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_STRING: return "a string";
    case pb::FieldDescriptor::CPPTYPE_BOOL: return "true or false";
    case pb::FieldDescriptor::CPPTYPE_ENUM: return "an enum value";
    case pb::FieldDescriptor::CPPTYPE_MESSAGE: return "a mapping";
    case pb::FieldDescriptor::CPPTYPE_INT32:
    case pb::FieldDescriptor::CPPTYPE_INT64:
    case pb::FieldDescriptor::CPPTYPE_UINT32:
    case pb::FieldDescriptor::CPPTYPE_UINT64: return "an integer";
    default: return "a number";
  }
}

// The range of an integer field's type: its bounds as text, and as doubles to compare a value
// with (the upper one exclusive, max + 1 = 2^digits, which a double holds exactly).
struct IntegerRange {
  std::string min, max;
  double lower{0}, upper_exclusive{0};
};

template <typename T>
IntegerRange RangeOf() {
  using L = std::numeric_limits<T>;
  return {absl::StrCat(L::min()), absl::StrCat(L::max()), static_cast<double>(L::min()),
          std::ldexp(1.0, L::digits)};
}

IntegerRange RangeOf(const pb::FieldDescriptor& field) {
  switch (field.cpp_type()) {
    case pb::FieldDescriptor::CPPTYPE_INT32: return RangeOf<std::int32_t>();
    case pb::FieldDescriptor::CPPTYPE_UINT32: return RangeOf<std::uint32_t>();
    case pb::FieldDescriptor::CPPTYPE_UINT64: return RangeOf<std::uint64_t>();
    default: return RangeOf<std::int64_t>();
  }
}

// "POLARITY_" for an enum whose zero value is POLARITY_UNSPECIFIED; "" otherwise.
std::string EnumPrefix(const pb::EnumDescriptor& type) {
  const std::string zero = type.value_count() > 0 ? type.value(0)->name() : "";
  constexpr std::string_view kUnspecified = "UNSPECIFIED";
  if (zero.size() > kUnspecified.size() &&
      std::string_view(zero).substr(zero.size() - kUnspecified.size()) == kUnspecified) {
    return zero.substr(0, zero.size() - kUnspecified.size());
  }
  return "";
}

class Converter {
 public:
  explicit Converter(const std::string& where) : where_(where) {}

  absl::Status Message(const YAML::Node& node, const pb::Descriptor& type, const std::string& path,
                       pb::Struct* out) const {
    if (node.IsNull()) return absl::OkStatus();
    if (!node.IsMap()) {
      return Error(node, path, absl::StrCat("expected a mapping of ", type.name(), " fields, got ",
                                            YamlKind(node)));
    }
    std::map<std::string, std::string> spelled;  // field name -> the key that set it
    for (const auto& entry : node) {
      if (!entry.first.IsScalar()) {
        return Error(entry.first, path,
                     "expected a field name as key, got " + YamlKind(entry.first));
      }
      const std::string key = entry.first.Scalar();
      const std::string field_path = path.empty() ? key : absl::StrCat(path, ".", key);
      const pb::FieldDescriptor* field = type.FindFieldByName(key);
      for (int i = 0; field == nullptr && i < type.field_count(); ++i) {
        if (type.field(i)->json_name() == key) field = type.field(i);
      }
      if (field == nullptr) {
        std::vector<std::string> names;
        for (int i = 0; i < type.field_count(); ++i) names.push_back(type.field(i)->name());
        return Error(entry.first, field_path,
                     absl::StrCat("no such field in ", type.full_name(), " (fields: ",
                                  absl::StrJoin(names, ", "), ")"));
      }
      if (const auto it = spelled.find(field->name()); it != spelled.end()) {
        return Error(entry.first, field_path,
                     absl::StrCat("duplicate key: '", it->second, "' already sets ",
                                  field->name()));
      }
      spelled.emplace(field->name(), key);
      if (entry.second.IsNull()) continue;  // unset
      pb::Value value;
      if (auto status = Field(entry.second, *field, field_path, &value); !status.ok()) {
        return status;
      }
      (*out->mutable_fields())[field->name()] = std::move(value);
    }
    return absl::OkStatus();
  }

 private:
  absl::Status Error(const YAML::Node& node, const std::string& path,
                     const std::string& message) const {
    return absl::InvalidArgumentError(
        absl::StrCat(Locate(where_, node), ": ", path.empty() ? "" : path + ": ", message));
  }

  // A proto string holds UTF-8 (what a file or a --set flag gives is bytes).
  absl::Status Utf8(const YAML::Node& node, const std::string& path, std::string_view text) const {
    const std::optional<std::size_t> at = FirstInvalidUtf8(text);
    if (!at) return absl::OkStatus();
    return Error(node, path, absl::StrCat("must be valid UTF-8, byte ", *at, " of ", text.size(),
                                          " is not"));
  }

  absl::Status Field(const YAML::Node& node, const pb::FieldDescriptor& field,
                     const std::string& path, pb::Value* out) const {
    if (field.is_map()) {
      if (!node.IsMap()) return Error(node, path, "expected a mapping, got " + YamlKind(node));
      const pb::FieldDescriptor& value_field = *field.message_type()->FindFieldByName("value");
      pb::Struct* map = out->mutable_struct_value();
      for (const auto& entry : node) {
        if (!entry.first.IsScalar()) {
          return Error(entry.first, path, "expected a text key, got " + YamlKind(entry.first));
        }
        const std::string key = entry.first.Scalar();
        if (auto bad = Utf8(entry.first, path, key); !bad.ok()) return bad;
        pb::Value value;
        if (auto s = Single(entry.second, value_field, absl::StrCat(path, ".", key), &value);
            !s.ok()) {
          return s;
        }
        (*map->mutable_fields())[key] = std::move(value);
      }
      return absl::OkStatus();
    }
    if (field.is_repeated()) {
      if (!node.IsSequence()) {
        return Error(node, path,
                     absl::StrCat("expected a list of ", TypeName(field), ", got ", YamlKind(node)));
      }
      pb::ListValue* list = out->mutable_list_value();
      for (std::size_t i = 0; i < node.size(); ++i) {
        if (auto s = Single(node[i], field, absl::StrCat(path, ".", i), list->add_values());
            !s.ok()) {
          return s;
        }
      }
      return absl::OkStatus();
    }
    return Single(node, field, path, out);
  }

  absl::Status Single(const YAML::Node& node, const pb::FieldDescriptor& field,
                      const std::string& path, pb::Value* out) const {
    using FD = pb::FieldDescriptor;
    if (field.cpp_type() == FD::CPPTYPE_MESSAGE) {
      return Message(node, *field.message_type(), path, out->mutable_struct_value());
    }
    if (!node.IsScalar()) {
      return Error(node, path, absl::StrCat("expected ", TypeName(field), ", got ", YamlKind(node)));
    }
    const std::string& text = node.Scalar();
    switch (field.cpp_type()) {
      case FD::CPPTYPE_STRING:
        if (auto bad = Utf8(node, path, text); !bad.ok()) return bad;
        out->set_string_value(text);
        return absl::OkStatus();
      case FD::CPPTYPE_BOOL: {
        const std::string lower = absl::AsciiStrToLower(text);
        if (lower == "true" || lower == "yes" || lower == "on") {
          out->set_bool_value(true);
        } else if (lower == "false" || lower == "no" || lower == "off") {
          out->set_bool_value(false);
        } else {
          return Error(node, path, absl::StrCat("expected true or false, got '", text, "'"));
        }
        return absl::OkStatus();
      }
      case FD::CPPTYPE_ENUM: return Enum(node, *field.enum_type(), path, out);
      default: return Number(node, field, path, out);
    }
  }

  absl::Status Number(const YAML::Node& node, const pb::FieldDescriptor& field,
                      const std::string& path, pb::Value* out) const {
    std::string text = node.Scalar();
    // YAML spells infinities .inf / -.inf and NaN .nan.
    std::string lower = absl::AsciiStrToLower(text);
    if (lower == ".inf" || lower == "+.inf") lower = "inf";
    if (lower == "-.inf") lower = "-inf";
    if (lower == ".nan") lower = "nan";
    std::string_view digits = lower;
    if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
    double value = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (ec != std::errc() || end != digits.data() + digits.size() || digits.empty()) {
      return Error(node, path, absl::StrCat("expected ", TypeName(field), ", got '", text, "'"));
    }
    const bool integral = field.cpp_type() != pb::FieldDescriptor::CPPTYPE_DOUBLE &&
                          field.cpp_type() != pb::FieldDescriptor::CPPTYPE_FLOAT;
    if (integral && (!std::isfinite(value) || value != std::floor(value))) {
      return Error(node, path, absl::StrCat("expected an integer, got '", text, "'"));
    }
    if (integral) {
      // Here, where the field is known, rather than protobuf's "invalid value ... for type
      // TYPE_INT32" after the JSON round trip.
      const IntegerRange range = RangeOf(field);
      if (value < range.lower || value >= range.upper_exclusive) {
        return Error(node, path, absl::StrCat("must be an integer in [", range.min, ", ",
                                              range.max, "], got ", text));
      }
    }
    if (std::isnan(value)) {
      out->set_string_value("NaN");
    } else if (std::isinf(value)) {
      out->set_string_value(value > 0 ? "Infinity" : "-Infinity");
    } else {
      out->set_number_value(value);
    }
    return absl::OkStatus();
  }

  absl::Status Enum(const YAML::Node& node, const pb::EnumDescriptor& type,
                    const std::string& path, pb::Value* out) const {
    const std::string& text = node.Scalar();
    const std::string prefix = EnumPrefix(type);
    const pb::EnumValueDescriptor* value = type.FindValueByName(text);
    if (value == nullptr) value = type.FindValueByName(prefix + absl::AsciiStrToUpper(text));
    if (value == nullptr || value->number() == 0) {
      std::vector<std::string> choices;
      for (int i = 1; i < type.value_count(); ++i) {
        choices.push_back(absl::AsciiStrToLower(type.value(i)->name().substr(prefix.size())));
      }
      return Error(node, path, absl::StrCat("expected one of ", absl::StrJoin(choices, ", "),
                                            "; got '", text, "'"));
    }
    out->set_string_value(value->name());
    return absl::OkStatus();
  }

  std::string where_;
};

// Lists of scalars and small mappings of scalars print on one line.
void UseFlowStyle(YAML::Node node) {
  if (node.IsSequence() || node.IsMap()) {
    bool all_scalar = true;
    for (auto it = node.begin(); it != node.end(); ++it) {
      YAML::Node child = node.IsMap() ? it->second : *it;
      if (!child.IsScalar()) all_scalar = false;
      UseFlowStyle(child);
    }
    const bool flow = all_scalar && (node.IsSequence() || node.size() <= 4);
    node.SetStyle(flow ? YAML::EmitterStyle::Flow : YAML::EmitterStyle::Block);
  }
}

// yaml-cpp keeps every entry of a mapping that gives a key twice, and the last one would win
// silently: refuse it at the second key's position.
absl::Status CheckDuplicateKeys(const YAML::Node& node, const std::string& where) {
  if (node.IsSequence()) {
    for (const auto& item : node) {
      if (auto status = CheckDuplicateKeys(item, where); !status.ok()) return status;
    }
  } else if (node.IsMap()) {
    std::map<std::string, YAML::Mark> seen;
    for (const auto& entry : node) {
      if (entry.first.IsScalar()) {
        const YAML::Mark mark = entry.first.Mark();
        const auto [it, fresh] = seen.emplace(entry.first.Scalar(), mark);
        if (!fresh) {
          return absl::InvalidArgumentError(absl::StrCat(
              where, ":", mark.line + 1, ":", mark.column + 1, ": duplicate key '",
              entry.first.Scalar(), "' (first at ", it->second.line + 1, ":",
              it->second.column + 1, ")"));
        }
      }
      if (auto status = CheckDuplicateKeys(entry.second, where); !status.ok()) return status;
    }
  }
  return absl::OkStatus();
}

}  // namespace

std::string YamlKind(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Scalar: return absl::StrCat("'", node.Scalar(), "'");
    default: return "nothing";
  }
}

absl::StatusOr<YAML::Node> ParseYaml(const std::string& text, const std::string& where) {
  // UTF-8 text only: yaml-cpp reads a stream that starts with a NUL pattern (x 00, 00 x) as
  // UTF-16 or UTF-32 and would turn bytes into other characters than the ones written.
  const std::size_t nul = text.find('\0');
  const std::optional<std::size_t> invalid = FirstInvalidUtf8(text);
  if (nul != std::string::npos || invalid) {
    const std::size_t at = std::min(nul, invalid.value_or(std::string::npos));
    const std::size_t line_start = at == 0 ? 0 : text.rfind('\n', at - 1) + 1;  // npos + 1 = 0
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at),
                                     '\n');
    return absl::InvalidArgumentError(absl::StrCat(
        where, ":", line, ":", at - line_start + 1, ": expected UTF-8 text, byte ", at, " is ",
        at == nul ? "a NUL" : "not valid UTF-8"));
  }
  try {
    YAML::Node tree = YAML::Load(text);
    if (auto status = CheckDuplicateKeys(tree, where); !status.ok()) return status;
    return tree;
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(where, ":", e.mark.line + 1, ":",
                                                   e.mark.column + 1, ": malformed YAML: ", e.msg));
  }
}

absl::StatusOr<YAML::Node> LoadYamlFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open file"));
  std::ostringstream text;
  text << in.rdbuf();
  return ParseYaml(text.str(), path);
}

absl::Status YamlToMessage(const YAML::Node& tree, pb::Message* message, const std::string& where) {
  pb::Struct root;
  try {
    if (!tree.IsNull() && !tree.IsMap()) {
      return absl::InvalidArgumentError(absl::StrCat(
          Locate(where, tree), ": expected a mapping of ", message->GetDescriptor()->name(),
          " fields, got ", YamlKind(tree)));
    }
    if (auto status = Converter(where).Message(tree, *message->GetDescriptor(), "", &root);
        !status.ok()) {
      return status;
    }
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": ", e.msg));
  }
  std::string json;
  if (auto status = pb::util::MessageToJsonString(root, &json); !status.ok()) {
    return absl::InternalError(absl::StrCat(where, ": ", StatusText(status)));
  }
  pb::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  message->Clear();
  if (auto status = pb::util::JsonStringToMessage(json, message, options); !status.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": ", StatusText(status)));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> MessageToJson(const pb::Message& message, bool pretty) {
  pb::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.add_whitespace = pretty;
  std::string json;
  if (auto status = pb::util::MessageToJsonString(message, &json, options); !status.ok()) {
    return absl::InternalError(StatusText(status));
  }
  return json;
}

absl::StatusOr<YAML::Node> MessageToYaml(const pb::Message& message) {
  auto json = MessageToJson(message, /*pretty=*/false);
  if (!json.ok()) return json.status();
  auto tree = ParseYaml(*json, "json");  // JSON is YAML's flow syntax
  if (!tree.ok()) return tree.status();
  UseFlowStyle(*tree);
  return tree;
}

absl::StatusOr<std::string> MessageToYamlText(const pb::Message& message,
                                              const std::string& comment) {
  auto tree = MessageToYaml(message);
  if (!tree.ok()) return tree.status();
  YAML::Emitter out;
  out.SetIndent(2);
  out << *tree;
  std::string text;
  if (!comment.empty()) {
    std::istringstream lines{comment};
    for (std::string line; std::getline(lines, line);) text += "# " + line + "\n";
  }
  text += out.c_str();
  text += "\n";
  return text;
}

}  // namespace armbench::config
