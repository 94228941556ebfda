// The CLI's option structs check themselves, one bound per field, naming the flag (or, for a
// library's own struct, the field) as the flags' own checks word it.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "client/bench_command.h"
#include "client/output_options.h"
#include "client/stability.h"
#include "client/study_command.h"
#include "client/study_runner.h"

namespace armbench::client {
namespace {

// Each case: what it breaks, and the message it gets.
template <class Options>
struct Case {
  std::function<void(Options&)> breaks;
  std::string message;
};

template <class Options>
void ExpectEach(const Options& valid, const std::vector<Case<Options>>& cases) {
  ASSERT_TRUE(valid.Validate().ok()) << valid.Validate();
  for (const Case<Options>& c : cases) {
    Options o = valid;
    c.breaks(o);
    const absl::Status status = o.Validate();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << c.message;
    EXPECT_EQ(status.message(), c.message);
  }
}

TEST(OutputOptions, EachBoundNamesItsFlag) {
  OutputOptions valid;
  valid.out_dir = "out";
  ExpectEach<OutputOptions>(
      valid,
      {{[](OutputOptions& o) { o.out_dir.clear(); }, "--out: must not be empty"},
       {[](OutputOptions& o) { o.sample_rate_hz = -1; }, "--sample-rate: must be >= 0, got -1"},
       {[](OutputOptions& o) { o.sample_rate_hz = NAN; }, "--sample-rate: must be finite, got nan"},
       {[](OutputOptions& o) { o.formats = {"bmp"}; },
        "--formats: unknown figure format 'bmp' (known: png, svg, pdf, tex)"},
       {[](OutputOptions& o) { o.formats.clear(); }, "--formats: give at least one of png, svg, pdf, tex"}});
}

TEST(StudyOptions, EachBoundNamesItsFlag) {
  StudyOptions valid;
  valid.out_dir = "out";
  ExpectEach<StudyOptions>(
      valid,
      {{[](StudyOptions& o) { o.out_dir.clear(); }, "--out: must not be empty"},
       {[](StudyOptions& o) { o.parallel = -1; }, "--parallel: must be >= 0, got -1"},
       {[](StudyOptions& o) { o.runs_per_call = 0; }, "--runs-per-call: must be >= 1, got 0"},
       {[](StudyOptions& o) { o.formats = {"gif"}; },
        "--formats: unknown figure format 'gif' (known: png, svg, pdf, tex)"}});
}

TEST(BenchOptions, EachBoundNamesItsFlag) {
  BenchOptions valid;
  valid.suite_path = "suite.yaml";
  ExpectEach<BenchOptions>(
      valid,
      {{[](BenchOptions& o) { o.suite_path.clear(); }, "suite: must not be empty"},
       {[](BenchOptions& o) { o.tolerance = -0.1; }, "--tolerance: must be >= 0, got -0.1"},
       {[](BenchOptions& o) { o.tolerance = INFINITY; }, "--tolerance: must be finite, got inf"}});
}

TEST(StabilitySettings, EachBoundNamesItsFlag) {
  ExpectEach<StabilitySettings>(
      StabilitySettings{},
      {{[](StabilitySettings& s) { s.dt_low = -1; }, "--dt-low: must be >= 0, got -1"},
       {[](StabilitySettings& s) { s.dt_high = -1e-3; }, "--dt-high: must be >= 0, got -0.001"},
       {[](StabilitySettings& s) { s.period_low = -1; }, "--period-low: must be >= 0, got -1"},
       {[](StabilitySettings& s) { s.period_high = NAN; },
        "--period-high: must be finite, got nan"},
       {[](StabilitySettings& s) { s.tolerance = "-1"; },
        "--tolerance: must be a percentage > 0 (10%, of the reference run's metric) or a number > "
        "0 (in the metric's unit), got '-1'"},
       {[](StabilitySettings& s) { s.tolerance = "0%"; },
        "--tolerance: must be a percentage > 0 (10%, of the reference run's metric) or a number > "
        "0 (in the metric's unit), got '0%'"},
       {[](StabilitySettings& s) { s.resolution = -1; }, "--resolution: must be >= 0, got -1"}});
}

TEST(SweepOptions, EachCountMustBeAtLeastOneInsteadOfBeingClamped) {
  ExpectEach<SweepOptions>(
      SweepOptions{},
      {{[](SweepOptions& o) { o.concurrency = 0; }, "concurrency: must be >= 1, got 0"},
       {[](SweepOptions& o) { o.runs_per_call = 0; }, "runs_per_call: must be >= 1, got 0"},
       {[](SweepOptions& o) { o.max_attempts = 0; }, "max_attempts: must be >= 1, got 0"}});
}

}  // namespace
}  // namespace armbench::client
