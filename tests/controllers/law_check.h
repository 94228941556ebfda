#pragma once
// What every law of the registry must do with any parameters it accepts: build on a unit arm and
// compute a finite u with its declared signals. The registry's tests run it on each law's
// defaults, the presets' tests on each preset's tunings.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <vector>

#include "controllers/registry.h"

namespace armbench::controllers::testing {

// τ = q̈ + q̇ (M = I, C q̇ = q̇, G = 0): enough for the model-based laws to build and run.
class UnitArm final : public ArmModel {
 public:
  explicit UnitArm(int m) : m_(m) {}
  int dof() const override { return m_; }
  void InverseDynamics(Data& /*none*/, const Eigen::Ref<const Eigen::VectorXd>&,
                       const Eigen::Ref<const Eigen::VectorXd>& dq,
                       const Eigen::Ref<const Eigen::VectorXd>& ddq,
                       Eigen::Ref<Eigen::VectorXd> tau) const override {
    tau = ddq + dq;
  }

 private:
  int m_;
};

inline LawContext Context(const ControllerRow& row, const ArmModel* model) {
  return {model->dof(), model, nullptr, base::FieldPath().Field("controller").Field(row.name)};
}

// `row` built with `params` on a 3-joint unit arm computes a finite u and declares its row's
// signals, each with a doc and a name of its own.
inline void ExpectBuildsAndRuns(const ControllerRow& row, const Params& params) {
  const UnitArm arm(3);
  const Eigen::VectorXd q{{0.1, 0.2, 0.3}}, zero = Eigen::VectorXd::Zero(3);
  auto c = row.create(params, Context(row, &arm));
  ASSERT_TRUE(c.ok()) << row.name << ": " << c.status();
  EXPECT_EQ((*c)->dof(), 3);
  Eigen::VectorXd u(3);
  // The law's declared signals: unique names, one buffer of their total width.
  std::vector<double> states(static_cast<std::size_t>(StatesWidth((*c)->states(), 3)));
  (*c)->compute({0.0, q, zero, zero, zero, zero}, 1e-4, u, states);
  EXPECT_TRUE(u.allFinite()) << row.name;
  // The row's declaration is the instances' own.
  EXPECT_EQ((*c)->states().data(), row.states.data()) << row.name;
  EXPECT_EQ((*c)->states().size(), row.states.size()) << row.name;
  for (const StateInfo& a : (*c)->states()) {
    EXPECT_FALSE(a.doc.empty()) << row.name << "." << a.name;
    int same = 0;
    for (const StateInfo& b : (*c)->states()) same += a.name == b.name;
    EXPECT_EQ(same, 1) << row.name << "." << a.name;
  }
}

}  // namespace armbench::controllers::testing
