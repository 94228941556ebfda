#include "store/recorder.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/store/store_test_util.h"

namespace armbench::store {
namespace {

TEST(RunRecorder, ARunIsStoredWhenItsFutureIsReady) {
  TempDir dir;
  auto store = Store::Open(dir.File("results.db"));
  ASSERT_TRUE(store.ok()) << store.status();
  auto recorder = RunRecorder::Create(*std::move(store), {});
  ASSERT_TRUE(recorder.ok()) << recorder.status();
  std::vector<std::shared_future<absl::Status>> stored;
  for (int i = 0; i < 50; ++i) stored.push_back((*recorder)->Record(StoredRun(absl::StrCat("r", i), i)));
  for (auto& s : stored) EXPECT_TRUE(s.get().ok());
  // Ready means committed: a second connection sees every run.
  auto reader = Store::Open(dir.File("results.db"));
  ASSERT_TRUE(reader.ok());
  EXPECT_EQ((*reader)->List(v1::RunFilter(), {}, 100)->size(), 50u);
}

TEST(RunRecorder, AFailedTransactionReachesEveryRunOfIt) {
  TempDir dir;
  auto recorder = RunRecorder::Create(*Store::Open(dir.File("results.db")), {});
  ASSERT_TRUE(recorder.ok());
  ASSERT_TRUE((*recorder)->Record(StoredRun("same", 1)).get().ok());
  EXPECT_FALSE((*recorder)->Record(StoredRun("same", 2)).get().ok());  // the id is taken
}

TEST(RunRecorder, StoresWhatIsQueuedBeforeItStops) {
  TempDir dir;
  {
    auto recorder = RunRecorder::Create(*Store::Open(dir.File("results.db")), {});
    ASSERT_TRUE(recorder.ok());
    for (int i = 0; i < 20; ++i) (*recorder)->Record(StoredRun(absl::StrCat("r", i), i));
  }
  EXPECT_EQ((*Store::Open(dir.File("results.db")))->List(v1::RunFilter(), {}, 100)->size(), 20u);
}

TEST(RunRecorder, StoredIdsAreUniqueAcrossRecorders) {
  TempDir dir;
  auto a = RunRecorder::Create(*Store::Open(dir.File("a.db")), {});
  auto b = RunRecorder::Create(*Store::Open(dir.File("b.db")), {});
  EXPECT_NE((*a)->StoredRunId("r000001"), (*b)->StoredRunId("r000001"));
  EXPECT_THAT((*a)->StoredRunId("r000001"), ::testing::MatchesRegex("[0-9a-f]{12}-r000001"));
}

TEST(RunRecorder, RetentionDeletesOldRunsAtStart) {
  TempDir dir;
  {
    auto store = Store::Open(dir.File("results.db"));
    v1::GetRunResponse old = StoredRun("old", 1);
    old.mutable_entry()->set_start_time("2000-01-01T00:00:00.000Z");
    v1::GetRunResponse recent = StoredRun("recent", 1);
    recent.mutable_entry()->set_start_time("2999-01-01T00:00:00.000Z");
    ASSERT_TRUE((*store)->Put(std::vector{old, recent}).ok());
  }
  // A run older than a day goes, one that starts after now stays.
  auto recorder =
      RunRecorder::Create(*Store::Open(dir.File("results.db")), {.retention_days = 1});
  ASSERT_TRUE(recorder.ok());
  const auto left = (*recorder)->store().List(v1::RunFilter(), {}, 10);
  ASSERT_EQ(left->size(), 1u);
  EXPECT_EQ(left->front().run_id(), "recent");
  EXPECT_EQ(RunRecorder::Create(*Store::Open(dir.File("x.db")), {.retention_days = -1})
                .status()
                .message(),
            "--store-retention: must be >= 0, got -1");
}

}  // namespace
}  // namespace armbench::store
