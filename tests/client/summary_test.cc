#include "client/summary.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "client/table.h"

namespace armbench::client {
namespace {

// The header's metric table of these runs (the server's, in a real stream).
void AddMetricInfo(v1::RunHeader& header, const std::string& name, const std::string& unit,
                   bool lower_is_better) {
  v1::MetricInfo* info = header.add_metrics();
  info->set_name(name);
  info->set_unit(unit);
  info->set_lower_is_better(lower_is_better);
  info->set_definition("a definition");
}

RunRecord Record(const std::string& label, std::map<std::string, double> metrics,
              v1::EndReason reason = v1::END_REASON_COMPLETED) {
  RunRecord r;
  r.label = label;
  AddMetricInfo(r.header, "rms_e", "rad", true);
  AddMetricInfo(r.header, "iae", "rad·s", true);
  AddMetricInfo(r.header, "max_zeta", "", false);
  r.summary.set_reason(reason);
  r.has_summary = true;
  for (const auto& [name, value] : metrics) (*r.summary.mutable_metrics())[name] = value;
  return r;
}

using Labels = std::vector<std::string>;

TEST(BestRuns, NamesEveryRunTiedForTheBest) {
  const std::vector<RunRecord> runs = {Record("proposed", {{"rms_e", 0.2}}),
                                       Record("proposed_known", {{"rms_e", 0.1}}),
                                       Record("song_huang", {{"rms_e", 0.1}})};
  EXPECT_EQ(BestRuns(runs, "rms_e"), (Labels{"proposed_known", "song_huang"}));
}

TEST(BestRuns, NoneWithoutABasisForARanking) {
  // All tie; one run defines it; higher is not better; a diverged run does not count.
  EXPECT_EQ(BestRuns({Record("a", {{"rms_e", 1}}), Record("b", {{"rms_e", 1}})}, "rms_e"), Labels{});
  EXPECT_EQ(BestRuns({Record("a", {{"rms_e", 1}}), Record("b", {})}, "rms_e"), Labels{});
  EXPECT_EQ(BestRuns({Record("a", {{"max_zeta", 1}}), Record("b", {{"max_zeta", 2}})}, "max_zeta"),
            Labels{});
  EXPECT_EQ(BestRuns({Record("a", {{"rms_e", 2}}), Record("b", {{"rms_e", 3}}),
                      Record("c", {{"rms_e", 1}}, v1::END_REASON_DIVERGED)},
                     "rms_e"),
            Labels{"a"});
}

TEST(MetricRows, FollowTheHeadersTableAndReadUnitsAndDirectionsFromIt) {
  std::vector<RunRecord> runs = {Record("a", {{"iae", 1}, {"rms_e", 2}, {"zz", 3}}),
                                 Record("b", {{"max_zeta", 1}, {"aa", 4}})};
  AddMetricInfo(runs[1].header, "max_w", "N·m", false);  // b's controller declares more
  (*runs[1].summary.mutable_metrics())["max_w"] = 5;
  EXPECT_EQ(MetricRows(runs), (Labels{"rms_e", "iae", "max_zeta", "max_w", "aa", "zz"}));
  EXPECT_EQ(MetricUnit(runs, "iae"), "rad·s");
  EXPECT_EQ(MetricUnit(runs, "max_w"), "N·m");
  EXPECT_EQ(MetricUnit(runs, "aa"), "");  // not in any header
  EXPECT_TRUE(LowerIsBetter(runs, "rms_e"));
  EXPECT_FALSE(LowerIsBetter(runs, "max_zeta"));
  EXPECT_FALSE(LowerIsBetter(runs, "aa"));  // undefined: never ranked
  // Another unit in the header is what the table prints (a dimensionless plant: none).
  runs[0].header.mutable_metrics(0)->set_unit("");
  runs[1].header.mutable_metrics(0)->set_unit("");
  EXPECT_NE(FormatMetricsTable(runs).find("\nrms_e "), std::string::npos);
  EXPECT_EQ(FormatMetricsTable(runs).find("rms_e ["), std::string::npos);
}

// Every object's keys in sorted order, at every depth (read without reordering them).
bool KeysSorted(const nlohmann::ordered_json& value) {
  if (value.is_array()) {
    for (const auto& item : value) {
      if (!KeysSorted(item)) return false;
    }
  }
  if (!value.is_object()) return true;
  std::string previous;
  for (const auto& [key, item] : value.items()) {
    if (key < previous || !KeysSorted(item)) return false;
    previous = key;
  }
  return true;
}

TEST(Summary, ARunSummaryHasItsProvenanceAndSortedKeys) {
  RunRecord run = Record("proposed", {{"rms_e", 0.2}, {"iae", 1}, {"max_zeta", 3}});
  v1::RunProvenance& p = *run.header.mutable_provenance();
  p.set_git_commit("abc1234-dirty");
  p.set_start_time("2026-12-25T03:40:00.123Z");
  p.set_command_line("armbench run --preset paper-arm3");
  p.set_request_hash("00ff");
  run.header.set_stored_run_id("0123456789ab-r000001");
  const auto dir = std::filesystem::temp_directory_path() /
                   ("armbench_summary_provenance_" + std::to_string(::getpid()));
  const std::string path = (dir / "summary.json").string();
  ASSERT_TRUE(WriteRunSummary(path, run, 1.0).ok());
  std::ifstream in(path);
  const nlohmann::ordered_json root = nlohmann::ordered_json::parse(in);
  std::filesystem::remove_all(dir);
  EXPECT_TRUE(KeysSorted(root)) << root.dump(2);
  EXPECT_EQ(root["provenance"]["git_commit"], "abc1234-dirty");
  EXPECT_EQ(root["provenance"]["start_time"], "2026-12-25T03:40:00.123Z");
  EXPECT_EQ(root["provenance"]["command_line"], "armbench run --preset paper-arm3");
  EXPECT_EQ(root["stored_run_id"], "0123456789ab-r000001");
}

TEST(Summary, CompareSummaryListsEveryTiedBestLabelAndTheTableMarksTheSame) {
  const std::vector<RunRecord> runs = {Record("proposed", {{"rms_e", 0.2}, {"iae", 1}}),
                                       Record("proposed_known", {{"rms_e", 0.1}, {"iae", 1}}),
                                       Record("song_huang", {{"rms_e", 0.1}, {"iae", 2}})};
  const auto dir = std::filesystem::temp_directory_path() /
                   ("armbench_summary_test_" + std::to_string(::getpid()));
  const std::string path = (dir / "summary.json").string();
  ASSERT_TRUE(WriteCompareSummary(path, "paper-arm3", runs, 1.0).ok());
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::filesystem::remove_all(dir);
  google::protobuf::Struct root;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(text.str(), &root).ok()) << text.str();
  const auto& best = root.fields().at("best").struct_value().fields();
  const auto labels = [&](const std::string& metric) {
    Labels out;
    for (const auto& v : best.at(metric).list_value().values()) out.push_back(v.string_value());
    return out;
  };
  EXPECT_EQ(labels("rms_e"), (Labels{"proposed_known", "song_huang"}));
  EXPECT_EQ(labels("iae"), (Labels{"proposed", "proposed_known"}));

  const std::string table = FormatMetricsTable(runs);
  EXPECT_NE(table.find("\nrms_e [rad]          0.2               0.1 *         0.1 *\n"), std::string::npos)
      << table;
  EXPECT_NE(table.find("\niae [rad·s]            1 *               1 *           2  \n"), std::string::npos)
      << table;
}

// 0.31631 is best and 0.31634 is not: at 4 digits both print 0.3163, so the row gets the digits
// that tell them apart (a star between equal-looking numbers could not be checked).
TEST(Summary, AStarredValueNeverPrintsLikeAnUnstarredOne) {
  const std::vector<RunRecord> runs = {Record("a", {{"rms_e", 0.31631}, {"iae", 1.5}}),
                                       Record("b", {{"rms_e", 0.31634}, {"iae", 2.5}})};
  const std::string table = FormatMetricsTable(runs);
  EXPECT_NE(table.find("0.31631 *"), std::string::npos) << table;
  EXPECT_NE(table.find("0.31634  "), std::string::npos) << table;
  EXPECT_NE(table.find("1.5 *"), std::string::npos) << table;  // other rows keep 4 digits
}

TEST(Table, ColumnsAreAsWideAsTheirWidestCellCountingCodePoints) {
  EXPECT_EQ(Width("rad²·s"), 6u);
  EXPECT_EQ(FormatTable({{"NAME", "DOC"}, {"ħ", "x"}, {"longer", "y"}}, {.indent = "  "}),
            "  NAME    DOC\n"
            "  ħ       x\n"
            "  longer  y\n");
  TableStyle numbers;
  numbers.right_align_after_first = true;
  numbers.rule_after_header = true;
  EXPECT_EQ(FormatTable({{"metric", "a"}, {"rms_e", "0.25"}}, numbers),
            "metric     a\n"
            "------------\n"
            "rms_e   0.25\n");
}

}  // namespace
}  // namespace armbench::client
