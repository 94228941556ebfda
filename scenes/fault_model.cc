#include "scenes/fault_model.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <charconv>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

#include "base/check.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "scenes/step_blocks.h"

namespace armbench::scenes {
// Named (not only anonymous): the scenes library is a unity build, so helpers of different files
// share one translation unit.
namespace fault_model_internal {

// One [t_start, t_end) piece of ρ_i, ε_i, compiled.
struct CompiledSegment {
  double t_start;
  double t_end;
  int rho;      // expression index
  int epsilon;  // expression index
};

struct Actuator {
  std::vector<CompiledSegment> segments;  // sorted by t_start, disjoint
  // Index of the last segment with t_start ≤ t at the previous call (−1: none). Moves forward as
  // t grows and backward if t goes back (after a reset), so a lookup is O(1) amortised.
  int cursor{-1};

  // The segment containing t, or null (healthy).
  const CompiledSegment* Active(double t) {
    const int n = static_cast<int>(segments.size());
    while (cursor + 1 < n && segments[static_cast<std::size_t>(cursor + 1)].t_start <= t) ++cursor;
    while (cursor >= 0 && segments[static_cast<std::size_t>(cursor)].t_start > t) --cursor;
    if (cursor < 0) return nullptr;
    const CompiledSegment& s = segments[static_cast<std::size_t>(cursor)];
    return t < s.t_end ? &s : nullptr;
  }
};

// Shortest round-trip digits: two segments 1e-9 apart must not print as the same interval.
std::string Interval(double a, double b) {
  char text[64];
  char* end = text;
  *end++ = '[';
  end = std::to_chars(end, text + sizeof(text), a).ptr;
  *end++ = ',';
  *end++ = ' ';
  end = std::to_chars(end, text + sizeof(text), b).ptr;
  *end++ = ')';
  return std::string(text, end);
}

}  // namespace fault_model_internal

struct FaultModel::Impl {
  explicit Impl(int dof) : m(dof), context(dof), zeros(Eigen::VectorXd::Zero(dof)) {}
  int m;
  double polarity{1.0};
  ExpressionContext context;
  std::vector<fault_model_internal::Actuator> actuators;  // m entries (no segments: healthy)
  std::vector<int> disturbance;                           // m expression indices, or empty
  Eigen::VectorXd saturation;                             // m limits, or empty
  double first_fault_time{kForever};
  int disturbance_error{-1};  // first non-finite τ_d component seen, or −1

  // SetStepTimes: ρ and ε of the actuators whose pieces read no state (`ahead`), evaluated at the
  // block of steps of `steps`.
  static constexpr int kRows = kBlockSteps;
  StepBlocks steps;  // off: per call
  std::vector<bool> ahead;  // per actuator
  bool any_ahead{false};
  std::vector<double> block_rho, block_epsilon;  // m × kRows, actuator by actuator
  Eigen::VectorXd zeros;  // the state EvaluateAtTimes is given (these expressions never read it)
  // The expressions evaluated per step at step times (τ_d, and ρ, ε of the actuators not ahead):
  // by expression index, its PartCount (−1: not split, or not one of them) and its parts at the
  // block's rows (kRows × PartCount, row by row). RememberBlockValues is only needed for those
  // not split (any_unsplit).
  std::vector<int> part_count;
  std::vector<std::vector<double>> block_parts;
  bool any_split{false};
  bool any_unsplit{false};

  // Evaluates the block at its step times.
  void FillBlock(std::span<const double> times);
  // Expression e at the current variables: with its parts at block row `row` when split.
  double EvaluateAtRow(int e, int row) {
    const int parts = row >= 0 ? part_count[static_cast<std::size_t>(e)] : -1;
    if (parts < 0) return context.Evaluate(e);
    const double* values =
        parts == 0 ? nullptr
                   : block_parts[static_cast<std::size_t>(e)].data() +
                         static_cast<std::ptrdiff_t>(row) * parts;
    return context.EvaluateWithParts(e, values);
  }
  // The parts of expression e (when split) at block rows [first, first + times.size()).
  void FillParts(int e, int first, std::span<const double> times) {
    const int parts = part_count[static_cast<std::size_t>(e)];
    if (parts <= 0) return;
    const auto count = static_cast<std::size_t>(parts);
    context.EvaluatePartsAtTimes(
        e, times,
        std::span<double>(block_parts[static_cast<std::size_t>(e)].data() +
                              static_cast<std::size_t>(first) * count,
                          times.size() * count));
  }
};

void FaultModel::Impl::FillBlock(std::span<const double> times) {
  for (const int e : disturbance) FillParts(e, 0, times);
  for (int a = 0; a < m; ++a) {
    auto& actuator = actuators[static_cast<std::size_t>(a)];
    // An actuator that reads the state: only the parts of its pieces, the rest per step.
    const bool values = ahead[static_cast<std::size_t>(a)];
    if (!values && (!any_split || actuator.segments.empty())) continue;
    // (block_rho and block_epsilon hold only when some actuator is ahead.)
    double* rho = values ? block_rho.data() + static_cast<std::ptrdiff_t>(a) * kRows : nullptr;
    double* epsilon =
        values ? block_epsilon.data() + static_cast<std::ptrdiff_t>(a) * kRows : nullptr;
    // Runs of the block's steps in one piece (or in none: healthy).
    for (int i = 0; i < kRows;) {
      const fault_model_internal::CompiledSegment* piece =
          actuator.Active(times[static_cast<std::size_t>(i)]);
      int end = i + 1;
      while (end < kRows && actuator.Active(times[static_cast<std::size_t>(end)]) == piece) ++end;
      const auto n = static_cast<std::size_t>(end - i);
      const auto run = times.subspan(static_cast<std::size_t>(i), n);
      if (!values) {
        if (piece != nullptr) {
          FillParts(piece->rho, i, run);
          FillParts(piece->epsilon, i, run);
        }
      } else if (piece == nullptr) {
        std::fill_n(rho + i, n, 1.0);
        std::fill_n(epsilon + i, n, 0.0);
      } else {
        context.EvaluateAtTimes(piece->rho, run, zeros, zeros, std::span<double>(rho + i, n));
        context.EvaluateAtTimes(piece->epsilon, run, zeros, zeros,
                                std::span<double>(epsilon + i, n));
      }
      i = end;
    }
  }
}

FaultModel::FaultModel(int m) : impl_(std::make_unique<Impl>(m)) {}
FaultModel::~FaultModel() = default;

absl::StatusOr<std::unique_ptr<FaultModel>> FaultModel::Create(
    const FaultScenarioSpec& spec, int m, const base::FieldPath& path,
    const std::map<std::string, double>& constants) {
  using absl::StrCat;
  using base::Check;
  if (m < 1) return Check::Invalid(path, StrCat("actuator count must be >= 1, got ", m));
  if (spec.polarity != 1.0 && spec.polarity != -1.0) {
    return Check::Violated(path.Field("polarity"), "+1 or -1", spec.polarity);
  }
  const std::size_t mm = static_cast<std::size_t>(m);
  if (!spec.actuators.empty() && spec.actuators.size() != mm) {
    return Check::Invalid(path.Field("actuators"),
                          StrCat(spec.actuators.size(), " actuators for a ", m,
                                 "-joint plant (give 0 or ", m, ")"));
  }
  if (!spec.disturbances.empty() && spec.disturbances.size() != mm) {
    return Check::Invalid(path.Field("disturbances"),
                          StrCat(spec.disturbances.size(), " expressions for a ", m,
                                 "-joint plant (give 0 or ", m, ")"));
  }
  const std::size_t ns = spec.saturation_limits.size();
  if (ns != 0 && ns != 1 && ns != mm) {
    return Check::Invalid(path.Field("saturation_limits"),
                          StrCat(ns, " limits for a ", m, "-joint plant (give 0, 1 or ", m, ")"));
  }

  std::unique_ptr<FaultModel> model(new FaultModel(m));
  Impl& impl = *model->impl_;
  impl.context.SetConstants(constants);  // a scenario's params, by name
  impl.polarity = spec.polarity;

  for (std::size_t i = 0; i < ns; ++i) {
    const double limit = spec.saturation_limits[i];
    if (absl::Status st = Check::Positive(path.Field("saturation_limits").Index(i), limit);
        !st.ok()) {
      return st;
    }
  }
  if (ns == 1) {
    impl.saturation = Eigen::VectorXd::Constant(m, spec.saturation_limits[0]);
  } else if (ns == mm) {
    impl.saturation = Eigen::Map<const Eigen::VectorXd>(spec.saturation_limits.data(), m);
  }

  impl.actuators.resize(mm);
  for (std::size_t a = 0; a < spec.actuators.size(); ++a) {
    const std::vector<FaultSegment>& segs = spec.actuators[a].segments;
    const base::FieldPath segments = path.Field("actuators").Index(a).Field("segments");
    for (std::size_t j = 0; j < segs.size(); ++j) {
      const FaultSegment& s = segs[j];
      if (absl::Status st = Check::NonNegative(segments.Index(j).Field("t_start"), s.t_start);
          !st.ok()) {
        return st;
      }
      // Refuses NaN; +Inf (forever) is allowed.
      if (absl::Status st =
              Check::Greater(segments.Index(j).Field("t_end"), s.t_end, "t_start", s.t_start);
          !st.ok()) {
        return st;
      }
    }
    // Segments may be listed in any order; they must not overlap once sorted by t_start.
    std::vector<std::size_t> order(segs.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
      return segs[x].t_start < segs[y].t_start;
    });
    for (std::size_t k = 1; k < order.size(); ++k) {
      const FaultSegment& prev = segs[order[k - 1]];
      const FaultSegment& cur = segs[order[k]];
      if (cur.t_start < prev.t_end) {
        return Check::Invalid(
            segments.Index(order[k]),
            StrCat(fault_model_internal::Interval(cur.t_start, cur.t_end), " overlaps ",
                   segments.Index(order[k - 1]).str(), " ",
                   fault_model_internal::Interval(prev.t_start, prev.t_end)));
      }
    }
    auto& act = impl.actuators[a];
    act.segments.reserve(segs.size());
    for (std::size_t j : order) {
      const FaultSegment& s = segs[j];
      const base::FieldPath field = segments.Index(j);
      absl::StatusOr<int> rho = impl.context.Compile(s.rho, field.Field("rho").str());
      if (!rho.ok()) return rho.status();
      absl::StatusOr<int> eps = impl.context.Compile(s.epsilon, field.Field("epsilon").str());
      if (!eps.ok()) return eps.status();
      act.segments.push_back({s.t_start, s.t_end, *rho, *eps});
      if (s.t_start > 0.0) impl.first_fault_time = std::min(impl.first_fault_time, s.t_start);
      if (s.t_end > 0.0 && std::isfinite(s.t_end)) {
        impl.first_fault_time = std::min(impl.first_fault_time, s.t_end);
      }
    }
  }

  impl.disturbance.reserve(spec.disturbances.size());
  for (std::size_t i = 0; i < spec.disturbances.size(); ++i) {
    absl::StatusOr<int> d = impl.context.Compile(spec.disturbances[i],
                                                 path.Field("disturbances").Index(i).str());
    if (!d.ok()) return d.status();
    impl.disturbance.push_back(*d);
  }
  return model;
}

std::string FaultModel::NonFinite::name() const {
  const char* prefix = signal == Signal::kRho       ? "rho"
                       : signal == Signal::kEpsilon ? "epsilon"
                                                    : "ua";
  return absl::StrCat(prefix, actuator + 1);
}

std::optional<FaultModel::NonFinite> FaultModel::Apply(
    double t, const Eigen::Ref<const Eigen::VectorXd>& q,
    const Eigen::Ref<const Eigen::VectorXd>& dq, const Eigen::Ref<const Eigen::VectorXd>& u,
    Eigen::Ref<Eigen::VectorXd> u_a, Eigen::Ref<Eigen::VectorXd> rho) {
  Impl& impl = *impl_;
  assert(u.size() == impl.m && u_a.size() == impl.m && rho.size() == impl.m);
  const int row = impl.any_ahead || impl.any_split
                      ? impl.steps.Row(t, [&impl](auto times) { impl.FillBlock(times); })
                      : -1;
  // An expression evaluated per step whole reads sin(t), cos(t), … evaluated ahead (only a pure
  // function's value).
  if (impl.any_unsplit) impl.context.RememberBlockValues(row);
  impl.context.Set(t, q, dq);
  const bool saturated = impl.saturation.size() != 0;
  for (int i = 0; i < impl.m; ++i) {
    double r = 1.0, e = 0.0;
    if (row >= 0 && impl.ahead[static_cast<std::size_t>(i)]) {
      const std::ptrdiff_t at = static_cast<std::ptrdiff_t>(i) * Impl::kRows + row;
      r = impl.block_rho[static_cast<std::size_t>(at)];
      e = impl.block_epsilon[static_cast<std::size_t>(at)];
    } else if (const auto* s = impl.actuators[static_cast<std::size_t>(i)].Active(t)) {
      r = impl.EvaluateAtRow(s->rho, row);
      e = impl.EvaluateAtRow(s->epsilon, row);
    }
    rho[i] = r;
    if (!std::isfinite(r)) return NonFinite{NonFinite::Signal::kRho, i};
    if (!std::isfinite(e)) return NonFinite{NonFinite::Signal::kEpsilon, i};
    // Checked before saturation so that an infinite control is not clamped into a finite one.
    double ua = impl.polarity * r * u[i] + e;
    if (!std::isfinite(ua)) {
      u_a[i] = ua;
      return NonFinite{NonFinite::Signal::kAppliedInput, i};
    }
    if (saturated) ua = std::clamp(ua, -impl.saturation[i], impl.saturation[i]);
    u_a[i] = ua;
  }
  return std::nullopt;
}

void FaultModel::SetStepTimes(double dt) {
  Impl& impl = *impl_;
  impl.steps.Reset(dt);
  impl.ahead.assign(static_cast<std::size_t>(impl.m), false);
  impl.any_ahead = false;
  for (std::size_t a = 0; a < impl.actuators.size(); ++a) {
    const auto& segments = impl.actuators[a].segments;
    const bool ahead = !segments.empty() && std::none_of(segments.begin(), segments.end(),
                                                         [&](const auto& s) {
                                                           return impl.context.UsesState(s.rho) ||
                                                                  impl.context.UsesState(s.epsilon);
                                                         });
    impl.ahead[a] = ahead;
    impl.any_ahead = impl.any_ahead || ahead;
  }
  const auto values = static_cast<std::size_t>(impl.m) * Impl::kRows;
  impl.block_rho.assign(impl.any_ahead ? values : 0, 0.0);
  impl.block_epsilon.assign(impl.any_ahead ? values : 0, 0.0);
  // The expressions evaluated per step: τ_d and the pieces of the actuators not ahead.
  std::vector<int> per_step(impl.disturbance);
  for (std::size_t a = 0; a < impl.actuators.size(); ++a) {
    if (impl.ahead[a]) continue;
    for (const auto& segment : impl.actuators[a].segments) {
      per_step.push_back(segment.rho);
      per_step.push_back(segment.epsilon);
    }
  }
  const int expressions =
      per_step.empty() ? 0 : *std::max_element(per_step.begin(), per_step.end()) + 1;
  impl.part_count.assign(static_cast<std::size_t>(expressions), -1);
  impl.block_parts.assign(static_cast<std::size_t>(expressions), {});
  impl.any_split = impl.any_unsplit = false;
  if (!impl.steps.on()) return;
  for (const int e : per_step) {
    const int parts = impl.context.PartCount(e);
    impl.part_count[static_cast<std::size_t>(e)] = parts;
    impl.block_parts[static_cast<std::size_t>(e)].assign(
        static_cast<std::size_t>(std::max(parts, 0)) * Impl::kRows, 0.0);
    impl.any_split = impl.any_split || parts >= 0;
    impl.any_unsplit = impl.any_unsplit || parts < 0;
  }
}

void FaultModel::Rho(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                     const Eigen::Ref<const Eigen::VectorXd>& dq, Eigen::Ref<Eigen::VectorXd> rho) {
  Impl& impl = *impl_;
  assert(rho.size() == impl.m);
  impl.context.Set(t, q, dq);
  for (int i = 0; i < impl.m; ++i) {
    const auto* s = impl.actuators[static_cast<std::size_t>(i)].Active(t);
    rho[i] = s ? impl.context.Evaluate(s->rho) : 1.0;
  }
}

std::vector<FaultModel::RhoPiece> FaultModel::RhoPieces(int i) const {
  std::vector<RhoPiece> pieces;
  if (i < 0 || i >= impl_->m) return pieces;
  for (const auto& s : impl_->actuators[static_cast<std::size_t>(i)].segments) {
    pieces.push_back({s.t_start, s.t_end, impl_->context.UsesTime(s.rho),
                      impl_->context.UsesState(s.rho), impl_->context.Text(s.rho)});
  }
  return pieces;
}

double FaultModel::PieceRho(int i, int piece, double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& dq) {
  Impl& impl = *impl_;
  assert(i >= 0 && i < impl.m);
  const auto& segments = impl.actuators[static_cast<std::size_t>(i)].segments;
  assert(piece >= 0 && static_cast<std::size_t>(piece) < segments.size());
  impl.context.Set(t, q, dq);
  return impl.context.Evaluate(segments[static_cast<std::size_t>(piece)].rho);
}

void FaultModel::PieceRhoAtTimes(int i, int piece, std::span<const double> times,
                                 const Eigen::Ref<const Eigen::VectorXd>& q,
                                 const Eigen::Ref<const Eigen::VectorXd>& dq,
                                 std::span<double> out) {
  Impl& impl = *impl_;
  assert(i >= 0 && i < impl.m);
  const auto& segments = impl.actuators[static_cast<std::size_t>(i)].segments;
  assert(piece >= 0 && static_cast<std::size_t>(piece) < segments.size());
  impl.context.EvaluateAtTimes(segments[static_cast<std::size_t>(piece)].rho, times, q, dq, out);
}

void FaultModel::Evaluate(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                          const Eigen::Ref<const Eigen::VectorXd>& dq,
                          Eigen::Ref<Eigen::VectorXd> out) {
  Impl& impl = *impl_;
  if (impl.disturbance.empty()) {
    out.setZero();
    return;
  }
  // Right after Apply() at a step time: the parts are those of this time's block row.
  const int row = impl.any_split ? impl.steps.LastRow(t) : -1;
  impl.context.Set(t, q, dq);
  for (std::size_t i = 0; i < impl.disturbance.size(); ++i) {
    const double value = impl.EvaluateAtRow(impl.disturbance[i], row);
    if (!std::isfinite(value) && impl.disturbance_error < 0) {
      impl.disturbance_error = static_cast<int>(i);
    }
    out[static_cast<Eigen::Index>(i)] = value;
  }
}

bool FaultModel::has_disturbance() const { return !impl_->disturbance.empty(); }
int FaultModel::disturbance_error() const { return impl_->disturbance_error; }
void FaultModel::ClearDisturbanceError() { impl_->disturbance_error = -1; }

const Eigen::VectorXd& FaultModel::saturation_limits() const { return impl_->saturation; }

double FaultModel::first_fault_time() const { return impl_->first_fault_time; }

}  // namespace armbench::scenes
