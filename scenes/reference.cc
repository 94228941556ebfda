#include "scenes/reference.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "base/check.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "scenes/step_blocks.h"

namespace armbench::scenes {

struct Reference::Impl {
  ReferenceSpec::Kind kind{ReferenceSpec::Kind::kSinusoid};
  int m{0};
  std::vector<Sinusoid> sinusoids;
  ExpressionContext context{0};                       // expressions of t only
  std::vector<int> position, velocity, acceleration;  // expression indices, m each

  // SetStepTimes (expressions): the values at the block's steps, row by row (q, then q̇, then q̈,
  // m each), and whether a row's values are all finite.
  static constexpr int kRows = StepBlocks::kRows;
  StepBlocks steps;
  std::vector<double> block;
  std::array<bool, kRows> row_finite{};
  std::array<double, kRows> column{};  // one expression over the block

  void FillBlock(std::span<const double> times);
};

void Reference::Impl::FillBlock(std::span<const double> times) {
  const auto width = static_cast<std::size_t>(3 * m);
  const auto mm = static_cast<std::size_t>(m);
  const Eigen::VectorXd none = Eigen::VectorXd::Zero(0);  // expressions of t only
  const std::vector<int>* lists[] = {&position, &velocity, &acceleration};
  for (std::size_t d = 0; d < 3; ++d) {
    for (std::size_t i = 0; i < mm; ++i) {
      const std::span<double> values(column.data(), times.size());
      context.EvaluateAtTimes((*lists[d])[i], times, none, none, values);
      for (std::size_t j = 0; j < times.size(); ++j) block[j * width + d * mm + i] = values[j];
    }
  }
  for (std::size_t j = 0; j < times.size(); ++j) {
    const double* row = block.data() + j * width;
    row_finite[j] = std::all_of(row, row + width, [](double x) { return std::isfinite(x); });
  }
}

Reference::Reference() : impl_(std::make_unique<Impl>()) {}
Reference::~Reference() = default;

absl::StatusOr<std::unique_ptr<Reference>> Reference::Create(
    const ReferenceSpec& spec, int m, const base::FieldPath& path,
    const std::map<std::string, double>& constants) {
  using absl::StrCat;
  using base::Check;
  if (m < 1) return Check::Invalid(path, StrCat("joint count must be >= 1, got ", m));
  const std::size_t mm = static_cast<std::size_t>(m);
  std::unique_ptr<Reference> ref(new Reference());
  Impl& impl = *ref->impl_;
  impl.kind = spec.kind;
  impl.m = m;
  impl.context.SetConstants(constants);  // a scenario's params, by name

  switch (spec.kind) {
    case ReferenceSpec::Kind::kSinusoid: {
      if (spec.sinusoids.size() != mm) {
        return Check::Invalid(path.Field("sinusoids"), StrCat(spec.sinusoids.size(),
                                                              " sinusoids for a ", m,
                                                              "-joint plant"));
      }
      for (std::size_t i = 0; i < mm; ++i) {
        const Sinusoid& s = spec.sinusoids[i];
        const std::pair<const char*, double> fields[] = {{"offset", s.offset},
                                                         {"amplitude", s.amplitude},
                                                         {"omega", s.omega},
                                                         {"phase", s.phase}};
        for (const auto& [name, value] : fields) {
          if (absl::Status st = Check::Finite(path.Field("sinusoids").Index(i).Field(name), value);
              !st.ok()) {
            return st;
          }
        }
        // q_d, q̇_d and q̈_d are then finite at every t (their bounds |c| + |A|, |A·ω|, |A·ω²|):
        // a reference that overflows is an input, not a divergence.
        const double bounds[] = {std::abs(s.offset) + std::abs(s.amplitude),
                                 std::abs(s.amplitude * s.omega),
                                 std::abs(s.amplitude * s.omega * s.omega)};
        if (!std::all_of(std::begin(bounds), std::end(bounds),
                         [](double b) { return std::isfinite(b); })) {
          return Check::Invalid(
              path.Field("sinusoids").Index(i),
              StrCat("q_d = offset + amplitude·sin(omega·t + phase) and its derivatives up to "
                     "amplitude·omega² must be finite, got offset ",
                     s.offset, ", amplitude ", s.amplitude, ", omega ", s.omega));
        }
      }
      impl.sinusoids = spec.sinusoids;
      return ref;
    }
    case ReferenceSpec::Kind::kExpression: {
      if (spec.positions.size() != mm) {
        return Check::Invalid(path.Field("positions"), StrCat(spec.positions.size(),
                                                              " expressions for a ", m,
                                                              "-joint plant"));
      }
      const std::pair<const char*, const std::vector<std::string>*> derivatives[] = {
          {"velocities", &spec.velocities}, {"accelerations", &spec.accelerations}};
      for (const auto& [name, list] : derivatives) {
        if (list->size() != mm) {
          return Check::Invalid(path.Field(name),
                                StrCat("required with ", path.Field("positions").str(), " (", m,
                                       " expressions), got ", list->size()));
        }
      }
      const std::pair<const char*, const std::vector<std::string>*> all[] = {
          {"positions", &spec.positions},
          {"velocities", &spec.velocities},
          {"accelerations", &spec.accelerations}};
      std::vector<int>* out[] = {&impl.position, &impl.velocity, &impl.acceleration};
      for (int k = 0; k < 3; ++k) {
        out[k]->reserve(mm);
        for (std::size_t i = 0; i < mm; ++i) {
          absl::StatusOr<int> index = impl.context.Compile(
              (*all[k].second)[i], path.Field(all[k].first).Index(i).str());
          if (!index.ok()) return index.status();
          out[k]->push_back(*index);
        }
      }
      return ref;
    }
  }
  return Check::Invalid(path.Field("kind"), "unknown kind");
}

bool Reference::Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> dq,
                         Eigen::Ref<Eigen::VectorXd> ddq) {
  Impl& impl = *impl_;
  assert(q.size() == impl.m && dq.size() == impl.m && ddq.size() == impl.m);
  if (const int r = impl.steps.on()
                        ? impl.steps.Row(t, [&impl](auto times) { impl.FillBlock(times); })
                        : -1;
      r >= 0) {
    const double* row = impl.block.data() + static_cast<std::ptrdiff_t>(r) * 3 * impl.m;
    for (int i = 0; i < impl.m; ++i) {
      q[i] = row[i];
      dq[i] = row[impl.m + i];
      ddq[i] = row[2 * impl.m + i];
    }
    return impl.row_finite[static_cast<std::size_t>(r)];
  }
  if (impl.kind == ReferenceSpec::Kind::kSinusoid) {
    // q = c + A sin(ωt + φ), q̇ = Aω cos(ωt + φ), q̈ = −Aω² sin(ωt + φ).
    for (int i = 0; i < impl.m; ++i) {
      const Sinusoid& s = impl.sinusoids[static_cast<std::size_t>(i)];
      const double arg = s.omega * t + s.phase;
      const double sn = std::sin(arg);
      const double cs = std::cos(arg);
      q[i] = s.offset + s.amplitude * sn;
      dq[i] = s.amplitude * s.omega * cs;
      ddq[i] = -s.amplitude * s.omega * s.omega * sn;
    }
  } else {
    impl_->context.SetTime(t);
    for (int i = 0; i < impl.m; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      q[i] = impl.context.Evaluate(impl.position[k]);
      dq[i] = impl.context.Evaluate(impl.velocity[k]);
      ddq[i] = impl.context.Evaluate(impl.acceleration[k]);
    }
  }
  return q.allFinite() && dq.allFinite() && ddq.allFinite();
}

void Reference::SetStepTimes(double dt) {
  // Expressions only: sinusoids cost their sincos either way, and computing them ahead measured
  // no faster (BM_StepRatios).
  impl_->steps.Reset(impl_->kind == ReferenceSpec::Kind::kExpression ? dt : 0.0);
  impl_->block.assign(impl_->steps.on() ? static_cast<std::size_t>(3 * impl_->m * Impl::kRows) : 0,
                      0.0);
}

}  // namespace armbench::scenes
