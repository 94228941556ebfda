// The server with a results store: every ended run stored before it is reported, with its
// provenance, tags and metrics; ListRuns, GetRun and DeleteRuns over it; and a server killed
// mid-study that loses no run it reported.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <set>

#include <google/protobuf/util/message_differencer.h>

#include "store/store.h"
#include "tests/server/test_server.h"

extern char** environ;

namespace armbench::server {
namespace {

using ::testing::HasSubstr;
using testing::ShortArm3;
using testing::TestOptions;

class StoreDir {
 public:
  StoreDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::path(::testing::TempDir()) /
           absl::StrCat("armbench_store_calls_", info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~StoreDir() { std::filesystem::remove_all(dir_); }
  std::string path() const { return (dir_ / "results.db").string(); }

 private:
  std::filesystem::path dir_;
};

bool Same(const google::protobuf::Message& a, const google::protobuf::Message& b) {
  return google::protobuf::util::MessageDifferencer::Equals(a, b);
}

ServerOptions StoringOptions(const StoreDir& dir) {
  ServerOptions o = TestOptions();
  o.store = dir.path();
  return o;
}

v1::ListRunsResponse List(v1::ArmBench::Stub& stub, const v1::ListRunsRequest& request,
                          grpc::Status* status = nullptr) {
  grpc::ClientContext context;
  v1::ListRunsResponse response;
  const grpc::Status s = stub.ListRuns(&context, request, &response);
  EXPECT_TRUE(status != nullptr || s.ok()) << s.error_message();
  if (status != nullptr) *status = s;
  return response;
}

TEST(StoreCalls, ARunIsStoredWithItsProvenanceTagsAndMetrics) {
  StoreDir dir;
  auto server = testing::StartServer(StoringOptions(dir));
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  v1::SimulateRequest request = ShortArm3(0.5);
  request.set_summary_only(true);
  (*request.mutable_context()->mutable_tags())["branch"] = "main";
  request.mutable_context()->set_command_line("armbench run --preset paper-arm3");
  const auto streamed = testing::Simulate(*stub, request);
  ASSERT_TRUE(streamed.status.ok()) << streamed.status.error_message();
  const v1::RunHeader& header = streamed.run.header;
  EXPECT_THAT(header.stored_run_id(), ::testing::EndsWith("-" + header.run_id()));
  EXPECT_EQ(header.provenance().command_line(), "armbench run --preset paper-arm3");
  EXPECT_EQ(header.provenance().request_hash().size(), 64u);
  EXPECT_FALSE(header.provenance().git_commit().empty());

  // Reported ended, so stored: the answer comes without any wait.
  v1::ListRunsRequest list;
  (*list.mutable_filter()->mutable_tags())["branch"] = "main";
  const v1::ListRunsResponse listed = List(*stub, list);
  ASSERT_EQ(listed.runs_size(), 1);
  const v1::StoredRunEntry& entry = listed.runs(0);
  EXPECT_EQ(entry.run_id(), header.stored_run_id());
  EXPECT_EQ(entry.preset(), "paper-arm3");
  EXPECT_EQ(entry.controller(), "proposed");
  EXPECT_EQ(entry.label(), "proposed");
  EXPECT_EQ(entry.reason(), v1::END_REASON_COMPLETED);
  EXPECT_TRUE(Same(entry.provenance(), header.provenance()));
  EXPECT_EQ(entry.metrics().at("rms_e"), streamed.run.summary.metrics().at("rms_e"));

  grpc::ClientContext context;
  v1::GetRunRequest get;
  get.set_run_id(entry.run_id());
  v1::GetRunResponse run;
  ASSERT_TRUE(stub->GetRun(&context, get, &run).ok());
  EXPECT_TRUE(Same(run.header(), header));
  EXPECT_TRUE(Same(run.summary(), streamed.run.summary));
  EXPECT_EQ(run.chunks_size(), 0);  // no --store-samples

  // The same request resolves alike: the same hash.
  const auto again = testing::Simulate(*stub, request);
  EXPECT_EQ(again.run.header.provenance().request_hash(), header.provenance().request_hash());
  EXPECT_NE(again.run.header.stored_run_id(), header.stored_run_id());
}

TEST(StoreCalls, SamplesAreStoredWithStoreSamples) {
  StoreDir dir;
  ServerOptions options = StoringOptions(dir);
  options.store_samples = true;
  auto server = testing::StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  const auto streamed = testing::Simulate(*stub, ShortArm3(0.5));
  ASSERT_TRUE(streamed.status.ok()) << streamed.status.error_message();
  grpc::ClientContext context;
  v1::GetRunRequest get;
  get.set_run_id(streamed.run.header.stored_run_id());
  v1::GetRunResponse run;
  ASSERT_TRUE(stub->GetRun(&context, get, &run).ok());
  testing::CollectedRun stored;
  stored.Add(run.header());
  for (const v1::SampleChunk& chunk : run.chunks()) stored.Add(chunk);
  EXPECT_EQ(stored.columns, streamed.run.columns);  // every sample, bit for bit
}

TEST(StoreCalls, CompareAndSweepRunsAreStoredUnderTheirLabels) {
  StoreDir dir;
  auto server = testing::StartServer(StoringOptions(dir));
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  v1::CompareRequest compare;
  compare.set_preset("paper-arm3");
  compare.mutable_options()->set_duration(0.2);
  compare.set_summary_only(true);
  compare.add_runs()->set_label("a");
  compare.mutable_runs(0)->mutable_controller()->mutable_pd();
  compare.add_runs()->set_label("b");
  compare.mutable_runs(1)->mutable_controller()->mutable_song_huang();
  compare.mutable_context()->set_group("suite:paper");
  {
    grpc::ClientContext context;
    auto reader = stub->Compare(&context, compare);
    v1::CompareResponse response;
    while (reader->Read(&response)) {
    }
    ASSERT_TRUE(reader->Finish().ok());
  }
  v1::SweepRequest sweep;
  for (int i = 0; i < 3; ++i) {
    v1::SweepRun& run = *sweep.add_runs();
    run.set_point(i);
    run.set_variant("v");
    *run.mutable_request() = ShortArm3(0.1 * (i + 1));
    run.mutable_request()->mutable_context()->set_group("study:s");
  }
  {
    grpc::ClientContext context;
    auto reader = stub->Sweep(&context, sweep);
    v1::SweepResponse response;
    while (reader->Read(&response)) {
    }
    ASSERT_TRUE(reader->Finish().ok());
  }
  v1::ListRunsRequest suite;
  suite.mutable_filter()->set_group("suite:paper");
  const auto compared = List(*stub, suite);
  ASSERT_EQ(compared.runs_size(), 2);
  std::set<std::string> labels = {compared.runs(0).label(), compared.runs(1).label()};
  EXPECT_EQ(labels, (std::set<std::string>{"a", "b"}));
  v1::ListRunsRequest study;
  study.mutable_filter()->set_group("study:s");
  study.mutable_filter()->set_label("v");
  EXPECT_EQ(List(*stub, study).runs_size(), 3);
  v1::ListRunsRequest pd;
  pd.mutable_filter()->set_controller("pd");
  EXPECT_EQ(List(*stub, pd).runs_size(), 1);

  v1::DeleteRunsRequest remove;
  remove.mutable_filter()->set_group("study:s");
  grpc::ClientContext context;
  v1::DeleteRunsResponse removed;
  ASSERT_TRUE(stub->DeleteRuns(&context, remove, &removed).ok());
  EXPECT_EQ(removed.deleted(), 3);
  EXPECT_EQ(List(*stub, v1::ListRunsRequest()).runs_size(), 2);
}

TEST(StoreCalls, BadRequestsAndAServerWithoutAStoreSaySo) {
  StoreDir dir;
  auto server = testing::StartServer(StoringOptions(dir));
  ASSERT_NE(server, nullptr);
  auto stub = testing::InProcessStub(*server);
  v1::SimulateRequest request = ShortArm3(0.1);
  (*request.mutable_context()->mutable_tags())["branch"] = std::string(300, 'x');
  const auto refused = testing::Simulate(*stub, request);
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(refused.status.error_message(),
            "context.tags.branch: must be <= 256 bytes long, got 300");
  v1::ListRunsRequest big;
  big.set_page_size(5000);
  grpc::Status status;
  List(*stub, big, &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), "page_size: must be <= 1000, got 5000");
  grpc::ClientContext context;
  v1::GetRunRequest get;
  get.set_run_id("nope");
  v1::GetRunResponse run;
  EXPECT_EQ(stub->GetRun(&context, get, &run).error_code(), grpc::StatusCode::NOT_FOUND);

  auto plain = testing::StartServer(TestOptions());
  ASSERT_NE(plain, nullptr);
  auto plain_stub = testing::InProcessStub(*plain);
  List(*plain_stub, v1::ListRunsRequest(), &status);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(status.error_message(), HasSubstr("--store PATH"));
}

TEST(StoreCalls, AStoreItCannotTrustStopsTheServerAtStart) {
  StoreDir dir;
  {
    std::ofstream garbage(dir.path());
    garbage << std::string(8192, 'x');
  }
  const auto server = Server::Start(StoringOptions(dir));
  ASSERT_FALSE(server.ok());
  EXPECT_THAT(server.status().message(),
              HasSubstr(absl::StrCat("store ", dir.path(), ": not an armbench store")));
}

#ifdef ARMBENCH_SERVER_BINARY
// A server killed with SIGKILL in the middle of a study has stored every run whose
// result it sent.
TEST(StoreCalls, AServerKilledMidStudyLosesNoRunItReported) {
  StoreDir dir;
  int port = 0;
  {
    ServerOptions probe_options = TestOptions();
    probe_options.listen = "127.0.0.1:0";
    auto probe = testing::StartServer(probe_options);
    ASSERT_NE(probe, nullptr);
    port = probe->port();
  }
  std::vector<std::string> args = {ARMBENCH_SERVER_BINARY, "--listen",
                                   absl::StrCat("127.0.0.1:", port), "--workers", "2",
                                   "--store", dir.path(), "--log-level", "warn"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ), 0);
  auto channel =
      grpc::CreateChannel(absl::StrCat("127.0.0.1:", port), grpc::InsecureChannelCredentials());
  ASSERT_TRUE(channel->WaitForConnected(std::chrono::system_clock::now() +
                                        std::chrono::seconds(60)));
  auto stub = v1::ArmBench::NewStub(channel);
  v1::SweepRequest sweep;
  for (int i = 0; i < 200; ++i) {
    v1::SweepRun& run = *sweep.add_runs();
    run.set_point(i);
    run.set_variant("proposed");
    *run.mutable_request() = ShortArm3(0.2);
  }
  std::vector<std::string> reported;
  {
    grpc::ClientContext context;
    auto reader = stub->Sweep(&context, sweep);
    v1::SweepResponse response;
    while (reported.size() < 10 && reader->Read(&response)) {
      reported.push_back(response.header().stored_run_id());
    }
    ASSERT_EQ(kill(pid, SIGKILL), 0);  // mid-study: most runs have not run
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status));
    reader->Finish();
  }
  ASSERT_EQ(reported.size(), 10u);
  auto store = store::Store::Open(dir.path());
  ASSERT_TRUE(store.ok()) << store.status();
  for (const std::string& id : reported) {
    EXPECT_TRUE((*store)->Get(id).ok()) << "reported run " << id << " was lost";
  }
  const auto all = (*store)->List(v1::RunFilter(), {}, 1000);
  EXPECT_LT(all->size(), 200u);
}
#endif

}  // namespace
}  // namespace armbench::server
