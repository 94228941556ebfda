#pragma once
// Nussbaum functions ħ(ζ) (Definition 1) and the integrable functions ν(t) of (u1)/(fu2).

#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "base/field_path.h"

namespace armbench::controllers {

/// BL-type Nussbaum functions of Section II-B.
enum class NussbaumKind {
  kExpSqCos,  ///< exp(a·ζ²)·cos(b·π·ζ)  (the paper's choice: a = 0.07, b = 0.1)
  kZeta2Sin,  ///< ζ²·sin(ζ)
  kExpSin,    ///< exp(ζ)·sin(ζ)
  kExpSqSin,  ///< exp(ζ²)·sin(ζ)
};

struct NussbaumParams {
  NussbaumKind kind{NussbaumKind::kExpSqCos};
  double a{0.07};  ///< growth rate a > 0 of exp(a·ζ²) (exp_sq_cos only)
  double b{0.1};   ///< frequency b > 0 of cos(b·π·ζ) (exp_sq_cos only)
};

/// ħ(ζ). Grows fast: the result may be ±Inf for large ζ, which the closed loop reports as a
/// divergence rather than hiding.
double NussbaumGain(const NussbaumParams& p, double zeta);

/// "exp_sq_cos", "zeta2_sin", "exp_sin", "exp_sq_sin".
std::string_view NussbaumName(NussbaumKind kind);
absl::StatusOr<NussbaumKind> ParseNussbaumKind(std::string_view name);

/// Positive integrable functions ν(t) ≥ 0 with ∫₀^∞ ν < ∞ (except kConstant, which is the
/// Song–Huang baseline's constant and is not integrable).
enum class NuKind {
  kExp,            ///< ν0·exp(−c·t)  (paper: ν0 = 0.5, c = 0.5)
  kConstant,       ///< ν0
  kInverseSquare,  ///< ν0 / (1 + t)²
};

struct NuParams {
  NuKind kind{NuKind::kExp};
  double nu0{0.5};  ///< ν(0) > 0
  double c{0.5};    ///< decay rate c > 0 [1/s] (exp only)
};

double Nu(const NuParams& p, double t);

/// "exp", "constant", "inverse_square".
std::string_view NuName(NuKind kind);
absl::StatusOr<NuKind> ParseNuKind(std::string_view name);

/// Errors name the field under `path` ("controller.proposed.nussbaum.a: must be > 0, got -1").
absl::Status Validate(const NussbaumParams& p, const base::FieldPath& path);
absl::Status Validate(const NuParams& p, const base::FieldPath& path);

}  // namespace armbench::controllers
