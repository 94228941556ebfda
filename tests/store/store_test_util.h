#pragma once
// Runs to store, and a temporary store file, for the store's tests.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "absl/strings/str_cat.h"
#include "armbench/v1/armbench.pb.h"

namespace armbench::store {

/// A run as the server stores it: `id`, started `minute` minutes after 2026-12-25T00:00Z.
inline v1::GetRunResponse StoredRun(const std::string& id, int minute,
                                    const std::string& controller = "proposed",
                                    const std::string& preset = "paper-arm3") {
  v1::GetRunResponse run;
  v1::StoredRunEntry& e = *run.mutable_entry();
  e.set_run_id(id);
  e.set_server_run_id("r000001");
  e.set_start_time(absl::StrCat("2026-12-25T", minute / 60 < 10 ? "0" : "", minute / 60, ":",
                                minute % 60 < 10 ? "0" : "", minute % 60, ":00.000Z"));
  e.set_end_time(e.start_time());
  e.set_preset(preset);
  e.set_controller(controller);
  e.set_label(controller);
  e.set_reason(v1::END_REASON_COMPLETED);
  e.mutable_provenance()->set_git_commit("abc1234");
  (*e.mutable_metrics())["rms_e"] = 0.01 * (minute + 1);
  *run.mutable_summary()->mutable_metrics() = e.metrics();
  run.mutable_summary()->set_reason(v1::END_REASON_COMPLETED);
  run.mutable_header()->set_run_id("r000001");
  return run;
}

/// A fresh directory under the test's temporary directory, removed at the end.
class TempDir {
 public:
  TempDir() {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::path(testing::TempDir()) /
            absl::StrCat("armbench_store_", info->test_suite_name(), "_", info->name());
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string File(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

}  // namespace armbench::store
