#include "server/bindings.h"

#include <cctype>

#include "absl/strings/str_split.h"

namespace armbench::server::internal {
namespace {

bool Present(const pb::Message& m, const pb::FieldDescriptor* f) {
  return f->is_repeated() ? m.GetReflection()->FieldSize(m, f) > 0
                          : m.GetReflection()->HasField(m, f);
}

// "NUSSBAUM_KIND_" from NUSSBAUM_KIND_UNSPECIFIED (the value numbered 0).
std::string EnumPrefix(const pb::EnumDescriptor* e) {
  const std::string& zero = e->FindValueByNumber(0)->name();
  constexpr std::string_view kUnspecified = "UNSPECIFIED";
  return zero.substr(0, zero.size() - kUnspecified.size());
}

}  // namespace

std::pair<const pb::Message*, const pb::FieldDescriptor*> FindPresent(const pb::Message& root,
                                                                      std::string_view path) {
  const pb::Message* m = &root;
  const std::vector<absl::string_view> parts =
      absl::StrSplit(absl::string_view(path.data(), path.size()), '.');
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const pb::FieldDescriptor* f = m->GetDescriptor()->FindFieldByName(std::string(parts[i]));
    if (f == nullptr || !Present(*m, f)) return {nullptr, nullptr};
    if (i + 1 == parts.size()) return {m, f};
    m = &m->GetReflection()->GetMessage(*m, f);
  }
  return {nullptr, nullptr};
}

std::pair<pb::Message*, const pb::FieldDescriptor*> FindMutable(pb::Message* root,
                                                                std::string_view path) {
  pb::Message* m = root;
  const std::vector<absl::string_view> parts =
      absl::StrSplit(absl::string_view(path.data(), path.size()), '.');
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const pb::FieldDescriptor* f = m->GetDescriptor()->FindFieldByName(std::string(parts[i]));
    if (f == nullptr) return {nullptr, nullptr};
    if (i + 1 == parts.size()) return {m, f};
    m = m->GetReflection()->MutableMessage(m, f);
  }
  return {nullptr, nullptr};
}

const pb::EnumValueDescriptor* EnumValueForName(const pb::EnumDescriptor* e,
                                                std::string_view name) {
  std::string upper = EnumPrefix(e);
  for (char c : name) upper.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  return e->FindValueByName(upper);
}

std::string NameForEnumValue(const pb::EnumValueDescriptor* v) {
  const std::string prefix = EnumPrefix(v->type());
  std::string name = v->name();
  if (name.rfind(prefix, 0) == 0) name.erase(0, prefix.size());
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return name;
}

std::vector<std::string> EnumChoices(const pb::EnumDescriptor* e) {
  std::vector<std::string> out;
  for (int i = 0; i < e->value_count(); ++i) {
    if (e->value(i)->number() != 0) out.push_back(NameForEnumValue(e->value(i)));
  }
  return out;
}

absl::Status Prefixed(const absl::Status& status, absl::string_view prefix) {
  return absl::Status(status.code(), absl::StrCat(prefix, status.message()));
}

}  // namespace armbench::server::internal
