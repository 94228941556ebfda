#pragma once
// Field-named parameter checks shared by the controllers' Validate() functions (internal).
// Messages have the form "<field>: must be > 0, got -1".

#include <cmath>
#include <string_view>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace armbench::controllers::internal {

/// Debian's Abseil has its own string_view (ABSL_USES_STD_STRING_VIEW off): convert for StrCat.
inline absl::string_view ToAbsl(std::string_view v) { return {v.data(), v.size()}; }

/// v > 0 and finite.
inline absl::Status CheckPositive(std::string_view field, double v) {
  if (!(v > 0.0))
    return absl::InvalidArgumentError(absl::StrCat(ToAbsl(field), ": must be > 0, got ", v));
  if (!std::isfinite(v)) {
    return absl::InvalidArgumentError(absl::StrCat(ToAbsl(field), ": must be finite, got ", v));
  }
  return absl::OkStatus();
}

/// v ≥ 0 and finite.
inline absl::Status CheckNonNegative(std::string_view field, double v) {
  if (!(v >= 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat(ToAbsl(field), ": must be >= 0, got ", v));
  }
  if (!std::isfinite(v)) {
    return absl::InvalidArgumentError(absl::StrCat(ToAbsl(field), ": must be finite, got ", v));
  }
  return absl::OkStatus();
}

/// v finite (not NaN, not ±Inf).
inline absl::Status CheckFinite(std::string_view field, double v) {
  if (!std::isfinite(v)) {
    return absl::InvalidArgumentError(absl::StrCat(ToAbsl(field), ": must be finite, got ", v));
  }
  return absl::OkStatus();
}

/// Joint count m ≥ 1.
inline absl::Status CheckDof(std::string_view field, int m) {
  if (m < 1)
    return absl::InvalidArgumentError(absl::StrCat(ToAbsl(field), ": must be >= 1, got ", m));
  return absl::OkStatus();
}

}  // namespace armbench::controllers::internal
