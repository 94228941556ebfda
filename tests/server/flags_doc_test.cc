#include "server/flags.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

namespace armbench::server {
namespace {

const std::string kPath = std::string(ARMBENCH_SOURCE_DIR) + "/docs/operations.md";
constexpr std::string_view kBegin =
    "<!-- flags: generated from server/flags.cc; ARMBENCH_UPDATE_DOCS=1 and "
    "tests/server/flags_doc_test.cc rewrite it -->\n";
constexpr std::string_view kEnd = "<!-- end of flags -->\n";

std::string ReadDoc() {
  std::ifstream in(kPath);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string ServerFlagsMarkdown() {
  CLI::App app;
  ServerOptions options;
  std::string log_level = "info";
  std::int64_t max_open_files = 0;
  AddServerFlags(app, options, log_level, max_open_files);
  return FlagsMarkdown(app);
}

TEST(FlagsDoc, TheOperationsPagesFlagTableIsTheServersFlags) {
  std::string doc = ReadDoc();
  const std::size_t begin = doc.find(kBegin), end = doc.find(kEnd);
  ASSERT_NE(begin, std::string::npos) << kPath << " lacks the marker " << kBegin;
  ASSERT_NE(end, std::string::npos) << kPath << " lacks the marker " << kEnd;
  ASSERT_LT(begin, end);
  const std::string want = ServerFlagsMarkdown();
  const std::size_t table = begin + kBegin.size();
  if (const char* update = std::getenv("ARMBENCH_UPDATE_DOCS"); update && *update == '1') {
    doc.replace(table, end - table, want);
    std::ofstream(kPath, std::ios::trunc) << doc;
    return;
  }
  EXPECT_EQ(doc.substr(table, end - table), want)
      << kPath << "'s flags table differs from server/flags.cc; regenerate it with "
      << "ARMBENCH_UPDATE_DOCS=1 and this test";
}

TEST(FlagsDoc, EveryFlagThePageNamesIsAFlagOfTheServer) {
  CLI::App app;
  ServerOptions options;
  std::string log_level;
  std::int64_t max_open_files = 0;
  AddServerFlags(app, options, log_level, max_open_files);
  std::set<std::string> flags;
  for (const CLI::Option* option : app.get_options()) flags.insert(option->get_name());
  // The page also shows the client's flags in its examples: only those of armbench-server
  // commands and of its limits table are the server's to check.
  const std::string doc = ReadDoc();
  std::istringstream lines(doc);
  const std::regex flag(R"(`(--[a-z][a-z0-9-]*))");
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| ", 0) != 0) continue;  // the tables' rows
    for (std::sregex_iterator it(line.begin(), line.end(), flag), none; it != none; ++it) {
      EXPECT_TRUE(flags.count((*it)[1].str())) << (*it)[1].str() << " in: " << line;
    }
  }
}

TEST(FlagsDoc, ANumericFlagsBoundAndDefaultAreInItsRow) {
  const std::string md = ServerFlagsMarkdown();
  EXPECT_THAT(md, ::testing::HasSubstr("| `--workers` | INT:>= 1 | `cores` | "));
  EXPECT_THAT(md, ::testing::HasSubstr("| `--max-queue` | INT:>= 0 | `16` | "));
  EXPECT_THAT(md, ::testing::HasSubstr("| `--stall-timeout` | FLOAT:0 or >= 10 | `60` | "));
}

}  // namespace
}  // namespace armbench::server
