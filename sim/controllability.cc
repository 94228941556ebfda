#include "sim/controllability.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "absl/strings/str_format.h"

namespace armbench::sim {
namespace {

using scenarios::AlphaKind;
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

// The smallest and largest eigenvalues of the symmetric `a`. For the paper's sizes (the 2-D
// example, the 3-DOF arm) the closed forms of Eigen's computeDirect: the check runs at every
// control tick, and the QR iteration of the general solver was 17% of a paper-arm3 run. Other
// sizes use `solver`, allocated once.
std::pair<double, double> ExtremeEigenvalues(
    const Eigen::MatrixXd& a, Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>& solver) {
  if (a.rows() == 2) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> direct;
    direct.computeDirect(Eigen::Matrix2d(a), Eigen::EigenvaluesOnly);
    return {direct.eigenvalues()[0], direct.eigenvalues()[1]};
  }
  if (a.rows() == 3) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> direct;
    direct.computeDirect(Eigen::Matrix3d(a), Eigen::EigenvaluesOnly);
    return {direct.eigenvalues()[0], direct.eigenvalues()[2]};
  }
  solver.compute(a, Eigen::EigenvaluesOnly);
  return {solver.eigenvalues()[0], solver.eigenvalues()[a.rows() - 1]};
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

ControllabilityMonitor::ControllabilityMonitor(const scenarios::ControllabilitySpec& spec, int m,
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
    const scenarios::ControllabilitySpec& spec, int m, double polarity, bool has_mass_matrix,
    const std::map<std::string, double>& constants) {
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
  monitor->context_->SetConstants(constants);  // a scenario's params, by name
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
                                    scenes::Plant& plant, const Eigen::VectorXd& rho) {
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
      const double smallest = ExtremeEigenvalues(alpha_, alpha_solver_).first;
      alpha_min_eig_ = std::min(alpha_min_eig_, smallest);
      if (smallest <= 0 && alpha_first_bad_ < 0) alpha_first_bad_ = t;
      break;
    }
  }
  // B = α·(b·g)·ρ; αGρ + ρGᵀα = B + Bᵀ for symmetric α and diagonal ρ.
  b_.noalias() = alpha_ * g_;
  for (int j = 0; j < m_; ++j) b_.col(j) *= polarity_ * rho[j];
  a_ = b_ + b_.transpose();
  std::tie(lambda_min_, lambda_max_) = ExtremeEigenvalues(a_, solver_);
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

// Ticks per block: block b holds the control ticks [b·kRhoBlock, (b+1)·kRhoBlock), whatever
// the pieces. Small, so that a piece's partial blocks at its ends (evaluated even when the memo
// knows the blocks between) are few ticks.
constexpr std::int64_t kRhoBlock = 512;
// Ticks per EvaluateAtTimes call (the times' buffer; the expression runs in blocks of 64 inside).
constexpr std::int64_t kTicksPerCall = 8192;
// The memo's bound (block slots of all profiles, ~60 B each, so ~8 MB): past it, it starts
// again empty; a piece reaching past block kMemoBlocks (67 M ticks) is sampled without it.
constexpr std::size_t kMemoBlocks = std::size_t{1} << 17;

// What the check keeps of a run of ticks, per side of the PLOE range ([0] ρ ≤ 0, [1] ρ > 1):
// the first and the last tick there and the extreme value. Noting ticks in order, or merging
// the summaries of consecutive runs of ticks in order, gives the same summary: first is the
// earliest, last the latest, and std::min / std::max keep the first of equal values (0 and −0),
// so the extreme is the earliest extreme value however the ticks are grouped.
struct TickSummary {
  bool seen[2] = {false, false};
  std::int64_t first[2] = {0, 0}, last[2] = {0, 0};
  double worst[2] = {0, 0};

  // ρ = r at the ticks [k_first, k_last] (later than every tick noted so far).
  void Note(double r, std::int64_t k_first, std::int64_t k_last) {
    // NaN is the loop's business (it ends the run naming rhoN); here only the model's range.
    const int which = r <= 0 ? 0 : (r > 1 ? 1 : -1);
    if (which < 0) return;
    Merge(which, k_first, k_last, r);
  }
  // A later run of ticks.
  void Append(const TickSummary& later) {
    for (int which = 0; which < 2; ++which) {
      if (later.seen[which]) {
        Merge(which, later.first[which], later.last[which], later.worst[which]);
      }
    }
  }

 private:
  void Merge(int which, std::int64_t k_first, std::int64_t k_last, double r) {
    if (!seen[which]) {
      seen[which] = true;
      first[which] = k_first;
      worst[which] = r;
    }
    last[which] = k_last;
    worst[which] = which == 0 ? std::min(worst[which], r) : std::max(worst[which], r);
  }
};

// Block summaries of time-varying profiles, shared by every run of the process: a study's
// points (the Sweep builds them one after another) mostly repeat their fault profiles with other
// gains or other fault times, and a block's summary is a function of the profile's text, h, the
// held state (when the profile reads it) and the block's index alone: the ticks t_k = k·h and
// ρ(t_k) evaluated by the same code. One lookup per piece under a mutex; evaluation outside it.
class RhoBlockMemo {
 public:
  struct Entry {
    bool known{false};
    TickSummary summary;
  };
  static RhoBlockMemo& Get() {
    static RhoBlockMemo* const memo = new RhoBlockMemo();
    return *memo;
  }
  // The blocks [b0, b1) of `profile`, known or not.
  void Fetch(const std::string& profile, std::int64_t b0, std::int64_t b1,
             std::vector<Entry>* out) {
    out->assign(static_cast<std::size_t>(b1 - b0), Entry{});
    const absl::MutexLock lock(&mutex_);
    const auto p = blocks_.find(profile);
    if (p == blocks_.end()) return;
    const std::vector<Entry>& kept = p->second;
    for (std::int64_t b = b0; b < b1 && b < static_cast<std::int64_t>(kept.size()); ++b) {
      (*out)[static_cast<std::size_t>(b - b0)] = kept[static_cast<std::size_t>(b)];
    }
  }
  // Keeps the known entries of the blocks [b0, b0 + entries.size()).
  void Store(const std::string& profile, std::int64_t b0, const std::vector<Entry>& entries) {
    const auto b1 = b0 + static_cast<std::int64_t>(entries.size());
    const absl::MutexLock lock(&mutex_);
    // Bounded by the slots held (known or not: a profile's blocks are kept from block 0).
    const auto held = [&]() -> std::size_t {
      const auto p = blocks_.find(profile);
      return p == blocks_.end() ? 0 : p->second.size();
    };
    const auto wanted = static_cast<std::size_t>(b1);
    if (wanted > held() && slots_ + (wanted - held()) > kMemoBlocks) {
      blocks_.clear();
      slots_ = 0;
    }
    std::vector<Entry>& kept = blocks_[profile];
    if (kept.size() < wanted) {
      slots_ += wanted - kept.size();
      kept.resize(wanted);
    }
    for (std::size_t j = 0; j < entries.size(); ++j) {
      Entry& slot = kept[static_cast<std::size_t>(b0) + j];
      if (entries[j].known && !slot.known) slot = entries[j];
    }
  }
  void Clear() {
    const absl::MutexLock lock(&mutex_);
    blocks_.clear();
    slots_ = 0;
  }

 private:
  absl::Mutex mutex_;
  // Per profile, its blocks from 0 by index (unknown ones marked so).
  absl::flat_hash_map<std::string, std::vector<Entry>> blocks_ ABSL_GUARDED_BY(mutex_);
  std::size_t slots_ ABSL_GUARDED_BY(mutex_) = 0;  // entries of all profiles' vectors
};

// The memo's key of a profile: its text, then the bits of h and, when it reads the state, of
// (q0, q̇0) (its value is then a function of them too).
std::string ProfileKey(const scenes::FaultModel::RhoPiece& piece, double h,
                       const Eigen::VectorXd& q0, const Eigen::VectorXd& dq0) {
  std::string key = piece.rho;
  key.push_back('\0');
  const auto append = [&key](const double* v, std::size_t n) {
    key.append(reinterpret_cast<const char*>(v), n * sizeof(double));
  };
  append(&h, 1);
  if (piece.uses_state) {
    append(q0.data(), static_cast<std::size_t>(q0.size()));
    append(dq0.data(), static_cast<std::size_t>(dq0.size()));
  }
  return key;
}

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

void ClearRhoCheckMemo() { RhoBlockMemo::Get().Clear(); }

absl::StatusOr<std::vector<RhoViolation>> CheckRhoProfiles(
    scenes::FaultModel& faults, int m, double control_period, std::int64_t ticks,
    const Eigen::VectorXd& q0, const Eigen::VectorXd& dq0,
    const std::function<bool()>& cancelled) {
  const double h = control_period;
  std::vector<RhoViolation> out;
  std::vector<double> times(kTicksPerCall), values(kTicksPerCall);
  RhoBlockMemo& memo = RhoBlockMemo::Get();
  std::vector<RhoBlockMemo::Entry> entries;
  // Per actuator, piece by piece in time order (outside the pieces ρ = 1, inside the model):
  // a piece whose ρ does not read t is one value at (q0, q̇0) over all its ticks, checked once;
  // only a piece that reads t is sampled, at every one of its ticks, in blocks: the blocks it
  // covers whole from the memo (or evaluated and kept there), its partial blocks at its ends
  // evaluated. Uncached, the cost is the pieces plus the ticks of time-varying pieces; cached,
  // the pieces plus two blocks per time-varying piece.
  for (int i = 0; i < m; ++i) {
    TickSummary found;
    const std::vector<scenes::FaultModel::RhoPiece> pieces = faults.RhoPieces(i);
    for (std::size_t p = 0; p < pieces.size(); ++p) {
      const std::int64_t k0 = FirstTickAtOrAfter(pieces[p].t_start, h, ticks);
      const std::int64_t k1 = FirstTickAtOrAfter(pieces[p].t_end, h, ticks);
      if (k0 >= k1) continue;  // no tick falls in it
      const int piece = static_cast<int>(p);
      if (!pieces[p].uses_time) {
        found.Note(faults.PieceRho(i, piece, static_cast<double>(k0) * h, q0, dq0), k0, k1 - 1);
        continue;
      }
      const std::string key = ProfileKey(pieces[p], h, q0, dq0);
      // ρ at the ticks [first, first + count) in blocks (ExpressionContext::EvaluateAtTimes: the
      // same values as PieceRho tick by tick, tests/scenes/fault_model_test.cc, without a call
      // per tick), each noted into the summary `into(k)` gives for its tick k.
      // False when cancelled (before its next call): the caller returns at once, storing nothing
      // of the blocks it was sampling.
      const auto sample = [&](std::int64_t first, std::int64_t count, const auto& into) {
        for (std::int64_t done = 0; done < count; done += kTicksPerCall) {
          if (cancelled && cancelled()) return false;
          const auto n = static_cast<std::size_t>(std::min(kTicksPerCall, count - done));
          for (std::size_t j = 0; j < n; ++j) {
            times[j] = static_cast<double>(first + done + static_cast<std::int64_t>(j)) * h;
          }
          faults.PieceRhoAtTimes(i, piece, std::span<const double>(times.data(), n), q0, dq0,
                                 std::span<double>(values.data(), n));
          for (std::size_t j = 0; j < n; ++j) {
            const std::int64_t k = first + done + static_cast<std::int64_t>(j);
            into(k).Note(values[j], k, k);
          }
        }
        return true;
      };
      const auto stopped = [&] {
        return absl::CancelledError(absl::StrCat(
            "cancelled while checking faults.actuators[", i, "]'s rho before the run"));
      };
      const auto into_found = [&found](std::int64_t) -> TickSummary& { return found; };
      // [k0, k1) = a partial block up to b0·kRhoBlock, the whole blocks [b0, b1), a partial
      // block from b1·kRhoBlock (either partial one possibly empty; all of it partial when the
      // piece lies inside one block). A piece longer than the memo holds is sampled without it.
      const std::int64_t b0 = (k0 + kRhoBlock - 1) / kRhoBlock, b1 = k1 / kRhoBlock;
      if (b0 >= b1 || b1 > static_cast<std::int64_t>(kMemoBlocks)) {
        if (!sample(k0, k1 - k0, into_found)) return stopped();
        continue;
      }
      if (!sample(k0, b0 * kRhoBlock - k0, into_found)) return stopped();
      memo.Fetch(key, b0, b1, &entries);
      const auto into_entry = [&](std::int64_t k) -> TickSummary& {
        return entries[static_cast<std::size_t>(k / kRhoBlock - b0)].summary;
      };
      // Runs of blocks the memo does not know, each in as few bulk calls as it can.
      bool evaluated = false;
      for (std::int64_t b = b0; b < b1;) {
        if (entries[static_cast<std::size_t>(b - b0)].known) {
          ++b;
          continue;
        }
        std::int64_t end = b;
        while (end < b1 && !entries[static_cast<std::size_t>(end - b0)].known) ++end;
        if (!sample(b * kRhoBlock, (end - b) * kRhoBlock, into_entry)) return stopped();
        for (std::int64_t u = b; u < end; ++u) entries[static_cast<std::size_t>(u - b0)].known = true;
        evaluated = true;
        b = end;
      }
      for (const RhoBlockMemo::Entry& entry : entries) found.Append(entry.summary);
      if (evaluated) memo.Store(key, b0, entries);
      if (!sample(b1 * kRhoBlock, k1 - b1 * kRhoBlock, into_found)) return stopped();
    }
    for (int which = 0; which < 2; ++which) {
      if (!found.seen[which]) continue;
      out.push_back({i, static_cast<double>(found.first[which]) * h,
                     static_cast<double>(found.last[which]) * h, found.worst[which], which == 0});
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
