// The server over loopback TCP: exclusive ports, health, shutdown, and the binary's signals.

#include "server/server.h"

#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <future>
#include <string>
#include <thread>
#include <tuple>

#include "google/protobuf/dynamic_message.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/generic/generic_stub.h"
#include "scenarios/presets.h"
#include "sim/simulation.h"
#include "tests/server/test_server.h"

// GCC says it builds with ASan by __SANITIZE_ADDRESS__, clang by __has_feature.
#if defined(__SANITIZE_ADDRESS__)
#define ARMBENCH_UNDER_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ARMBENCH_UNDER_SANITIZER 1
#endif
#endif
#ifndef ARMBENCH_UNDER_SANITIZER
#define ARMBENCH_UNDER_SANITIZER 0
#endif

extern char** environ;

namespace armbench::server {
namespace {

using ::testing::HasSubstr;
using testing::ShortArm3;
using testing::TestOptions;

ServerOptions TcpOptions() {
  ServerOptions o = TestOptions();
  o.listen = "127.0.0.1:0";  // any free port
  return o;
}

std::shared_ptr<grpc::Channel> TcpChannel(int port) {
  return grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                             grpc::InsecureChannelCredentials());
}

grpc::health::v1::HealthCheckResponse::ServingStatus Health(
    const std::shared_ptr<grpc::Channel>& channel, const std::string& service = "") {
  auto stub = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = stub->Check(&context, request, &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return response.status();
}

TEST(ServerTest, SimulateOverLoopbackTcpMatchesTheLibraryBitForBit) {
  auto server = testing::StartServer(TcpOptions());
  ASSERT_NE(server, nullptr);
  ASSERT_GT(server->port(), 0);
  auto stub = v1::ArmBench::NewStub(TcpChannel(server->port()));
  const auto streamed = testing::Simulate(*stub, ShortArm3(2.0));
  ASSERT_TRUE(streamed.status.ok()) << streamed.status.error_message();

  scenarios::Scenario s = *scenarios::FindPreset("paper-arm3");
  s.options.duration = 2.0;
  auto simulation = sim::Simulation::Create(s);
  ASSERT_TRUE(simulation.ok());
  sim::Trajectory direct(**simulation);
  const sim::RunResult result = (*simulation)->Run(&direct);
  ASSERT_EQ(streamed.run.columns.size(), (*simulation)->signals().size());
  for (int i = 0; i < streamed.run.header.signals_size(); ++i) {
    const auto& column = *direct.column(streamed.run.header.signals(i).name());
    const auto& got = streamed.run.columns[static_cast<std::size_t>(i)];
    ASSERT_EQ(got.size(), column.size());
    EXPECT_EQ(std::memcmp(got.data(), column.data(), got.size() * sizeof(double)), 0)
        << streamed.run.header.signals(i).name();
  }
  EXPECT_EQ(streamed.run.summary.metrics().at("rms_e"), *result.metrics.rms_e);
}

TEST(ServerTest, ASecondServerOnATakenPortFailsAtStart) {
  auto first = testing::StartServer(TcpOptions());
  ASSERT_NE(first, nullptr);
  ServerOptions o = TcpOptions();
  o.listen = "127.0.0.1:" + std::to_string(first->port());
  auto second = Server::Start(o);
  ASSERT_FALSE(second.ok());
  EXPECT_THAT(std::string(second.status().message()),
              HasSubstr("cannot listen on " + o.listen));
  // The first one still serves.
  EXPECT_EQ(Health(TcpChannel(first->port())),
            grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST(ServerTest, HealthServesTheServiceByName) {
  auto server = testing::StartServer(TcpOptions());
  ASSERT_NE(server, nullptr);
  EXPECT_EQ(Health(TcpChannel(server->port()), "armbench.v1.ArmBench"),
            grpc::health::v1::HealthCheckResponse::SERVING);
}

// What server reflection lists, asked the way generic tools (grpcurl) ask: a
// ServerReflectionInfo stream with list_services. The messages come from the reflection
// library's generated descriptors, built dynamically (Debian ships no reflection headers).
std::vector<std::string> ReflectedServices(const std::shared_ptr<grpc::Channel>& channel) {
  namespace pb = google::protobuf;
  const pb::DescriptorPool* pool = pb::DescriptorPool::generated_pool();
  const pb::Descriptor* request_type =
      pool->FindMessageTypeByName("grpc.reflection.v1alpha.ServerReflectionRequest");
  const pb::Descriptor* response_type =
      pool->FindMessageTypeByName("grpc.reflection.v1alpha.ServerReflectionResponse");
  if (request_type == nullptr || response_type == nullptr) return {"no reflection descriptors"};
  pb::DynamicMessageFactory factory(pool);
  std::unique_ptr<pb::Message> request(factory.GetPrototype(request_type)->New());
  request->GetReflection()->SetString(request.get(),
                                      request_type->FindFieldByName("list_services"), "*");
  std::string bytes = request->SerializeAsString();

  grpc::GenericStub stub(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  auto call = stub.PrepareCall(
      &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  void* tag = nullptr;
  bool ok = false;
  const auto step = [&](int id) {
    return cq.Next(&tag, &ok) && ok && tag == reinterpret_cast<void*>(id);
  };
  call->StartCall(reinterpret_cast<void*>(1));
  if (!step(1)) return {"start failed"};
  grpc::Slice slice(bytes);
  grpc::ByteBuffer out(&slice, 1);
  call->Write(out, reinterpret_cast<void*>(2));
  if (!step(2)) return {"write failed"};
  grpc::ByteBuffer in;
  call->Read(&in, reinterpret_cast<void*>(3));
  if (!step(3)) return {"read failed"};
  std::vector<grpc::Slice> slices;
  (void)in.Dump(&slices);
  std::string received;
  for (const grpc::Slice& piece : slices) {
    received.append(reinterpret_cast<const char*>(piece.begin()), piece.size());
  }
  std::unique_ptr<pb::Message> response(factory.GetPrototype(response_type)->New());
  if (!response->ParseFromString(received)) return {"unparsable response"};
  call->WritesDone(reinterpret_cast<void*>(4));
  step(4);
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(5));
  step(5);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }

  std::vector<std::string> names;
  const pb::Reflection* r = response->GetReflection();
  const pb::Message& list =
      r->GetMessage(*response, response_type->FindFieldByName("list_services_response"));
  const pb::FieldDescriptor* services = list.GetDescriptor()->FindFieldByName("service");
  for (int i = 0; i < list.GetReflection()->FieldSize(list, services); ++i) {
    const pb::Message& service = list.GetReflection()->GetRepeatedMessage(list, services, i);
    names.push_back(service.GetReflection()->GetString(
        service, service.GetDescriptor()->FindFieldByName("name")));
  }
  return names;
}

TEST(ServerTest, ReflectionListsTheServiceForGenericTools) {
  auto server = testing::StartServer(TcpOptions());
  ASSERT_NE(server, nullptr);
  EXPECT_THAT(ReflectedServices(TcpChannel(server->port())),
              ::testing::IsSupersetOf({"armbench.v1.ArmBench", "grpc.health.v1.Health"}));
}

// A stream that is live when shutdown begins: health goes NOT_SERVING and new calls are refused
// during the grace period, then the stream is cancelled and ends with a summary.
TEST(ServerTest, ShutdownWhileStreamingDrainsThenCancelsWithinTheGracePeriod) {
  ServerOptions o = TcpOptions();
  o.grace_period = 1.0;
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  auto channel = TcpChannel(server->port());
  auto stub = v1::ArmBench::NewStub(channel);

  grpc::ClientContext context;
  v1::SimulateRequest long_run = ShortArm3(20.0);
  long_run.mutable_options()->set_chunk_samples(50);
  auto reader = stub->Simulate(&context, long_run);
  v1::SimulateResponse response;
  ASSERT_TRUE(reader->Read(&response));
  ASSERT_TRUE(reader->Read(&response));  // streaming

  const auto begun = std::chrono::steady_clock::now();
  auto shutdown = std::async(std::launch::async, [&] { server->Shutdown(); });
  // During the grace period: NOT_SERVING, and new calls are refused.
  while (Health(channel) != grpc::health::v1::HealthCheckResponse::NOT_SERVING) {
    std::this_thread::yield();
  }
  const auto refused = testing::Simulate(*stub, ShortArm3(0.05));
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::UNAVAILABLE);

  testing::CollectedRun rest;
  while (reader->Read(&response)) rest.AddResponse(response);
  const grpc::Status status = reader->Finish();
  shutdown.get();
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begun).count();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
  ASSERT_TRUE(rest.has_summary);
  EXPECT_EQ(rest.summary.reason(), v1::END_REASON_CANCELLED);
  EXPECT_LT(rest.summary.end_time(), 20.0);
  // Not a speed bound: shutdown waits the grace period, then at most 0.5 s for the cancelled
  // streams' summaries (this client reads, so its stream ends well within that).
  EXPECT_LT(took, o.grace_period + 1.0);
}

// Starts a run with far more data than the transport and the stream's queue can hold (600,000
// samples in 50-sample chunks), reads two messages and from then on reads nothing. Null if the
// stream did not start.
std::unique_ptr<grpc::ClientReader<v1::SimulateResponse>> StartThenStopReading(
    v1::ArmBench::Stub& stub, grpc::ClientContext& context) {
  v1::SimulateRequest request = ShortArm3(60.0);
  request.mutable_options()->set_decimation(1);
  request.mutable_options()->set_chunk_samples(50);
  auto reader = stub.Simulate(&context, request);
  v1::SimulateResponse response;
  if (!reader->Read(&response) || !reader->Read(&response)) return nullptr;
  return reader;
}

// A client that stops reading: its run blocks on the full stream and its handler in Write. The
// cancellation at the end of the grace period must still reach both (TryCancel + closing the
// queue), so shutdown takes the grace period plus a bounded allowance, not gRPC's own deadline.
TEST(ServerTest, ShutdownWithAStalledReaderEndsWithinTheGracePeriodPlusASecond) {
  ServerOptions o = TcpOptions();
  o.grace_period = 1.0;
  o.stall_timeout = 0;  // never: the shutdown alone must free the stream
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  auto stub = v1::ArmBench::NewStub(TcpChannel(server->port()));

  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  auto reader = StartThenStopReading(*stub, context);
  ASSERT_NE(reader, nullptr);
  v1::SimulateResponse response;

  const auto begun = std::chrono::steady_clock::now();
  server->Shutdown();
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begun).count();
  // The grace period, 0.5 s for summaries nobody reads, then the abort: bounded, not gRPC's
  // own shutdown deadline.
  EXPECT_LT(took, o.grace_period + 1.5);
  EXPECT_EQ(server->service().pool().pending(), 0);
  EXPECT_EQ(server->service().live_calls(), 0);
  while (reader->Read(&response)) {  // what the transport holds, then the reset stream
  }
  EXPECT_FALSE(reader->Finish().ok());
}

// A client that neither reads nor cancels: after --stall-timeout its call is cancelled and its
// worker freed for the next call (here the only worker, with no queue).
TEST(ServerTest, AStalledClientIsCancelledAfterTheStallTimeoutAndFreesItsWorker) {
  ServerOptions o = TcpOptions();
  o.workers = 1;
  o.max_queue = 0;
  o.stall_timeout = 0.5;
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  auto stub = v1::ArmBench::NewStub(TcpChannel(server->port()));

  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  auto reader = StartThenStopReading(*stub, context);
  ASSERT_NE(reader, nullptr);
  v1::SimulateResponse response;

  // Admitted as soon as the stalled run parks on its full stream (before, only once the
  // watchdog had cancelled it). Bounded, not a speed bound.
  const auto begun = std::chrono::steady_clock::now();
  testing::SimulateResult next;
  do {
    grpc::ClientContext within;
    within.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    next = testing::Simulate(*stub, ShortArm3(0.05), &within);
    if (next.status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  } while (next.status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED &&
           std::chrono::steady_clock::now() - begun < std::chrono::seconds(10));
  EXPECT_TRUE(next.status.ok()) << next.status.error_message();

  // Still not reading: the watchdog (asleep until the write's deadline) cancels the call after
  // 0.5 s without progress, and its run ends. Only then does this client read what its
  // transport holds.
  EXPECT_TRUE(server->service().WaitIdle(std::chrono::steady_clock::now() +
                                         std::chrono::seconds(30)));
  while (reader->Read(&response)) {
  }
  const grpc::Status stalled = reader->Finish();
  EXPECT_EQ(stalled.error_code(), grpc::StatusCode::CANCELLED) << stalled.error_message();
}

// 600,000 samples in 1000-sample (~220 KB) messages: far more than the transport buffers.
v1::SimulateRequest LargeMessages() {
  v1::SimulateRequest request = ShortArm3(60.0);
  request.mutable_options()->set_decimation(1);
  request.mutable_options()->set_chunk_samples(1000);
  return request;
}

// A client that reads one message per 0.25 s under a 1 s stall timeout (one per second under
// 3 s, scaled down) streams on. The server sees a reader's
// progress only when its writes complete, i.e. when the client's HTTP/2 window updates arrive;
// a gRPC client sends the update for what it has read only with its next write, or once half
// its BDP-grown window (about 20 of these messages) is free. Without the server's pings (every
// stall timeout / 4, whose acks are such writes) this reader would be cancelled as stalled after
// ~15 reads. (This client shares the server's poller, so its
// connection is read at once, as a Python or callback-API client's is; a C++ sync client in a
// process of its own reads it only inside a waiting call or at gRPC's 5 s backup poll: docs/operations.md.)
TEST(ServerTest, ASteadySlowReaderIsNeverTakenForStalled) {
  ServerOptions o = TcpOptions();
  o.stall_timeout = 1.0;
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  auto stub = v1::ArmBench::NewStub(TcpChannel(server->port()));
  grpc::ClientContext slow;
  slow.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  auto reader = stub->Simulate(&slow, LargeMessages());
  v1::SimulateResponse response;
  // Not a read until the writer waits on this client (its window full and the run parked), so
  // that the slow reads below hold the stream back at any build's speed (ASan's runs are ~10×
  // slower than release and would otherwise spend the reads filling the window).
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (server->service().pool().parked() == 0 && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_GT(server->service().pool().parked(), 0) << "the writer never waited on the client";
  constexpr auto kReadEvery = std::chrono::milliseconds(250);
  constexpr int kReads = 20;  // 5 s: five stall timeouts
  int read = 0, parked_seen = 0;
  for (; read < kReads && reader->Read(&response); ++read) {
    ASSERT_FALSE(response.has_summary()) << response.summary().detail();
    std::this_thread::sleep_for(kReadEvery);
    // The run parks while its writer waits on this client: proof that the writes do wait.
    if (server->service().pool().parked() > 0) ++parked_seen;
  }
  EXPECT_EQ(read, kReads) << "the slow reader's stream ended early";
  // How many of the reads find it parked is the build's speed, not the server's behaviour: under
  // ASan, with another test beside it, a resumed run computes through several reads (10 of 20
  // seen). That the reader held the writer back at all is what makes this reader slow.
  EXPECT_GT(parked_seen, 0) << "the stream was not held back by the reader";
  EXPECT_EQ(server->service().live_calls(), 1);
  slow.TryCancel();
  while (reader->Read(&response)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
}

// The same stream to a client that stops reading: cancelled after the stall timeout, not
// before, and its worker is free again.
TEST(ServerTest, AClientThatStopsReadingIsCancelledNotBeforeTheStallTimeout) {
  ServerOptions o = TcpOptions();
  o.stall_timeout = 1.0;
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  auto stub = v1::ArmBench::NewStub(TcpChannel(server->port()));
  grpc::ClientContext silent;
  silent.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  const auto begun = std::chrono::steady_clock::now();  // no write can wait before this
  auto stopped = stub->Simulate(&silent, LargeMessages());
  v1::SimulateResponse response;
  ASSERT_TRUE(stopped->Read(&response));
  while (server->service().live_calls() > 0 &&
         std::chrono::steady_clock::now() - begun < std::chrono::seconds(30)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begun).count();
  EXPECT_EQ(server->service().live_calls(), 0);
  EXPECT_GE(took, o.stall_timeout);
  EXPECT_TRUE(server->service().pool().WaitIdle(std::chrono::steady_clock::now() +
                                                std::chrono::seconds(10)));
  while (stopped->Read(&response)) {
  }
  EXPECT_EQ(stopped->Finish().error_code(), grpc::StatusCode::CANCELLED);
}

// Shutdown cancels a run mid-chunk: the samples it recorded are all delivered before its
// summary, and the summary counts exactly those (the partial last chunk included).
TEST(ServerTest, ShutdownDeliversEveryRecordedSampleBeforeTheSummary) {
  ServerOptions o = TcpOptions();
  o.grace_period = 0.3;
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  auto stub = v1::ArmBench::NewStub(TcpChannel(server->port()));

  grpc::ClientContext simulate_context;
  v1::SimulateRequest long_run = ShortArm3(20.0);
  long_run.mutable_options()->set_chunk_samples(997);  // a partial chunk at any cancellation
  auto simulate = stub->Simulate(&simulate_context, long_run);
  grpc::ClientContext compare_context;
  v1::CompareRequest compare;
  compare.set_preset("paper-arm3");
  compare.mutable_options()->set_duration(20.0);
  compare.mutable_options()->set_chunk_samples(997);
  compare.add_runs()->mutable_controller()->mutable_pd();
  auto compared = stub->Compare(&compare_context, compare);
  v1::SimulateResponse first;
  ASSERT_TRUE(simulate->Read(&first));  // both streams are live
  v1::CompareResponse compare_first;
  ASSERT_TRUE(compared->Read(&compare_first));

  auto shutdown = std::async(std::launch::async, [&] { server->Shutdown(); });
  testing::CollectedRun simulated;
  simulated.AddResponse(first);
  v1::SimulateResponse response;
  testing::CollectedRun compared_run;
  compared_run.AddResponse(compare_first);
  v1::CompareResponse compare_response;
  // Both read to their ends (alternately: neither stream may stall behind the other).
  bool simulate_open = true, compare_open = true;
  while (simulate_open || compare_open) {
    if (simulate_open && (simulate_open = simulate->Read(&response))) {
      simulated.AddResponse(response);
    }
    if (compare_open && (compare_open = compared->Read(&compare_response))) {
      compared_run.AddResponse(compare_response);
    }
  }
  EXPECT_EQ(simulate->Finish().error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(compared->Finish().error_code(), grpc::StatusCode::UNAVAILABLE);
  shutdown.get();
  for (const testing::CollectedRun* run : {&simulated, &compared_run}) {
    ASSERT_TRUE(run->has_summary);
    EXPECT_EQ(run->summary.reason(), v1::END_REASON_CANCELLED);
    std::int64_t delivered = 0;
    for (std::size_t i = 0; i < run->chunk_sizes.size(); ++i) {
      EXPECT_EQ(run->chunk_starts[i], delivered);  // contiguous, nothing skipped
      delivered += run->chunk_sizes[i];
    }
    EXPECT_GT(delivered, 0);
    EXPECT_EQ(run->summary.samples(), delivered);
    EXPECT_EQ(static_cast<std::int64_t>(run->columns[0].size()), delivered);
  }
}

// A channel of its own connection (gRPC shares one connection between equal channels).
std::shared_ptr<grpc::Channel> OwnConnection(int port) {
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(port),
                                   grpc::InsecureChannelCredentials(), args);
}

// One connection holds at most --workers + --max-queue-per-connection runs
// once it holds any (default: half of --max-queue), so a greedy client cannot take every queue
// slot: its next call is refused naming the flag while another connection is still admitted.
TEST(ServerTest, OneConnectionTakesAtMostItsShareOfTheQueue) {
  ServerOptions o = TcpOptions();
  o.workers = 1;
  o.max_queue = 4;  // -1 (the default): 2 queue slots per connection
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  auto greedy = v1::ArmBench::NewStub(OwnConnection(server->port()));
  constexpr int kHeld = 3;  // the worker's run and its 2 queue slots
  v1::SimulateRequest long_run = ShortArm3(20.0);
  long_run.mutable_options()->set_chunk_samples(50);
  grpc::ClientContext contexts[kHeld];
  std::unique_ptr<grpc::ClientReader<v1::SimulateResponse>> readers[kHeld];
  v1::SimulateResponse response;
  // Admitted: on the pool (a run sends its header only once it starts on the one worker, which
  // the first holds for its whole run), a sync point on the pool's own counts.
  const auto admitted = [&](int n) {
    return server->service().pool().WaitUntil(
        [n](const WorkerPool::Counts& c) { return c.pending + c.parked == n; },
        std::chrono::steady_clock::now() + std::chrono::seconds(60));
  };
  for (int i = 0; i < kHeld; ++i) {
    contexts[i].set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
    readers[i] = greedy->Simulate(&contexts[i], long_run);
    ASSERT_TRUE(admitted(i + 1)) << i;
  }
  const auto refused = testing::Simulate(*greedy, ShortArm3(0.05));
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(refused.status.error_message(), HasSubstr("--max-queue-per-connection 2"));
  EXPECT_THAT(refused.status.error_message(), HasSubstr("this connection: it holds 3 runs"));
  // Another connection is still admitted (into the queue slots the greedy one cannot take).
  auto other = v1::ArmBench::NewStub(OwnConnection(server->port()));
  grpc::ClientContext other_context;
  other_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  auto other_reader = other->Simulate(&other_context, long_run);
  EXPECT_TRUE(admitted(kHeld + 1));
  for (auto& context : contexts) context.TryCancel();
  other_context.TryCancel();
  for (auto& reader : readers) {
    while (reader->Read(&response)) {
    }
    reader->Finish();
  }
  while (other_reader->Read(&response)) {
  }
  EXPECT_EQ(other_reader->Finish().error_code(), grpc::StatusCode::CANCELLED);  // not refused
  EXPECT_TRUE(server->service().pool().WaitIdle(std::chrono::steady_clock::now() +
                                                std::chrono::seconds(30)));
}

// Clients that never read hold no worker and no queue slot while an ordinary request waits:
// their runs park on their full streams (the stall timeout, far away here, would free them
// only after 60 s).
TEST(ServerTest, NeverReadingClientsDoNotKeepAnOrdinaryRequestWaiting) {
  ServerOptions o = TcpOptions();
  o.workers = 1;
  o.max_queue = 1;
  o.stall_timeout = 60;
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  // Three clients, each on its own connection (one connection holds at most its share).
  auto first_stub = v1::ArmBench::NewStub(OwnConnection(server->port()));
  auto second_stub = v1::ArmBench::NewStub(OwnConnection(server->port()));
  auto stub = v1::ArmBench::NewStub(OwnConnection(server->port()));
  grpc::ClientContext first_context, second_context;
  first_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  second_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
  auto first = StartThenStopReading(*first_stub, first_context);
  ASSERT_NE(first, nullptr);
  auto second = StartThenStopReading(*second_stub, second_context);
  ASSERT_NE(second, nullptr);

  // Retried while refused, within a bound far below the stall timeout.
  const auto begun = std::chrono::steady_clock::now();
  testing::SimulateResult ordinary;
  do {
    ordinary = testing::Simulate(*stub, ShortArm3(0.05));
    if (ordinary.status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  } while (ordinary.status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED &&
           std::chrono::steady_clock::now() - begun < std::chrono::seconds(30));
  EXPECT_TRUE(ordinary.status.ok()) << ordinary.status.error_message();
  EXPECT_EQ(ordinary.run.summary.reason(), v1::END_REASON_COMPLETED);
  first_context.TryCancel();
  second_context.TryCancel();
  v1::SimulateResponse response;
  while (first->Read(&response)) {
  }
  while (second->Read(&response)) {
  }
  first->Finish();
  second->Finish();
}

TEST(ServerTest, ShutdownWithoutRunsIsImmediateAndIdempotent) {
  ServerOptions o = TcpOptions();
  o.grace_period = 30.0;  // without a stream there is nothing to wait for
  auto server = testing::StartServer(o);
  ASSERT_NE(server, nullptr);
  auto channel = TcpChannel(server->port());
  ASSERT_EQ(Health(channel), grpc::health::v1::HealthCheckResponse::SERVING);

  const auto begun = std::chrono::steady_clock::now();
  server->Shutdown();
  server->Shutdown();
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begun).count();
  EXPECT_LT(took, o.grace_period);  // the grace period was not waited out

  // Stopped: a call fails instead of being served (or hanging).
  auto stub = v1::ArmBench::NewStub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  v1::ListPresetsResponse presets;
  const grpc::Status status = stub->ListPresets(&context, {}, &presets);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
}

#ifdef ARMBENCH_SERVER_BINARY
// The binary: serves, and on SIGTERM drains and exits 0; a second one on its port exits 1.
pid_t Spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ), 0);
  return pid;
}

int ExitCode(pid_t pid) {
  int status = 0;
  EXPECT_EQ(waitpid(pid, &status, 0), pid);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST(ServerBinaryTest, ExitsZeroOnSigtermAndRefusesATakenPort) {
  // A free port: bind one, note it, let it go.
  int port = 0;
  {
    auto probe = testing::StartServer(TcpOptions());
    ASSERT_NE(probe, nullptr);
    port = probe->port();
  }
  const std::string listen = "127.0.0.1:" + std::to_string(port);
  const pid_t server = Spawn({ARMBENCH_SERVER_BINARY, "--listen", listen, "--workers", "1",
                              "--grace-period", "0.5", "--log-level", "warn"});
  auto channel = TcpChannel(port);
  ASSERT_TRUE(channel->WaitForConnected(std::chrono::system_clock::now() +
                                        std::chrono::seconds(60)));
  EXPECT_EQ(Health(channel), grpc::health::v1::HealthCheckResponse::SERVING);

  const pid_t second = Spawn({ARMBENCH_SERVER_BINARY, "--listen", listen});
  EXPECT_EQ(ExitCode(second), 1);

  ASSERT_EQ(kill(server, SIGTERM), 0);
  EXPECT_EQ(ExitCode(server), 0);
}

// gRPC 1.51 never accepts again on a listener that hit EMFILE. Under a low file limit, idle
// connections exhaust it; the binary must then exit with status 75 (restart me) rather than
// stay alive and deaf (fresh clients would time out for good).
TEST(ServerBinaryTest, ExitsToBeRestartedWhenItsListenerRunsOutOfFileHandles) {
#if ARMBENCH_UNDER_SANITIZER
  // UBSan's vptr check probes memory through a pipe: in a process out of descriptors it calls
  // valid objects invalid (gRPC's completion-queue tags, fmt's buffers) and halts the server.
  // A vptr suppressions file handed to that server passed three runs alone and failed in the
  // whole pass, so the test does not run there. make test runs it.
  GTEST_SKIP() << "starves the server of descriptors, which UBSan's vptr check needs";
#endif
  int port = 0;
  {
    auto probe = testing::StartServer(TcpOptions());
    ASSERT_NE(probe, nullptr);
    port = probe->port();
  }
  const pid_t server = Spawn({ARMBENCH_SERVER_BINARY, "--listen",
                              "127.0.0.1:" + std::to_string(port), "--workers", "1",
                              "--grace-period", "0.5", "--max-open-files", "64",
                              "--log-level", "critical"});
  auto channel = TcpChannel(port);
  ASSERT_TRUE(channel->WaitForConnected(std::chrono::system_clock::now() +
                                        std::chrono::seconds(60)));
  EXPECT_EQ(Health(channel), grpc::health::v1::HealthCheckResponse::SERVING);
  // 100 idle loopback connections: more than the 64 handles the server may hold.
  std::vector<int> connections;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  for (int i = 0; i < 100; ++i) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    ASSERT_GE(fd, 0);
    if (connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0) {
      connections.push_back(fd);
    } else {
      close(fd);
    }
  }
  // Bounded wait for the exit (the grace period plus shutdown), not a speed bound.
  int status = 0;
  pid_t waited = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while ((waited = waitpid(server, &status, WNOHANG)) == 0 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (const int fd : connections) close(fd);
  if (waited == 0) {
    kill(server, SIGKILL);
    waitpid(server, &status, 0);
    FAIL() << "the server neither recovered nor exited";
  }
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 75);  // EX_TEMPFAIL: armbench-server asks to be restarted
}

TEST(ServerBinaryTest, RefusesAListenValueGrpcWouldMisread) {
  for (const char* bad : {"", "127.0.0.1", "127.0.0.1:99999"}) {
    const pid_t server = Spawn({ARMBENCH_SERVER_BINARY, "--listen", bad});
    EXPECT_NE(ExitCode(server), 0) << "--listen '" << bad << "'";
  }
}

// A C++ sync client's progress reaches the server only when it polls (at worst gRPC's 5 s backup
// poll), so a stall timeout of 3 s would cancel a steady reader of one message per second. Such a
// timeout is refused at start, naming the flag and the bound (`timeout` bounds a binary that
// started anyway: exit 124, no message).
TEST(ServerBinaryTest, RefusesAStallTimeoutBelowWhatASyncClientCanAnswer) {
  const std::string command = std::string("timeout 20 ") + ARMBENCH_SERVER_BINARY +
                              " --listen 127.0.0.1:0 --stall-timeout 3 2>&1";
  const testing::CommandResult r = testing::RunCommand(command);
  const std::string& text = r.output;
  ASSERT_TRUE(r.exited) << text;
  EXPECT_EQ(r.code, 105) << text;  // CLI11's validation failure
  EXPECT_THAT(text, HasSubstr("--stall-timeout"));
  EXPECT_THAT(text, HasSubstr("must be 0 (never) or >= 10 s, got 3"));
}

// The flags are checked by the options' own bounds (server/options.h), in the same words
// ServerOptions::Validate and Server::Start use.
TEST(ServerBinaryTest, RefusesAFlagOutOfItsBoundInTheOptionsOwnWords) {
  for (const auto& [flag, value, message] :
       {std::tuple{"--workers", "0", "--workers: must be >= 1, got 0"},
        {"--grace-period", "inf", "--grace-period: must be finite, got inf"},
        {"--max-duration", "0", "--max-duration: must be > 0, got 0"}}) {
    const testing::CommandResult r = testing::RunCommand(
        std::string("timeout 20 ") + ARMBENCH_SERVER_BINARY + " --listen 127.0.0.1:0 " + flag +
        " " + value + " 2>&1");
    ASSERT_TRUE(r.exited) << r.output;
    EXPECT_EQ(r.code, 105) << r.output;  // CLI11's validation failure
    EXPECT_THAT(r.output, HasSubstr(message));
  }
}
#endif

}  // namespace
}  // namespace armbench::server
