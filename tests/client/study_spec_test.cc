#include "client/study_spec.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "config/scenario_file.h"

namespace armbench::client {

using config::ParseYaml;
using config::YamlToMessage;
namespace {

v1::StudySpec Parse(const std::string& yaml) {
  auto tree = ParseYaml(yaml, "study");
  EXPECT_TRUE(tree.ok()) << tree.status();
  v1::StudySpec spec;
  const absl::Status s = YamlToMessage(*tree, &spec, "study");
  EXPECT_TRUE(s.ok()) << s;
  return spec;
}

std::vector<std::string> Values(const StudyPoint& p) {
  std::vector<std::string> out;
  for (const auto& c : p.coordinates) out.push_back(c.name() + "=" + c.value());
  return out;
}

TEST(StudySpec, ProductVariesTheLastAxisFastest) {
  const v1::StudySpec spec = Parse(R"(
base: {preset: paper-arm3}
axes:
  - {name: k, paths: [controller.proposed.k], values: [10, 20]}
  - {paths: [options.duration], linspace: {start: 1, stop: 2, count: 3}}
)");
  auto points = ExpandPoints(spec);
  ASSERT_TRUE(points.ok()) << points.status();
  ASSERT_EQ(points->size(), 6u);
  EXPECT_EQ(Values((*points)[0]), (std::vector<std::string>{"k=10", "options.duration=1"}));
  EXPECT_EQ(Values((*points)[1]), (std::vector<std::string>{"k=10", "options.duration=1.5"}));
  EXPECT_EQ(Values((*points)[5]), (std::vector<std::string>{"k=20", "options.duration=2"}));
  EXPECT_EQ((*points)[5].sets,
            (std::vector<std::string>{"controller.proposed.k=20", "options.duration=2"}));
  for (std::size_t i = 0; i < points->size(); ++i) EXPECT_EQ((*points)[i].index, i);
}

TEST(StudySpec, ZipPairsTheValuesAndOneValueFeedsEveryPath) {
  const v1::StudySpec spec = Parse(R"(
combine: zip
axes:
  - {name: t, paths: [a.t_end, b.t_start], values: [1, 2, 3]}
  - {name: r, paths: [c], logspace: {start: 1, stop: 100, count: 3}}
)");
  auto points = ExpandPoints(spec);
  ASSERT_TRUE(points.ok()) << points.status();
  ASSERT_EQ(points->size(), 3u);
  EXPECT_EQ((*points)[1].sets, (std::vector<std::string>{"a.t_end=2", "b.t_start=2", "c=10"}));
  EXPECT_EQ(Values((*points)[2]), (std::vector<std::string>{"t=3", "r=100"}));
}

TEST(StudySpec, MonteCarloDrawsTheSamePointsForTheSameSeed) {
  const std::string yaml = R"(
axes: [{name: g, paths: [x], values: [a, b]}]
monte_carlo:
  samples: 4
  seed: 42
  distributions:
    - {name: u, paths: [p.u], uniform: {low: 0, high: 10}}
    - {name: c, paths: [p.c], choice: [positive, negative]}
)";
  auto a = ExpandPoints(Parse(yaml));
  auto b = ExpandPoints(Parse(yaml));
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), 8u);  // 2 grid points × 4 samples
  for (std::size_t i = 0; i < a->size(); ++i) EXPECT_EQ((*a)[i].sets, (*b)[i].sets);
  // Sample 0: u from the first output of seed 42 (0.74156…·10), c from the second (0.1599 → 0).
  EXPECT_EQ(Values((*a)[0]),
            (std::vector<std::string>{"g=a", "u=7.415648787718233", "c=positive"}));
  // The same samples repeat for every grid point.
  EXPECT_EQ((*a)[4].sets[1], (*a)[0].sets[1]);
  EXPECT_EQ((*a)[4].sets[0], "x=b");
  v1::StudySpec other = Parse(yaml);
  other.mutable_monte_carlo()->set_seed(43);
  auto c = ExpandPoints(other);
  ASSERT_TRUE(c.ok());
  EXPECT_NE((*c)[0].sets[1], (*a)[0].sets[1]);
}

TEST(StudySpec, BadSpecsNameTheField) {
  const auto error = [](const std::string& yaml) {
    return std::string(CheckStudySpec(Parse(yaml)).message());
  };
  EXPECT_EQ(error("axes: [{paths: [x], linspace: {start: 0, stop: 1, count: 0}}]"),
            "axes.0.linspace.count: must be >= 1, got 0");
  EXPECT_EQ(error("axes: [{paths: [x], values: [1], linspace: {start: 0, stop: 1, count: 2}}]"),
            "axes.0: give exactly one of values, linspace, logspace (got 2)");
  EXPECT_EQ(error("axes: [{values: [1]}]"), "axes.0.paths: must name at least one field path");
  EXPECT_EQ(error("axes: [{paths: [x], logspace: {start: 0, stop: 1, count: 2}}]"),
            "axes.0.logspace: start and stop must be > 0, got 0 and 1");
  EXPECT_EQ(error("combine: zip\naxes: [{paths: [x], values: [1, 2]}, {paths: [y], values: [1]}]"),
            "axes.1: zipped axes must have the same length: axes.0 has 2 values, this one 1");
  EXPECT_EQ(error("monte_carlo: {samples: 0}"), "monte_carlo.samples: must be >= 1, got 0");
  EXPECT_EQ(error("monte_carlo: {samples: 1, distributions: [{paths: [x], "
                  "uniform: {low: 2, high: 1}}]}"),
            "monte_carlo.distributions.0.uniform: must have low < high, got 2 and 1");
  EXPECT_EQ(error("monte_carlo: {samples: 1, distributions: [{paths: [x], "
                  "log_uniform: {low: 0, high: 1}}]}"),
            "monte_carlo.distributions.0.log_uniform.low: must be > 0, got 0");
  EXPECT_EQ(error("variants: [{label: a}, {label: a}]"), "variants: label 'a' given twice");
  EXPECT_EQ(error("axes: [{name: steps, paths: [x], values: [1]}]"),
            "axes.0.name: 'steps' is a column of results.csv already; give the coordinate "
            "another name");
  EXPECT_EQ(error("axes: [{paths: [x], values: [1]}, {paths: [x], values: [2]}]"),
            "axes.1.name: coordinate 'x' given twice");
  EXPECT_EQ(CheckStudySpec(Parse("axes: [{paths: [x], linspace: {start: 0, stop: 1, count: "
                                 "1000}}]\nmonte_carlo: {samples: 1000}"))
                .code(),
            absl::StatusCode::kResourceExhausted);
}

TEST(StudySpec, AFieldThatDoesNotExistIsNamedWithItsFile) {
  const auto dir = std::filesystem::temp_directory_path() / "armbench_study_spec_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "typo.yaml").string();
  std::ofstream(path) << "axes:\n  - {pathz: [x], values: [1]}\n";
  auto spec = LoadStudySpec(path);
  ASSERT_FALSE(spec.ok());
  EXPECT_NE(spec.status().message().find("axes.0.pathz"), std::string::npos) << spec.status();
  std::filesystem::remove_all(dir);
}

TEST(StudyRuns, AppliesBaseThenVariantThenPointOverridesAndResolvesTheWildcard) {
  const v1::StudySpec spec = Parse(R"(
base: {preset: paper-mimo2}
set: [options.duration=2]
axes: [{paths: ["controller.*.k"], values: [10, 20]}]
variants:
  - {label: p, controller: {proposed: {}}, set: [controller.proposed.sigma1=0.5]}
  - {label: known, controller: {proposed_known: {}}}
)");
  auto points = ExpandPoints(spec);
  ASSERT_TRUE(points.ok());
  std::vector<std::vector<std::string>> seen;
  auto runs = StudyRuns(spec, *points,
                        [&](const v1::SimulateRequest& base, const std::vector<std::string>& sets)
                            -> absl::StatusOr<v1::SimulateRequest> {
                          seen.push_back(sets);
                          v1::SimulateRequest r = base;
                          r.mutable_options()->set_duration(static_cast<double>(seen.size()));
                          return r;
                        });
  ASSERT_TRUE(runs.ok()) << runs.status();
  ASSERT_EQ(runs->size(), 4u);  // point-major
  EXPECT_EQ(seen[0], (std::vector<std::string>{"options.duration=2",
                                               "controller.proposed.sigma1=0.5",
                                               "controller.proposed.k=10"}));
  EXPECT_EQ(seen[1], (std::vector<std::string>{"options.duration=2", "controller.proposed_known.k=10"}));
  EXPECT_EQ((*runs)[1].variant(), "known");
  EXPECT_EQ((*runs)[2].point(), 1);
  EXPECT_TRUE((*runs)[0].request().summary_only());
  EXPECT_TRUE((*runs)[1].request().controller().has_proposed_known());
  EXPECT_EQ((*runs)[3].coordinates(0).value(), "20");
  // Every run has its own key; the same request under another label has another key.
  EXPECT_NE((*runs)[0].key(), (*runs)[1].key());
  EXPECT_EQ((*runs)[0].key(), RunKey("p", (*runs)[0].request()));
  EXPECT_NE(RunKey("p", (*runs)[0].request()), RunKey("q", (*runs)[0].request()));
  EXPECT_EQ((*runs)[0].key().size(), 16u);
}

TEST(StudyRuns, AWildcardWithoutAControllerIsRefused) {
  const v1::StudySpec spec = Parse("axes: [{paths: [\"controller.*.k\"], values: [1]}]");
  auto points = ExpandPoints(spec);
  ASSERT_TRUE(points.ok());
  auto runs = StudyRuns(spec, *points, [](const v1::SimulateRequest& b, const auto&) {
    return absl::StatusOr<v1::SimulateRequest>(b);
  });
  ASSERT_FALSE(runs.ok());
  EXPECT_NE(runs.status().message().find("needs the variant's controller"), std::string::npos);
}

TEST(FormatNumber, ShortestTextThatReadsBack) {
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(1e-5), "1e-05");
  EXPECT_EQ(FormatNumber(100), "100");
  EXPECT_EQ(std::stod(FormatNumber(1.0 / 3.0)), 1.0 / 3.0);
}

}  // namespace
}  // namespace armbench::client
