#include "config/request_parsing.h"

#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "google/protobuf/descriptor.h"
#include "google/protobuf/stubs/common.h"
#include "google/protobuf/unknown_field_set.h"

namespace armbench::config {

namespace pb = google::protobuf;

std::optional<std::size_t> FirstInvalidUtf8(std::string_view text) {
  if (pb::internal::IsStructurallyValidUTF8(text.data(), static_cast<int>(text.size()))) {
    return std::nullopt;
  }
  // Bisect for the longest valid prefix (the validator only answers yes or no).
  std::size_t lo = 0, hi = text.size();  // prefix [0, lo) valid, [0, hi) not
  while (hi - lo > 1) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (pb::internal::IsStructurallyValidUTF8(text.data(), static_cast<int>(mid))) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return lo;
}

namespace {

// Walks the wire data as unknown fields alongside the message's descriptor, so that the string
// the typed parser refused is found and named by its path.
std::string FindInvalidUtf8(const pb::UnknownFieldSet& fields, const pb::Descriptor* type,
                            const std::string& prefix) {
  std::vector<int> seen(static_cast<std::size_t>(type->field_count()), 0);
  for (int i = 0; i < fields.field_count(); ++i) {
    const pb::UnknownField& u = fields.field(i);
    if (u.type() != pb::UnknownField::TYPE_LENGTH_DELIMITED) continue;
    const pb::FieldDescriptor* f = type->FindFieldByNumber(u.number());
    if (f == nullptr) continue;
    const int index = seen[static_cast<std::size_t>(f->index())]++;
    std::string path = absl::StrCat(prefix, f->name());
    if (f->is_repeated()) absl::StrAppend(&path, "[", index, "]");
    const std::string& payload = u.length_delimited();
    if (f->type() == pb::FieldDescriptor::TYPE_STRING) {
      if (auto at = FirstInvalidUtf8(payload)) {
        return absl::StrCat(path, ": must be valid UTF-8, byte ", *at, " of ", payload.size(),
                            " is not");
      }
    } else if (f->type() == pb::FieldDescriptor::TYPE_MESSAGE) {
      pb::UnknownFieldSet nested;
      if (!nested.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) continue;
      std::string found = FindInvalidUtf8(nested, f->message_type(), path + ".");
      if (!found.empty()) return found;
    }
  }
  return {};
}

}  // namespace

absl::Status ParseRequest(std::string_view bytes, pb::Message* out) {
  if (out->ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    return absl::OkStatus();
  }
  pb::UnknownFieldSet fields;
  if (fields.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    std::string found = FindInvalidUtf8(fields, out->GetDescriptor(), "");
    if (!found.empty()) return absl::InvalidArgumentError(found);
  }
  return absl::InvalidArgumentError(absl::StrCat(
      "request: not a valid ", out->GetDescriptor()->full_name(), " message (", bytes.size(),
      " bytes)"));
}

absl::Status ParseRequest(const grpc::ByteBuffer& buffer, pb::Message* out) {
  std::vector<grpc::Slice> slices;
  if (!buffer.Dump(&slices).ok()) {
    return absl::InvalidArgumentError("request: the message could not be read");
  }
  std::string bytes;
  bytes.reserve(buffer.Length());
  for (const grpc::Slice& s : slices) {
    bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  }
  return ParseRequest(bytes, out);
}

}  // namespace armbench::config
