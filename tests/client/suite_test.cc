#include "client/suite.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <utility>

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
    EXPECT_EQ(e->lhs.refs, std::vector<std::string>{"a.rms_e"});
    EXPECT_TRUE(e->rhs.is_number());
    EXPECT_EQ(e->rhs.text, "0.5");
  }
  auto both = ParseExpectation("proposed_known.rms_e_post_fault<song_huang.rms_e_post_fault");
  ASSERT_TRUE(both.ok());
  EXPECT_EQ(both->rhs.refs, std::vector<std::string>{"song_huang.rms_e_post_fault"});
  EXPECT_FALSE(ParseExpectation("a.rms_e 0.5").ok());
  EXPECT_FALSE(ParseExpectation("a.rms_e = 0.5").ok());
  EXPECT_FALSE(ParseExpectation("rms_e < 0.5").ok());
}

TEST(Expectation, SidesAreArithmeticOverReferences) {
  auto e = ParseExpectation("proposed.rms_e < 0.9 * song_huang.rms_e + max(a.x, 2*.5)");
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->rhs.refs, (std::vector<std::string>{"a.x", "song_huang.rms_e"}));
  auto wildcard = ParseExpectation("*.rms_e < 2 * *.iae");
  ASSERT_TRUE(wildcard.ok()) << wildcard.status();
  EXPECT_EQ(wildcard->lhs.refs, std::vector<std::string>{"*.rms_e"});
  EXPECT_EQ(wildcard->rhs.refs, std::vector<std::string>{"*.iae"});
  const auto bad = ParseExpectation("a.rms_e < 0.9 * (b.rms_e");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("0.9 * (b.rms_e"), std::string::npos) << bad.status();
  EXPECT_FALSE(ParseExpectation("a.rms_e < nosuchfunction(1)").ok());
}

TEST(Expectation, ArithmeticIsEvaluatedWithTheRunsValues) {
  const std::vector<RunRecord> runs = {
      MakeRun("p", v1::END_REASON_COMPLETED, {{"rms_e", 0.5}}),
      MakeRun("s", v1::END_REASON_COMPLETED, {{"rms_e", 1.0}}),
  };
  auto pass = Evaluate(*ParseExpectation("p.rms_e < 0.9 * s.rms_e"), runs);
  ASSERT_EQ(pass.size(), 1u);
  EXPECT_TRUE(pass[0].passed);
  EXPECT_EQ(pass[0].measured, "p.rms_e = 0.5, s.rms_e = 1, 0.9 * s.rms_e = 0.9");
  EXPECT_FALSE(Evaluate(*ParseExpectation("p.rms_e < 0.4 * s.rms_e"), runs)[0].passed);
  const auto each = Evaluate(*ParseExpectation("*.rms_e <= 2 * p.rms_e"), runs);
  ASSERT_EQ(each.size(), 2u);
  EXPECT_EQ(each[1].text, "s.rms_e <= 2 * p.rms_e");
  EXPECT_TRUE(each[0].passed && each[1].passed);
}

TEST(Expectation, AFailureNamesTheDivergenceOfTheRunsItReads) {
  RunRecord diverged = MakeRun("p", v1::END_REASON_DIVERGED, {});
  diverged.summary.set_end_time(0.039);
  diverged.summary.set_detail("dq2 = 1.2e3 over the bound 1000");
  const auto r = Evaluate(*ParseExpectation("p.max_abs_e_tail < 0.005"), {diverged});
  ASSERT_EQ(r.size(), 1u);
  EXPECT_FALSE(r[0].passed);
  EXPECT_NE(r[0].measured.find("p diverged at t = 0.039 s: dq2 = 1.2e3 over the bound 1000"),
            std::string::npos)
      << r[0].measured;
}

// A run as the server streams it: its header's metric table says which metrics are
// lower-is-better (the baseline, read back from a file, has no header).
RunRecord MakeStreamedRun(const std::string& label, v1::EndReason reason,
                          std::map<std::string, double> metrics) {
  RunRecord r = MakeRun(label, reason, std::move(metrics));
  for (const auto& [name, lower] : {std::pair<std::string, bool>{"rms_e", true},
                                    {"iae", true}, {"max_zeta", false}}) {
    v1::MetricInfo* info = r.header.add_metrics();
    info->set_name(name);
    info->set_lower_is_better(lower);
  }
  return r;
}

TEST(Baseline, AMetricPastItsToleranceFailsAndNamesIt) {
  const std::map<std::string, RunRecord> baseline = {
      {"p",
       MakeRun("p", v1::END_REASON_COMPLETED, {{"rms_e", 1.0}, {"iae", 2.0}, {"max_zeta", 5}})}};
  const auto within = CompareWithBaseline(
      {MakeStreamedRun("p", v1::END_REASON_COMPLETED,
                       {{"rms_e", 1.04}, {"iae", 1.0}, {"max_zeta", 50}})},
      baseline, 0.05);
  ASSERT_EQ(within.size(), 1u);
  EXPECT_TRUE(within[0].passed) << within[0].measured;  // max_zeta has no better direction
  const auto past = CompareWithBaseline(
      {MakeStreamedRun("p", v1::END_REASON_COMPLETED, {{"rms_e", 1.06}, {"iae", 2.0}})}, baseline,
      0.05);
  ASSERT_EQ(past.size(), 1u);
  EXPECT_FALSE(past[0].passed);
  EXPECT_EQ(past[0].measured, "p.rms_e = 1.06 (baseline 1, bound 1.05)");
  const auto ended =
      CompareWithBaseline({MakeStreamedRun("p", v1::END_REASON_DIVERGED, {})}, baseline, 0.05);
  EXPECT_FALSE(ended[0].passed);
  EXPECT_NE(ended[0].measured.find("diverged now"), std::string::npos);
}

TEST(Baseline, ToleranceTakesAPercentageOrAFraction) {
  EXPECT_EQ(*ParseTolerance("5%"), 0.05);
  EXPECT_EQ(*ParseTolerance("0.1"), 0.1);
  EXPECT_FALSE(ParseTolerance("-1%").ok());
  EXPECT_FALSE(ParseTolerance("five").ok());
}

TEST(StudyCase, StatisticsPerVariant) {
  const StudyStats stats = {{"proposed", {{"failure_rate", 0.02}, {"rms_e_median", 0.1}}}};
  EXPECT_TRUE(EvaluateStudy(*ParseExpectation("proposed.failure_rate <= 0.02"), stats)[0].passed);
  EXPECT_FALSE(EvaluateStudy(*ParseExpectation("proposed.rms_e_median < 0.05"), stats)[0].passed);
  EXPECT_FALSE(EvaluateStudy(*ParseExpectation("other.failure_rate < 1"), stats)[0].passed);
  EXPECT_TRUE(IsStudyStatName("rms_e_p95"));
  EXPECT_FALSE(IsStudyStatName("rms_ee_p95"));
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

TEST(Suite, AMetricNameWithATypoIsRefusedWhenTheSuiteLoads) {
  const auto path = std::filesystem::temp_directory_path() / "armbench_suite_typo.yaml";
  std::ofstream(path) << "cases:\n  - preset: paper-mimo2\n    controllers: [proposed]\n"
                         "    expect: [\"proposed.rms_ee < 0.9 * proposed.rms_e\"]\n";
  auto suite = LoadSuite(path.string());
  ASSERT_FALSE(suite.ok());
  EXPECT_NE(suite.status().message().find("unknown metric 'rms_ee'"), std::string::npos)
      << suite.status();
  // The laws' declared adaptive states are known by name before any run; a typo in one is not.
  std::ofstream(path, std::ios::trunc)
      << "cases:\n  - preset: paper-mimo2\n    controllers: [proposed]\n"
         "    expect: [\"proposed.max_zeta < 10\", \"proposed.final_theta_hat >= 0\"]\n";
  EXPECT_TRUE(LoadSuite(path.string()).ok());
  std::ofstream(path, std::ios::trunc)
      << "cases:\n  - preset: paper-mimo2\n    controllers: [proposed]\n"
         "    expect: [\"proposed.max_zetaa < 10\"]\n";
  suite = LoadSuite(path.string());
  ASSERT_FALSE(suite.ok());
  EXPECT_NE(suite.status().message().find("unknown metric 'max_zetaa'"), std::string::npos)
      << suite.status();
  std::ofstream(path, std::ios::trunc)
      << "cases:\n  - study: s.yaml\n    expect: [proposed.failure_rat < 0.1]\n";
  suite = LoadSuite(path.string());
  ASSERT_FALSE(suite.ok());
  EXPECT_NE(suite.status().message().find("unknown statistic 'failure_rat'"), std::string::npos)
      << suite.status();
  std::filesystem::remove(path);
}

TEST(JUnit, CountsFailuresAndErrorsAndEscapesText) {
  CaseResult ok{"c1",
                absl::OkStatus(),
                1.5,
                {{"a.x < 1", true, "a.x = 0.5"}, {"a.y > 2 & up", false, "<3>"}}};
  CaseResult broken{"c2", absl::InvalidArgumentError("invalid request: \"k\""), 0.1, {}};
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
