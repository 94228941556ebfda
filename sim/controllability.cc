#include "sim/controllability.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace armbench::sim {
namespace {

using scenes::AlphaKind;
constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

constexpr std::pair<AlphaKind, std::string_view> kAlphaNames[] = {
    {AlphaKind::kOff, "off"},         {AlphaKind::kIdentity, "identity"},
    {AlphaKind::kRho, "rho"},         {AlphaKind::kInertia, "inertia"},
    {AlphaKind::kMatrix, "matrix"},
};

std::string WithoutSpaces(std::string_view text) {
  std::string out;
  for (char c : text) {
    if (c != ' ' && c != '\t' && c != '\n') out.push_back(c);
  }
  return out;
}

}  // namespace

std::string_view AlphaName(AlphaKind kind) {
  for (const auto& [k, name] : kAlphaNames) {
    if (k == kind) return name;
  }
  return "off";
}

absl::StatusOr<AlphaKind> ParseAlphaKind(std::string_view name) {
  for (const auto& [k, n] : kAlphaNames) {
    if (n == name) return k;
  }
  return absl::InvalidArgumentError(absl::StrCat(
      "unknown alpha '", std::string(name), "' (known: off, identity, rho, inertia, matrix)"));
}

ControllabilityMonitor::ControllabilityMonitor(const scenes::ControllabilitySpec& spec, int m,
                                               double polarity)
    : kind_(spec.alpha),
      m_(m),
      polarity_(polarity),
      g_(Eigen::MatrixXd::Zero(m, m)),
      alpha_(Eigen::MatrixXd::Identity(m, m)),
      b_(Eigen::MatrixXd::Zero(m, m)),
      a_(Eigen::MatrixXd::Zero(m, m)),
      mass_(Eigen::MatrixXd::Zero(m, m)),
      solver_(m),
      alpha_solver_(m),
      llt_(m) {
  Reset();
}

absl::StatusOr<std::unique_ptr<ControllabilityMonitor>> ControllabilityMonitor::Create(
    const scenes::ControllabilitySpec& spec, int m, double polarity, bool has_mass_matrix) {
  if (spec.alpha == AlphaKind::kOff) {
    return absl::InvalidArgumentError("options.controllability.alpha: is off: nothing to measure");
  }
  if (spec.alpha == AlphaKind::kInertia && !has_mass_matrix) {
    return absl::InvalidArgumentError(
        "options.controllability.alpha: inertia (α = M(q), Remark 13 iii) needs an arm scene; "
        "this scene has no mass matrix");
  }
  std::unique_ptr<ControllabilityMonitor> monitor(new ControllabilityMonitor(spec, m, polarity));
  // Entries given with another α (a preset's matrix under alpha = identity) are not used.
  if (spec.alpha != AlphaKind::kMatrix) return monitor;
  const auto mm = static_cast<std::size_t>(m) * static_cast<std::size_t>(m);
  if (spec.alpha_entries.size() != mm) {
    return absl::InvalidArgumentError(absl::StrCat(
        "options.controllability.alpha_entries: must have m·m = ", mm,
        " expressions (α row by row) for alpha = matrix, got ", spec.alpha_entries.size()));
  }
  for (int i = 0; i < m; ++i) {
    for (int j = i + 1; j < m; ++j) {
      const std::string& upper = spec.alpha_entries[static_cast<std::size_t>(i * m + j)];
      const std::string& lower = spec.alpha_entries[static_cast<std::size_t>(j * m + i)];
      if (WithoutSpaces(upper) != WithoutSpaces(lower)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "options.controllability.alpha_entries[", j * m + i, "]: must equal alpha_entries[",
            i * m + j, "] (α is symmetric: entry (", j + 1, ",", i + 1, ") mirrors (", i + 1, ",",
            j + 1, ")), got '", lower, "' and '", upper, "'"));
      }
    }
  }
  monitor->context_ = std::make_unique<scenes::ExpressionContext>(m);
  for (std::size_t k = 0; k < mm; ++k) {
    auto id = monitor->context_->Compile(
        spec.alpha_entries[k], absl::StrCat("options.controllability.alpha_entries[", k, "]"));
    if (!id.ok()) return id.status();
    monitor->entries_.push_back(*id);
  }
  return monitor;
}

void ControllabilityMonitor::Reset() {
  lambda_min_ = lambda_max_ = margin_ = kNoValue;
  direction_ = 0;
  ticks_ = failing_ = 0;
  min_margin_ = kInfinity;
  min_margin_time_ = 0;
  first_violation_ = last_violation_ = -1;
  lambda_min_min_ = kInfinity;
  lambda_max_max_ = -kInfinity;
  alpha_min_eig_ = kInfinity;
  alpha_first_bad_ = -1;
}

bool ControllabilityMonitor::Update(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                    const scenes::Plant& plant, const Eigen::VectorXd& rho) {
  if (!plant.InputGain(t, g_) || !g_.allFinite()) {
    lambda_min_ = lambda_max_ = margin_ = kNoValue;
    return false;
  }
  switch (kind_) {
    case AlphaKind::kOff:
    case AlphaKind::kIdentity:
      break;  // α = I from the constructor
    case AlphaKind::kRho:
      alpha_.setZero();
      alpha_.diagonal() = rho;
      break;
    case AlphaKind::kInertia:
      // M = (M⁻¹)⁻¹: g is symmetric positive definite for an arm.
      llt_.compute(g_);
      mass_.setIdentity();
      llt_.solveInPlace(mass_);
      alpha_ = mass_;
      break;
    case AlphaKind::kMatrix: {
      context_->Set(t, q, dq);
      for (int i = 0; i < m_; ++i) {
        for (int j = 0; j < m_; ++j) {
          alpha_(i, j) = context_->Evaluate(entries_[static_cast<std::size_t>(i * m_ + j)]);
        }
      }
      if (!alpha_.allFinite()) {
        lambda_min_ = lambda_max_ = margin_ = kNoValue;
        return false;
      }
      alpha_solver_.compute(alpha_, Eigen::EigenvaluesOnly);
      const double smallest = alpha_solver_.eigenvalues()[0];
      alpha_min_eig_ = std::min(alpha_min_eig_, smallest);
      if (smallest <= 0 && alpha_first_bad_ < 0) alpha_first_bad_ = t;
      break;
    }
  }
  // B = α·(b·g)·ρ; αGρ + ρGᵀα = B + Bᵀ for symmetric α and diagonal ρ.
  b_.noalias() = alpha_ * g_;
  for (int j = 0; j < m_; ++j) b_.col(j) *= polarity_ * rho[j];
  a_ = b_ + b_.transpose();
  solver_.compute(a_, Eigen::EigenvaluesOnly);
  lambda_min_ = solver_.eigenvalues()[0];
  lambda_max_ = solver_.eigenvalues()[m_ - 1];
  if (direction_ == 0) direction_ = lambda_min_ + lambda_max_ >= 0 ? 1 : -1;
  margin_ = direction_ > 0 ? lambda_min_ : -lambda_max_;
  ++ticks_;
  lambda_min_min_ = std::min(lambda_min_min_, lambda_min_);
  lambda_max_max_ = std::max(lambda_max_max_, lambda_max_);
  if (margin_ < min_margin_) {
    min_margin_ = margin_;
    min_margin_time_ = t;
  }
  if (!(margin_ > 0)) {
    ++failing_;
    if (first_violation_ < 0) first_violation_ = t;
    last_violation_ = t;
  }
  return true;
}

ControllabilityResult ControllabilityMonitor::Finish() const {
  ControllabilityResult r;
  r.measured = true;
  r.direction = direction_;
  if (ticks_ == 0) return r;
  r.min_margin = min_margin_;
  r.min_margin_time = min_margin_time_;
  r.fail_fraction = static_cast<double>(failing_) / static_cast<double>(ticks_);
  if (first_violation_ >= 0) {
    r.first_violation_time = first_violation_;
    r.last_violation_time = last_violation_;
  }
  r.lambda_min_min = lambda_min_min_;
  r.lambda_max_max = lambda_max_max_;
  if (kind_ == AlphaKind::kMatrix) {
    r.alpha_min_eigenvalue = alpha_min_eig_;
    if (alpha_first_bad_ >= 0) r.alpha_first_not_positive_time = alpha_first_bad_;
  }
  return r;
}

namespace {

// The first control tick k in [0, ticks] with k·h ≥ t, computed as the sampler's t_k = k·h (so
// a piece holds exactly the ticks at which FaultModel::Active would find it).
std::int64_t FirstTickAtOrAfter(double t, double h, std::int64_t ticks) {
  if (!(t > 0)) return 0;
  const double guess = std::ceil(t / h);
  if (!(guess < static_cast<double>(ticks))) return ticks;  // also +Inf
  auto k = static_cast<std::int64_t>(guess);
  while (k > 0 && static_cast<double>(k - 1) * h >= t) --k;
  while (k < ticks && static_cast<double>(k) * h < t) ++k;
  return k;
}

}  // namespace

std::vector<RhoViolation> CheckRhoProfiles(scenes::FaultModel& faults, int m, double control_period,
                                           std::int64_t ticks, const Eigen::VectorXd& q0,
                                           const Eigen::VectorXd& dq0) {
  std::vector<RhoViolation> out;
  // Per actuator, piece by piece in time order (outside the pieces ρ = 1, inside the model):
  // a piece whose ρ does not read t is one value at (q0, q̇0) over all its ticks, checked once;
  // only a piece that reads t is sampled, at its own ticks. The cost is the pieces plus the
  // ticks of time-varying pieces, not the run's length.
  for (int i = 0; i < m; ++i) {
    // [0] ρ ≤ 0, [1] ρ > 1.
    RhoViolation found[2];
    bool seen[2] = {false, false};
    const auto note = [&](double r, double first, double last) {
      // NaN is the loop's business (it ends the run naming rhoN); here only the model's range.
      const int which = r <= 0 ? 0 : (r > 1 ? 1 : -1);
      if (which < 0) return;
      RhoViolation& v = found[which];
      if (!seen[which]) {
        seen[which] = true;
        v = {i, first, last, r, which == 0};
      }
      v.last_time = last;
      v.worst = which == 0 ? std::min(v.worst, r) : std::max(v.worst, r);
    };
    const std::vector<scenes::FaultModel::RhoPiece> pieces = faults.RhoPieces(i);
    for (std::size_t p = 0; p < pieces.size(); ++p) {
      const std::int64_t k0 = FirstTickAtOrAfter(pieces[p].t_start, control_period, ticks);
      const std::int64_t k1 = FirstTickAtOrAfter(pieces[p].t_end, control_period, ticks);
      if (k0 >= k1) continue;  // no tick falls in it
      const int piece = static_cast<int>(p);
      if (!pieces[p].uses_time) {
        const double t0 = static_cast<double>(k0) * control_period;
        note(faults.PieceRho(i, piece, t0, q0, dq0), t0,
             static_cast<double>(k1 - 1) * control_period);
        continue;
      }
      for (std::int64_t k = k0; k < k1; ++k) {
        const double t = static_cast<double>(k) * control_period;
        note(faults.PieceRho(i, piece, t, q0, dq0), t, t);
      }
    }
    for (int which = 0; which < 2; ++which) {
      if (seen[which]) out.push_back(found[which]);
    }
  }
  return out;
}

std::string RhoWarning(const RhoViolation& v) {
  if (v.non_positive) {
    return absl::StrFormat(
        "faults.actuators[%d]: rho%d <= 0 at the control ticks from t = %.6g s to %.6g s "
        "(min %.4g): outside the PLOE model 0 < rho <= 1 (Section IV-A); the actuator is lost "
        "or pushes the wrong way, so Assumption 4 cannot hold there",
        v.actuator, v.actuator + 1, v.first_time, v.last_time, v.worst);
  }
  return absl::StrFormat(
      "faults.actuators[%d]: rho%d > 1 at the control ticks from t = %.6g s to %.6g s "
      "(max %.4g): outside the PLOE model 0 < rho <= 1 (Section IV-A)",
      v.actuator, v.actuator + 1, v.first_time, v.last_time, v.worst);
}

}  // namespace armbench::sim
