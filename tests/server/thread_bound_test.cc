// The server's threads do not grow with its open calls: the callback API serves every call from
// gRPC's fixed pool and the runs from the worker pool's fixed threads, so 200 calls cost no more
// threads than 20 (no handler thread per call).
#include <dirent.h>
#include <malloc.h>

#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tests/server/test_server.h"

namespace armbench::server {
namespace {

using testing::StartServer;
using testing::TestOptions;

// This process's threads (/proc/self/task), the server's and the test's client's together.
int ProcessThreads() {
  DIR* dir = opendir("/proc/self/task");
  if (dir == nullptr) return -1;
  int n = 0;
  while (const dirent* entry = readdir(dir)) {
    if (entry->d_name[0] != '.') ++n;
  }
  closedir(dir);
  return n;
}

// This process's threads by name (/proc/self/task/*/comm).
std::map<std::string, int> ThreadsByName() {
  std::map<std::string, int> names;
  DIR* dir = opendir("/proc/self/task");
  if (dir == nullptr) return names;
  while (const dirent* entry = readdir(dir)) {
    if (entry->d_name[0] == '.') continue;
    std::ifstream comm(std::string("/proc/self/task/") + entry->d_name + "/comm");
    std::string name;
    std::getline(comm, name);
    ++names[name];
  }
  closedir(dir);
  return names;
}

// This process's resident memory [MB] (VmRSS).
double RssMb() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmRSS:") {
      double kb = 0;
      status >> kb;
      return kb / 1024;
    }
    status.ignore(1 << 10, '\n');
  }
  return -1;
}

struct OpenFigures {
  int threads_idle{0};   // the server started, no call yet
  int threads_open{0};   // `calls` calls open
  double rss_idle_mb{0};
  double rss_open_mb{0};
  int admitted{0};       // live calls (their runs parked on clients that do not read)
  std::map<std::string, int> threads_by_name;  // with `calls` open
};


// `calls` Simulate calls opened at once over 10 connections by clients that never read, on a
// `server` of 2 workers and a queue of 16 (the rest refused at once). The figures are read
// once every call has either registered (admitted, its run computing or
// parked on its full stream) or ended (refused).
OpenFigures OpenCalls(Server* server, int calls) {
  OpenFigures figures;
  malloc_trim(0);  // what an earlier round freed does not count against this one
  figures.threads_idle = ProcessThreads();
  figures.rss_idle_mb = RssMb();
  constexpr int kConnections = 10;
  std::vector<std::unique_ptr<v1::ArmBench::Stub>> stubs;
  for (int i = 0; i < kConnections; ++i) {
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // a connection of its own
    stubs.push_back(v1::ArmBench::NewStub(grpc::CreateCustomChannel(
        "127.0.0.1:" + std::to_string(server->port()), grpc::InsecureChannelCredentials(),
        args)));
  }
  v1::SimulateRequest request = testing::ShortArm3(20);  // 2,000,000 steps: never done here
  request.mutable_options()->set_decimation(1);           // every step a sample: streams fill
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<std::unique_ptr<grpc::ClientReader<v1::SimulateResponse>>> readers;
  const std::uint64_t ended_before = server->service().calls().ended_calls();
  for (int i = 0; i < calls; ++i) {
    contexts.push_back(std::make_unique<grpc::ClientContext>());
    readers.push_back(stubs[static_cast<std::size_t>(i % kConnections)]->Simulate(
        contexts.back().get(), request));
  }
  // Every call admitted or refused: a sync point on the server's own counts (1 ms steps).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  const auto settled = [&] {
    const auto ended = server->service().calls().ended_calls() - ended_before;
    const int live = server->service().live_calls();
    const WorkerPool& pool = server->service().pool();
    // Every admitted run started (parked on its full stream, or, beyond the parking places,
    // blocked on it in its worker) or queued behind workers that are all so blocked: a run that
    // parked early gave its admission to a later call, which may wait there for good.
    const int queued = pool.pending() - pool.running();
    return live + static_cast<int>(ended) == calls &&
           (queued == 0 || pool.running() == pool.workers()) &&
           pool.running() + pool.parked() + queued == live;
  };
  while (!settled() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_TRUE(settled()) << "live " << server->service().live_calls() << ", ended "
                         << server->service().calls().ended_calls() - ended_before
                         << ", pending " << server->service().pool().pending() << ", running "
                         << server->service().pool().running() << ", parked "
                         << server->service().pool().parked();
  figures.threads_open = ProcessThreads();
  figures.threads_by_name = ThreadsByName();
  figures.rss_open_mb = RssMb();
  figures.admitted = server->service().live_calls();
  for (auto& context : contexts) context->TryCancel();
  for (auto& reader : readers) reader->Finish();
  EXPECT_TRUE(server->service().WaitIdle(std::chrono::steady_clock::now() +
                                         std::chrono::seconds(30)));
  // Every call of this round counted ended (OnDone comes after the registry let it go), so the
  // next round counts its own.
  while (server->service().calls().ended_calls() - ended_before < static_cast<std::uint64_t>(calls) &&
         std::chrono::steady_clock::now() < deadline + std::chrono::seconds(30)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return figures;
}

TEST(ThreadBound, TwoHundredOpenCallsCostNoMoreThreadsThanTwenty) {
  ServerOptions options = TestOptions();
  options.listen = "127.0.0.1:0";
  options.workers = 2;
  options.max_queue = 16;
  auto server = StartServer(options);
  ASSERT_NE(server, nullptr);
  // gRPC starts some of its threads as work first comes (its executor, its event engine's
  // pool: bounded by the machine, not by the calls); a first round lets them start, so the two
  // rounds compared differ only in their calls.
  OpenCalls(server.get(), 200);
  const OpenFigures twenty = OpenCalls(server.get(), 20);
  const OpenFigures two_hundred = OpenCalls(server.get(), 200);
  std::printf("threads: idle %d, 20 calls open %d; idle %d, 200 calls open %d; admitted %d / %d; "
              "RSS (server and client) per call opened %.1f KB (20) and %.1f KB (200)\n",
              twenty.threads_idle, twenty.threads_open, two_hundred.threads_idle,
              two_hundred.threads_open, twenty.admitted, two_hundred.admitted,
              1024 * (twenty.rss_open_mb - twenty.rss_idle_mb) / 20,
              1024 * (two_hundred.rss_open_mb - two_hundred.rss_idle_mb) / 200);
  // Admitted: --workers 2 + --max-queue 16 slots, and as many parking places (a run parked on
  // its client frees its slot); the rest were refused.
  for (const OpenFigures* f : {&twenty, &two_hundred}) {
    EXPECT_GE(f->admitted, 18);
    EXPECT_LE(f->admitted, 36);
  }
  // A thread per call would add 180 between the two. The server's threads are the worker
  // pool's (workers + parking places, fixed at start), the watchdog's, and gRPC's own.
  EXPECT_LE(two_hundred.threads_open, twenty.threads_open);
  EXPECT_EQ(two_hundred.threads_by_name, twenty.threads_by_name);
}

}  // namespace
}  // namespace armbench::server
