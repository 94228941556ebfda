#pragma once
// The path of a field in a request, composed structurally so that every layer names a field the
// way the API spells it: FieldPath().Field("faults").Field("actuators").Index(0)
// .Field("segments").Index(1).Field("rho") is "faults.actuators[0].segments[1].rho".
//
// A library validates its part under the path its caller gives (the server passes
// "runs[2].controller" for a compared run, the library's own default is its root name), so no
// layer ever prefixes, parses or rewrites another layer's message.

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>

#include "absl/strings/str_cat.h"

namespace armbench::base {

class FieldPath {
 public:
  /// The root: the empty path (a field under it has no leading dot).
  FieldPath() = default;

  /// The member `name` of this message ("faults" → "faults.polarity").
  FieldPath Field(std::string_view name) const {
    FieldPath out = *this;
    if (!out.text_.empty()) out.text_ += '.';
    out.text_.append(name.data(), name.size());
    return out;
  }
  /// Element `i` of this list ("actuators" → "actuators[0]").
  FieldPath Index(std::size_t i) const {
    FieldPath out = *this;
    absl::StrAppend(&out.text_, "[", i, "]");
    return out;
  }

  bool empty() const { return text_.empty(); }
  const std::string& str() const { return text_; }
  friend bool operator==(const FieldPath&, const FieldPath&) = default;

 private:
  std::string text_;
};

/// "faults.polarity" (for absl::StrCat and the errors of base/check.h).
inline absl::string_view ToAbsl(const FieldPath& path) { return path.str(); }

}  // namespace armbench::base
