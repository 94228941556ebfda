#pragma once
// The desired trajectory q_d(t) with its derivatives: exact for sinusoids, given for expressions
// (never finite differences).

#include <Eigen/Core>
#include <map>
#include <memory>

#include "absl/status/statusor.h"
#include "base/field_path.h"
#include "scenes/expression.h"
#include "scenes/specs.h"

namespace armbench::scenes {

class Reference {
 public:
  /// m: joint count; errors name "reference.sinusoids[1].omega" etc.
  /// Errors name the field under `path`.
  static absl::StatusOr<std::unique_ptr<Reference>> Create(
      const ReferenceSpec& spec, int m,
      const base::FieldPath& path = base::FieldPath().Field("reference"),
      const std::map<std::string, double>& constants = {});
  ~Reference();
  /// q, dq, ddq: dim m. Returns false if any value is non-finite.
  bool Evaluate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> dq,
                Eigen::Ref<Eigen::VectorXd> ddq);

  /// Tells the reference that Evaluate() is called at the loop's times k·dt (StepBlocks): an
  /// expression reference is then evaluated a block of steps ahead (ExpressionContext::
  /// EvaluateAtTimes), the same bits as per call. Any other time, and sinusoids, are evaluated
  /// per call. dt ≤ 0 turns it off.
  void SetStepTimes(double dt);

 private:
  Reference();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armbench::scenes
