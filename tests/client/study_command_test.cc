// `armbench study`, the real binary as a user runs it (in-process server): the shipped example
// studies (shortened with --set), resuming, and Ctrl-C.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"

extern char** environ;

namespace armbench::client {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string> Lines(const std::string& text) {
  return absl::StrSplit(text, '\n', absl::SkipEmpty());
}

// The CSV as rows of named fields.
std::vector<std::map<std::string, std::string>> Rows(const fs::path& csv) {
  const std::vector<std::string> lines = Lines(ReadText(csv));
  std::vector<std::map<std::string, std::string>> rows;
  if (lines.empty()) return rows;
  const std::vector<std::string> names = absl::StrSplit(lines[0], ',');
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> fields = absl::StrSplit(lines[i], ',');
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < names.size() && k < fields.size(); ++k) row[names[k]] = fields[k];
    rows.push_back(std::move(row));
  }
  return rows;
}

class StudyCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           (std::string("armbench_study_") +
            ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  pid_t Spawn(std::vector<std::string> args) {
    args.insert(args.begin(), ARMBENCH_BIN);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    const std::string out = (dir_ / "stdout.txt").string(), err = (dir_ / "stderr.txt").string();
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    pid_t pid = 0;
    EXPECT_EQ(posix_spawn(&pid, ARMBENCH_BIN, &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    return pid;
  }

  // Runs armbench to its end; its exit code, stdout in out_.
  int Run(const std::vector<std::string>& args) {
    const pid_t pid = Spawn(args);
    int status = 0;
    waitpid(pid, &status, 0);
    out_ = ReadText(dir_ / "stdout.txt");
    err_ = ReadText(dir_ / "stderr.txt");
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  std::string Study(const std::string& name) const {
    return std::string(ARMBENCH_SOURCE_DIR) + "/studies/" + name;
  }

  fs::path dir_;
  std::string out_, err_;
};

google::protobuf::Struct Json(const fs::path& path) {
  google::protobuf::Struct s;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(ReadText(path), &s).ok()) << path;
  return s;
}

// Shortened: 1 s with the jump at 0.5 s, two ρ levels. After a jump to ρ = 0.2 the known-
// direction laws still track (the paper's claim) and every run completes.
TEST_F(StudyCommandTest, TheArmRhoStudyRunsShortened) {
  const fs::path out = dir_ / "rho";
  ASSERT_EQ(Run({"study", Study("arm3-rho-after-fault.yaml"), "--out", out.string(),
                 "--set", "base.options.duration=1", "--set", "axes.0.values=[0.5]",
                 "--set", "axes.1.values=[0.2,1.0]", "--no-progress"}),
            0)
      << out_ << err_;
  const auto rows = Rows(out / "results.csv");
  ASSERT_EQ(rows.size(), 6u) << out_;  // 2 ρ levels × 3 laws
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("end_reason"), "completed") << row.at("variant") << " " << row.at("rho_after");
    EXPECT_EQ(row.at("fault_time"), "0.5");
    EXPECT_FALSE(row.at("rms_e_post_fault").empty());
  }
  EXPECT_EQ(rows[0].at("variant"), "proposed");
  EXPECT_EQ(rows[0].at("rho_after"), "0.2");
  EXPECT_EQ(rows[5].at("variant"), "song_huang");
  const auto summary = Json(out / "summary.json");
  EXPECT_EQ(summary.fields().at("variants").struct_value().fields().at("song_huang")
                .struct_value().fields().at("runs").number_value(),
            2);
  if (fs::exists("/usr/bin/gnuplot")) {
    EXPECT_TRUE(fs::exists(out / "rms_e" / "rms_e_vs_rho_after.png")) << err_;
    // t_fault takes one value here: a constant, not a dimension (no figure against it, and the
    // study is 1-D: no map).
    EXPECT_FALSE(fs::exists(out / "rms_e" / "rms_e_vs_t_fault.png")) << err_;
    EXPECT_FALSE(fs::exists(out / "rms_e" / "heatmap_rms_e_proposed.png")) << err_;
  }
}

// Shortened: 3 fault times in [0.2, 0.8) s over 1 s. The proposed law converges in both
// directions; the known-direction law, which assumes b = +1, diverges when b = -1.
TEST_F(StudyCommandTest, TheMimoFaultTimeStudyRunsShortenedInBothDirections) {
  const fs::path out = dir_ / "mimo";
  ASSERT_EQ(Run({"study", Study("mimo2-fault-times.yaml"), "--out", out.string(), "--set",
                 "base.options.duration=1", "--set", "monte_carlo.samples=3", "--set",
                 "monte_carlo.distributions.0.uniform={low: 0.2, high: 0.8}", "--no-progress"}),
            0)
      << out_ << err_;
  const auto rows = Rows(out / "results.csv");
  ASSERT_EQ(rows.size(), 12u);  // 2 directions × 3 samples × 2 laws
  for (const auto& row : rows) {
    const double t = std::stod(row.at("t_fault"));
    EXPECT_GE(t, 0.2);
    EXPECT_LT(t, 0.8);
    EXPECT_EQ(std::stod(row.at("fault_time")), t);  // the server's own record of the fault
    const bool known_reversed = row.at("variant") == "proposed_known" &&
                                row.at("polarity") == "negative";
    EXPECT_EQ(row.at("end_reason"), known_reversed ? "diverged" : "completed")
        << row.at("variant") << " " << row.at("polarity") << " t=" << t;
  }
  // The same fault times for both directions and both laws.
  EXPECT_EQ(rows[0].at("t_fault"), rows[6].at("t_fault"));
  EXPECT_EQ(rows[0].at("t_fault"), rows[1].at("t_fault"));
  const auto summary = Json(out / "summary.json");
  const auto& variants = summary.fields().at("variants").struct_value().fields();
  EXPECT_EQ(variants.at("proposed").struct_value().fields().at("failure_rate").number_value(), 0);
  EXPECT_EQ(variants.at("proposed_known").struct_value().fields().at("failure_rate").number_value(),
            0.5);
  if (fs::exists("/usr/bin/gnuplot")) EXPECT_TRUE(fs::exists(out / "rms_e" / "ecdf_rms_e.png")) << err_;
}

// Shortened: 0.5 s, k ∈ {10, 100, 1000}; then resumed runs skip what is done.
TEST_F(StudyCommandTest, TheKSweepRunsAndARerunResumesWhatIsMissing) {
  const fs::path out = dir_ / "k";
  const std::vector<std::string> args = {"study", Study("arm3-k-sweep.yaml"), "--out",
                                         out.string(), "--set", "base.options.duration=0.5",
                                         "--set", "axes.0.logspace.count=3", "--no-progress",
                                         "--no-plots"};
  ASSERT_EQ(Run(args), 0) << out_ << err_;
  const auto rows = Rows(out / "results.csv");
  ASSERT_EQ(rows.size(), 9u);
  EXPECT_EQ(rows[0].at("k"), "10");
  EXPECT_EQ(rows[3].at("k"), "100");
  EXPECT_EQ(rows[8].at("k"), "1000");
  const std::string first = ReadText(out / "results.jsonl");
  ASSERT_EQ(Lines(first).size(), 9u);

  ASSERT_EQ(Run(args), 0) << out_ << err_;
  EXPECT_NE(out_.find("9 done in"), std::string::npos) << out_;
  EXPECT_NE(out_.find("0 to run"), std::string::npos) << out_;
  EXPECT_EQ(ReadText(out / "results.jsonl"), first);  // nothing run again

  // Two results lost: exactly those two run again, with the same metrics.
  std::vector<std::string> lines = Lines(first);
  const std::string dropped = lines[4];
  lines.erase(lines.begin() + 3, lines.begin() + 5);
  std::ofstream(out / "results.jsonl", std::ios::trunc) << absl::StrJoin(lines, "\n") << "\n";
  ASSERT_EQ(Run(args), 0) << out_ << err_;
  EXPECT_NE(out_.find("7 done in"), std::string::npos) << out_;
  EXPECT_NE(out_.find("2 to run"), std::string::npos) << out_;
  const auto again = Rows(out / "results.csv");
  ASSERT_EQ(again.size(), 9u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (const auto& [column, value] : rows[i]) {
      if (column != "wall_time_s") EXPECT_EQ(again[i].at(column), value) << i << " " << column;
    }
  }
}

TEST_F(StudyCommandTest, CtrlCKeepsWhatFinishedAndTheRerunFindsIt) {
  // Two short runs, then four far longer than the test waits for.
  const fs::path spec = dir_ / "interrupt.yaml";
  std::ofstream(spec) << "base: {preset: paper-mimo2}\n"
                         "axes: [{name: duration, paths: [options.duration], "
                         "values: [0.2, 0.3, 40, 41, 42, 43]}]\n";
  const fs::path out = dir_ / "out";
  const pid_t pid = Spawn({"study", spec.string(), "--out", out.string(), "--parallel", "2",
                           "--no-progress", "--no-plots"});
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (Lines(ReadText(out / "results.jsonl")).size() < 2 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // The long runs are under way, or about to start: either way the study keeps the two
  // finished and stops.
  ASSERT_EQ(Lines(ReadText(out / "results.jsonl")).size(), 2u);
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130) << ReadText(dir_ / "stderr.txt");
  EXPECT_NE(ReadText(dir_ / "stdout.txt").find("interrupted: 2 of 6 runs done"), std::string::npos)
      << ReadText(dir_ / "stdout.txt");
  EXPECT_EQ(Rows(out / "results.csv").size(), 2u);
  // The same two points in a smaller study: found done, keyed by their requests.
  ASSERT_EQ(Run({"study", spec.string(), "--out", out.string(), "--set",
                 "axes.0.values=[0.2, 0.3]", "--no-progress", "--no-plots"}),
            0)
      << out_ << err_;
  EXPECT_NE(out_.find("2 done in"), std::string::npos) << out_;
  EXPECT_NE(out_.find("0 to run"), std::string::npos) << out_;
}

TEST_F(StudyCommandTest, AStudyFieldThatDoesNotExistIsRefusedBeforeAnythingRuns) {
  EXPECT_EQ(Run({"study", Study("arm3-k-sweep.yaml"), "--out", (dir_ / "x").string(), "--set",
                 "monte_carlo.sample=3"}),
            3);  // INVALID_ARGUMENT (docs/cli.md "Exit status")
  EXPECT_NE(err_.find("monte_carlo.sample"), std::string::npos) << err_;
  EXPECT_FALSE(fs::exists(dir_ / "x" / "results.jsonl"));
}

// The fault-matrix machinery end to end, tiny (20 ms runs): an axis over presets (a fault class
// each: the paper's faults, and the same with a tip payload) × a parameter axis (the fault and
// payload time, params.t_fault) × two laws. Every run takes its preset and the parameter (the
// server's record of the fault time), and the matrix and its table are written.
TEST_F(StudyCommandTest, AStudyVariesThePresetAndAParameterAndDrawsTheMatrix) {
  const fs::path spec = dir_ / "matrix.yaml";
  std::ofstream(spec) << "name: tiny-matrix\n"
                         "base: {preset: paper-arm3, options: {duration: 0.02}}\n"
                         "axes:\n"
                         "  - {name: fault, paths: [preset], values: [paper-arm3, "
                         "paper-arm3-payload]}\n"
                         "  - {name: t_fault, paths: [params.t_fault], values: [0.005, 0.01]}\n"
                         "variants:\n"
                         "  - {label: proposed, controller: {proposed: {}}}\n"
                         "  - {label: pd, controller: {pd: {}}}\n";
  const fs::path out = dir_ / "matrix";
  ASSERT_EQ(Run({"study", spec.string(), "--out", out.string(), "--no-progress"}), 0)
      << out_ << err_;
  const auto rows = Rows(out / "results.csv");
  ASSERT_EQ(rows.size(), 8u) << out_;  // 2 presets × 2 times × 2 laws
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("end_reason"), "completed") << row.at("fault") << " " << row.at("variant");
    EXPECT_EQ(row.at("fault_time"), row.at("t_fault"));
  }
  // The payload changes the runs after t_fault: same law, same time, another preset.
  EXPECT_NE(rows[0].at("rms_e"), rows[4].at("rms_e"));
  EXPECT_EQ(rows[0].at("fault"), "paper-arm3");
  EXPECT_EQ(rows[4].at("fault"), "paper-arm3-payload");
  if (fs::exists("/usr/bin/gnuplot")) {
    for (const char* panel : {"t_fault_0_005", "t_fault_0_01"}) {
      EXPECT_TRUE(fs::exists(out / "rms_e" / absl::StrCat("matrix_rms_e_", panel, ".png")))
          << panel << ": " << err_;
    }
    const std::string table = ReadText(out / "rms_e" / "matrix_rms_e.csv");
    EXPECT_EQ(table.substr(0, table.find('\n')),
              "variant,paper-arm3 (t_fault=0.005),paper-arm3-payload (t_fault=0.005),"
              "paper-arm3 (t_fault=0.01),paper-arm3-payload (t_fault=0.01)");
    EXPECT_EQ(Lines(table).size(), 3u);  // the header and the two laws
  }
}

}  // namespace
}  // namespace armbench::client
