#include "sim/metrics_doc.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "sim/metrics.h"

namespace armbench::sim {
namespace {

const std::string kPath = std::string(ARMBENCH_SOURCE_DIR) + "/docs/metrics.md";

TEST(MetricsDoc, TheDocsPageIsTheMetricTable) {
  const std::string want = MetricsMarkdown();
  if (const char* update = std::getenv("ARMBENCH_UPDATE_DOCS"); update && *update == '1') {
    std::ofstream(kPath, std::ios::trunc) << want;
  }
  std::ifstream in(kPath);
  ASSERT_TRUE(in) << kPath << " is missing";
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), want) << kPath << " differs from the metric table; regenerate it with "
                              << "ARMBENCH_UPDATE_DOCS=1 and this test";
}

TEST(MetricsDoc, EveryMetricHasARowWithItsUnitAndDefinition) {
  const std::string md = MetricsMarkdown();
  for (const MetricSpec& spec : kMetricTable) {
    EXPECT_NE(md.find(absl::StrCat("| `", std::string(spec.name), "` |")), std::string::npos)
        << spec.name;
    EXPECT_NE(md.find(absl::StrReplaceAll(std::string(spec.definition), {{"|", "\\|"}})),
              std::string::npos)
        << spec.name;
  }
  EXPECT_NE(md.find("| `ise` | [q]²·s | lower |"), std::string::npos) << md;
  EXPECT_NE(md.find("| `u_tv_rate` | [u]/s | lower |"), std::string::npos) << md;
  EXPECT_NE(md.find("| `max_<state>` |"), std::string::npos) << md;
}

}  // namespace
}  // namespace armbench::sim
