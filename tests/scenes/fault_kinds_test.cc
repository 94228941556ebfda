// The fault kind table: every row well formed, every parameter's bound refused with its path
// and bound, the kind's own checks, and docs/faults.md generated from it.

#include "scenes/fault_kinds.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace armbench::scenes {
namespace {

const std::string kDocPath = std::string(ARMBENCH_SOURCE_DIR) + "/docs/faults.md";

// A value each bound accepts, and one it refuses.
double Valid(FaultBound bound) {
  switch (bound) {
    case FaultBound::kFinite: return -0.25;
    case FaultBound::kPositive: return 0.5;
    case FaultBound::kNonNegative: return 0.0;
    case FaultBound::kProbability: return 1.0;
    case FaultBound::kSign: return -1.0;
    case FaultBound::kSeed: return 7.0;
  }
  return 0.0;
}
double Invalid(FaultBound bound) {
  switch (bound) {
    case FaultBound::kFinite: return INFINITY;
    case FaultBound::kPositive: return 0.0;
    case FaultBound::kNonNegative: return -1e-3;
    case FaultBound::kProbability: return 1.5;
    case FaultBound::kSign: return 0.5;
    case FaultBound::kSeed: return 2.5;
  }
  return 0.0;
}

struct Context {
  FaultScenarioSpec faults;
  FaultCheckContext check{3, 1e-3, 2.0, &faults};
  Context() { faults.saturation_limits = {10.0}; }
};

StageFault ValidFault(const FaultKindRow& row) {
  StageFault f{std::string(row.name), 2, SensedSignal::kDq, 0.5, 1.5, {}};
  for (const FaultParam& p : row.params) f.params.push_back(Valid(p.bound));
  return f;
}

TEST(FaultKinds, EveryRowIsWellFormedAndEveryNameIsUniqueAtItsPlace) {
  std::set<std::pair<int, std::string>> names;
  for (const FaultKindRow& row : FaultKinds()) {
    SCOPED_TRACE(std::string(row.name));
    EXPECT_TRUE(names.insert({static_cast<int>(row.place), std::string(row.name)}).second);
    EXPECT_FALSE(row.doc.empty());
    EXPECT_FALSE(row.records.empty());
    EXPECT_FALSE(row.assumptions.empty());
    EXPECT_EQ(FindFaultKind(row.name, row.place), &row);
    for (const FaultParam& p : row.params) EXPECT_FALSE(p.doc.empty()) << p.name;
  }
  EXPECT_EQ(FindFaultKind("lock", FaultPlace::kSensor), nullptr);
  EXPECT_EQ(FindFaultKind("bias", FaultPlace::kActuator), nullptr);
}

TEST(FaultKinds, EveryParametersBoundIsCheckedNamingItsPathAndBound) {
  Context c;
  const base::FieldPath path = base::FieldPath().Field("faults").Field("f").Index(0);
  for (const FaultKindRow& row : FaultKinds()) {
    SCOPED_TRACE(std::string(row.name));
    const StageFault valid = ValidFault(row);
    EXPECT_TRUE(CheckStageFault(valid, row.place, c.check, path).ok())
        << CheckStageFault(valid, row.place, c.check, path);
    for (std::size_t i = 0; i < row.params.size(); ++i) {
      const FaultParam& p = row.params[i];
      StageFault bad = valid;
      bad.params[i] = Invalid(p.bound);
      const absl::Status s = CheckStageFault(bad, row.place, c.check, path);
      ASSERT_FALSE(s.ok()) << p.name;
      const std::string where = "faults.f[0]." + std::string(row.name) + "." + std::string(p.name);
      EXPECT_NE(std::string(s.message()).find(where), std::string::npos) << s.message();
      const std::string bound = std::isinf(bad.params[i]) ? "finite"
                                                          : std::string(FaultBoundText(p.bound));
      EXPECT_NE(std::string(s.message()).find(bound), std::string::npos) << s.message();
      // NaN is "unset": accepted only where the row says the parameter is optional.
      bad.params[i] = std::nan("");
      EXPECT_EQ(CheckStageFault(bad, row.place, c.check, path).ok(), p.optional) << p.name;
    }
    StageFault extra = valid;
    extra.params.push_back(1.0);
    EXPECT_FALSE(CheckStageFault(extra, row.place, c.check, path).ok());
    StageFault joint = valid;
    joint.joint = 0;
    EXPECT_FALSE(CheckStageFault(joint, row.place, c.check, path).ok());
  }
}

TEST(FaultKinds, TheKindsOwnChecksRefuseWhatTheirStageCannotDo) {
  Context c;
  const base::FieldPath path = base::FieldPath().Field("f");
  const auto message = [&](StageFault f, FaultPlace place) {
    return std::string(CheckStageFault(f, place, c.check, path).message());
  };
  EXPECT_EQ(message({"delay", 1, SensedSignal::kQ, 0, kForever, {3.0}}, FaultPlace::kActuator),
            "f.delay.tau: must be <= the run's duration 2, got 3");
  c.check.duration = 1e4;
  EXPECT_EQ(message({"delay", 1, SensedSignal::kQ, 0, kForever, {2000.0}}, FaultPlace::kActuator),
            "f.delay.tau: must be <= 1048576·dt = 1048.576 (its buffer), got 2000");
  EXPECT_EQ(message({"lock", 1, SensedSignal::kQ, 0, kForever, {-10.5}}, FaultPlace::kActuator),
            "f.lock.value: must be within the saturation limit ±10, got -10.5");
  c.faults.saturation_limits.clear();
  EXPECT_EQ(message({"hard_over", 1, SensedSignal::kQ, 0, kForever, {1.0}}, FaultPlace::kActuator),
            "f.hard_over: drives the actuator to its limit: needs faults.saturation_limits");
  EXPECT_TRUE(CheckStageFault({"lock", 1, SensedSignal::kQ, 0, kForever, {1e6}},
                              FaultPlace::kActuator, c.check, path)
                  .ok());  // no saturation: any finite value
}

TEST(FaultKinds, WarningsNameTheFaultsThatLeaveThePaper) {
  FaultScenarioSpec faults;
  faults.actuator_faults = {{"rate_limit", 1, SensedSignal::kQ, 0, kForever, {1.0}},
                            {"lock", 1, SensedSignal::kQ, 0, kForever, {std::nan("")}}};
  faults.sensor_faults = {{"noise", 2, SensedSignal::kQ, 1.0, 2.0, {0.1, 1}}};
  const std::vector<std::string> w =
      StageFaultWarnings(faults, base::FieldPath().Field("faults"));
  ASSERT_EQ(w.size(), 2u);  // a rate limit keeps (af) while the command is slow
  EXPECT_EQ(w[0].rfind("faults.actuator_faults[1].lock: leaves the paper's assumptions", 0), 0u);
  EXPECT_EQ(w[1].rfind("faults.sensor_faults[0].noise: leaves", 0), 0u);
  EXPECT_EQ(FirstStageFaultTime(faults), 1.0);
}

TEST(FaultKinds, DocsFaultsMdIsGeneratedFromTheTable) {
  const std::string expected = FaultKindsMarkdown();
  if (std::getenv("ARMBENCH_UPDATE_DOCS") != nullptr) {
    std::ofstream(kDocPath) << expected;
  }
  std::ifstream in(kDocPath);
  std::stringstream actual;
  actual << in.rdbuf();
  EXPECT_EQ(actual.str(), expected) << "regenerate docs/faults.md: see its header";
}

}  // namespace
}  // namespace armbench::scenes
