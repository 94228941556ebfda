#include "client/study_output.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include "absl/strings/str_cat.h"
#include "config/scenario_file.h"

namespace armbench::client {

namespace {

namespace fs = std::filesystem;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

class StudyOutputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("armbench_study_output_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  fs::path dir_;
};

v1::SweepResponse Result(std::int64_t point, const std::string& variant, v1::EndReason reason,
                         std::map<std::string, double> metrics) {
  v1::SweepResponse r;
  r.set_point(point);
  r.set_variant(variant);
  r.set_key(absl::StrCat(variant, point));
  r.mutable_summary()->set_reason(reason);
  r.mutable_summary()->set_end_time(1.5);
  for (const auto& [k, v] : metrics) (*r.mutable_summary()->mutable_metrics())[k] = v;
  // The header's metric table, as the server publishes it for an arm (its first rows).
  for (const auto& [name, unit] : {std::pair<std::string, std::string>{"rms_e", "rad"},
                                   {"rms_e_pre_fault", "rad"}, {"iae", "rad·s"}}) {
    v1::MetricInfo* info = r.mutable_header()->add_metrics();
    info->set_name(name);
    info->set_unit(unit);
    info->set_lower_is_better(true);
  }
  return r;
}

TEST(Aggregated, MatchesNumpysDefinitions) {
  // numpy: mean 3.0, std(ddof=1) 1.5811388300841898, percentile 5 → 1.2, 50 → 3, 95 → 4.8.
  const Aggregate a = Aggregated({5, 1, 4, 2, 3});
  EXPECT_EQ(a.n, 5);
  EXPECT_DOUBLE_EQ(a.mean, 3.0);
  EXPECT_DOUBLE_EQ(a.std, 1.5811388300841898);
  EXPECT_DOUBLE_EQ(a.p5, 1.2);
  EXPECT_DOUBLE_EQ(a.median, 3.0);
  EXPECT_DOUBLE_EQ(a.p95, 4.8);
  EXPECT_EQ(a.min, 1);
  EXPECT_EQ(a.max, 5);
  const Aggregate one = Aggregated({7});
  EXPECT_EQ(one.std, 0.0);
  EXPECT_EQ(one.p95, 7.0);
  EXPECT_TRUE(std::isnan(Aggregated({}).mean));
}

TEST_F(StudyOutputTest, ResultsAreAppendedAndReadBackSkippingACutOffLine) {
  {
    auto log = StudyResults::Open(dir_.string());
    ASSERT_TRUE(log.ok()) << log.status();
    ASSERT_TRUE((*log)->Append(Result(0, "a", v1::END_REASON_COMPLETED, {{"rms_e", 0.1}})).ok());
    ASSERT_TRUE((*log)->Append(Result(1, "a", v1::END_REASON_DIVERGED, {})).ok());
  }
  std::ofstream(dir_ / "results.jsonl", std::ios::app) << "{\"point\": 2, \"vari";  // a crash
  auto again = StudyResults::Open(dir_.string());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ((*again)->size(), 2u);
  EXPECT_EQ((*again)->skipped_lines(), 1);
  ASSERT_NE((*again)->Find("a0"), nullptr);
  EXPECT_EQ((*again)->Find("a0")->summary().metrics().at("rms_e"), 0.1);
  EXPECT_EQ((*again)->Find("a2"), nullptr);
  // An append after the cut-off line starts a line of its own.
  ASSERT_TRUE((*again)->Append(Result(2, "a", v1::END_REASON_COMPLETED, {})).ok());
  auto third = StudyResults::Open(dir_.string());
  ASSERT_TRUE(third.ok());
  EXPECT_EQ((*third)->size(), 3u);
}

TEST_F(StudyOutputTest, CsvAndSummaryHoldEveryRunInPointOrder) {
  v1::StudySpec spec;
  spec.set_name("s");
  v1::StudyAxis* axis = spec.add_axes();
  axis->set_name("k");
  axis->add_paths("controller.proposed.k");
  spec.add_variants()->set_label("a");
  spec.add_variants()->set_label("b");
  std::vector<v1::SweepRun> runs;
  std::vector<v1::SweepResponse> results;
  const double values[] = {1, 2, 3, 4};
  for (int i = 0; i < 4; ++i) {
    for (const char* label : {"a", "b"}) {
      v1::SweepRun& run = runs.emplace_back();
      run.set_point(i);
      run.set_variant(label);
      v1::StudyCoordinate* c = run.add_coordinates();
      c->set_name("k");
      c->set_value(absl::StrCat(10 * i));
      const bool fails = std::string(label) == "b" && i == 3;
      v1::SweepResponse r = Result(i, label,
                                   fails ? v1::END_REASON_DIVERGED : v1::END_REASON_COMPLETED,
                                   fails ? std::map<std::string, double>{}
                                         : std::map<std::string, double>{{"rms_e", values[i]},
                                                                         {"iae", 2 * values[i]}});
      *r.mutable_coordinates() = run.coordinates();
      results.push_back(r);
    }
  }
  fs::create_directories(dir_);
  ASSERT_TRUE(WriteStudyCsv((dir_ / "results.csv").string(), spec, results).ok());
  const std::string csv = ReadText(dir_ / "results.csv");
  std::istringstream lines(csv);
  std::string header, first;
  std::getline(lines, header);
  std::getline(lines, first);
  // The metrics from the summaries, in the metric table's order (rms_e before iae).
  EXPECT_EQ(header, "point,variant,k,end_reason,end_time,fault_time,steps,wall_time_s,rms_e,iae,detail");
  EXPECT_EQ(first, "0,a,0,completed,1.5,,0,0,1,2,");
  EXPECT_NE(csv.find("3,b,30,diverged,1.5,,0,0,,,"), std::string::npos) << csv;

  ASSERT_TRUE(WriteStudySummary((dir_ / "summary.json").string(), spec, runs, results).ok());
  google::protobuf::Struct summary;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(ReadText(dir_ / "summary.json"), &summary).ok());
  const auto& b = summary.fields().at("variants").struct_value().fields().at("b").struct_value();
  EXPECT_EQ(b.fields().at("runs").number_value(), 4);
  EXPECT_EQ(b.fields().at("diverged").number_value(), 1);
  EXPECT_EQ(b.fields().at("failure_rate").number_value(), 0.25);
  const auto& rms = b.fields().at("metrics").struct_value().fields().at("rms_e").struct_value();
  EXPECT_EQ(rms.fields().at("n").number_value(), 3);  // completed runs only
  EXPECT_EQ(rms.fields().at("mean").number_value(), 2.0);
  EXPECT_EQ(rms.fields().at("median").number_value(), 2.0);
}

// A Monte Carlo study over a grid axis (polarity: positive, negative): summary.json gives each
// variant per grid point too, never only a mixture of both directions (its ECDFs:
// tests/client/figures/study_figures_test.cc).
TEST_F(StudyOutputTest, TheSummaryOfAMonteCarloStudyIsPerGridPoint) {
  v1::StudySpec spec;
  spec.set_name("s");
  v1::StudyAxis* axis = spec.add_axes();
  axis->set_name("polarity");
  axis->add_paths("faults.polarity");
  spec.mutable_monte_carlo()->set_samples(2);
  spec.add_variants()->set_label("a");
  std::vector<v1::SweepResponse> results;
  for (int i = 0; i < 4; ++i) {
    const bool negative = i >= 2;
    v1::SweepResponse r =
        Result(i, "a", negative ? v1::END_REASON_DIVERGED : v1::END_REASON_COMPLETED,
               {{"rms_e", 0.25 * (i + 1)}});
    v1::StudyCoordinate* c = r.add_coordinates();
    c->set_name("polarity");
    c->set_value(negative ? "negative" : "positive");
    results.push_back(r);
  }
  fs::create_directories(dir_);
  // summary.json: the variant over all its runs, and per grid point.
  std::vector<v1::SweepRun> runs(4);
  for (v1::SweepRun& run : runs) run.set_variant("a");
  ASSERT_TRUE(WriteStudySummary((dir_ / "summary.json").string(), spec, runs, results).ok());
  google::protobuf::Struct summary;
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(ReadText(dir_ / "summary.json"), &summary).ok());
  const auto& a = summary.fields().at("variants").struct_value().fields().at("a").struct_value();
  EXPECT_EQ(a.fields().at("failure_rate").number_value(), 0.5);
  const auto& points = a.fields().at("by_grid_point").struct_value().fields();
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points.at("polarity=positive").struct_value().fields().at("failure_rate")
                .number_value(),
            0.0);
  const auto& negative = points.at("polarity=negative").struct_value().fields();
  EXPECT_EQ(negative.at("failure_rate").number_value(), 1.0);
  EXPECT_EQ(negative.at("runs").number_value(), 2);
  EXPECT_EQ(negative.at("metrics").struct_value().fields().at("rms_e").struct_value().fields()
                .at("n").number_value(),
            0);
}

}  // namespace
}  // namespace armbench::client
