#include "client/suite.h"

#include <gtest/gtest.h>

namespace armbench::client {
namespace {

RunRecord MakeRun(const std::string& label, v1::EndReason reason,
                  std::map<std::string, double> metrics) {
  RunRecord r;
  r.label = label;
  r.summary.set_reason(reason);
  for (const auto& [k, v] : metrics) (*r.summary.mutable_metrics())[k] = v;
  r.has_summary = true;
  return r;
}

TEST(Expectation, ParsesEveryComparison) {
  for (const std::string op : {"<", "<=", ">", ">=", "==", "!="}) {
    auto e = ParseExpectation("a.rms_e " + op + " 0.5");
    ASSERT_TRUE(e.ok()) << op;
    EXPECT_EQ(e->op, op);
    EXPECT_EQ(e->lhs.label, "a");
    EXPECT_EQ(e->lhs.metric, "rms_e");
    EXPECT_TRUE(e->rhs.is_number);
    EXPECT_EQ(e->rhs.number, 0.5);
  }
  auto both = ParseExpectation("proposed_known.rms_e_post_fault<song_huang.rms_e_post_fault");
  ASSERT_TRUE(both.ok());
  EXPECT_EQ(both->rhs.label, "song_huang");
  EXPECT_FALSE(ParseExpectation("a.rms_e 0.5").ok());
  EXPECT_FALSE(ParseExpectation("a.rms_e = 0.5").ok());
  EXPECT_FALSE(ParseExpectation("rms_e < 0.5").ok());
}

TEST(Expectation, EvaluatesAgainstTheRunsAndExpandsTheWildcard) {
  const std::vector<RunRecord> runs = {
      MakeRun("a", v1::END_REASON_COMPLETED, {{"rms_e", 0.1}}),
      MakeRun("b", v1::END_REASON_DIVERGED, {{"rms_e", 0.3}}),
  };
  auto results = Evaluate(*ParseExpectation("a.rms_e < b.rms_e"), runs);
  ASSERT_EQ(results.size(), 1u);
  EXPECT_TRUE(results[0].passed);
  EXPECT_EQ(results[0].measured, "a.rms_e = 0.1, b.rms_e = 0.3");

  results = Evaluate(*ParseExpectation("*.diverged == 0"), runs);
  ASSERT_EQ(results.size(), 2u);
  EXPECT_EQ(results[0].text, "a.diverged == 0");
  EXPECT_TRUE(results[0].passed);
  EXPECT_FALSE(results[1].passed);

  results = Evaluate(*ParseExpectation("a.recovery_time < 1"), runs);
  ASSERT_EQ(results.size(), 1u);
  EXPECT_FALSE(results[0].passed);
  EXPECT_NE(results[0].measured.find("undefined"), std::string::npos);
}

TEST(JUnit, CountsFailuresAndErrorsAndEscapesText) {
  CaseResult ok{"c1", "", 1.5, {{"a.x < 1", true, "a.x = 0.5"}, {"a.y > 2 & up", false, "<3>"}}};
  CaseResult broken{"c2", "invalid request: \"k\"", 0.1, {}};
  const std::string xml = JUnitXml("s", {ok, broken});
  EXPECT_NE(xml.find("<testsuites name=\"s\" tests=\"3\" failures=\"1\" errors=\"1\""),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("name=\"a.y &gt; 2 &amp; up\""), std::string::npos) << xml;
  EXPECT_NE(xml.find("<failure message=\"&lt;3&gt;\"/>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<error message=\"invalid request: &quot;k&quot;\"/>"), std::string::npos)
      << xml;
}

}  // namespace
}  // namespace armbench::client
