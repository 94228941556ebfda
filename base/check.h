#pragma once
// The one set of bound checks of every layer: one function and one message per bound.
//
//   PATH: must be > 0, got -1
//   PATH: must be finite, got nan       (NaN and ±Inf always say this, whatever the bound)
//   PATH: must have 3 entries (one per joint), got 2
//
// PATH is a base::FieldPath (see field_path.h); the status is INVALID_ARGUMENT.

#include <charconv>
#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "base/field_path.h"

namespace armbench::base {

/// Debian's Abseil has its own string_view (ABSL_USES_STD_STRING_VIEW off): convert for StrCat.
inline absl::string_view ToAbsl(std::string_view v) { return {v.data(), v.size()}; }

/// The shortest text that reads back as `v` ("0.1", "1e+19", "5e-324", "1.0000001e-05"): a
/// value and the bound it broke never print alike when they differ (six digits did).
inline std::string Shortest(double v) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof(text), v).ptr;
  return std::string(text, end);
}

/// The bound of a real parameter, as declared in a schema (controllers/registry.h) and checked
/// by Check::Satisfies.
enum class Bound {
  kFinite,       ///< any finite value
  kPositive,     ///< > 0
  kNonNegative,  ///< >= 0
};

/// "finite", "> 0", ">= 0": the text of the bound, as in the messages and in ListControllers.
constexpr std::string_view BoundText(Bound bound) {
  switch (bound) {
    case Bound::kFinite: return "finite";
    case Bound::kPositive: return "> 0";
    case Bound::kNonNegative: return ">= 0";
  }
  return "finite";
}

struct Check {
  /// "PATH: <what>" as INVALID_ARGUMENT ("<what>" at the root); the other checks are made of it.
  static absl::Status Invalid(const FieldPath& path, std::string_view what) {
    if (path.empty()) return absl::InvalidArgumentError(ToAbsl(what));
    return absl::InvalidArgumentError(absl::StrCat(path.str(), ": ", ToAbsl(what)));
  }
  /// "PATH: must be <bound>, got <v>".
  /// Integers print as integers (-2147483648, not -2.14748e+09), reals in full (Shortest).
  template <class T>
  static absl::Status Violated(const FieldPath& path, std::string_view bound, T got) {
    if constexpr (std::is_floating_point_v<T>) {
      return Invalid(path, absl::StrCat("must be ", ToAbsl(bound), ", got ",
                                        Shortest(static_cast<double>(got))));
    } else {
      return Invalid(path, absl::StrCat("must be ", ToAbsl(bound), ", got ", got));
    }
  }

  /// v not NaN and not ±Inf.
  static absl::Status Finite(const FieldPath& path, double v) {
    return std::isfinite(v) ? absl::OkStatus() : Violated(path, "finite", v);
  }
  /// v finite and within `bound`.
  static absl::Status Satisfies(const FieldPath& path, double v, Bound bound) {
    if (!std::isfinite(v)) return Violated(path, "finite", v);
    switch (bound) {
      case Bound::kFinite: return absl::OkStatus();
      case Bound::kPositive:
        return v > 0.0 ? absl::OkStatus() : Violated(path, BoundText(bound), v);
      case Bound::kNonNegative:
        return v >= 0.0 ? absl::OkStatus() : Violated(path, BoundText(bound), v);
    }
    return absl::OkStatus();
  }
  /// v > 0 and finite.
  static absl::Status Positive(const FieldPath& path, double v) {
    return Satisfies(path, v, Bound::kPositive);
  }
  /// v >= 0 and finite.
  static absl::Status NonNegative(const FieldPath& path, double v) {
    return Satisfies(path, v, Bound::kNonNegative);
  }
  /// v > `other` (named `other_name` in the message: "must be > t_start = 3, got 2"), finite.
  static absl::Status Greater(const FieldPath& path, double v, std::string_view other_name,
                              double other) {
    if (std::isnan(v)) return Violated(path, "finite", v);
    if (v > other) return absl::OkStatus();
    return Violated(path, absl::StrCat("> ", ToAbsl(other_name), " = ", Shortest(other)), v);
  }
  /// An integer v >= min.
  static absl::Status AtLeast(const FieldPath& path, long long v, long long min) {
    return v >= min ? absl::OkStatus() : Violated(path, absl::StrCat(">= ", min), v);
  }
  /// An integer v <= max.
  static absl::Status AtMost(const FieldPath& path, long long v, long long max) {
    return v <= max ? absl::OkStatus() : Violated(path, absl::StrCat("<= ", max), v);
  }
  /// A list of at most `max` entries ("must have <= 32 entries, got 40").
  static absl::Status MaxCount(const FieldPath& path, std::size_t got, std::size_t max) {
    if (got <= max) return absl::OkStatus();
    return Invalid(path, absl::StrCat("must have <= ", max, " entries, got ", got));
  }
  /// A text of at most `max` bytes ("must be <= 64 bytes long, got 70").
  static absl::Status MaxBytes(const FieldPath& path, std::size_t got, std::size_t max) {
    if (got <= max) return absl::OkStatus();
    return Invalid(path, absl::StrCat("must be <= ", max, " bytes long, got ", got));
  }
  /// A list of `want` entries ("must have 3 entries (one per joint), got 2"); `what` may be
  /// empty.
  static absl::Status Count(const FieldPath& path, std::size_t got, std::size_t want,
                            std::string_view what = {}) {
    if (got == want) return absl::OkStatus();
    std::string bound = absl::StrCat("have ", want, want == 1 ? " entry" : " entries");
    if (!what.empty()) absl::StrAppend(&bound, " (", ToAbsl(what), ")");
    return Invalid(path, absl::StrCat("must ", bound, ", got ", got));
  }
};

}  // namespace armbench::base
