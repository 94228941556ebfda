#pragma once
// Formulas as the paper writes them ("0.9+0.1*sin(t)"), parsed once with muparser and evaluated
// per step. One context per run: muparser parsers are not thread-safe.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"


namespace armbench::scenes {

/// The variables expressions may use: t, q1..qm, dq1..dqm. Compiled expressions read them from
/// here, so Set() once and evaluate many.
class ExpressionContext {
 public:
  explicit ExpressionContext(int m);
  ~ExpressionContext();
  ExpressionContext(const ExpressionContext&) = delete;
  ExpressionContext& operator=(const ExpressionContext&) = delete;

  int dof() const;
  void Set(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
           const Eigen::Ref<const Eigen::VectorXd>& dq);
  void SetTime(double t);

  /// Parses `text`; `field` names it in errors ("faults.actuators[0][1].rho: unknown variable
  /// 'x' (known: t, q1..q3, dq1..dq3)"). Returns an index for Evaluate().
  absl::StatusOr<int> Compile(std::string_view text, std::string_view field);

  /// Value of expression `index` at the current variables. May be non-finite: callers check.
  double Evaluate(int index) const;

  /// True when expression `index` reads t (else its value depends on the state alone: muparser's
  /// functions are pure, it has no random one).
  bool UsesTime(int index) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armbench::scenes
