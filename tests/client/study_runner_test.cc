// RunSweep over one channel: the same results in-process and over three armbench-server
// replicas (round_robin), one of them killed mid-study; interrupts; errors that stop a sweep.

#include "client/study_runner.h"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "client/connection.h"

extern char** environ;

namespace armbench::client {
namespace {

namespace fs = std::filesystem;

std::vector<v1::SweepRun> MimoRuns(int n, double duration) {
  std::vector<v1::SweepRun> runs;
  for (int i = 0; i < n; ++i) {
    v1::SweepRun& run = runs.emplace_back();
    run.set_point(i);
    run.set_variant("proposed");
    run.set_key(absl::StrCat("k", i));
    v1::SimulateRequest& r = *run.mutable_request();
    r.set_preset("paper-mimo2");
    r.set_summary_only(true);
    r.mutable_options()->set_duration(duration);
    r.mutable_controller()->mutable_proposed()->set_k(40.0 + 5.0 * i);  // every point differs
  }
  return runs;
}

// A replica: armbench-server on 127.0.0.1:0, its port read from its log.
struct Replica {
  pid_t pid{0};
  int port{0};
};

std::optional<Replica> StartReplica(const fs::path& log) {
  std::vector<std::string> args = {ARMBENCH_SERVER_BINARY, "--listen", "127.0.0.1:0",
                                   "--workers", "1", "--grace-period", "1"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  Replica r;
  const int rc = posix_spawn(&r.pid, ARMBENCH_SERVER_BINARY, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return std::nullopt;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    const std::string s = text.str();
    const std::size_t at = s.find("(port ");
    if (at != std::string::npos && s.find(')', at) != std::string::npos) {
      r.port = std::stoi(s.substr(at + 6));
      return r;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(r.pid, SIGKILL);
  waitpid(r.pid, nullptr, 0);
  return std::nullopt;
}

// The Sweep calls the replica logging to `log` has open: the calls whose start it logged
// ("sweep r…: N runs, …") and not yet their end ("sweep r… end: …").
int OpenSweeps(const fs::path& log) {
  std::ifstream in(log);
  int started = 0;
  int ended = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.find("] sweep ") == std::string::npos) continue;
    if (line.find(" end: ") != std::string::npos) ++ended;
    else if (line.find(" runs, ") != std::string::npos) ++started;
  }
  return started - ended;
}

std::map<std::int64_t, v1::SweepResponse> Collect(Connection& c,
                                                  const std::vector<v1::SweepRun>& runs,
                                                  SweepOptions options, absl::Status* status,
                                                  const std::function<void(int)>& after = {}) {
  std::map<std::int64_t, v1::SweepResponse> got;
  int count = 0;
  *status = RunSweep(c.stub(), runs, options, [&](const v1::SweepResponse& r) {
    EXPECT_TRUE(got.emplace(r.point(), r).second) << "point " << r.point() << " answered twice";
    if (after) after(++count);
    return absl::OkStatus();
  });
  return got;
}

TEST(RunSweep, ThreeReplicasOneKilledMidStudyGiveTheInProcessResults) {
  const fs::path dir = fs::temp_directory_path() / absl::StrCat("armbench_replicas_", getpid());
  fs::create_directories(dir);
  std::vector<Replica> replicas;
  for (int i = 0; i < 3; ++i) {
    auto r = StartReplica(dir / absl::StrCat("replica", i, ".log"));
    ASSERT_TRUE(r.has_value()) << "replica " << i << " did not start";
    replicas.push_back(*r);
  }
  std::vector<std::string> targets;
  for (const Replica& r : replicas) targets.push_back(absl::StrCat("127.0.0.1:", r.port));
  const std::vector<v1::SweepRun> runs = MimoRuns(18, 0.5);

  auto remote = Connection::Open(absl::StrJoin(targets, ","));
  ASSERT_TRUE(remote.ok()) << remote.status();
  SweepStats stats;
  SweepOptions options;
  options.concurrency = 6;  // two calls per replica: the killed one has calls in flight
  options.stats = &stats;
  absl::Status status;
  bool killed = false;
  const auto got = Collect(**remote, runs, options, &status, [&](int finished) {
    if (finished != 3 || killed) return;
    // Kill a replica that has a call not yet answered (which one round_robin gave the next
    // calls depends on timing: a fixed choice could find it idle, and nothing to retry). With
    // one worker a replica answers one call at a time, and a call it has answered logs its end
    // a moment later: of two open calls, one at least is unanswered. One open call is the
    // fallback (it may be the one just answered; under the sanitizers' slowness it was, now and
    // then, and the study had nothing to retry).
    std::size_t victim = 1;
    bool found = false;
    for (int need : {2, 1}) {
      for (int attempt = 0; attempt < 100 && !found; ++attempt) {
        for (std::size_t i = 0; i < replicas.size() && !found; ++i) {
          if (OpenSweeps(dir / absl::StrCat("replica", i, ".log")) >= need) {
            victim = i;
            found = true;
          }
        }
        if (!found) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      if (found) break;
    }
    killed = true;
    kill(replicas[victim].pid, SIGKILL);
  });
  ASSERT_TRUE(killed);
  EXPECT_TRUE(status.ok()) << status;
  EXPECT_EQ(got.size(), runs.size());
  EXPECT_GE(stats.retries.load(), 1) << "the killed replica's calls were not retried";

  auto local = Connection::Open("");
  ASSERT_TRUE(local.ok());
  SweepOptions one;
  one.concurrency = 2;
  absl::Status local_status;
  const auto expected = Collect(**local, runs, one, &local_status);
  ASSERT_TRUE(local_status.ok()) << local_status;
  ASSERT_EQ(expected.size(), runs.size());
  for (const auto& [point, r] : expected) {
    ASSERT_TRUE(got.contains(point));
    const v1::SweepResponse& g = got.at(point);
    EXPECT_EQ(g.summary().reason(), r.summary().reason()) << point;
    EXPECT_EQ(g.summary().steps(), r.summary().steps()) << point;
    ASSERT_EQ(g.summary().metrics().size(), r.summary().metrics().size()) << point;
    for (const auto& [name, value] : r.summary().metrics()) {
      EXPECT_EQ(g.summary().metrics().at(name), value) << point << " " << name;  // bit for bit
    }
  }
  for (const Replica& r : replicas) kill(r.pid, SIGTERM);
  for (const Replica& r : replicas) waitpid(r.pid, nullptr, 0);
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

TEST(RunSweep, AnInterruptStopsItKeepingWhatFinished) {
  auto c = Connection::Open("");
  ASSERT_TRUE(c.ok());
  std::atomic<bool> interrupted{false};
  SweepOptions options;
  options.concurrency = 2;
  options.interrupted = &interrupted;
  std::vector<v1::SweepRun> runs = MimoRuns(2, 0.2);
  for (v1::SweepRun run : MimoRuns(6, 60.0)) {  // long: still running at the interrupt
    run.set_point(run.point() + 2);
    runs.push_back(run);
  }
  absl::Status status;
  const auto start = std::chrono::steady_clock::now();
  const auto got = Collect(**c, runs, options, &status, [&](int finished) {
    if (finished == 2) interrupted = true;
  });
  EXPECT_TRUE(absl::IsCancelled(status)) << status;
  EXPECT_EQ(got.size(), 2u);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30));
}

TEST(RunSweep, ABadPointStopsTheSweepWithTheServersMessage) {
  auto c = Connection::Open("");
  ASSERT_TRUE(c.ok());
  std::vector<v1::SweepRun> runs = MimoRuns(3, 0.1);
  runs[1].mutable_request()->mutable_controller()->mutable_proposed()->set_k(-1);
  absl::Status status;
  Collect(**c, runs, SweepOptions(), &status);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("runs[0].request.controller.proposed.k: must be > 0, got -1"),
            std::string::npos)
      << status;
}

TEST(RunSweep, BatchesOfSeveralRunsPerCallAnswerEveryRun) {
  auto c = Connection::Open("");
  ASSERT_TRUE(c.ok());
  SweepOptions options;
  options.runs_per_call = 4;
  absl::Status status;
  const auto got = Collect(**c, MimoRuns(10, 0.1), options, &status);
  EXPECT_TRUE(status.ok()) << status;
  EXPECT_EQ(got.size(), 10u);
}

TEST(Retryable, OnlyWhatAnotherReplicaCanCure) {
  EXPECT_TRUE(Retryable(grpc::StatusCode::UNAVAILABLE));
  EXPECT_TRUE(Retryable(grpc::StatusCode::RESOURCE_EXHAUSTED));
  EXPECT_FALSE(Retryable(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_FALSE(Retryable(grpc::StatusCode::UNIMPLEMENTED));
}

}  // namespace
}  // namespace armbench::client
