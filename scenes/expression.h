#pragma once
// Formulas as the paper writes them ("0.9+0.1*sin(t)"), parsed once with muparser and evaluated
// per step. One context per run: muparser parsers are not thread-safe.

#include <Eigen/Core>
#include <map>
#include <memory>
#include <span>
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

  /// Named numbers every expression compiled after this call may use as constants (a scenario's
  /// params: "t_fault"); muparser folds them into the expression. Names must be identifiers other
  /// than the variables' (config checks a scenario's: translate.cc).
  void SetConstants(const std::map<std::string, double>& constants);

  void Set(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
           const Eigen::Ref<const Eigen::VectorXd>& dq);
  void SetTime(double t);

  /// Parses `text`; `field` names it in errors ("faults.actuators[0][1].rho: unknown variable
  /// 'x' (known: t, q1..q3, dq1..dq3)"). Returns an index for Evaluate().
  absl::StatusOr<int> Compile(std::string_view text, std::string_view field);

  /// Value of expression `index` at the current variables. May be non-finite: callers check.
  /// Not const: muparser's Eval() writes its parser's stack, and sin, cos, tanh and exp their
  /// per-thread memo.
  double Evaluate(int index);

  /// True when expression `index` reads t (else its value depends on the state alone: muparser's
  /// functions are pure, it has no random one).
  bool UsesTime(int index) const;

  /// True when expression `index` reads q or q̇ (else it is a function of t alone).
  bool UsesState(int index) const;

  /// The text expression `index` was compiled from ("" for an unknown index).
  const std::string& Text(int index) const;

  /// Values EvaluateAtTimes computes per pass over the bytecode.
  static constexpr int kBlockValues = 64;

  /// Expression `index` at every time of `times` with the state held at (q, q̇), into `out`
  /// (same size). muparser's bytecode of the expression run kBlockValues values at a time, each
  /// token one operation over all of them (where Evaluate() dispatches every token per value),
  /// and one-argument functions computed once per argument across the expressions of a block
  /// (cos(t) of two expressions at the same times). Bit for bit what SetTime(times[i]) (state
  /// (q, q̇)) and Evaluate(index) give: the same IEEE operations in the same order, the same
  /// functions. Expressions with a token it does not run (the ternary ?:) are evaluated value by
  /// value. Leaves the context's variables as they were. Non-finite values as they are.
  void EvaluateAtTimes(int index, std::span<const double> times,
                       const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& dq, std::span<double> out);

  /// Splitting an expression that reads the state, for the loop's τ_d = 0.02*dq1*sin(t): its
  /// largest sub-expressions of t alone that compute something ("sin(t)") are its parts,
  /// evaluated ahead at a block of step times by EvaluatePartsAtTimes; EvaluateWithParts
  /// evaluates the rest at each step with the parts' values at that time. The number of parts of
  /// expression `index` (an expression of t alone is one part); −1 when it has a token the block
  /// runner does not run (the ternary ?:), which leaves it to Evaluate().
  int PartCount(int index) const;

  /// The parts of expression `index` (PartCount ≥ 0) at each time of `times`: part p at
  /// times[j] into out[j·PartCount + p] (out has times.size()·PartCount values). Bit for bit
  /// what the expression computes for them at that time; one-argument functions shared with the
  /// block's other expressions as in EvaluateAtTimes. Allocates nothing.
  void EvaluatePartsAtTimes(int index, std::span<const double> times, std::span<double> out);

  /// Expression `index` at the current variables (Set) with its parts' values `parts` (PartCount
  /// values, those EvaluatePartsAtTimes gave at the current time): bit for bit Evaluate(index).
  /// Evaluate(index) itself when PartCount(index) is −1. Allocates nothing.
  double EvaluateWithParts(int index, const double* parts);

  /// Hands value `row` of the functions EvaluateAtTimes kept (sin, cos, tanh, exp of the last
  /// blocks' arguments) to the per-step remembering ones, so that Evaluate() of another
  /// expression with the same function and argument takes it (τ_d's sin(t) after ρ's sin(t) was
  /// evaluated ahead). Values only ever come from the same function of the same argument.
  void RememberBlockValues(int row);

  /// For the differential test (tests/scenes/expression_test.cc): the operations the block and
  /// the one-value runners run, by the names of muparser's bytecode tokens ("cmVARMUL"; a
  /// function call by its argument count: "cmFUNC/1", "cmFUNC/2", "cmFUNC/n" for any count),
  /// from the runners' own table.
  static std::vector<std::string_view> RunnerOperations();
  enum class Program {
    kWhole,  ///< the expression's program: what EvaluateAtTimes runs
    kRest,   ///< the rest of its split: what EvaluateWithParts runs, its parts' loads not listed
  };
  /// The runners' operations of expression `index`'s `program`, in order; empty when the
  /// expression is left to Evaluate() (PartCount −1) or unknown.
  std::vector<std::string_view> ProgramOperations(int index, Program program) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armbench::scenes
