#include "controllers/nussbaum.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "base/check.h"

namespace armbench::controllers {

double NussbaumGain(const NussbaumParams& p, double zeta) {
  switch (p.kind) {
    case NussbaumKind::kExpSqCos:  // exp(a·ζ²)·cos(b·π·ζ), the paper's a = 0.07, b = 0.1
      return std::exp(p.a * zeta * zeta) * std::cos(p.b * std::numbers::pi * zeta);
    case NussbaumKind::kZeta2Sin:  // ζ²·sin(ζ)  (BL-type, Section II-B)
      return zeta * zeta * std::sin(zeta);
    case NussbaumKind::kExpSin:  // exp(ζ)·sin(ζ)  (BL-type)
      return std::exp(zeta) * std::sin(zeta);
    case NussbaumKind::kExpSqSin:  // exp(ζ²)·sin(ζ)  (B-type)
      return std::exp(zeta * zeta) * std::sin(zeta);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

std::string_view NussbaumName(NussbaumKind kind) {
  switch (kind) {
    case NussbaumKind::kExpSqCos:
      return "exp_sq_cos";
    case NussbaumKind::kZeta2Sin:
      return "zeta2_sin";
    case NussbaumKind::kExpSin:
      return "exp_sin";
    case NussbaumKind::kExpSqSin:
      return "exp_sq_sin";
  }
  return "unknown";
}

absl::StatusOr<NussbaumKind> ParseNussbaumKind(std::string_view name) {
  for (NussbaumKind k : {NussbaumKind::kExpSqCos, NussbaumKind::kZeta2Sin, NussbaumKind::kExpSin,
                         NussbaumKind::kExpSqSin}) {
    if (name == NussbaumName(k)) return k;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown Nussbaum function \"", base::ToAbsl(name),
                   "\"; known: exp_sq_cos, zeta2_sin, exp_sin, exp_sq_sin"));
}

double Nu(const NuParams& p, double t) {
  switch (p.kind) {
    case NuKind::kExp:  // ν0·exp(−c·t), ∫₀^∞ ν = ν0/c
      return p.nu0 * std::exp(-p.c * t);
    case NuKind::kConstant:  // ν0 (Song–Huang 2016; not integrable)
      return p.nu0;
    case NuKind::kInverseSquare: {  // ν0/(1+t)², ∫₀^∞ ν = ν0
      const double d = 1.0 + t;
      return p.nu0 / (d * d);
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

std::string_view NuName(NuKind kind) {
  switch (kind) {
    case NuKind::kExp:
      return "exp";
    case NuKind::kConstant:
      return "constant";
    case NuKind::kInverseSquare:
      return "inverse_square";
  }
  return "unknown";
}

absl::StatusOr<NuKind> ParseNuKind(std::string_view name) {
  for (NuKind k : {NuKind::kExp, NuKind::kConstant, NuKind::kInverseSquare}) {
    if (name == NuName(k)) return k;
  }
  return absl::InvalidArgumentError(absl::StrCat("unknown nu function \"", base::ToAbsl(name),
                                                 "\"; known: exp, constant, inverse_square"));
}

// a and b are checked whatever the kind (they are only used by exp_sq_cos, but a value ≤ 0 is
// a mistake in any case); likewise c for ν.
absl::Status Validate(const NussbaumParams& p, const base::FieldPath& path) {
  if (absl::Status st = base::Check::Positive(path.Field("a"), p.a); !st.ok()) return st;
  return base::Check::Positive(path.Field("b"), p.b);
}

absl::Status Validate(const NuParams& p, const base::FieldPath& path) {
  if (absl::Status st = base::Check::Positive(path.Field("nu0"), p.nu0); !st.ok()) return st;
  return base::Check::Positive(path.Field("c"), p.c);
}

}  // namespace armbench::controllers
