#include "client/manifest.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace armbench::client {
namespace {

namespace fs = std::filesystem;

class ManifestTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("armbench_manifest_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "a");
  }
  void TearDown() override { fs::remove_all(dir_); }
  void Touch(const fs::path& p) { std::ofstream(p) << "x"; }
  fs::path dir_;
};

TEST_F(ManifestTest, RemovesWhatItListsAndTheFoldersLeftEmptyButNothingElse) {
  Touch(dir_ / "summary.json");
  Touch(dir_ / "a" / "trajectory.csv");
  Touch(dir_ / "mine.txt");
  ASSERT_TRUE(WriteManifest(dir_.string(), "compare",
                            {(dir_ / "summary.json").string(), (dir_ / "a/trajectory.csv").string(),
                             (dir_ / "missing.png").string(), "/etc/passwd"})
                  .ok());
  std::ifstream in(dir_ / kManifestName);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"a/trajectory.csv\""), std::string::npos) << text;
  EXPECT_EQ(text.find("missing.png"), std::string::npos) << "only files that exist";
  EXPECT_EQ(text.find("passwd"), std::string::npos) << "only files inside the directory";
  ASSERT_TRUE(RemovePreviousRun(dir_.string()).ok());
  EXPECT_FALSE(fs::exists(dir_ / "summary.json"));
  EXPECT_FALSE(fs::exists(dir_ / "a"));
  EXPECT_FALSE(fs::exists(dir_ / kManifestName));
  EXPECT_TRUE(fs::exists(dir_ / "mine.txt"));
}

TEST_F(ManifestTest, NoManifestIsNothingToRemove) {
  Touch(dir_ / "mine.txt");
  EXPECT_TRUE(RemovePreviousRun(dir_.string()).ok());
  EXPECT_TRUE(fs::exists(dir_ / "mine.txt"));
}

TEST_F(ManifestTest, APathOutsideTheDirectoryIsRefusedAndNothingIsRemoved) {
  Touch(dir_ / "summary.json");
  std::ofstream(dir_ / kManifestName) << R"({"files": ["summary.json", "../elsewhere"]})";
  const absl::Status status = RemovePreviousRun(dir_.string());
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("'../elsewhere', which is not inside"), std::string::npos)
      << status;
  EXPECT_TRUE(fs::exists(dir_ / "summary.json"));
}

TEST_F(ManifestTest, AFileThatIsNotAManifestIsRefused) {
  std::ofstream(dir_ / kManifestName) << "[1, 2]";
  EXPECT_NE(RemovePreviousRun(dir_.string()).message().find("not an armbench manifest"),
            std::string::npos);
}

}  // namespace
}  // namespace armbench::client
