// The real `armbench` binary, run as a user would (in-process server, short runs).
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "scenes/fault_kinds.h"
#include "tests/client/figures/figure_files.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
namespace pb = google::protobuf;
namespace figure_test = armbench::client::figure_test;

struct CliResult {
  int code{-1};
  std::string out, err;
};

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::trunc) << text;
}

std::string ShellQuote(const std::string& arg) {
  std::string q = "'";
  for (char c : arg) {
    if (c == '\'') {
      q.append("'\\''");
    } else {
      q.push_back(c);
    }
  }
  return q + "'";
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("armbench_cli_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // Runs armbench with `args`; `env` is prepended to the command ("ARMBENCH_GNUPLOT=").
  CliResult Run(const std::vector<std::string>& args, const std::string& env = "") {
    std::string command = env;
    command += " ";
    command += ShellQuote(ARMBENCH_BIN);
    for (const std::string& a : args) {
      command += " ";
      command += ShellQuote(a);
    }
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    command += " > ";
    command += ShellQuote(out.string());
    command += " 2> ";
    command += ShellQuote(err.string());
    command += " < /dev/null";
    const int status = std::system(command.c_str());
    CliResult r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = ReadText(out);
    r.err = ReadText(err);
    return r;
  }

  pb::Struct ReadJson(const fs::path& path) {
    pb::Struct root;
    const auto status = pb::util::JsonStringToMessage(ReadText(path), &root);
    EXPECT_TRUE(status.ok()) << path;
    return root;
  }

  // A bad-input case: nonzero exit, one line on stderr that contains `expected`, no crash text.
  void ExpectOneLineError(const CliResult& r, const std::string& expected) {
    EXPECT_NE(r.code, 0);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("armbench: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("terminate"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("what()"), std::string::npos) << r.err;
  }

  fs::path dir_;
};

const pb::Value& Field(const pb::Struct& s, const std::string& key) {
  static const pb::Value kNull;
  const auto it = s.fields().find(key);
  return it == s.fields().end() ? kNull : it->second;
}

TEST_F(CliTest, RunWritesTheDocumentedCsvHeaderAndOneRowPerSample) {
  const fs::path out = dir_ / "run";
  const CliResult r =
      Run({"run", "--preset", "paper-arm3", "--set", "options.duration=0.2", "--out", out.string(),
           "--no-plots"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream csv(out / "trajectory.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "t,q1,q2,q3,dq1,dq2,dq3,q_ref1,q_ref2,q_ref3,e1,e2,e3,u1,u2,u3,u_a1,u_a2,u_a3,"
            "rho1,rho2,rho3,u_min1,u_min2,u_min3,u_max1,u_max2,u_max3,u_a_min1,u_a_min2,u_a_min3,"
            "u_a_max1,u_a_max2,u_a_max3,controllability_lambda_min,controllability_lambda_max,"
            "s1,s2,s3,zeta,theta_hat,hbar");  // the preset measures Assumption 4 with (Alpha)
  int rows = 0;
  for (std::string line; std::getline(csv, line);) {
    ++rows;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 41) << "row " << rows;
  }
  const pb::Struct summary = ReadJson(out / "summary.json");
  // 0.2 s at the preset's dt = 1e-5 and decimation 100: 200 samples.
  EXPECT_EQ(Field(summary, "samples").number_value(), 200);
  EXPECT_EQ(rows, 200);
}

TEST_F(CliTest, RunWritesSummaryJsonWithConfigurationMetricsEndReasonAndWallTime) {
  const fs::path out = dir_ / "run";
  const CliResult r = Run({"run", "--preset", "paper-mimo2", "--set", "options.duration=0.2",
                           "--out", out.string(), "--no-plots"});
  ASSERT_EQ(r.code, 0) << r.err;
  const pb::Struct summary = ReadJson(out / "summary.json");
  for (const char* key : {"label", "controller", "preset", "run_id", "server_version",
                          "end_reason", "end_time", "steps", "samples", "wall_time_s",
                          "client_wall_time_s", "fault_time", "metrics", "scenario", "trajectory"}) {
    EXPECT_TRUE(summary.fields().contains(key)) << key;
  }
  EXPECT_EQ(Field(summary, "end_reason").string_value(), "completed");
  EXPECT_EQ(Field(summary, "preset").string_value(), "paper-mimo2");
  EXPECT_TRUE(Field(summary, "metrics").struct_value().fields().contains("rms_e"));
  const pb::Struct& scenario = Field(summary, "scenario").struct_value();
  for (const char* key : {"scene", "faults", "reference", "controller", "options"}) {
    EXPECT_TRUE(scenario.fields().contains(key)) << key;
  }
  EXPECT_GT(Field(summary, "wall_time_s").number_value(), 0);
  // Not a terminal: no progress bar, nothing on stderr.
  EXPECT_EQ(r.err, "");
}

TEST_F(CliTest, SetOverridesAFieldOfTheRequest) {
  const fs::path out = dir_ / "run";
  const CliResult r =
      Run({"run", "--preset", "paper-arm3", "--set", "controller.proposed.k=50", "--set",
           "options.duration=0.1", "--out", out.string(), "--no-plots"});
  ASSERT_EQ(r.code, 0) << r.err;
  const pb::Struct summary = ReadJson(out / "summary.json");
  const auto& proposed = Field(Field(Field(summary, "scenario").struct_value(), "controller")
                                   .struct_value(),
                               "proposed")
                             .struct_value();
  EXPECT_EQ(Field(proposed, "k").number_value(), 50);
  EXPECT_EQ(Field(summary, "samples").number_value(), 100);
}

TEST_F(CliTest, ScenarioFileOverridesThePresetAndSetOverridesTheFile) {
  WriteText(dir_ / "scenario.yaml",
            "preset: paper-arm3\n"
            "controller:\n  song_huang:\n    lambda1: 10\n"
            "faults:\n  polarity: negative\n"
            "options:\n  duration: 0.3\n");
  const fs::path out = dir_ / "run";
  const CliResult r = Run({"run", "--scenario", (dir_ / "scenario.yaml").string(), "--set",
                           "options.duration=0.1", "--out", out.string(), "--no-plots"});
  // song_huang under reversed polarity diverges (exit 9); what matters here is the request.
  ASSERT_TRUE(r.code == 0 || r.code == 9) << r.code << r.err;
  const pb::Struct summary = ReadJson(out / "summary.json");
  const pb::Struct& scenario = Field(summary, "scenario").struct_value();
  EXPECT_EQ(Field(summary, "controller").string_value(), "song_huang");
  const auto& song_huang =
      Field(Field(scenario, "controller").struct_value(), "song_huang").struct_value();
  EXPECT_EQ(Field(song_huang, "lambda1").number_value(), 10);
  EXPECT_EQ(Field(Field(scenario, "faults").struct_value(), "polarity").string_value(),
            "POLARITY_NEGATIVE");
  EXPECT_EQ(Field(Field(scenario, "options").struct_value(), "duration").number_value(), 0.1);
}

TEST_F(CliTest, AScenarioFilesUrdfFileIsReadByTheCliAndSentAsText) {
  // A ROS-style copy of the bundled Panda: its visual is read past, with a warning saying so.
  std::string urdf = ReadText(fs::path(ARMBENCH_SOURCE_DIR) / "models/panda.urdf");
  const std::size_t end = urdf.rfind("</robot>");
  ASSERT_NE(end, std::string::npos);
  urdf.insert(end, "<gazebo reference=\"panda_link1\"/>\n");
  fs::create_directories(dir_ / "arms");
  WriteText(dir_ / "arms/panda.urdf", urdf);
  WriteText(dir_ / "scenario.yaml",
            "preset: panda7-faults\nscene:\n  arm:\n    urdf_file: arms/panda.urdf\n"
            "options:\n  duration: 0.01\n");
  const fs::path out = dir_ / "run";
  const CliResult r = Run({"run", "--scenario", (dir_ / "scenario.yaml").string(), "--out",
                           out.string(), "--no-plots"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("urdf: read past, not simulated: 1 <gazebo>"), std::string::npos) << r.err;
  // The run's scenario carries the text (relative to the scenario file's folder), not the path.
  const pb::Struct summary = ReadJson(out / "summary.json");
  const pb::Struct& arm = Field(Field(Field(summary, "scenario").struct_value(), "scene")
                                    .struct_value(), "arm").struct_value();
  EXPECT_EQ(Field(arm, "urdf").string_value(), urdf);
  EXPECT_EQ(arm.fields().count("urdf_file"), 0u);

  // A missing file, or a file beside a text, is refused naming the field.
  WriteText(dir_ / "missing.yaml",
            "preset: panda7-faults\nscene:\n  arm:\n    urdf_file: arms/none.urdf\n");
  ExpectOneLineError(Run({"run", "--scenario", (dir_ / "missing.yaml").string(), "--out",
                          (dir_ / "missing").string(), "--no-plots"}),
                     "scene.arm.urdf_file: cannot read ");
  WriteText(dir_ / "both.yaml", "preset: panda7-faults\nscene:\n  arm:\n    urdf_file: "
                                "arms/panda.urdf\n    model: panda\n");
  ExpectOneLineError(Run({"run", "--scenario", (dir_ / "both.yaml").string(), "--out",
                          (dir_ / "both").string(), "--no-plots"}),
                     "scene.arm.urdf_file: give one of scene.arm.urdf_file, scene.arm.urdf and "
                     "scene.arm.model");
}

TEST_F(CliTest, ASetOfAnotherLawThanThePresetsIsRefusedWithoutController) {
  // paper-arm3 runs the proposed law: controller.pd.kp would silently switch it to pd.
  ExpectOneLineError(Run({"run", "--preset", "paper-arm3", "--set", "controller.pd.kp=5",
                          "--out", (dir_ / "run").string(), "--no-plots"}),
                     "controller.pd.kp: the request runs controller 'proposed', not 'pd'");
}

TEST_F(CliTest, ShowPresetPrintsAScenarioFileThatRunsAsThePreset) {
  const CliResult shown = Run({"show-preset", "paper-mimo2-reversed"});
  ASSERT_EQ(shown.code, 0) << shown.err;
  EXPECT_NE(shown.out.find("preset: paper-mimo2-reversed"), std::string::npos);
  EXPECT_NE(shown.out.find("POLARITY_NEGATIVE"), std::string::npos);
  WriteText(dir_ / "preset.yaml", shown.out);
  // The preset's own values, sent back without the preset name, give the same run.
  const fs::path a = dir_ / "a", b = dir_ / "b";
  ASSERT_EQ(Run({"run", "--scenario", (dir_ / "preset.yaml").string(), "--set", "preset=",
                 "--set", "options.duration=0.2", "--out", a.string(), "--no-plots"})
                .code,
            0);
  ASSERT_EQ(Run({"run", "--preset", "paper-mimo2-reversed", "--set", "options.duration=0.2",
                 "--out", b.string(), "--no-plots"})
                .code,
            0);
  EXPECT_EQ(ReadText(a / "trajectory.csv"), ReadText(b / "trajectory.csv"));
}

TEST_F(CliTest, ListShowsPresetsAndControllers) {
  const CliResult presets = Run({"list", "presets"});
  ASSERT_EQ(presets.code, 0) << presets.err;
  for (const char* name : {"paper-arm3", "paper-mimo2", "paper-mimo2-reversed"}) {
    EXPECT_NE(presets.out.find(name), std::string::npos) << name;
  }
  const CliResult controllers = Run({"list", "controllers"});
  ASSERT_EQ(controllers.code, 0) << controllers.err;
  for (const char* name : {"proposed", "proposed_known", "song_huang", "pd", "lambda1"}) {
    EXPECT_NE(controllers.out.find(name), std::string::npos) << name;
  }
}

TEST_F(CliTest, ListModelsShowsTheBundledArmsWithTheirJoints) {
  const CliResult models = Run({"list", "models"});
  ASSERT_EQ(models.code, 0) << models.err;
  for (const char* text : {"panda (7 DOF)", "ur5 (6 DOF)", "panda_joint7", "EFFORT"}) {
    EXPECT_NE(models.out.find(text), std::string::npos) << text << "\n" << models.out;
  }
}

// Every kind of the fault table with its parameters, bounds and units.
TEST_F(CliTest, ListFaultsShowsEveryKindWithItsParametersBoundsAndUnits) {
  const CliResult faults = Run({"list", "faults"});
  ASSERT_EQ(faults.code, 0) << faults.err;
  for (const armbench::scenes::FaultKindRow& row : armbench::scenes::FaultKinds()) {
    EXPECT_NE(faults.out.find(std::string(row.name) + " — "), std::string::npos) << row.name;
    for (const armbench::scenes::FaultParam& p : row.params) {
      EXPECT_NE(faults.out.find(std::string(p.name)), std::string::npos) << p.name;
    }
  }
  for (const char* text : {"a multiple of dt", "in [0, 1]", "+1 or -1", "(u)/s", "(q)"}) {
    EXPECT_NE(faults.out.find(text), std::string::npos) << text << "\n" << faults.out;
  }
}

// A scenario file's stage faults reach the run (the YAML goes through the proto's JSON
// mapping): the resolved request shows them and the law reads the biased q1.
TEST_F(CliTest, AScenarioFilesActuatorAndSensorFaultsReachTheRun) {
  WriteText(dir_ / "faults.yaml",
            "preset: paper-arm3\n"
            "faults:\n"
            "  actuator_faults:\n"
            "    - {joint: 2, t_start: 0.02, lock: {}}\n"
            "    - {joint: 1, delay: {tau: 0.00003}}\n"
            "  sensor_faults:\n"
            "    - {joint: 1, signal: q, bias: {bias: 0.02}}\n"
            "options:\n  duration: 0.05\n");
  const fs::path out = dir_ / "faulty";
  // pd rides out the lock during paper-arm3's start-up transient (proposed does not).
  const CliResult r = Run({"run", "--scenario", (dir_ / "faults.yaml").string(), "--controller",
                           "pd", "--out", out.string(), "--no-plots"});
  ASSERT_EQ(r.code, 0) << r.err;
  const pb::Struct summary = ReadJson(out / "summary.json");
  const pb::Struct& faults =
      Field(Field(summary, "scenario").struct_value(), "faults").struct_value();
  const auto& actuator = Field(faults, "actuator_faults").list_value();
  ASSERT_EQ(actuator.values_size(), 2);
  EXPECT_EQ(Field(actuator.values(1).struct_value(), "delay").struct_value().fields().at("tau")
                .number_value(),
            0.00003);
  const auto& sensor = Field(faults, "sensor_faults").list_value();
  ASSERT_EQ(sensor.values_size(), 1);
  EXPECT_EQ(Field(sensor.values(0).struct_value(), "signal").string_value(), "SENSED_SIGNAL_Q");
  EXPECT_NE(ReadText(out / "trajectory.csv").find("q_meas1"), std::string::npos);
  EXPECT_NE(r.err.find("faults.actuator_faults[0].lock: leaves the paper's assumptions"),
            std::string::npos)
      << r.err;
}

TEST_F(CliTest, AParameterThatDoesNotApplyToTheChosenKindIsRefused) {
  const CliResult r = Run({"run", "--preset", "paper-mimo2", "--set",
                           "controller.proposed.nussbaum.kind=zeta2_sin", "--set",
                           "controller.proposed.nussbaum.a=0.2", "--out", (dir_ / "na").string()});
  EXPECT_EQ(r.code, 3) << r.err;  // INVALID_ARGUMENT
  ExpectOneLineError(r, "controller.proposed.nussbaum.a: applies only when nussbaum.kind is "
                        "exp_sq_cos, got zeta2_sin");
}

TEST_F(CliTest, AControllerKeyThatIsNotANameIsRefused) {
  WriteText(dir_ / "scenario.yaml", "preset: paper-mimo2\ncontroller: {pd: {}, [a]: {}}\n");
  const std::string scenario = (dir_ / "scenario.yaml").string();
  const std::string out = (dir_ / "key").string();
  const CliResult run = Run({"run", "--scenario", scenario, "--controller", "pd", "--out", out});
  EXPECT_EQ(run.code, 3) << run.err;
  ExpectOneLineError(run, "controller: expected controller names as keys, got a list");
  const CliResult compare =
      Run({"compare", "--scenario", scenario, "--controllers", "pd", "--out", out});
  EXPECT_EQ(compare.code, 3) << compare.err;
  ExpectOneLineError(compare, "controller: expected controller names as keys, got a list");
}

TEST_F(CliTest, CompareWritesOneCsvPerControllerTheSummaryTheTableAndTheFigures) {
  const fs::path out = dir_ / "cmp";
  const CliResult r = Run({"compare", "--preset", "paper-mimo2", "--controllers",
                           "proposed,song_huang", "--set", "options.duration=0.5", "--out",
                           out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "proposed" / "trajectory.csv"));
  EXPECT_TRUE(fs::exists(out / "song_huang" / "trajectory.csv"));
  const pb::Struct summary = ReadJson(out / "summary.json");
  const pb::Struct& runs = Field(summary, "runs").struct_value();
  EXPECT_TRUE(runs.fields().contains("proposed"));
  EXPECT_TRUE(runs.fields().contains("song_huang"));
  // best: every metric with a ranking names its best runs as a list (all of them on a tie).
  const pb::Struct& best = Field(summary, "best").struct_value();
  EXPECT_TRUE(best.fields().contains("rms_e"));
  for (const auto& [metric, labels] : best.fields()) {
    ASSERT_TRUE(labels.has_list_value()) << metric;
    ASSERT_GE(labels.list_value().values_size(), 1) << metric;
    for (const pb::Value& label : labels.list_value().values()) {
      EXPECT_TRUE(runs.fields().contains(label.string_value())) << metric;
    }
  }
  // The table: a row per metric, a column per controller, the best of a row marked, with the
  // units of the header's metric table: the analytic MIMO plant is dimensionless.
  EXPECT_NE(r.out.find("\nrms_e  "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\niae [s]  "), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("[rad"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("N·m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("song_huang"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" *"), std::string::npos) << r.out;
  if (!fs::exists("/usr/bin/gnuplot")) GTEST_SKIP() << "gnuplot-nox is not installed";
  for (const char* stem : {"joint_positions", "tracking_error", "control_input", "actuator_output",
                           "error_norm", "actuator_effectiveness", "s", "adaptive_states"}) {
    for (const char* ext : {".png", ".svg"}) {
      const fs::path figure = out / (std::string(stem) + ext);
      EXPECT_TRUE(fs::exists(figure) && fs::file_size(figure) > 1000) << figure;
    }
  }
  // The analytic plant's figures print no rad and no N·m either; the title is the preset (the
  // duration is the only field that differs from it).
  for (const auto& entry : fs::directory_iterator(out)) {
    if (entry.path().extension() != ".svg") continue;
    for (const std::string& text : figure_test::SvgTexts(ReadText(entry.path()))) {
      EXPECT_EQ(text.find("[rad"), std::string::npos) << entry.path() << ": " << text;
      EXPECT_EQ(text.find("N·m"), std::string::npos) << entry.path() << ": " << text;
    }
  }
  EXPECT_TRUE(figure_test::SvgTexts(ReadText(out / "tracking_error.svg"))
                  .count("paper-mimo2, options.duration=0.5"));
}

// The figures' title says what was run: the preset and every field that differs from it.
TEST_F(CliTest, FigureTitlesNameThePresetAndEveryFieldThatDiffersFromIt) {
  if (!fs::exists("/usr/bin/gnuplot")) GTEST_SKIP() << "gnuplot-nox is not installed";
  const fs::path out = dir_ / "run";
  const CliResult r = Run({"run", "--preset", "paper-arm3", "--set", "faults.polarity=negative",
                           "--set", "faults.saturation_limits=[50,50,50]", "--set",
                           "controller.proposed.k=50", "--set", "options.duration=0.02",
                           "--formats", "svg", "--no-progress", "--out", out.string()});
  ASSERT_TRUE(r.code == 0 || r.code == 9) << r.err;
  // The title's lines, as drawn: what was run (it fits the page's width), then the figure.
  const std::set<std::string> texts = figure_test::SvgTexts(ReadText(out / "joint_positions.svg"));
  for (const char* line : {"paper-arm3, faults.polarity=negative, "
                           "faults.saturation_limits=[50,50,50], options.duration=0.02, "
                           "controller.proposed.k=50",
                           "joint positions q and reference q_d per joint"}) {
    EXPECT_TRUE(texts.count(line)) << line << " in " << ::testing::PrintToString(texts);
  }
  // --formats svg: no PNG.
  EXPECT_TRUE(fs::exists(out / "joint_positions.svg"));
  EXPECT_FALSE(fs::exists(out / "joint_positions.png"));
  EXPECT_NE(r.out.find("(redraw: cd "), std::string::npos) << r.out;
  ExpectOneLineError(Run({"run", "--preset", "paper-arm3", "--formats", "png,eps", "--out",
                          out.string()}),
                     "--formats: unknown figure format 'eps' (known: png, svg, pdf, tex)");
  ExpectOneLineError(Run({"run", "--preset", "paper-arm3", "--figure-size", "letter", "--out",
                          out.string()}),
                     "--figure-size: must be column, page or WxH in inches (e.g. 5x3), got 'letter'");
  ExpectOneLineError(Run({"compare", "--preset", "paper-arm3", "--controllers", "pd", "--window",
                          "1,0.5", "--out", out.string()}),
                     "--window: T1 must be > T0 = 1, got 0.5");
}

TEST_F(CliTest, AStandaloneScenarioSaysSoInTheFigureTitles) {
  if (!fs::exists("/usr/bin/gnuplot")) GTEST_SKIP() << "gnuplot-nox is not installed";
  const CliResult shown = Run({"show-preset", "paper-mimo2", "--standalone"});
  ASSERT_EQ(shown.code, 0) << shown.err;
  WriteText(dir_ / "mine.yaml", shown.out);
  const fs::path out = dir_ / "run";
  const CliResult r = Run({"run", "--scenario", (dir_ / "mine.yaml").string(), "--set",
                           "options.duration=0.05", "--formats", "svg", "--no-progress", "--out",
                           out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(figure_test::SvgTexts(ReadText(out / "tracking_error.svg"))
                  .count("standalone scenario mine.yaml (no preset)"));
}

// A run that diverges early (reversed actuators, t < 0.1 s) still gets every figure, drawn.
TEST_F(CliTest, ARunThatDivergesEarlyGetsEveryFigure) {
  if (!fs::exists("/usr/bin/gnuplot")) GTEST_SKIP() << "gnuplot-nox is not installed";
  const fs::path out = dir_ / "run";
  const CliResult r = Run({"run", "--preset", "paper-arm3", "--set", "faults.polarity=negative",
                           "--set", "options.duration=8", "--formats", "png", "--no-progress",
                           "--out", out.string()});
  ASSERT_EQ(r.code, 9) << r.err;
  EXPECT_EQ(r.err.find("armbench: figure"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("skipped"), std::string::npos) << r.err;
  for (const char* stem : {"joint_positions", "tracking_error", "control_input", "actuator_output",
                           "error_norm", "actuator_effectiveness", "s", "adaptive_states"}) {
    const fs::path figure = out / (std::string(stem) + ".png");
    EXPECT_TRUE(fs::exists(figure) && fs::file_size(figure) > 1000) << figure;
  }
}

// The width of a PNG (its IHDR chunk's first field).
std::uint32_t PngWidth(const fs::path& path) {
  const std::string png = ReadText(path);
  if (png.size() < 24 || png.compare(1, 3, "PNG") != 0) return 0;
  std::uint32_t width = 0;
  for (int i = 16; i < 20; ++i) width = width << 8 | static_cast<unsigned char>(png[i]);
  return width;
}

// A law has its colour whatever its place in --controllers and whatever the preset; every
// format is drawn at the size asked; an early divergence gets its own figure.
TEST_F(CliTest, FiguresDrawEachLawInItsColourInEveryFormatAndSize) {
  if (!fs::exists("/usr/bin/gnuplot")) GTEST_SKIP() << "gnuplot-nox is not installed";
  const fs::path arm = dir_ / "arm", mimo = dir_ / "mimo";
  const CliResult a = Run({"compare", "--preset", "paper-arm3", "--controllers",
                           "proposed_known,proposed", "--set", "options.duration=0.05",
                           "--formats", "png,svg,pdf,tex", "--figure-size", "column",
                           "--no-progress", "--out", arm.string()});
  ASSERT_EQ(a.code, 0) << a.err;
  const CliResult m = Run({"compare", "--preset", "paper-mimo2", "--controllers",
                           "song_huang,proposed_known", "--set", "options.duration=0.05",
                           "--formats", "svg", "--window", "0.01,0.04", "--no-progress", "--out",
                           mimo.string()});
  ASSERT_EQ(m.code, 0) << m.err;
  const std::string proposed_known = "stroke='rgb(213,  94,   0)'";  // #d55e00
  const std::string proposed = "stroke='rgb(  0, 114, 178)'";        // #0072b2
  const std::string song_huang = "stroke='rgb(  0, 158, 115)'";      // #009e73
  const std::string arm_svg = ReadText(arm / "tracking_error.svg");
  const std::string mimo_svg = ReadText(mimo / "tracking_error.svg");
  EXPECT_NE(arm_svg.find(proposed_known), std::string::npos) << "first on paper-arm3";
  EXPECT_NE(arm_svg.find(proposed), std::string::npos);
  EXPECT_EQ(arm_svg.find(song_huang), std::string::npos);
  EXPECT_NE(mimo_svg.find(proposed_known), std::string::npos) << "second on paper-mimo2";
  EXPECT_NE(mimo_svg.find(song_huang), std::string::npos);
  // The legend names the runs.
  for (const char* label : {">proposed_known<", ">proposed<"}) {
    EXPECT_NE(arm_svg.find(label), std::string::npos) << label;
  }
  EXPECT_EQ(PngWidth(arm / "tracking_error.png"), 525u) << "3.5 in at 150 dpi";
  EXPECT_EQ(ReadText(arm / "tracking_error.pdf").rfind("%PDF", 0), 0u);
  EXPECT_NE(ReadText(arm / "tex" / "tracking_error.tex").find("$e_{1}$ [rad]"), std::string::npos);
  EXPECT_TRUE(fs::exists(arm / "tex" / "tracking_error.pdf"));
  // --window 0.01,0.04: the time axis' tics are the window's.
  const std::set<std::string> mimo_texts = figure_test::SvgTexts(mimo_svg);
  for (const char* tic : {"0.01", "0.02", "0.03", "0.04"}) {
    EXPECT_TRUE(mimo_texts.count(tic)) << tic << " in " << ::testing::PrintToString(mimo_texts);
  }
  EXPECT_FALSE(mimo_texts.count("0.05")) << "past the window";
  // What was drawn is in the manifest, scripts and data included.
  const std::string manifest = ReadText(arm / "manifest.json");
  for (const char* file : {"tracking_error.pdf", "tex/tracking_error.tex", "plot/tracking_error.gp",
                           "plot/tracking_error_600dpi.dat"}) {
    EXPECT_NE(manifest.find(file), std::string::npos) << file;
  }
}

// A figure gnuplot cannot draw is named with gnuplot's reason; the others are drawn.
TEST_F(CliTest, AFigureGnuplotFailsOnIsNamedWithTheReason) {
  if (!fs::exists("/usr/bin/gnuplot")) GTEST_SKIP() << "gnuplot-nox is not installed";
  const fs::path out = dir_ / "run";
  fs::create_directories(out / "control_input.png");  // not writable as a file
  const CliResult r = Run({"run", "--preset", "paper-mimo2", "--set", "options.duration=0.1",
                           "--formats", "png", "--no-progress", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("armbench: figure control_input (control_input.png): gnuplot: cannot open "
                       "file"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::exists(out / "error_norm.png"));
  EXPECT_EQ(ReadText(out / "manifest.json").find("control_input.png"), std::string::npos);
}

// paper-arm3 records every 100th step while the proposed law chatters at the step rate: the
// written samples show a fraction of u's total variation, and the CLI says so and what to do.
TEST_F(CliTest, DecimationThatHidesTheVariationOfUIsWarnedWithWhatToDo) {
  const fs::path out = dir_ / "run";
  const CliResult r = Run({"run", "--preset", "paper-arm3", "--set", "options.duration=0.05",
                           "--no-plots", "--no-progress", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: proposed: u_tv_rate = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("options.decimation = 100 hides the step-rate variation of u"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("--set options.decimation=1 records every step"), std::string::npos)
      << r.err;
  // Every step recorded: the samples show it all, no warning.
  const CliResult full = Run({"run", "--preset", "paper-arm3", "--set", "options.duration=0.05",
                              "--set", "options.decimation=1", "--no-plots", "--no-progress",
                              "--out", out.string()});
  ASSERT_EQ(full.code, 0) << full.err;
  EXPECT_EQ(full.err.find("u_tv_rate"), std::string::npos) << full.err;
}

// A diverged run's tail is written at full rate: its blow-up is not what decimation hides. Only
// the variation before the tail counts (here 1000 steps from t = 0.03024 s on, after a 1e6 N·m
// disturbance at t = 0.04 s; a decimation-1 run measures 2.78e8 N·m/s over [0, 0.03024] against
// 1.05e6 in the written samples). A run whose tail holds every step gets no warning.
TEST_F(CliTest, DecimationWarningCountsOnlyWhatLiesBeforeTheFullRateTail) {
  const CliResult r =
      Run({"run", "--preset", "paper-arm3", "--set", "options.duration=0.05", "--set",
           R"(faults.disturbances=["t > 0.04 ? 1e6 : 0", "0", "0"])", "--no-plots",
           "--no-progress", "--out", (dir_ / "late").string()});
  ASSERT_EQ(r.code, 9) << r.err;  // diverged
  EXPECT_NE(r.err.find("warning: proposed: before its full-rate divergence tail (t < 0.03024 s), "
                       "u varies at 2.78e+08 N·m/s at full rate, but the written samples' u "
                       "varies at 1.05e+06 N·m/s (265× less)"),
            std::string::npos)
      << r.err;
  // proposed_known against reversed actuators diverges in 9 ms: its tail holds every step.
  const CliResult all = Run({"run", "--preset", "paper-mimo2-reversed", "--controller",
                             "proposed_known", "--no-plots", "--no-progress", "--out",
                             (dir_ / "early").string()});
  ASSERT_EQ(all.code, 9) << all.err;
  EXPECT_EQ(all.err.find("u_tv_rate"), std::string::npos) << all.err;
  EXPECT_EQ(all.err.find("hides"), std::string::npos) << all.err;
}

TEST_F(CliTest, CompareGivesEachControllerItsOwnOverrides) {
  WriteText(dir_ / "cmp.yaml",
            "preset: paper-mimo2\n"
            "controller:\n  proposed: {k: 50}\n  song_huang: {lambda1: 10}\n"
            "options: {duration: 0.2}\n");
  const fs::path out = dir_ / "cmp";
  const CliResult r = Run({"compare", "--scenario", (dir_ / "cmp.yaml").string(), "--controllers",
                           "proposed,song_huang", "--set", "controller.song_huang.k=7", "--out",
                           out.string(), "--no-plots"});
  ASSERT_EQ(r.code, 0) << r.err;
  const pb::Struct summary = ReadJson(out / "summary.json");
  const pb::Struct& runs = Field(summary, "runs").struct_value();
  const auto params = [&](const std::string& name) {
    return Field(Field(Field(Field(runs, name).struct_value(), "scenario").struct_value(),
                       "controller")
                     .struct_value(),
                 name)
        .struct_value();
  };
  EXPECT_EQ(Field(params("proposed"), "k").number_value(), 50);
  EXPECT_EQ(Field(params("song_huang"), "lambda1").number_value(), 10);
  EXPECT_EQ(Field(params("song_huang"), "k").number_value(), 7);
  // Overrides for a controller that is not compared are an error, not silently dropped.
  ExpectOneLineError(Run({"compare", "--scenario", (dir_ / "cmp.yaml").string(), "--controllers",
                          "proposed", "--out", out.string()}),
                     "controller.song_huang: overrides for a controller that is not compared");
}

TEST_F(CliTest, WithoutGnuplotTheDataIsWrittenAndANoteSaysSo) {
  const fs::path out = dir_ / "cmp";
  const CliResult r =
      Run({"compare", "--preset", "paper-mimo2", "--controllers", "proposed", "--set",
           "options.duration=0.2", "--out", out.string()},
          "ARMBENCH_GNUPLOT=");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("gnuplot not found"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(out / "proposed" / "trajectory.csv"));
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(fs::exists(out / "tracking_error.png"));
}

constexpr const char* kTinySuite =
    "name: tiny\n"
    "cases:\n"
    "  - name: mimo2-short\n"
    "    preset: paper-mimo2\n"
    "    controllers: [proposed, song_huang]\n"
    "    set: [options.duration=0.5]\n"
    "    expect:\n"
    "      - \"*.diverged == 0\"\n"
    "      - proposed.rms_e > 0\n";

// The step-size study, shortened (0.2 s, a small bracket, the known-direction law: every run
// passes, so the study is two runs per bracket).
TEST_F(CliTest, StabilityPrintsTheBoundsAndDrawsTheFigure) {
  const fs::path out = dir_ / "stability";
  const CliResult r = Run({"stability", "--preset", "paper-arm3", "--controllers",
                           "proposed_known", "--set", "options.duration=0.2", "--dt-high", "4e-5",
                           "--period-high", "4e-5", "--no-progress", "--out", out.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("largest passing [s]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("proposed_known  dt"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("proposed_known  control_period"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("every run passes up to the bracket's top dt = 4e-05 s"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("|max_abs_e_tail - reference| <= 10% of |reference|"), std::string::npos)
      << r.out;
  EXPECT_TRUE(fs::exists(out / "stability.gp"));
  EXPECT_TRUE(fs::exists(out / "stability_proposed_known_dt.dat"));
  if (!fs::exists("/usr/bin/gnuplot")) GTEST_SKIP() << "gnuplot-nox is not installed";
  EXPECT_EQ(figure_test::ReadPng(out / "stability.png").width, 1074) << r.err;
  // The metric with the arm's unit, as it is named (no subscripts), on the figure.
  EXPECT_TRUE(figure_test::SvgTexts(ReadText(out / "stability.svg")).count("max_abs_e_tail [rad]"));
}

// A rerun of the study into the same --out holds that run alone (the manifest's files of the
// previous one go), in the formats asked, and its script redraws it from inside the directory.
TEST_F(CliTest, AStabilityRerunReplacesThePreviousOneInTheFormatsAsked) {
  const fs::path out = dir_ / "stability";
  const auto study = [&](const char* controllers, const char* formats) {
    return Run({"stability", "--preset", "paper-mimo2", "--controllers", controllers, "--set",
                "options.duration=0.1", "--dt-high", "4e-4", "--no-control-period",
                "--no-progress", "--formats", formats, "--out", out.string()});
  };
  const CliResult first = study("proposed_known,song_huang", "png,svg");
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_TRUE(fs::exists(out / "stability_song_huang_dt.dat"));
  EXPECT_TRUE(fs::exists(out / "stability.png")) << first.err;
  const CliResult second = study("proposed_known", "svg");
  ASSERT_EQ(second.code, 0) << second.err;
  EXPECT_FALSE(fs::exists(out / "stability_song_huang_dt.dat")) << "the previous run's data";
  EXPECT_FALSE(fs::exists(out / "stability.png")) << "--formats svg draws no PNG";
  EXPECT_TRUE(fs::exists(out / "stability.svg")) << second.err;
  const pb::Struct manifest = ReadJson(out / "manifest.json");
  EXPECT_EQ(Field(manifest, "command").string_value(), "stability");
  for (const pb::Value& v : Field(manifest, "files").list_value().values()) {
    EXPECT_TRUE(fs::exists(out / v.string_value())) << v.string_value();
  }
  // The script's paths are relative to its directory: gnuplot there redraws the figure.
  fs::remove(out / "stability.svg");
  const std::string redraw =
      "cd '" + out.string() + "' && gnuplot stability.gp > /dev/null 2>&1";
  ASSERT_EQ(std::system(redraw.c_str()), 0);
  EXPECT_TRUE(fs::exists(out / "stability.svg"));
}

// The pre-run check's warnings reach the user, and the run goes ahead.
TEST_F(CliTest, RhoOutsideThePloeModelIsWarnedAndTheRunGoesAhead) {
  const CliResult r =
      Run({"run", "--preset", "paper-mimo2", "--set", "options.duration=0.05", "--set",
           "faults.actuators.1.segments.0.rho=1.5", "--no-plots", "--no-progress", "--out",
           (dir_ / "warned").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: proposed: faults.actuators[1]: rho2 > 1"), std::string::npos)
      << r.err;
  EXPECT_NE(r.out.find("completed"), std::string::npos) << r.out;
}

TEST_F(CliTest, BenchExitsZeroWhenEveryCheckPassesAndWritesJUnit) {
  WriteText(dir_ / "suite.yaml", kTinySuite);
  const fs::path junit = dir_ / "junit.xml";
  const CliResult r = Run({"bench", (dir_ / "suite.yaml").string(), "--junit", junit.string()});
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("PASS  song_huang.diverged == 0"), std::string::npos) << r.out;
  const std::string xml = ReadText(junit);
  EXPECT_NE(xml.find("<testsuites name=\"tiny\" tests=\"3\" failures=\"0\" errors=\"0\""),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("<testcase classname=\"tiny.mimo2-short\" name=\"proposed.rms_e &gt; 0\""),
            std::string::npos)
      << xml;
}

TEST_F(CliTest, BenchExitsOneWhenACheckFailsAndTheJUnitFileSaysWhich) {
  WriteText(dir_ / "suite.yaml", std::string(kTinySuite) +
                                     "      - proposed.max_abs_e_tail < 0\n");
  const fs::path junit = dir_ / "junit.xml";
  const CliResult r = Run({"bench", (dir_ / "suite.yaml").string(), "--junit", junit.string()});
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("FAIL  proposed.max_abs_e_tail < 0"), std::string::npos) << r.out;
  const std::string xml = ReadText(junit);
  EXPECT_NE(xml.find("failures=\"1\""), std::string::npos) << xml;
  EXPECT_NE(xml.find("<failure message=\"proposed.max_abs_e_tail = "), std::string::npos) << xml;
}

// A baseline from --out; the same suite against it passes, and against a baseline whose
// proposed.rms_e is half the value measured (a 100% regression), fails past a 5% tolerance and
// passes within 150%.
TEST_F(CliTest, BenchFailsWhenAMetricRegressesPastItsBaselineTolerance) {
  WriteText(dir_ / "suite.yaml", kTinySuite);
  const std::string suite = (dir_ / "suite.yaml").string();
  const fs::path old_dir = dir_ / "old";
  CliResult r = Run({"bench", suite, "--out", old_dir.string()});
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const fs::path baseline = old_dir / "summary.json";
  r = Run({"bench", suite, "--baseline", baseline.string(), "--tolerance", "5%"});
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("PASS  proposed within 5% of the baseline"), std::string::npos) << r.out;

  pb::Struct summary;
  ASSERT_TRUE(pb::util::JsonStringToMessage(ReadText(baseline), &summary).ok());
  auto& proposed = *(*(*(*summary.mutable_fields())["cases"].mutable_struct_value()
                            ->mutable_fields())["mimo2-short"].mutable_struct_value()
                          ->mutable_fields())["runs"].mutable_struct_value()
                        ->mutable_fields();
  auto& metrics = *(*proposed["proposed"].mutable_struct_value()->mutable_fields())["metrics"]
                       .mutable_struct_value()->mutable_fields();
  const double measured = metrics["rms_e"].number_value();
  metrics["rms_e"].set_number_value(measured / 2);
  std::string json;
  ASSERT_TRUE(pb::util::MessageToJsonString(summary, &json).ok());
  WriteText(dir_ / "halved.json", json);
  const fs::path junit = dir_ / "junit.xml";
  r = Run({"bench", suite, "--baseline", (dir_ / "halved.json").string(), "--tolerance", "5%",
           "--junit", junit.string()});
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("FAIL  proposed within 5% of the baseline"), std::string::npos) << r.out;
  EXPECT_NE(ReadText(junit).find("<failure message=\"proposed.rms_e = "), std::string::npos);
  r = Run({"bench", suite, "--baseline", (dir_ / "halved.json").string(), "--tolerance", "150%"});
  EXPECT_EQ(r.code, 0) << r.out << r.err;
}

// The in-process server's store: every run kept (the default file under $XDG_DATA_HOME, or
// --store), listed by history with its tags, shown by show, a store baseline for bench.
TEST_F(CliTest, RunsAreStoredAndHistoryShowAndAStoreBaselineReadThem) {
  const std::string env = "XDG_DATA_HOME=" + ShellQuote((dir_ / "data").string());
  CliResult r = Run({"--tag", "branch=main", "--tag", "commit=c1", "run", "--preset",
                     "paper-mimo2", "--set", "options.duration=0.2", "--out",
                     (dir_ / "run").string(), "--no-plots"},
                    env);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "data" / "armbench" / "results.db"));
  const pb::Struct summary = ReadJson(dir_ / "run" / "summary.json");
  const std::string id = Field(summary, "stored_run_id").string_value();
  ASSERT_FALSE(id.empty());
  const pb::Struct& provenance = Field(summary, "provenance").struct_value();
  EXPECT_NE(Field(provenance, "command_line").string_value().find("--tag branch=main"),
            std::string::npos);
  EXPECT_EQ(Field(provenance, "request_hash").string_value().size(), 64u);

  r = Run({"history", "--tag", "branch=main", "--metric", "rms_e", "--out",
           (dir_ / "history").string()},
          env);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(id), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" c1 "), std::string::npos) << r.out;  // the commit tag
  EXPECT_TRUE(fs::exists(dir_ / "history" / "history_rms_e.dat"));
  r = Run({"history", "--tag", "branch=topic"}, env);
  EXPECT_EQ(r.out, "no stored run matches\n");

  r = Run({"show", id, "--out", (dir_ / "shown").string()}, env);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("branch=main commit=c1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rms_e"), std::string::npos) << r.out;
  EXPECT_EQ(Field(ReadJson(dir_ / "shown" / "summary.json"), "stored_run_id").string_value(), id);
  r = Run({"show", "no-such-run"}, env);
  ExpectOneLineError(r, "no stored run 'no-such-run'");

  // --no-store keeps nothing; --store goes elsewhere; neither goes with --server.
  r = Run({"--no-store", "run", "--preset", "paper-mimo2", "--set", "options.duration=0.1",
           "--out", (dir_ / "unstored").string(), "--no-plots"},
          env);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Field(ReadJson(dir_ / "unstored" / "summary.json"), "stored_run_id").string_value(),
            "");
  r = Run({"--no-store", "history"}, env);
  ExpectOneLineError(r, "this server keeps no results store");
  r = Run({"--store", (dir_ / "other.db").string(), "history"}, env);
  EXPECT_EQ(r.out, "no stored run matches\n");
  r = Run({"--server", "127.0.0.1:1", "--no-store", "history"}, env);
  ExpectOneLineError(r, "--store, --no-store and --store-samples choose the in-process server's store");
  r = Run({"--tag", "branch", "history"}, env);
  ExpectOneLineError(r, "--tag: must be KEY=VALUE, got 'branch'");
}

// armbench dashboard refuses what it cannot serve before it serves (tests/dashboard/ serves).
TEST_F(CliTest, TheDashboardNeedsAStoreAndAHostPort) {
  const std::string env = "XDG_DATA_HOME=" + ShellQuote((dir_ / "data").string());
  CliResult r = Run({"--no-store", "dashboard"}, env);
  ExpectOneLineError(r, "armbench dashboard needs a store: drop --no-store");
  r = Run({"dashboard", "--http", "127.0.0.1"}, env);
  ExpectOneLineError(r, "--http: must be host:port, got '127.0.0.1'");
}

TEST_F(CliTest, BenchComparesWithTheLatestStoredRunOfTheSameCase) {
  const std::string env = "XDG_DATA_HOME=" + ShellQuote((dir_ / "data").string());
  WriteText(dir_ / "suite.yaml", kTinySuite);
  const std::string suite = (dir_ / "suite.yaml").string();
  CliResult r = Run({"bench", suite, "--baseline", "store:branch=main"}, env);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("no stored run of this case carries branch=main"), std::string::npos)
      << r.out;
  r = Run({"--tag", "branch=main", "bench", suite}, env);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  r = Run({"--tag", "branch=topic", "bench", suite, "--baseline", "store:branch=main"}, env);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("PASS  proposed within 5% of the baseline"), std::string::npos) << r.out;
  r = Run({"bench", suite, "--baseline", "store:"}, env);
  ExpectOneLineError(r, "--baseline: store: needs at least one tag");
}

TEST_F(CliTest, BenchRunsOneCaseAndRefusesAnUnknownOne) {
  WriteText(dir_ / "suite.yaml", kTinySuite);
  CliResult r = Run({"bench", (dir_ / "suite.yaml").string(), "--case", "mimo2-short"});
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  ExpectOneLineError(Run({"bench", (dir_ / "suite.yaml").string(), "--case", "mimo3"}),
                     "--case mimo3: no such case");
}

TEST_F(CliTest, UnknownFlagIsOneClearLine) {
  ExpectOneLineError(Run({"run", "--preset", "paper-arm3", "--out", dir_.string(), "--bogus"}),
                     "--bogus");
  ExpectOneLineError(Run({"frobnicate"}), "unknown command 'frobnicate'");
}

TEST_F(CliTest, UnknownPresetIsOneClearLine) {
  ExpectOneLineError(Run({"run", "--preset", "paper-arm99", "--out", dir_.string()}),
                     "unknown preset 'paper-arm99'");
  ExpectOneLineError(Run({"show-preset", "nope"}), "unknown preset 'nope'");
}

TEST_F(CliTest, MalformedYamlIsOneClearLineWithItsPosition) {
  WriteText(dir_ / "bad.yaml", "preset: paper-arm3\noptions: {duration: 0.1\n");
  ExpectOneLineError(
      Run({"run", "--scenario", (dir_ / "bad.yaml").string(), "--out", dir_.string()}),
      "bad.yaml:3:1: malformed YAML");
  WriteText(dir_ / "suite.yaml", "name: x\ncases: [\n");
  ExpectOneLineError(Run({"bench", (dir_ / "suite.yaml").string()}), "malformed YAML");
}

TEST_F(CliTest, AFieldThatDoesNotExistIsNamedByItsPath) {
  WriteText(dir_ / "typo.yaml", "preset: paper-arm3\ncontroller:\n  proposed:\n    gain: 3\n");
  ExpectOneLineError(
      Run({"run", "--scenario", (dir_ / "typo.yaml").string(), "--out", dir_.string()}),
      "typo.yaml:4:5: controller.proposed.gain: no such field in armbench.v1.ProposedParams");
  ExpectOneLineError(Run({"run", "--preset", "paper-arm3", "--set", "options.durration=1",
                          "--out", dir_.string()}),
                     "options.durration: no such field in armbench.v1.RunOptions");
  ExpectOneLineError(Run({"run", "--preset", "paper-arm3", "--set", "options.duration=abc",
                          "--out", dir_.string()}),
                     "options.duration: expected a number, got 'abc'");
}

TEST_F(CliTest, ADuplicateKeyIsOneClearLineWithItsPosition) {
  WriteText(dir_ / "dup.yaml", "preset: paper-arm3\noptions: {duration: 0.1}\npreset: paper-mimo2\n");
  ExpectOneLineError(
      Run({"run", "--scenario", (dir_ / "dup.yaml").string(), "--out", dir_.string()}),
      "dup.yaml:3:1: duplicate key 'preset'");
  WriteText(dir_ / "suite.yaml", "name: x\ncases: []\nname: y\n");
  ExpectOneLineError(Run({"bench", (dir_ / "suite.yaml").string()}),
                     "suite.yaml:3:1: duplicate key 'name'");
}

TEST_F(CliTest, AnIntegerOutOfRangeNamesTheFieldAndTheBounds) {
  ExpectOneLineError(Run({"run", "--preset", "paper-arm3", "--set",
                          "options.decimation=99999999999", "--out", dir_.string()}),
                     "options.decimation: must be an integer in [-2147483648, 2147483647], got "
                     "99999999999");
}

TEST_F(CliTest, ANumericOptionOutOfRangeSaysWhatItMustBe) {
  ExpectOneLineError(Run({"run", "--preset", "paper-arm3", "--sample-rate", "0", "--out",
                          dir_.string()}),
                     "--sample-rate: must be a number > 0, got 0");
  ExpectOneLineError(Run({"--connect-timeout", "-1", "list", "presets"}),
                     "--connect-timeout: must be a number > 0, got -1");
}

TEST_F(CliTest, AValueTheServerRejectsIsNamedByItsPath) {
  const CliResult refused = Run(
      {"run", "--preset", "paper-arm3", "--set", "controller.proposed.k=-1", "--out", dir_.string()});
  ExpectOneLineError(refused, "controller.proposed.k: must be > 0, got -1");
  EXPECT_EQ(refused.code, 3) << "INVALID_ARGUMENT keeps its exit status";
}

TEST_F(CliTest, TheExitStatusTellsTheStatusCodeOfAFailedCall) {
  // A server limit (the in-process server caps the duration): RESOURCE_EXHAUSTED.
  const CliResult over = Run({"run", "--preset", "paper-arm3", "--set", "options.duration=1e9",
                              "--out", dir_.string()});
  EXPECT_EQ(over.code, 4) << over.err;
  EXPECT_NE(over.err.find("options.duration: must be <= "), std::string::npos) << over.err;
  EXPECT_EQ(Run({"show-preset", "nope"}).code, 3);
}

// One exit policy in every command: a limit and a bad value exit with their calls' own codes.
TEST_F(CliTest, EveryCommandExitsWithTheStatusCodeOfItsFailedCall) {
  struct Case {
    std::vector<std::string> command;
    std::string over_limit, limit_error;  // a --set over a server limit: RESOURCE_EXHAUSTED
    std::string bad_value, value_error;   // a --set of a bad value: INVALID_ARGUMENT
  };
  const std::string study = std::string(ARMBENCH_SOURCE_DIR) + "/studies/arm3-k-sweep.yaml";
  const std::vector<Case> cases = {
      {{"run", "--preset", "paper-mimo2"}, "options.duration=1e9",
       "options.duration: must be <= 3600 s", "options.dt=-1", "options.dt: must be > 0, got -1"},
      {{"compare", "--preset", "paper-mimo2", "--controllers", "proposed,pd"},
       "options.duration=1e9", "options.duration: must be <= 3600 s", "options.dt=-1",
       "options.dt: must be > 0, got -1"},
      {{"stability", "--preset", "paper-mimo2", "--controllers", "proposed"},
       "options.duration=1e9", "options.duration: must be <= 3600 s", "controller.proposed.k=-1",
       "runs[0].controller.proposed.k: must be > 0, got -1"},
      {{"study", study}, "base.options.duration=1e9",
       "runs[0].request.options.duration: must be <= 3600 s", "base.options.dt=-1",
       "runs[0].request.options.dt: must be > 0, got -1"},
  };
  for (const Case& c : cases) {
    const auto with = [&](const std::string& set) {
      std::vector<std::string> args = c.command;
      args.insert(args.end(),
                  {"--set", set, "--out", (dir_ / "out").string(), "--no-plots", "--no-progress"});
      return Run(args);
    };
    const CliResult limit = with(c.over_limit);
    EXPECT_EQ(limit.code, 4) << c.command[0] << ": " << limit.err;
    EXPECT_NE(limit.err.find(c.limit_error), std::string::npos) << limit.err;
    const CliResult bad = with(c.bad_value);
    EXPECT_EQ(bad.code, 3) << c.command[0] << ": " << bad.err;
    EXPECT_NE(bad.err.find(c.value_error), std::string::npos) << bad.err;
  }
}

TEST_F(CliTest, UnreachableServerIsOneClearLine) {
  const CliResult unreachable = Run({"--server", "127.0.0.1:1", "list", "presets"});
  ExpectOneLineError(unreachable, "cannot reach the armbench server at 127.0.0.1:1");
  EXPECT_EQ(unreachable.code, 5) << "UNAVAILABLE";
  ExpectOneLineError(Run({"--server", "no-port", "list", "presets"}), "expected host:port");
}

TEST_F(CliTest, ARerunIntoTheSameOutRemovesWhatThePreviousRunsManifestLists) {
  const fs::path out = dir_ / "cmp";
  ASSERT_EQ(Run({"compare", "--preset", "paper-mimo2", "--controllers", "proposed,song_huang",
                 "--set", "options.duration=0.2", "--out", out.string()})
                .code,
            0);
  const pb::Struct manifest = ReadJson(out / "manifest.json");
  std::vector<std::string> listed;
  for (const pb::Value& v : Field(manifest, "files").list_value().values()) {
    listed.push_back(v.string_value());
  }
  EXPECT_NE(std::find(listed.begin(), listed.end(), "proposed/trajectory.csv"), listed.end());
  EXPECT_NE(std::find(listed.begin(), listed.end(), "summary.json"), listed.end());
  for (const std::string& f : listed) EXPECT_TRUE(fs::exists(out / f)) << f;
  WriteText(out / "notes.txt", "mine");  // not armbench's: never removed
  ASSERT_EQ(Run({"compare", "--preset", "paper-mimo2", "--controllers", "pd", "--set",
                 "options.duration=0.2", "--out", out.string()})
                .code,
            0);
  EXPECT_FALSE(fs::exists(out / "proposed")) << "the previous run's folders are removed";
  EXPECT_FALSE(fs::exists(out / "song_huang"));
  EXPECT_FALSE(fs::exists(out / "adaptive_states.png")) << "pd has no adaptive-state figure";
  EXPECT_TRUE(fs::exists(out / "pd" / "trajectory.csv"));
  EXPECT_TRUE(fs::exists(out / "notes.txt"));
  const pb::Struct again = ReadJson(out / "manifest.json");
  EXPECT_EQ(Field(again, "command").string_value(), "compare");
  for (const pb::Value& v : Field(again, "files").list_value().values()) {
    EXPECT_TRUE(fs::exists(out / v.string_value())) << v.string_value();
    EXPECT_EQ(v.string_value().find("proposed"), std::string::npos) << v.string_value();
  }
}

TEST_F(CliTest, CompareRunsLabelledVariantsAndAcceptsSpacesInTheList) {
  const fs::path out = dir_ / "cmp";
  const CliResult r = Run({"compare", "--preset", "paper-mimo2", "--controllers",
                           "proposed, proposed:k=50 ,proposed", "--set", "options.duration=0.2",
                           "--out", out.string(), "--no-plots"});
  ASSERT_EQ(r.code, 0) << r.err;
  const pb::Struct summary = ReadJson(out / "summary.json");
  const pb::Struct& runs = Field(summary, "runs").struct_value();
  ASSERT_EQ(runs.fields_size(), 3);
  const auto k = [&](const std::string& label) {
    return Field(Field(Field(Field(Field(runs, label).struct_value(), "scenario").struct_value(),
                             "controller")
                           .struct_value(),
                       "proposed")
                     .struct_value(),
                 "k")
        .number_value();
  };
  EXPECT_EQ(k("proposed:k=50"), 50);
  EXPECT_EQ(k("proposed"), k("proposed#2")) << "a repeated entry is the same controller";
  EXPECT_NE(k("proposed"), 50);
  EXPECT_TRUE(fs::exists(out / "proposed:k=50" / "trajectory.csv"));
  EXPECT_TRUE(fs::exists(out / "proposed#2" / "trajectory.csv"));
  ExpectOneLineError(Run({"compare", "--preset", "paper-mimo2", "--controllers", "proposed:k",
                          "--out", out.string()}),
                     "expected proposed:PARAM=VALUE, got 'k'");
  ExpectOneLineError(Run({"compare", "--preset", "paper-mimo2", "--controllers", "proposed:kk=1",
                          "--out", out.string()}),
                     "controller.proposed.kk: no such field");
}

TEST_F(CliTest, VersionPrintsTheVersion) {
  const CliResult r = Run({"--version"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("armbench ", 0), 0u) << r.out;
}

TEST_F(CliTest, ADivergedRunExitsNineAndSaysSo) {
  const fs::path out = dir_ / "run";
  const CliResult r = Run({"run", "--preset", "paper-arm3", "--set", "faults.polarity=negative",
                           "--set", "options.duration=8", "--out", out.string(), "--no-plots"});
  EXPECT_EQ(r.code, 9) << r.err;
  EXPECT_NE(r.err.find("armbench: the run diverged at t = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(exit status 9)"), std::string::npos) << r.err;
  EXPECT_EQ(Field(ReadJson(out / "summary.json"), "end_reason").string_value(), "diverged");
  EXPECT_TRUE(fs::exists(out / "manifest.json"));
}

// The rows of a CSV, split at commas; the header is row 0.
std::vector<std::vector<std::string>> CsvRows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string> cells;
    std::istringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
    rows.push_back(std::move(cells));
  }
  return rows;
}

double CsvValue(const std::vector<std::vector<std::string>>& rows, std::size_t row,
                const std::string& column) {
  const auto& header = rows.front();
  const auto it = std::find(header.begin(), header.end(), column);
  EXPECT_NE(it, header.end()) << column;
  return std::stod(rows[row][static_cast<std::size_t>(it - header.begin())]);
}

// paper-arm3 with reversed polarity diverges at t ≈ 5.695 s; trajectory.csv (every 100th step)
// ends at ζ = 6.27 while the summary says 11.37. So divergence_tail.csv beside it has the last
// steps at full rate, ending at the divergence with the summary's ζ, in the same columns, listed
// in the manifest and the summary.
TEST_F(CliTest, ADivergedRunWritesItsLastStepsToDivergenceTailCsv) {
  const fs::path out = dir_ / "run";
  const CliResult r = Run({"run", "--preset", "paper-arm3", "--set", "faults.polarity=negative",
                           "--set", "options.duration=6", "--out", out.string(), "--no-plots"});
  ASSERT_EQ(r.code, 9) << r.err;
  ASSERT_TRUE(fs::exists(out / "divergence_tail.csv")) << r.out;
  const auto regular = CsvRows(ReadText(out / "trajectory.csv"));
  const auto tail = CsvRows(ReadText(out / "divergence_tail.csv"));
  EXPECT_EQ(tail.front(), regular.front()) << "the same columns";
  // The last 1,000 steps, then the diverging state (header row apart).
  EXPECT_EQ(tail.size() - 1, 1001u);
  const pb::Struct summary = ReadJson(out / "summary.json");
  const double end_time = Field(summary, "end_time").number_value();
  EXPECT_NEAR(end_time, 5.695, 0.005);
  EXPECT_EQ(Field(summary, "tail_samples").number_value(), static_cast<double>(tail.size() - 1));
  EXPECT_EQ(Field(summary, "divergence_tail").string_value(), "divergence_tail.csv");
  const double final_zeta =
      Field(summary, "metrics").struct_value().fields().at("final_zeta").number_value();
  EXPECT_GT(final_zeta, 11.0);
  EXPECT_LT(CsvValue(regular, regular.size() - 1, "zeta"), 7.0);  // what the CSV alone showed
  EXPECT_EQ(CsvValue(tail, tail.size() - 1, "zeta"), final_zeta);
  EXPECT_EQ(CsvValue(tail, tail.size() - 1, "t"), end_time);
  // Full rate over the last 1,000 steps: 10 ms back from the divergence, over the last regular
  // samples.
  EXPECT_NEAR(CsvValue(tail, 2, "t") - CsvValue(tail, 1, "t"), 1e-5, 1e-12);
  EXPECT_NEAR(end_time - CsvValue(tail, 1, "t"), 1000 * 1e-5, 1e-9);
  EXPECT_LT(CsvValue(tail, 1, "t"), CsvValue(regular, regular.size() - 1, "t"));
  const pb::Struct manifest = ReadJson(out / "manifest.json");
  std::vector<std::string> listed;
  for (const pb::Value& v : Field(manifest, "files").list_value().values()) {
    listed.push_back(v.string_value());
  }
  EXPECT_NE(std::find(listed.begin(), listed.end(), "divergence_tail.csv"), listed.end());

  // A completed run into the same directory: no tail, and the previous one is gone.
  ASSERT_EQ(Run({"run", "--preset", "paper-arm3", "--set", "options.duration=0.05", "--out",
                 out.string(), "--no-plots"})
                .code,
            0);
  EXPECT_FALSE(fs::exists(out / "divergence_tail.csv"));
  EXPECT_TRUE(Field(ReadJson(out / "summary.json"), "divergence_tail").has_null_value());
}

// Starts armbench with `args` in the background (stdout to `out_path`, stderr to `err_path`), for
// a test that signals it; its pid, or -1.
pid_t SpawnArmbench(std::vector<std::string> args, const std::string& err_path,
                    const std::string& out_path = "/dev/null") {
  args.insert(args.begin(), ARMBENCH_BIN);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, ARMBENCH_BIN, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return spawned == 0 ? pid : -1;
}

TEST_F(CliTest, CtrlCWritesWhatItHasAndASummaryMarkedCancelled) {
  const fs::path out = dir_ / "run";
  const std::string err_path = (dir_ / "stderr.txt").string();
  const pid_t pid = SpawnArmbench({"run", "--preset", "paper-arm3", "--set", "options.duration=20",
                                   "--out", out.string(), "--no-plots", "--no-progress"},
                                  err_path);
  ASSERT_GT(pid, 0);
  // Interrupt once samples are on disk (bounded wait: the whole run takes seconds).
  const fs::path csv = out / "trajectory.csv";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::error_code ec;
  while (std::chrono::steady_clock::now() < deadline &&
         !(fs::exists(csv, ec) && fs::file_size(csv, ec) >= 4096)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "ended by a signal: the interrupt was not handled";
  EXPECT_EQ(WEXITSTATUS(status), 130) << ReadText(err_path);
  EXPECT_NE(ReadText(err_path).find("interrupted"), std::string::npos) << ReadText(err_path);
  const pb::Struct summary = ReadJson(out / "summary.json");
  EXPECT_EQ(Field(summary, "end_reason").string_value(), "cancelled");
  const double end_time = Field(summary, "end_time").number_value();
  EXPECT_GT(end_time, 0);
  EXPECT_LT(end_time, 20);
  // The CSV is complete up to the summary's end time: one row per recorded sample.
  const std::string text = ReadText(csv);
  const auto rows = std::count(text.begin(), text.end(), '\n') - 1;
  EXPECT_EQ(rows, static_cast<long>(Field(summary, "samples").number_value()));
  EXPECT_TRUE(fs::exists(out / "manifest.json"));
}

// Ctrl-C while the server still builds the run (a 3600 s run's pre-run check of ρ takes ~11 s
// before its header): no run came, so nothing is recorded, and the CLI says so and exits 130
// (not dereferencing the empty list of runs).
TEST_F(CliTest, CtrlCBeforeTheRunStartsRecordsNothingAndSaysSo) {
  const fs::path out = dir_ / "run";
  const std::string err_path = (dir_ / "stderr.txt").string();
  const pid_t pid =
      SpawnArmbench({"run", "--preset", "paper-arm3", "--set", "options.duration=3600", "--out",
                     out.string(), "--no-plots", "--no-progress"},
                    err_path);
  ASSERT_GT(pid, 0);
  // The output directory is prepared just before the call, with Ctrl-C already the call's to
  // answer: interrupt once it exists.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  std::error_code ec;
  while (std::chrono::steady_clock::now() < deadline && !fs::exists(out, ec)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "ended by a signal " << WTERMSIG(status) << ": "
                                 << ReadText(err_path);
  EXPECT_EQ(WEXITSTATUS(status), 130) << ReadText(err_path);
  EXPECT_NE(ReadText(err_path).find("interrupted before the run started: nothing was recorded"),
            std::string::npos)
      << ReadText(err_path);
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(fs::exists(out / "trajectory.csv"));
  EXPECT_EQ(Field(ReadJson(out / "manifest.json"), "files").list_value().values_size(), 0);
}

// Ctrl-C in a suite: the case whose runs it cancelled is not judged on their partial metrics, no
// later case starts, the JUnit file holds the cases judged before, and the exit status is 130.
TEST_F(CliTest, CtrlCStopsASuiteWithoutJudgingTheCancelledCase) {
  const std::string err_path = (dir_ / "stderr.txt").string();
  const std::string out_path = (dir_ / "stdout.txt").string();
  const fs::path junit = dir_ / "junit.xml";
  const pid_t pid = SpawnArmbench(
      {"bench", ARMBENCH_SOURCE_DIR "/bench/paper.yaml", "--no-progress", "--junit", junit.string()},
      err_path, out_path);
  ASSERT_GT(pid, 0);
  // The suite's first line comes before its first case, whose runs take seconds, with Ctrl-C
  // already noted rather than a bare exit: interrupt once it is out.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline &&
         ReadText(out_path).find("cases\n") == std::string::npos) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << ReadText(err_path);
  EXPECT_EQ(WEXITSTATUS(status), 130) << ReadText(out_path) << ReadText(err_path);
  const std::string out = ReadText(out_path);
  EXPECT_NE(out.find("interrupted: not judged; the suite stops here"), std::string::npos) << out;
  EXPECT_NE(out.find("INTERRUPTED paper: 0 of 0 checks passed in the 0 of "), std::string::npos)
      << out;
  EXPECT_EQ(out.find("FAIL"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(junit));
}

TEST_F(CliTest, AnOverrideForAControllerThatIsNotRunIsRefusedByName) {
  ExpectOneLineError(Run({"run", "--preset", "paper-arm3", "--controller", "pd", "--set",
                          "controller.proposed.k=50", "--out", dir_.string()}),
                     "controller.proposed: not the controller being run (pd)");
}

TEST_F(CliTest, ScenarioWithPresetIsRefusedAndNeitherIsAClearError) {
  WriteText(dir_ / "s.yaml", "preset: paper-arm3\n");
  ExpectOneLineError(Run({"run", "--scenario", (dir_ / "s.yaml").string(), "--preset",
                          "paper-mimo2", "--out", dir_.string()}),
                     "--scenario and --preset both given: give one");
  ExpectOneLineError(Run({"run", "--out", dir_.string()}),
                     "nothing to run: give --preset NAME");
  ExpectOneLineError(Run({"compare", "--controllers", "pd", "--out", dir_.string()}),
                     "nothing to run: give --preset NAME");
}

TEST_F(CliTest, AStandaloneScenarioMeansWhatItSays) {
  const CliResult shown = Run({"show-preset", "paper-arm3", "--standalone"});
  ASSERT_EQ(shown.code, 0) << shown.err;
  // No preset fallback, no clear_* flags, no pinned decimation (outside the comment lines).
  std::string body, line;
  std::istringstream lines(shown.out);
  while (std::getline(lines, line)) {
    if (line.rfind("#", 0) == 0) continue;
    EXPECT_EQ(line.find("preset:"), std::string::npos) << line;
    EXPECT_EQ(line.find("clear_"), std::string::npos) << line;
    EXPECT_EQ(line.find("decimation"), std::string::npos) << line;
    // Deleting the disturbances line deletes the disturbances.
    if (line.find("disturbances:") == std::string::npos) body += line + "\n";
  }
  ASSERT_NE(shown.out.find("disturbances:"), std::string::npos) << "paper-arm3 has some";
  WriteText(dir_ / "s.yaml", body);
  const fs::path out = dir_ / "run";
  // --sample-rate applies, as the file pins no decimation: 100 Hz over 0.2 s is 20 samples.
  const CliResult r = Run({"run", "--scenario", (dir_ / "s.yaml").string(), "--set",
                           "options.duration=0.2", "--sample-rate", "100", "--out", out.string(),
                           "--no-plots"});
  ASSERT_EQ(r.code, 0) << r.err;
  const pb::Struct summary = ReadJson(out / "summary.json");
  EXPECT_EQ(Field(summary, "samples").number_value(), 20);
  const pb::Struct& faults =
      Field(Field(summary, "scenario").struct_value(), "faults").struct_value();
  EXPECT_EQ(Field(faults, "disturbances").list_value().values_size(), 0);
  EXPECT_GT(Field(faults, "actuators").list_value().values_size(), 0) << "the rest stays";
  // Asked for, the decimation is written.
  const CliResult pinned = Run({"show-preset", "paper-arm3", "--standalone", "--sample-rate", "10"});
  EXPECT_NE(pinned.out.find("decimation: 10000"), std::string::npos) << pinned.out;
}

TEST_F(CliTest, SampleRateAndADecimationInTheFileAreAnErrorNotASilentChoice) {
  const CliResult shown = Run({"show-preset", "paper-arm3"});
  ASSERT_NE(shown.out.find("decimation:"), std::string::npos);
  WriteText(dir_ / "s.yaml", shown.out);
  ExpectOneLineError(Run({"run", "--scenario", (dir_ / "s.yaml").string(), "--sample-rate", "10",
                          "--out", dir_.string()}),
                     "--sample-rate conflicts with options.decimation = 100");
  ExpectOneLineError(Run({"run", "--preset", "paper-arm3", "--set", "options.decimation=7",
                          "--sample-rate", "10", "--out", dir_.string()}),
                     "--sample-rate conflicts with options.decimation = 7");
}

}  // namespace
