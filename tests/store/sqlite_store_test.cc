#include "store/sqlite_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <fstream>

#include <google/protobuf/util/message_differencer.h>

#include "store/schema.h"
#include "store/store.h"
#include "tests/store/store_test_util.h"

namespace armbench::store {
namespace {

using ::testing::HasSubstr;

std::vector<std::string> Ids(const std::vector<v1::StoredRunEntry>& entries) {
  std::vector<std::string> ids;
  for (const auto& e : entries) ids.push_back(e.run_id());
  return ids;
}

TEST(SqliteStore, KeepsWhatItIsGivenAndListsNewestFirst) {
  TempDir dir;
  auto store = Store::Open(dir.File("results.db"));
  ASSERT_TRUE(store.ok()) << store.status();
  EXPECT_EQ((*store)->schema_version(), CurrentSchemaVersion());
  std::vector<v1::GetRunResponse> runs = {StoredRun("a", 1), StoredRun("b", 3),
                                          StoredRun("c", 2, "song_huang")};
  (*runs[1].mutable_entry()->mutable_tags())["branch"] = "main";
  v1::SampleChunk& chunk = *runs[1].add_chunks();
  chunk.set_sample_count(2);
  chunk.add_columns()->set_name("t");
  chunk.mutable_columns(0)->add_values(0.0);
  chunk.mutable_columns(0)->add_values(0.5);
  ASSERT_TRUE((*store)->Put(runs).ok());

  auto all = (*store)->List(v1::RunFilter(), {}, 10);
  ASSERT_TRUE(all.ok()) << all.status();
  EXPECT_EQ(Ids(*all), (std::vector<std::string>{"b", "c", "a"}));
  EXPECT_EQ(all->front().tags().at("branch"), "main");

  auto b = (*store)->Get("b");
  ASSERT_TRUE(b.ok()) << b.status();
  using google::protobuf::util::MessageDifferencer;
  EXPECT_TRUE(MessageDifferencer::Equals(b->entry(), runs[1].entry()));
  EXPECT_TRUE(MessageDifferencer::Equals(b->summary(), runs[1].summary()));
  ASSERT_EQ(b->chunks_size(), 1);  // the samples come back as they went in
  EXPECT_EQ(b->chunks(0).SerializeAsString(), chunk.SerializeAsString());
  EXPECT_EQ((*store)->Get("a")->chunks_size(), 0);

  const auto missing = (*store)->Get("zzz");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr("zzz"));
}

TEST(SqliteStore, FiltersOnEveryField) {
  TempDir dir;
  auto store = Store::Open(dir.File("results.db"));
  ASSERT_TRUE(store.ok()) << store.status();
  std::vector<v1::GetRunResponse> runs = {StoredRun("a", 1), StoredRun("b", 2, "song_huang"),
                                          StoredRun("c", 3, "proposed", "paper-mimo2"),
                                          StoredRun("d", 4)};
  (*runs[0].mutable_entry()->mutable_tags())["branch"] = "main";
  (*runs[3].mutable_entry()->mutable_tags())["branch"] = "topic";
  (*runs[3].mutable_entry()->mutable_tags())["commit"] = "fff0000";
  runs[2].mutable_entry()->set_group("suite:paper");
  runs[1].mutable_entry()->set_label("sh");
  ASSERT_TRUE((*store)->Put(runs).ok());
  const auto ids = [&](const v1::RunFilter& f) { return Ids(*(*store)->List(f, {}, 10)); };
  v1::RunFilter f;
  f.set_controller("proposed");
  EXPECT_EQ(ids(f), (std::vector<std::string>{"d", "c", "a"}));
  f.set_preset("paper-arm3");
  EXPECT_EQ(ids(f), (std::vector<std::string>{"d", "a"}));
  (*f.mutable_tags())["branch"] = "main";
  EXPECT_EQ(ids(f), (std::vector<std::string>{"a"}));
  v1::RunFilter label;
  label.set_label("sh");
  EXPECT_EQ(ids(label), (std::vector<std::string>{"b"}));
  v1::RunFilter group;
  group.set_group("suite:paper");
  EXPECT_EQ(ids(group), (std::vector<std::string>{"c"}));
  v1::RunFilter commit;  // the commit tag, or armbench's own commit
  commit.set_commit("fff0000");
  EXPECT_EQ(ids(commit), (std::vector<std::string>{"d"}));
  commit.set_commit("abc1234");
  EXPECT_EQ(ids(commit).size(), 4u);
  v1::RunFilter times;
  times.set_since("2026-12-25T00:02:00.000Z");
  times.set_until("2026-12-25T00:04:00.000Z");
  EXPECT_EQ(ids(times), (std::vector<std::string>{"c", "b"}));
  // A value is a parameter, never SQL.
  v1::RunFilter injected;
  injected.set_preset("x' OR '1'='1");
  EXPECT_TRUE(ids(injected).empty());
}

TEST(SqliteStore, DeletesWhatTheFilterMatchesWithTheirTagsAndMetrics) {
  TempDir dir;
  const std::string path = dir.File("results.db");
  auto store = Store::Open(path);
  ASSERT_TRUE(store.ok()) << store.status();
  std::vector<v1::GetRunResponse> runs = {StoredRun("a", 1), StoredRun("b", 2, "song_huang")};
  (*runs[0].mutable_entry()->mutable_tags())["branch"] = "main";
  ASSERT_TRUE((*store)->Put(runs).ok());
  v1::RunFilter f;
  f.set_controller("proposed");
  EXPECT_EQ(*(*store)->Delete(f), 1);
  EXPECT_EQ(Ids(*(*store)->List(v1::RunFilter(), {}, 10)), std::vector<std::string>{"b"});
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  const auto count = [db](const char* sql) {
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(db, sql, -1, &s, nullptr);
    sqlite3_step(s);
    const int n = sqlite3_column_int(s, 0);
    sqlite3_finalize(s);
    return n;
  };
  EXPECT_EQ(count("SELECT COUNT(*) FROM run_tags"), 0);
  EXPECT_EQ(count("SELECT COUNT(*) FROM run_metrics WHERE run_id = 'a'"), 0);
  EXPECT_EQ(count("SELECT COUNT(*) FROM run_metrics WHERE run_id = 'b'"), 1);
  sqlite3_close(db);
  EXPECT_EQ(*(*store)->DeleteStartedBefore(absl::FromUnixSeconds(0)), 0);
  EXPECT_EQ(*(*store)->DeleteStartedBefore(absl::Now()), 1);
}

TEST(SqliteStore, APutIsAllOrNothing) {
  TempDir dir;
  auto store = Store::Open(dir.File("results.db"));
  ASSERT_TRUE(store.ok()) << store.status();
  ASSERT_TRUE((*store)->Put(std::vector{StoredRun("a", 1)}).ok());
  // "a" again: the second run's insert fails, and "b" before it goes too.
  const absl::Status twice = (*store)->Put(std::vector{StoredRun("b", 2), StoredRun("a", 3)});
  EXPECT_FALSE(twice.ok());
  EXPECT_EQ(Ids(*(*store)->List(v1::RunFilter(), {}, 10)), std::vector<std::string>{"a"});
}

TEST(SqliteStore, ReopensWhatItStoredAndMigratesAnEmptyFile) {
  TempDir dir;
  const std::string path = dir.File("results.db");
  std::ofstream(path).close();  // an empty file is an empty database: version 0
  {
    auto store = Store::Open(path);
    ASSERT_TRUE(store.ok()) << store.status();
    ASSERT_TRUE((*store)->Put(std::vector{StoredRun("a", 1)}).ok());
  }
  auto again = Store::Open(path);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(Ids(*(*again)->List(v1::RunFilter(), {}, 10)), std::vector<std::string>{"a"});
}

TEST(SqliteStore, RefusesANewerSchemaVersion) {
  TempDir dir;
  const std::string path = dir.File("results.db");
  ASSERT_TRUE(Store::Open(path).ok());
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE armbench_schema SET version = 99", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  const auto store = Store::Open(path);
  EXPECT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(store.status().message(),
              HasSubstr(absl::StrCat("store ", path, ": schema version 99 is newer than this "
                                     "armbench's (", CurrentSchemaVersion(), ")")));
}

TEST(SqliteStore, RefusesACorruptFileAndAnotherProgramsDatabase) {
  TempDir dir;
  const std::string garbage = dir.File("garbage.db");
  std::ofstream(garbage) << std::string(8192, 'x');
  const auto corrupt = Store::Open(garbage);
  EXPECT_EQ(corrupt.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(corrupt.status().message(), HasSubstr("not an armbench store, or corrupt"));

  const std::string other = dir.File("other.db");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(other.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE t (x)", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  const auto foreign = Store::Open(other);
  EXPECT_EQ(foreign.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(foreign.status().message(), HasSubstr("without its armbench_schema table"));

  EXPECT_THAT(Store::Open(dir.File("")).status().message(), HasSubstr("is a directory"));
}

TEST(SqliteStore, RefusesAStoreLockedByAnotherProcess) {
  TempDir dir;
  const std::string path = dir.File("results.db");
  ASSERT_TRUE(Store::Open(path).ok());
  sqlite3* holder = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &holder), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(holder, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  const auto locked = Store::Open(path, {.lock_timeout = absl::Milliseconds(50)});
  EXPECT_EQ(locked.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(locked.status().message(), HasSubstr("locked by another process (waited 50ms)"));
  sqlite3_exec(holder, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(holder);
  EXPECT_TRUE(Store::Open(path).ok());
}

}  // namespace
}  // namespace armbench::store
