#pragma once
// A control law evaluated outside the simulation (by a Control client), as a
// controllers::Controller the closed loop runs like any built-in law.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "controllers/controller.h"

namespace armbench::server {

/// u = κ(t, q, q̇, q_d, q̇_d, q̈_d) computed remotely: compute() hands the observation to
/// `exchange`, which returns the remote answer, and takes it as u when it has m finite entries
/// (and as the declared states' values when it has as many as they need).
/// The first failure (the exchange fails, or the answer is refused) is kept in status(); from
/// then on u holds its last accepted value and no more exchanges happen, so the caller's
/// cancellation check ends the run. The law's own signals are those the client declares
/// (ControlStart.states; none: its records have no s, ζ, θ̂ or ħ columns), and each answer
/// carries their values, recorded like a built-in law's; the states themselves live with the
/// client: reset() has nothing to restore. An answer may hold for more ticks (the batched
/// lockstep, Answer::hold_ticks): those ticks take its u and states without an exchange.
///
/// A run advanced piece by piece (sim::Simulation::Advance) stops at a tick whose exchange
/// would wait: ready() is false there until AnswerArrived() says the client's answer is in, so
/// the exchange only takes it. Run() does not stop: its exchanges wait for their answers.
class RemoteController final : public controllers::Controller {
 public:
  /// The remote answer for one tick: views valid until the next call.
  struct Answer {
    std::span<const double> u;       ///< m values
    std::span<const double> states;  ///< the declared states' values, in states() order
    /// The next hold_ticks ticks take the same u and states without an exchange.
    std::int64_t hold_ticks{0};
  };
  /// One tick's exchange. A non-OK status ends the run (its message says why, e.g. the
  /// client's timeout).
  using Exchange = std::function<absl::StatusOr<Answer>(std::int64_t tick,
                                                        const controllers::ControlInput& in)>;

  /// A signal the client declares, owning its text (StateInfo views it).
  struct DeclaredState {
    std::string name;
    std::string doc;
    controllers::Width width{controllers::Width::kScalar};
    controllers::Dimension unit;
    controllers::StateKind kind{controllers::StateKind::kDerived};
  };

  RemoteController(int m, std::vector<DeclaredState> states, Exchange exchange);
  // states() views the declarations' text: neither copied nor moved.
  RemoteController(const RemoteController&) = delete;
  RemoteController& operator=(const RemoteController&) = delete;

  int dof() const override { return m_; }
  void reset() override;
  std::span<const controllers::StateInfo> states() const override { return infos_; }
  void compute(const controllers::ControlInput& in, double h, Eigen::Ref<Eigen::VectorXd> u,
               std::span<double> states) override;
  /// The next compute() needs no exchange (held, or failed), or its answer has arrived.
  bool ready() const override { return answer_arrived_ || held_ticks_left_ > 0 || failed(); }
  /// The answer (or the end: a broken stream, a timeout) of the tick ready() waited on is there
  /// for the exchange to take, which it does at once.
  void AnswerArrived() { answer_arrived_ = true; }

  /// OK until the first failure; then why ("u[1]: must be finite, got nan").
  const absl::Status& status() const { return status_; }
  bool failed() const { return !status_.ok(); }
  /// Ticks answered so far.
  std::int64_t ticks() const { return tick_; }

  /// OK when `u` is an acceptable control input of dimension m; else the error naming `u` or
  /// `u[i]` and the bound.
  static absl::Status CheckAction(std::span<const double> u, int m);

  /// OK when `states` can be recorded beside the loop's signals: names lower snake case, at most
  /// 32 characters, unique and none of the loop's (nor an adaptive one whose max_/final_ metric
  /// is one of the loop's); at most kMaxStates; else the error naming `states[i].FIELD`.
  static absl::Status CheckDeclarations(std::span<const DeclaredState> states);
  static constexpr int kMaxStates = 16;

 private:
  int m_;
  std::vector<DeclaredState> declared_;
  std::vector<controllers::StateInfo> infos_;  // views declared_
  int states_width_{0};
  Exchange exchange_;
  std::int64_t tick_{0};
  std::int64_t held_ticks_left_{0};  // ticks the last answer still answers
  bool answer_arrived_{false};       // AnswerArrived() since the last exchange
  Eigen::VectorXd held_u_;           // its u (m), sized once
  std::vector<double> held_states_;  // its states (states_width_), sized once
  absl::Status status_;
};

}  // namespace armbench::server
