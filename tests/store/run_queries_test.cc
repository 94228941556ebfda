#include "store/run_queries.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/store/store_test_util.h"

namespace armbench::store {
namespace {

using ::testing::HasSubstr;

class RunQueries : public ::testing::Test {
 protected:
  void SetUp() override {
    auto opened = Store::Open(dir_.File("results.db"));
    ASSERT_TRUE(opened.ok()) << opened.status();
    store_ = *std::move(opened);
    std::vector<v1::GetRunResponse> runs;
    for (int i = 0; i < 25; ++i) runs.push_back(StoredRun(absl::StrCat("run", 100 + i), i));
    ASSERT_TRUE(store_->Put(runs).ok());
  }
  TempDir dir_;
  std::unique_ptr<Store> store_;
};

TEST_F(RunQueries, PagesThroughEveryRunNewestFirst) {
  v1::ListRunsRequest request;
  request.set_page_size(10);
  std::vector<std::string> ids;
  int pages = 0;
  do {
    auto page = ListRuns(*store_, request);
    ASSERT_TRUE(page.ok()) << page.status();
    for (const auto& e : page->runs()) ids.push_back(e.run_id());
    request.set_page_token(page->next_page_token());
    ++pages;
  } while (!request.page_token().empty());
  EXPECT_EQ(pages, 3);
  ASSERT_EQ(ids.size(), 25u);
  EXPECT_EQ(ids.front(), "run124");
  EXPECT_EQ(ids.back(), "run100");
}

TEST_F(RunQueries, TheDefaultPageIsAHundredAndTheLastPageHasNoToken) {
  auto page = ListRuns(*store_, v1::ListRunsRequest());
  ASSERT_TRUE(page.ok()) << page.status();
  EXPECT_EQ(page->runs_size(), 25);
  EXPECT_TRUE(page->next_page_token().empty());
}

TEST_F(RunQueries, BadRequestsNameTheFieldAndTheBound) {
  v1::ListRunsRequest big;
  big.set_page_size(1001);
  EXPECT_EQ(ListRuns(*store_, big).status().message(), "page_size: must be <= 1000, got 1001");
  v1::ListRunsRequest token;
  token.set_page_token("nonsense");
  EXPECT_THAT(ListRuns(*store_, token).status().message(),
              HasSubstr("page_token: must be a next_page_token of an earlier ListRuns"));
  v1::ListRunsRequest since;
  since.mutable_filter()->set_since("last week");
  EXPECT_THAT(ListRuns(*store_, since).status().message(),
              HasSubstr("filter.since: must be a UTC ISO 8601 time"));
  v1::ListRunsRequest tags;
  (*tags.mutable_filter()->mutable_tags())["bad key"] = "x";
  EXPECT_THAT(ListRuns(*store_, tags).status().message(),
              HasSubstr("filter.tags: a tag's key must be made of [A-Za-z0-9_.-]"));
  EXPECT_EQ(GetRun(*store_, v1::GetRunRequest()).status().message(),
            "run_id: must name a stored run");
}

TEST_F(RunQueries, TimesInAnyOffsetFilterAsUtc) {
  v1::ListRunsRequest request;
  request.mutable_filter()->set_since("2026-12-25T01:20:00+01:00");  // 00:20Z
  auto page = ListRuns(*store_, request);
  ASSERT_TRUE(page.ok()) << page.status();
  EXPECT_EQ(page->runs_size(), 5);
}

TEST_F(RunQueries, DeleteNeedsAFilter) {
  const auto all = DeleteRuns(*store_, v1::DeleteRunsRequest());
  EXPECT_EQ(all.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(all.status().message(), HasSubstr("filter: must set at least one field"));
  v1::DeleteRunsRequest older;
  older.mutable_filter()->set_until("2026-12-25T00:10:00Z");
  EXPECT_EQ(DeleteRuns(*store_, older)->deleted(), 10);
  EXPECT_EQ(ListRuns(*store_, v1::ListRunsRequest())->runs_size(), 15);
}

TEST(RunContextBounds, TagsAndTextsAreBounded) {
  const base::FieldPath path = base::FieldPath().Field("context");
  v1::RunContext ok;
  (*ok.mutable_tags())["branch"] = "main";
  EXPECT_TRUE(CheckRunContext(ok, path).ok());
  v1::RunContext many;
  for (int i = 0; i <= kMaxTags; ++i) (*many.mutable_tags())[absl::StrCat("k", i)] = "v";
  EXPECT_EQ(CheckRunContext(many, path).message(), "context.tags: must have <= 32 entries, got 33");
  v1::RunContext long_value;
  (*long_value.mutable_tags())["branch"] = std::string(257, 'x');
  EXPECT_EQ(CheckRunContext(long_value, path).message(),
            "context.tags.branch: must be <= 256 bytes long, got 257");
  v1::RunContext long_key;
  (*long_key.mutable_tags())[std::string(65, 'k')] = "v";
  EXPECT_EQ(CheckRunContext(long_key, path).message(),
            "context.tags.key: must be <= 64 bytes long, got 65");
  v1::RunContext command;
  command.set_command_line(std::string(4097, 'c'));
  EXPECT_EQ(CheckRunContext(command, path).message(),
            "context.command_line: must be <= 4096 bytes long, got 4097");
}

}  // namespace
}  // namespace armbench::store
