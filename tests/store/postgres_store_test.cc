// The PostgreSQL backend against a real PostgreSQL 15 the test starts itself: initdb into a
// temporary directory as an unprivileged user (root hands it to the `postgres` or `nobody`
// account), the server on a Unix socket in that directory only (no TCP), stopped at the end.
// Skipped, naming the package, when PostgreSQL 15 is not installed.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pwd.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include <google/protobuf/util/message_differencer.h>

#include "store/recorder.h"
#include "store/run_queries.h"
#include "store/store.h"
#include "tests/store/store_test_util.h"

namespace armbench::store {
namespace {

using ::testing::HasSubstr;

constexpr char kBin[] = "/usr/lib/postgresql/15/bin";

// One PostgreSQL server for the whole suite (initdb costs seconds).
class Postgres : public ::testing::Environment {
 public:
  static std::string uri;
  static std::string skip;

  void SetUp() override {
    if (!std::filesystem::exists(std::string(kBin) + "/initdb")) {
      skip = "PostgreSQL 15 is not installed (Debian package postgresql-15)";
      return;
    }
    dir_ = std::filesystem::temp_directory_path() / absl::StrCat("armbench_pg_", getpid());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    // initdb refuses root: the cluster belongs to an unprivileged account.
    std::string as;
    if (geteuid() == 0) {
      const passwd* user = getpwnam("postgres");
      if (user == nullptr) user = getpwnam("nobody");
      if (user == nullptr) {
        skip = "no unprivileged account (postgres, nobody) to run PostgreSQL as";
        return;
      }
      if (chown(dir_.c_str(), user->pw_uid, user->pw_gid) != 0) {
        skip = "cannot hand the temporary directory to an unprivileged account";
        return;
      }
      as = absl::StrCat("runuser -u ", user->pw_name, " -- ");
    }
    const std::string data = (dir_ / "data").string();
    const std::string init = absl::StrCat(as, kBin, "/initdb -D ", data,
                                          " -A trust -U armbench --no-sync >", dir_.string(),
                                          "/initdb.log 2>&1");
    ASSERT_EQ(std::system(init.c_str()), 0) << init;
    start_ = absl::StrCat(as, kBin, "/pg_ctl -D ", data, " -w -l ", dir_.string(),
                          "/server.log -o \"-k ", dir_.string(),
                          " -c listen_addresses='' -F\" start >/dev/null");
    ASSERT_EQ(std::system(start_.c_str()), 0) << start_;
    stop_ = absl::StrCat(as, kBin, "/pg_ctl -D ", data, " -m immediate stop >/dev/null");
    uri = absl::StrCat("postgresql://armbench@/postgres?host=", dir_.string());
  }
  void TearDown() override {
    if (!stop_.empty()) std::system(stop_.c_str());
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }

 private:
  std::filesystem::path dir_;
  std::string start_, stop_;
};
std::string Postgres::uri;
std::string Postgres::skip;
const auto* const kPostgres = ::testing::AddGlobalTestEnvironment(new Postgres);

class PostgresStore : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!Postgres::skip.empty()) GTEST_SKIP() << Postgres::skip;
    auto opened = Store::Open(Postgres::uri);
    ASSERT_TRUE(opened.ok()) << opened.status();
    store_ = *std::move(opened);
    v1::RunFilter everything;
    everything.set_since("2000-01-01T00:00:00Z");
    ASSERT_TRUE(store_->Delete(everything).ok());  // each test starts empty
  }
  std::unique_ptr<Store> store_;
};

TEST_F(PostgresStore, KeepsFiltersPagesAndDeletesAsSqliteDoes) {
  std::vector<v1::GetRunResponse> runs;
  for (int i = 0; i < 12; ++i) {
    runs.push_back(StoredRun(absl::StrCat("run", 100 + i), i, i % 2 ? "song_huang" : "proposed"));
    (*runs.back().mutable_entry()->mutable_tags())["branch"] = i < 6 ? "main" : "topic";
  }
  v1::SampleChunk& chunk = *runs[0].add_chunks();
  chunk.set_sample_count(1);
  chunk.add_columns()->set_name("t");
  chunk.mutable_columns(0)->add_values(0.25);
  ASSERT_TRUE(store_->Put(runs).ok());
  EXPECT_EQ(store_->schema_version(), CurrentSchemaVersion());

  v1::ListRunsRequest request;
  request.set_page_size(2);
  request.mutable_filter()->set_controller("proposed");
  (*request.mutable_filter()->mutable_tags())["branch"] = "main";
  std::vector<std::string> ids;
  do {
    auto page = ListRuns(*store_, request);
    ASSERT_TRUE(page.ok()) << page.status();
    for (const auto& e : page->runs()) ids.push_back(e.run_id());
    request.set_page_token(page->next_page_token());
  } while (!request.page_token().empty());
  EXPECT_EQ(ids, (std::vector<std::string>{"run104", "run102", "run100"}));

  auto first = store_->Get("run100");
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(first->entry(), runs[0].entry()));
  ASSERT_EQ(first->chunks_size(), 1);
  EXPECT_EQ(first->chunks(0).columns(0).values(0), 0.25);
  EXPECT_EQ(store_->Get("nope").status().code(), absl::StatusCode::kNotFound);

  v1::RunFilter injected;
  injected.set_preset("x' OR '1'='1");
  EXPECT_TRUE(store_->List(injected, {}, 100)->empty());
  v1::RunFilter topic;
  (*topic.mutable_tags())["branch"] = "topic";
  EXPECT_EQ(*store_->Delete(topic), 6);
  EXPECT_EQ(store_->List(v1::RunFilter(), {}, 100)->size(), 6u);
  EXPECT_FALSE(store_->Put(std::vector{StoredRun("run100", 1)}).ok());  // all or nothing
}

TEST_F(PostgresStore, SeveralWritersShareOneStore) {
  auto a = RunRecorder::Create(*Store::Open(Postgres::uri), {});
  auto b = RunRecorder::Create(*Store::Open(Postgres::uri), {});
  ASSERT_TRUE(a.ok() && b.ok());
  std::vector<std::shared_future<absl::Status>> stored;
  for (int i = 0; i < 10; ++i) {
    stored.push_back((*a)->Record(StoredRun((*a)->StoredRunId(absl::StrCat("r", i)), i)));
    stored.push_back((*b)->Record(StoredRun((*b)->StoredRunId(absl::StrCat("r", i)), i)));
  }
  for (auto& s : stored) EXPECT_TRUE(s.get().ok());
  EXPECT_EQ(store_->List(v1::RunFilter(), {}, 100)->size(), 20u);
}

TEST_F(PostgresStore, RefusesANewerSchemaVersion) {
  {
    auto other = Store::Open(Postgres::uri);
    ASSERT_TRUE(other.ok());
  }
  ASSERT_EQ(std::system(absl::StrCat("psql -q '", Postgres::uri,
                                     "' -c 'UPDATE armbench_schema SET version = 99'")
                            .c_str()),
            0);
  const auto refused = Store::Open(Postgres::uri);
  std::system(absl::StrCat("psql -q '", Postgres::uri,
                           "' -c 'UPDATE armbench_schema SET version = ",
                           CurrentSchemaVersion(), "'")
                  .c_str());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(refused.status().message(), HasSubstr("schema version 99 is newer"));
}

}  // namespace
}  // namespace armbench::store
