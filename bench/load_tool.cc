// armbench_load: a hostile client's load against an armbench-server binary (descriptor
// exhaustion, huge requests, slow readers, stall attacks, stream floods, calls held open; and
// Control, Sweep and Stability at the server's edge: --scenario issue28), with their figures.
// Loopback only; every scenario starts its own server (so its RSS and its file limit are its
// own), is bounded in calls and in time, and stops the server at the end.
//
//   armbench_load --server-binary build/server/armbench-server [--scenario all|emfile|segments|
//                 slow-reader|stall-attack|flood|sweep-flood|open-calls|silent-control]
//                 [--flood-calls 20000] [--sweep-flood-calls 2000] [--flood-rounds 4]
//
// Figures: recovery after EMFILE (or the exit status when the server exits to be restarted),
// RSS and time of a 100,000-segment request (and its rejection latency with the worker busy),
// when a steady slow reader is cancelled, the wait of an ordinary request under a stall attack,
// RSS before and after each round of a stream flood (Simulate, and Sweep) with the server's CPU
// per call, and when a Control client that never answers frees its worker.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <future>
#include <iterator>
#include <sstream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "CLI/CLI.hpp"
#include "armbench/v1/armbench.grpc.pb.h"
#include "grpcpp/grpcpp.h"

namespace {

using Clock = std::chrono::steady_clock;
using armbench::v1::ArmBench;

// How long a started server may take to answer (longer under heaptrack or valgrind).
double start_timeout_s = 10;
// Extra flags for the flood scenarios' servers (--flood-server-flag), e.g. to compare limits.
std::vector<std::string> flood_server_flags;
// How long a flood round lets the server settle before its RSS is read [s].
double flood_settle_s = 2;
// With --check-flood-rss: how long after a round's calls its RSS may take to fall to the bound,
// read every 0.25 s once flood_settle_s passed [s] (a server starved of CPU, e.g. by a niced
// run beside a busy machine, drains its calls seconds late); 0: flood_settle_s only.
double flood_settle_max_s = 0;
// --check-flood-rss: the largest RSS a flood round may leave once it settled [MB]; 0: no check.
double check_flood_rss_mb = 0;
// The largest RSS a flood round left once it settled [MB] (for the check).
double flood_settled_rss_mb = 0;
// Ordinary calls (a short summary-only Simulate every 0.2 s from a second connection) that
// failed during the stream flood's rounds, for --check-flood-ordinary.
int flood_ordinary_failed = 0;
// The started servers' --log-level (debug shows gRPC's own tracers, GRPC_TRACE).
std::string server_log_level = "warn";

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A free loopback port (bound to 0, read back, released).
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t len = sizeof(a);
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  close(fd);
  return ntohs(a.sin_port);
}

// One armbench-server child on 127.0.0.1.
class ServerProcess {
 public:
  ServerProcess(const std::string& binary, std::vector<std::string> flags, rlim_t nofile = 0)
      : port_(FreePort()) {
    flags.insert(flags.begin(), {binary, "--listen", "127.0.0.1:" + std::to_string(port_),
                                 "--log-level", server_log_level});
    pid_ = fork();
    if (pid_ == 0) {
      if (nofile > 0) {
        const rlimit limit{nofile, nofile};
        setrlimit(RLIMIT_NOFILE, &limit);
      }
      std::vector<char*> argv;
      for (std::string& f : flags) argv.push_back(f.data());
      argv.push_back(nullptr);
      execv(binary.c_str(), argv.data());
      _exit(127);
    }
  }
  ~ServerProcess() { Stop(); }

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  pid_t pid() const { return pid_; }

  // Waits until the server answers ListPresets (true) or `timeout` passes.
  bool WaitReady(double timeout_s) {
    const auto t0 = Clock::now();
    while (Since(t0) < timeout_s) {
      if (Ping(0.5)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

  // A fresh connection's ListPresets within `timeout_s`.
  bool Ping(double timeout_s) const {
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);  // a new connection, not a shared one
    auto stub = ArmBench::NewStub(
        grpc::CreateCustomChannel(address(), grpc::InsecureChannelCredentials(), args));
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::milliseconds(static_cast<int>(timeout_s * 1e3)));
    armbench::v1::ListPresetsResponse response;
    return stub->ListPresets(&ctx, {}, &response).ok();
  }

  // VmRSS / VmHWM [MB] of the server.
  double RssMb(const char* key = "VmRSS:") const {
    std::ifstream status("/proc/" + std::to_string(pid_) + "/status");
    std::string line;
    while (std::getline(status, line)) {
      if (line.rfind(key, 0) == 0) return std::stod(line.substr(std::strlen(key))) / 1024.0;
    }
    return -1;
  }

  // The server's thread count (/proc/PID/status).
  int Threads() const {
    std::ifstream status("/proc/" + std::to_string(pid_) + "/status");
    std::string line;
    while (std::getline(status, line)) {
      if (line.rfind("Threads:", 0) == 0) return std::stoi(line.substr(8));
    }
    return -1;
  }

  // User + system CPU time the server has used [s] (/proc/PID/stat, fields 14 and 15).
  double CpuSeconds() const {
    std::ifstream stat("/proc/" + std::to_string(pid_) + "/stat");
    std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
    // The command name (field 2) may hold spaces: count fields after its closing parenthesis.
    const auto close = text.rfind(')');
    if (close == std::string::npos) return -1;
    std::istringstream rest(text.substr(close + 2));
    std::string field;
    double ticks = 0;
    for (int i = 3; i <= 15 && rest >> field; ++i) {
      if (i >= 14) ticks += std::stod(field);
    }
    return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
  }

  // The exit status if the server has exited (waits up to `timeout_s`), else nullopt.
  std::optional<int> WaitExit(double timeout_s) {
    const auto t0 = Clock::now();
    while (pid_ > 0) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      if (Since(t0) >= timeout_s) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return std::nullopt;
  }

  void Stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    if (!WaitExit(15)) {
      kill(pid_, SIGKILL);
      WaitExit(5);
    }
  }

 private:
  int port_;
  pid_t pid_{-1};
};

// `bdp_probe` false: the channel's receive window stays at 64 KB (gRPC grows it by probing).
std::unique_ptr<ArmBench::Stub> NewStub(const std::string& address, bool own_connection,
                                        bool bdp_probe = true) {
  grpc::ChannelArguments args;
  if (own_connection) args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  if (!bdp_probe) args.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  args.SetMaxReceiveMessageSize(-1);
  return ArmBench::NewStub(
      grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args));
}

armbench::v1::SimulateRequest Arm3(double duration) {
  armbench::v1::SimulateRequest r;
  r.set_preset("paper-arm3");
  r.mutable_options()->set_duration(duration);
  return r;
}

// ---- 1: file handles -------------------------------------------------------------------------

// Reads a Simulate stream to its end; its status.
grpc::Status ReadToEnd(grpc::ClientReader<armbench::v1::SimulateResponse>& reader) {
  armbench::v1::SimulateResponse r;
  while (reader.Read(&r)) {
  }
  return reader.Finish();
}

// Sends `request` (read to its end) until the server admits it or `timeout_s` pass, waiting
// `retry` between RESOURCE_EXHAUSTED answers, which it counts in `refusals`.
grpc::Status SimulateUntilAdmitted(ArmBench::Stub& stub,
                                   const armbench::v1::SimulateRequest& request, double timeout_s,
                                   std::chrono::milliseconds retry, int* refusals) {
  const auto t0 = Clock::now();
  grpc::Status status;
  while (Since(t0) < timeout_s) {
    grpc::ClientContext ctx;
    status = ReadToEnd(*stub.Simulate(&ctx, request));
    if (status.error_code() != grpc::StatusCode::RESOURCE_EXHAUSTED) break;
    ++*refusals;
    std::this_thread::sleep_for(retry);
  }
  return status;
}

void Emfile(const std::string& binary) {
  constexpr rlim_t kLimit = 64;
  constexpr int kConnections = 100;
  std::printf("\n[1] EMFILE: server under RLIMIT_NOFILE %d, %d idle loopback connections\n",
              static_cast<int>(kLimit), kConnections);
  ServerProcess server(binary, {"--workers", "1"}, kLimit);
  if (!server.WaitReady(start_timeout_s)) {
    std::printf("    server did not start\n");
    return;
  }
  std::vector<int> fds;
  for (int i = 0; i < kConnections; ++i) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<uint16_t>(std::stoi(server.address().substr(10))));
    if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0) fds.push_back(fd);
    else close(fd);
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  for (int fd : fds) close(fd);
  std::printf("    %zu connections opened and closed\n", fds.size());
  const auto t0 = Clock::now();
  for (double at : {0.0, 5.0, 15.0}) {
    while (Since(t0) < at) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (auto code = server.WaitExit(0)) {
      std::printf("    +%.0f s: the server exited with status %d (to be restarted)\n", Since(t0),
                  *code);
      return;
    }
    const bool served = server.Ping(2.0);
    std::printf("    +%.0f s: a fresh client is %s\n", at, served ? "served" : "NOT served (timeout)");
    if (served) return;
  }
  if (auto code = server.WaitExit(5)) {
    std::printf("    the server exited with status %d\n", *code);
  } else {
    std::printf("    the server is still running but does not accept: a supervisor cannot tell\n");
  }
}

// ---- 2: segments -------------------------------------------------------------------------------

armbench::v1::SimulateRequest ManySegments(int n) {
  armbench::v1::SimulateRequest r = Arm3(0.01);
  r.set_summary_only(true);
  auto* faults = r.mutable_faults();
  auto* actuator = faults->add_actuators();
  for (int i = 0; i < n; ++i) {
    auto* s = actuator->add_segments();
    s->set_t_start(i * 1e-3);
    s->set_t_end((i + 1) * 1e-3);
    s->set_rho("0.5+0.1*sin(t)");
    s->set_epsilon("0.01*cos(t)");
  }
  faults->add_actuators();
  faults->add_actuators();
  return r;
}

void Segments(const std::string& binary) {
  constexpr int kSegments = 100000;
  const auto request = ManySegments(kSegments);
  std::printf("\n[2] %d fault segments in one request (%.1f MB)\n", kSegments,
              static_cast<double>(request.ByteSizeLong()) / 1e6);
  {
    ServerProcess server(binary, {"--workers", "1", "--max-request-bytes", "16777216"});
    if (!server.WaitReady(start_timeout_s)) return;
    const double before = server.RssMb();
    auto stub = NewStub(server.address(), true);
    grpc::ClientContext ctx;
    const auto t0 = Clock::now();
    const grpc::Status status = ReadToEnd(*stub->Simulate(&ctx, request));
    std::printf("    idle server: %s after %.3f s; RSS %.0f MB before, peak %.0f MB\n",
                status.ok() ? "OK" : ("code " + std::to_string(status.error_code()) + " '" +
                                      status.error_message().substr(0, 100) + "'").c_str(),
                Since(t0), before, server.RssMb("VmHWM:"));
  }
  {
    ServerProcess server(binary, {"--workers", "1", "--max-queue", "0", "--max-request-bytes",
                                  "16777216"});
    if (!server.WaitReady(start_timeout_s)) return;
    // The only worker busy with a long run.
    auto busy_stub = NewStub(server.address(), true);
    grpc::ClientContext busy_ctx;
    auto busy_request = Arm3(600);  // outlasts the measurement; cancelled after it
    busy_request.set_summary_only(true);
    auto busy = busy_stub->Simulate(&busy_ctx, busy_request);
    armbench::v1::SimulateResponse header;
    busy->Read(&header);
    const double before = server.RssMb();
    auto stub = NewStub(server.address(), true);
    grpc::ClientContext ctx;
    const auto t0 = Clock::now();
    const grpc::Status status = ReadToEnd(*stub->Simulate(&ctx, request));
    std::printf("    worker busy: code %d after %.3f s (rejection latency); RSS %.0f MB before, "
                "peak %.0f MB\n",
                status.error_code(), Since(t0), before, server.RssMb("VmHWM:"));
    busy_ctx.TryCancel();
    busy->Finish();
  }
}

// ---- 3: a steady slow reader ----------------------------------------------------------------

// `polling`: a thread of the client's process waits on a completion queue meanwhile, which
// (epoll1: one poller for the process) keeps the client's connection read between its Read()s,
// as the Python client's channel thread and the callback API do. Without it, a C++ sync client
// reads its socket only inside a call that has to wait, or at gRPC's backup poll (every 5 s,
// GRPC_CLIENT_CHANNEL_BACKUP_POLL_INTERVAL_MS): it answers the server's pings, and sends the
// window updates for what it has read, no sooner. True when the reader did not stream on (the
// server cancelled it, or the server did not start).
bool SlowReader(const std::string& binary, int chunk_samples, double interval, double stall,
                bool polling, double bound, bool bdp_probe = true) {
  std::printf("\n[3] a %s reader taking one message (%d samples) per %.2f s, --stall-timeout "
              "%g%s\n",
              polling ? "polling" : "sync C++", chunk_samples, interval, stall,
              bdp_probe ? "" : ", BDP probing off");
  std::ostringstream stall_flag;
  stall_flag << stall;
  ServerProcess server(binary, {"--stall-timeout", stall_flag.str()});
  if (!server.WaitReady(start_timeout_s)) {
    std::printf("    server did not start\n");
    return true;
  }
  std::atomic<bool> stop_polling{false};
  std::thread poller;
  if (polling) {
    poller = std::thread([&stop_polling] {
      grpc::CompletionQueue cq;
      void* tag = nullptr;
      bool ok = false;
      while (!stop_polling) {
        cq.AsyncNext(&tag, &ok, std::chrono::system_clock::now() + std::chrono::milliseconds(50));
      }
      cq.Shutdown();
      while (cq.Next(&tag, &ok)) {
      }
    });
  }
  auto stub = NewStub(server.address(), true, bdp_probe);
  grpc::ClientContext ctx;
  // Every step recorded: far more messages than the client's window holds, so the server's
  // writes wait on the reader (at the default decimation the whole run fits in the window and
  // the reader is never waited on).
  auto request = Arm3(60);
  request.mutable_options()->set_decimation(1);
  request.mutable_options()->set_chunk_samples(chunk_samples);
  auto reader = stub->Simulate(&ctx, request);
  armbench::v1::SimulateResponse r;
  const auto t0 = Clock::now();
  int messages = 0;
  std::int64_t slow_bytes = 0, drained_bytes = 0;  // gRPC framing (5 bytes) included
  bool ended = false;
  while (Since(t0) < bound) {
    if (!reader->Read(&r)) {
      ended = true;
      break;
    }
    ++messages;
    slow_bytes += static_cast<std::int64_t>(r.ByteSizeLong()) + 5;
    if (r.has_summary()) {
      std::printf("    summary at %.1f s: reason %d '%s'\n", Since(t0), r.summary().reason(),
                  r.summary().detail().c_str());
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(interval));
  }
  // A call the server cancelled still delivers what the client's transport holds (megabytes),
  // and a sync client sees the reset only once it has read that: read on at full speed for a
  // while, then its status tells.
  const double slow_for = Since(t0);
  const auto drain_start = Clock::now();
  while (!ended && Since(drain_start) < 5.0) {
    ended = !reader->Read(&r);
    if (!ended) {
      ++messages;
      drained_bytes += static_cast<std::int64_t>(r.ByteSizeLong()) + 5;
    }
  }
  // What the client's transport held once the slow reads ended: what a server that has
  // stopped sending (cancelled the call) had sent beyond what was read.
  std::printf("    read slowly: %.2f MB; then at full speed: %.2f MB%s\n",
              static_cast<double>(slow_bytes) / 1e6, static_cast<double>(drained_bytes) / 1e6,
              ended ? " (all the transport held)" : "");
  if (!ended) ctx.TryCancel();
  const grpc::Status status = reader->Finish();
  const bool by_server = status.error_message().find("server side") != std::string::npos;
  if (status.ok()) {
    std::printf("    the run completed (%d messages): not taken for stalled\n", messages);
  } else if (!by_server) {
    std::printf("    still streaming after %.0f s read slowly and 5 s at full speed (%d "
                "messages): not taken for stalled\n",
                slow_for, messages);
  } else {
    std::printf("    cancelled by the server (seen at %.1f s, after %d messages): code %d '%s'\n",
                Since(t0), messages, status.error_code(), status.error_message().c_str());
  }
  stop_polling = true;
  if (poller.joinable()) poller.join();
  return !status.ok() && by_server;
}

// ---- 4: a stall attack ------------------------------------------------------------------------

void StallAttack(const std::string& binary) {
  constexpr int kAttackers = 18;
  std::printf("\n[4] %d never-reading streams, --stall-timeout 10, --workers 2 --max-queue 16; "
              "the wait of an ordinary request\n",
              kAttackers);
  ServerProcess server(binary, {"--stall-timeout", "10", "--workers", "2", "--max-queue", "16"});
  if (!server.WaitReady(start_timeout_s)) return;
  struct Attacker {
    std::unique_ptr<ArmBench::Stub> stub;
    grpc::ClientContext ctx;
    std::unique_ptr<grpc::ClientReader<armbench::v1::SimulateResponse>> reader;
  };
  std::vector<std::unique_ptr<Attacker>> attackers;
  for (int i = 0; i < kAttackers; ++i) {
    auto a = std::make_unique<Attacker>();
    a->stub = NewStub(server.address(), true);
    // Every step recorded (100 kHz): far more data than the transport buffers, so the stream
    // is full within a fraction of a second (at 1 kHz a 20 s run fits in the buffers whole).
    auto heavy = Arm3(20);
    heavy.mutable_options()->set_decimation(1);
    a->reader = a->stub->Simulate(&a->ctx, heavy);
    attackers.push_back(std::move(a));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  auto stub = NewStub(server.address(), true);
  auto ordinary = Arm3(0.05);
  ordinary.set_summary_only(true);
  const auto t0 = Clock::now();
  int refusals = 0;
  const grpc::Status status =
      SimulateUntilAdmitted(*stub, ordinary, 120, std::chrono::milliseconds(100), &refusals);
  std::printf("    ordinary request: code %d after %.1f s (%d RESOURCE_EXHAUSTED retries)\n",
              status.error_code(), Since(t0), refusals);
  for (auto& a : attackers) a->ctx.TryCancel();
  for (auto& a : attackers) a->reader->Finish();
}

// ---- 5: a stream flood ------------------------------------------------------------------------

// `calls` calls opened and reset at once by kFloodThreads threads on one connection, `rounds`
// times; per round the server's RSS before and after (once it settled), its peak, and its CPU
// time per call. `open_and_reset(stub)` opens one call and resets it.
template <class OpenAndReset>
void FloodRounds(const ServerProcess& server, ArmBench::Stub& stub, int calls, int rounds,
                 const OpenAndReset& open_and_reset) {
  constexpr int kFloodThreads = 8;
  for (int round = 0; round < rounds; ++round) {
    const double rss_before = server.RssMb();
    const double cpu_before = server.CpuSeconds();
    const auto t0 = Clock::now();
    std::atomic<int> next{0};
    std::vector<std::thread> threads;
    for (int k = 0; k < kFloodThreads; ++k) {
      threads.emplace_back([&] {
        while (next.fetch_add(1) < calls && Since(t0) < 120) open_and_reset(stub);
      });
    }
    for (std::thread& t : threads) t.join();
    const double took = Since(t0);
    const int made = std::min(next.load(), calls);
    const auto ended = Clock::now();
    std::this_thread::sleep_for(std::chrono::duration<double>(flood_settle_s));  // and trim
    while (check_flood_rss_mb > 0 && server.RssMb() > check_flood_rss_mb &&
           Since(ended) < flood_settle_max_s) {
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    const double settled_after = Since(ended);
    const double cpu = server.CpuSeconds() - cpu_before;
    const double rss = server.RssMb();
    flood_settled_rss_mb = std::max(flood_settled_rss_mb, rss);
    // Drained: the server used under 10 ms of CPU in a quarter second (up to 10 s more), so
    // the RSS then is what the round left, not calls still being torn down.
    double cpu_seen = server.CpuSeconds();
    for (const auto give_up = Clock::now() + std::chrono::seconds(10); Clock::now() < give_up;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
      const double cpu_now = server.CpuSeconds();
      if (cpu_now - cpu_seen < 0.01) break;
      cpu_seen = cpu_now;
    }
    std::printf("    round %d: %d calls in %.1f s; server CPU %.2f s (%.0f us per call); "
                "RSS %.0f -> %.0f MB %.1f s later, %.0f MB once drained %.1f s later (peak so "
                "far %.0f MB), %d threads\n",
                round + 1, made, took, cpu, 1e6 * cpu / std::max(1, made), rss_before, rss,
                settled_after, server.RssMb(), Since(ended), server.RssMb("VmHWM:"),
                server.Threads());
  }
}

void Flood(const std::string& binary, int calls, int rounds) {
  std::printf("\n[5] one connection opening and resetting %d Simulate calls, %d rounds; an "
              "ordinary Simulate every 0.2 s from a second connection meanwhile\n",
              calls, rounds);
  ServerProcess server(binary, flood_server_flags);
  if (!server.WaitReady(start_timeout_s)) return;
  auto stub = NewStub(server.address(), true);  // one channel: one connection
  std::printf("    RSS at start: %.0f MB\n", server.RssMb());
  // The other client: its calls must all succeed while the flood goes on (one greedy
  // connection must not starve the others).
  std::atomic<bool> flooding{true};
  // Each ordinary call starts at its 0.2 s tick whether or not the earlier ones have ended (a
  // call that waits behind the flood must not lower the count sent), on its own thread; at most
  // kMaxOrdinary of them.
  constexpr int kMaxOrdinary = 1000;
  std::mutex ordinary_mu;  // guards ordinary_failures, ordinary_took, first_failure
  std::atomic<int> ordinary_sent{0};
  std::string ordinary_failures;
  std::vector<double> ordinary_took;  // each ordinary call's wall time, start to status [s]
  std::string first_failure;          // the first failed ordinary call's message
  std::thread ordinary([&] {
    auto other = NewStub(server.address(), true);
    auto short_run = Arm3(0.05);
    short_run.set_summary_only(true);
    std::vector<std::thread> in_flight;
    auto next = Clock::now();
    while (flooding && static_cast<int>(in_flight.size()) < kMaxOrdinary) {
      in_flight.emplace_back([&] {
        const auto started = Clock::now();
        grpc::ClientContext ctx;
        ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
        auto reader = other->Simulate(&ctx, short_run);
        armbench::v1::SimulateResponse response;
        while (reader->Read(&response)) {
        }
        const grpc::Status status = reader->Finish();
        ++ordinary_sent;
        std::lock_guard lock(ordinary_mu);
        ordinary_took.push_back(Since(started));
        if (!status.ok()) {
          ++flood_ordinary_failed;
          ordinary_failures += " " + std::to_string(status.error_code());
          if (first_failure.empty()) first_failure = status.error_message();
        }
      });
      next += std::chrono::milliseconds(200);
      std::this_thread::sleep_until(next);  // the client's pace, not an ordering of events
    }
    for (std::thread& t : in_flight) t.join();
  });
  const auto request = Arm3(20);
  FloodRounds(server, *stub, calls, rounds, [&](ArmBench::Stub& s) {
    grpc::ClientContext ctx;
    auto reader = s.Simulate(&ctx, request);
    ctx.TryCancel();
    reader->Finish();
  });
  flooding = false;
  ordinary.join();
  std::sort(ordinary_took.begin(), ordinary_took.end());
  const auto took_at = [&](double quantile) {
    if (ordinary_took.empty()) return 0.0;
    return ordinary_took[static_cast<std::size_t>(
        quantile * static_cast<double>(ordinary_took.size() - 1))];
  };
  std::printf("    ordinary calls from a second connection during the rounds: %d sent, %d "
              "failed%s%s; wall time median %.3f s, 90%% %.3f s, max %.3f s\n",
              ordinary_sent.load(), flood_ordinary_failed,
              ordinary_failures.empty() ? "" : ", codes",
              ordinary_failures.c_str(), took_at(0.5), took_at(0.9), took_at(1.0));
  if (!first_failure.empty()) std::printf("    the first failure: %s\n", first_failure.c_str());
  // The same with a call that is no run at all: what the transport and gRPC keep per call.
  std::printf("    the same connection, %d ListPresets calls opened and reset per round:\n", calls);
  FloodRounds(server, *stub, calls, 1, [&](ArmBench::Stub& s) {
    grpc::ClientContext ctx;
    armbench::v1::ListPresetsRequest request_presets;
    armbench::v1::ListPresetsResponse response;
    std::promise<void> done;
    s.async()->ListPresets(&ctx, &request_presets, &response,
                           [&done](const grpc::Status&) { done.set_value(); });
    ctx.TryCancel();
    done.get_future().wait();
  });
  stub.reset();  // the connection closes
  std::this_thread::sleep_for(std::chrono::seconds(3));
  std::printf("    the flooding connection closed: RSS %.0f MB\n", server.RssMb());
}

// ---- 5c: calls held open -----------------------------------------------------------------------

// `calls` Control calls opened over 10 connections and left without a ControlStart (each waits
// up to 10 s for it): the server's threads and RSS while they are open, against its idle
// figures (the threads must not grow with the open calls).
void OpenCalls(const std::string& binary, int calls) {
  constexpr int kConnections = 10;
  std::printf("\n[5c] %d calls held open (Control without a ControlStart) over %d connections, "
              "--workers 2 --max-queue 16\n",
              calls, kConnections);
  ServerProcess server(binary, {"--workers", "2", "--max-queue", "16"});
  if (!server.WaitReady(start_timeout_s)) return;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // settled
  const int idle_threads = server.Threads();
  const double idle_rss = server.RssMb();
  std::vector<std::unique_ptr<ArmBench::Stub>> stubs;
  for (int i = 0; i < kConnections; ++i) stubs.push_back(NewStub(server.address(), true));
  struct Open {
    grpc::ClientContext ctx;
    std::unique_ptr<grpc::ClientReaderWriter<armbench::v1::ControlRequest,
                                             armbench::v1::ControlResponse>>
        stream;
  };
  std::vector<std::unique_ptr<Open>> open;
  for (int i = 0; i < calls; ++i) {
    auto o = std::make_unique<Open>();
    o->ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    o->stream = stubs[static_cast<std::size_t>(i % kConnections)]->Control(&o->ctx);
    open.push_back(std::move(o));
  }
  std::this_thread::sleep_for(std::chrono::seconds(2));  // the server takes them up
  const int threads = server.Threads();
  const double rss = server.RssMb();
  std::printf("    server threads: %d idle, %d with %d calls open; RSS %.1f -> %.1f MB (%.1f KB "
              "per open call)\n",
              idle_threads, threads, calls, idle_rss, rss, 1e3 * (rss - idle_rss) / calls);
  int refused = 0;
  for (auto& o : open) {
    o->ctx.TryCancel();
    if (o->stream->Finish().error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) ++refused;
  }
  std::printf("    of them refused RESOURCE_EXHAUSTED (before being cancelled): %d\n", refused);
}

// ---- 5b: a Sweep flood ------------------------------------------------------------------------

void SweepFlood(const std::string& binary, int calls, int rounds) {
  constexpr int kRuns = 16;
  std::printf("\n[5b] one connection opening and resetting %d Sweep calls of %d runs, %d rounds\n",
              calls, kRuns, rounds);
  ServerProcess server(binary, flood_server_flags);
  if (!server.WaitReady(start_timeout_s)) return;
  auto stub = NewStub(server.address(), true);
  std::printf("    RSS at start: %.0f MB\n", server.RssMb());
  armbench::v1::SweepRequest request;
  for (int i = 0; i < kRuns; ++i) {
    auto* run = request.add_runs();
    run->set_point(i);
    *run->mutable_request() = Arm3(20);
    run->mutable_request()->mutable_options()->set_control_period(1e-3 * (i + 1));
  }
  FloodRounds(server, *stub, calls, rounds, [&](ArmBench::Stub& s) {
    grpc::ClientContext ctx;
    auto reader = s.Sweep(&ctx, request);
    ctx.TryCancel();
    reader->Finish();
  });
}

// ---- 5c: a Control client that never answers ---------------------------------------------------

void SilentControl(const std::string& binary) {
  constexpr double kTickTimeout = 3.0;
  std::printf("\n[5c] a Control client that sends its start and never answers (tick_timeout %.0f "
              "s), --workers 1 --max-queue 0\n",
              kTickTimeout);
  ServerProcess server(binary, {"--workers", "1", "--max-queue", "0"});
  if (!server.WaitReady(start_timeout_s)) return;
  auto stub = NewStub(server.address(), true);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  auto stream = stub->Control(&ctx);
  armbench::v1::ControlRequest start;
  start.mutable_start()->set_preset("paper-arm3");
  start.mutable_start()->mutable_options()->set_duration(20);
  start.mutable_start()->set_summary_only(true);
  start.mutable_start()->set_tick_timeout(kTickTimeout);
  const auto t0 = Clock::now();
  stream->Write(start);
  // An ordinary request retried while refused: admitted once the silent client's worker slot
  // is free (parked while it thinks, or released at the tick timeout).
  std::thread ordinary([&] {
    auto other = NewStub(server.address(), true);
    auto request = Arm3(0.05);
    request.set_summary_only(true);
    int refusals = 0;
    const grpc::Status status =
        SimulateUntilAdmitted(*other, request, 30, std::chrono::milliseconds(50), &refusals);
    std::printf("    an ordinary request: code %d after %.2f s (%d RESOURCE_EXHAUSTED retries)\n",
                status.error_code(), Since(t0), refusals);
  });
  armbench::v1::ControlResponse response;
  std::string reason;
  while (stream->Read(&response)) {
    if (response.has_summary()) reason = response.summary().detail();
  }
  const grpc::Status status = stream->Finish();
  std::printf("    the silent call ended after %.2f s: code %d '%s' (summary: '%s')\n", Since(t0),
              status.error_code(), status.error_message().c_str(), reason.c_str());
  ordinary.join();
  // The worker is free again: how long after the call ended (the client learns of the end
  // when the server cancels the call, a moment before its handler has unwound).
  auto request = Arm3(0.05);
  request.set_summary_only(true);
  const auto t1 = Clock::now();
  int refusals = 0;
  const grpc::Status after =
      SimulateUntilAdmitted(*stub, request, 10, std::chrono::milliseconds(5), &refusals);
  std::printf("    after it: a request is answered code %d %.3f s later (%d RESOURCE_EXHAUSTED "
              "first)\n",
              after.error_code(), Since(t1), refusals);
}

// ---- Control, Sweep and Stability at the server's edge (--scenario issue28) -------------------

// A Control client that never reads beside an ordinary Simulate, --workers 1.
void NonReadingControl(const std::string& binary, double stall_timeout) {
  std::printf("\n[28.4] a Control client that never reads (it answers every tick blindly), "
              "--workers 1 --stall-timeout %g; the wait of an ordinary 0.05 s Simulate\n",
              stall_timeout);
  ServerProcess server(binary,
                       {"--workers", "1", "--stall-timeout", std::to_string(stall_timeout)});
  if (!server.WaitReady(start_timeout_s)) return;
  auto stub = NewStub(server.address(), true);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(600));
  auto stream = stub->Control(&ctx);
  armbench::v1::ControlRequest start;
  start.mutable_start()->set_preset("paper-arm3");
  start.mutable_start()->mutable_options()->set_duration(600);
  start.mutable_start()->mutable_options()->set_decimation(1);
  start.mutable_start()->mutable_options()->set_chunk_samples(1000);
  stream->Write(start);
  armbench::v1::ControlResponse header;
  if (!stream->Read(&header)) {
    std::printf("    the Control call ended at once: %s\n",
                stream->Finish().error_message().c_str());
    return;
  }
  std::thread answers([&] {
    armbench::v1::ControlRequest answer;
    answer.mutable_action()->mutable_u()->Resize(3, 0.0);
    for (std::int64_t tick = 0;; ++tick) {
      answer.mutable_action()->set_tick(tick);
      if (!stream->Write(answer)) return;
    }
  });
  std::this_thread::sleep_for(std::chrono::seconds(1));  // the client's window fills
  auto other = NewStub(server.address(), true);
  auto request = Arm3(0.05);
  request.set_summary_only(true);
  const auto t0 = Clock::now();
  int refusals = 0;
  const grpc::Status status =
      SimulateUntilAdmitted(*other, request, stall_timeout + 60, std::chrono::milliseconds(50),
                            &refusals);
  std::printf("    the ordinary Simulate: code %d after %.2f s (%d RESOURCE_EXHAUSTED retries)\n",
              status.error_code(), Since(t0), refusals);
  ctx.TryCancel();
  answers.join();
  armbench::v1::ControlResponse rest;
  while (stream->Read(&rest)) {
  }
  const grpc::Status ended = stream->Finish();
  std::printf("    the Control call: code %d '%s'\n", ended.error_code(),
              ended.error_message().c_str());
}

// Answers that do not follow the lockstep (each observation answered twice; 5,000
// answers sent at once, none echoing its tick). Over the server's answer: the applied u1 of the
// first ticks (the run's `u` column), which shows where the answers went.
void Lockstep(const std::string& binary) {
  std::printf("\n[28.5] Control answers out of lockstep: the call's end and the u1 applied at "
              "ticks 0-5\n");
  ServerProcess server(binary, {"--workers", "1"});
  if (!server.WaitReady(start_timeout_s)) return;
  auto stub = NewStub(server.address(), true);
  const auto run = [&](const char* name, bool twice) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    auto stream = stub->Control(&ctx);
    armbench::v1::ControlRequest start;
    start.mutable_start()->set_preset("paper-arm3");
    start.mutable_start()->mutable_options()->set_duration(0.01);
    start.mutable_start()->mutable_options()->set_decimation(1);
    stream->Write(start);
    armbench::v1::ControlResponse response;
    armbench::v1::ControlRequest answer;
    int u_column = -1;
    std::vector<double> u1;
    std::int64_t observed = 0;
    std::string summary;
    while (stream->Read(&response)) {
      if (response.has_header()) {
        for (int i = 0; i < response.header().signals_size(); ++i) {
          if (response.header().signals(i).name() == "u") u_column = i;
        }
      } else if (response.has_chunk() && u_column >= 0 && u1.size() < 6) {
        const auto& values = response.chunk().columns(u_column).values();
        for (int k = 0; k < response.chunk().sample_count() && u1.size() < 6; ++k) {
          u1.push_back(values[k * 3]);  // u is 3 wide, sample-major
        }
      } else if (response.has_summary()) {
        summary = response.summary().detail();
      } else if (response.has_observation()) {
        const std::int64_t tick = response.observation().tick();
        ++observed;
        if (twice) {
          for (int copy = 0; copy < 2; ++copy) {
            answer.mutable_action()->set_tick(tick);
            answer.mutable_action()->clear_u();
            for (int j = 0; j < 3; ++j) {
              answer.mutable_action()->add_u(copy * 1000.0 + static_cast<double>(tick));
            }
            stream->Write(answer);
          }
        } else if (tick == 0) {
          for (int i = 0; i < 5000; ++i) {  // answers for ticks not observed yet, no tick set
            answer.mutable_action()->clear_tick();
            answer.mutable_action()->clear_u();
            for (int j = 0; j < 3; ++j) answer.mutable_action()->add_u(i);
            stream->Write(answer);
          }
        }
      }
    }
    const grpc::Status status = stream->Finish();
    std::string applied;
    for (double v : u1) {
      char text[32];
      std::snprintf(text, sizeof text, "%g ", v);
      applied += text;
    }
    std::printf("    %s: code %d after %lld observations '%s'; u1 at ticks 0-5: %s\n", name,
                status.error_code(), static_cast<long long>(observed),
                status.error_message().c_str(), applied.c_str());
  };
  run("each observation answered twice (u = tick, then 1000 + tick)", true);
  run("5,000 answers after the first observation (u = 0, 1, 2, …), no tick echoed", false);
}

// A Sweep run of paper-arm3 for `duration` s whose first actuator's rho varies in time with a
// profile of its own (`k`): its pre-run check samples every tick, and no memo helps. Its law is
// a PD far past the step's stability bound, so the run itself diverges within a few steps: the
// call's cost is its validation.
armbench::v1::SweepRun CostlySweepRun(int point, double duration, int k) {
  armbench::v1::SweepRun run;
  run.set_point(point);
  run.set_key(std::to_string(point));
  *run.mutable_request() = Arm3(duration);
  run.mutable_request()->set_summary_only(true);
  run.mutable_request()->mutable_controller()->mutable_pd()->set_kp(1e12);
  std::string rho = "0.6+0.3*sin(";
  rho += std::to_string(k);
  rho += ".5*t)";
  for (int i = 0; i < 3; ++i) {
    run.mutable_request()->mutable_faults()->add_actuators()->add_segments()->set_rho(
        i == 0 ? rho : std::string("1"));
  }
  return run;
}

// A Sweep's cost per call, and its validation holding the admission window.
void SweepCost(const std::string& binary, int sweeps, int runs_per_sweep, double duration) {
  std::printf("\n[28.6] a costly Sweep: 1,024 runs of 3,600 s (dt 1e-5, time-varying rho), "
              "--workers 2 --max-queue 16\n");
  {
    ServerProcess server(binary, {"--workers", "2", "--max-queue", "16"});
    if (!server.WaitReady(start_timeout_s)) return;
    auto stub = NewStub(server.address(), true);
    armbench::v1::SweepRequest request;
    for (int i = 0; i < 1024; ++i) *request.add_runs() = CostlySweepRun(i, 3600, i);
    grpc::ClientContext ctx;
    constexpr int kWatch = 20;  // s: how long a call still validating is watched
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(kWatch));
    const auto t0 = Clock::now();
    const double cpu0 = server.CpuSeconds();
    auto reader = stub->Sweep(&ctx, request);
    armbench::v1::SweepResponse r;
    const bool got = reader->Read(&r);
    const grpc::Status status = reader->Finish();
    std::printf("    %s after %.3f s: code %d '%s' (server CPU %.1f s)\n",
                got ? "a first result" : "no result", Since(t0), status.error_code(),
                status.error_message().substr(0, 200).c_str(), server.CpuSeconds() - cpu0);
  }
  std::printf("\n[28.6] %d Sweeps of %d runs of %g s (dt 1e-5, each run's rho its own "
              "time-varying profile; the runs diverge at once) validating at once, --workers 2 "
              "--max-queue 16: when an ordinary 0.05 s Simulate is answered\n",
              sweeps, runs_per_sweep, duration);
  ServerProcess server(binary, {"--workers", "2", "--max-queue", "16"});
  if (!server.WaitReady(start_timeout_s)) return;
  std::vector<std::thread> callers;
  const auto n = static_cast<std::size_t>(sweeps);
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts(n);
  for (auto& c : contexts) c = std::make_unique<grpc::ClientContext>();
  // A sweep's first result comes once every run of it is validated; then the sweep is
  // cancelled (its runs would cost far longer than their checks).
  std::vector<std::atomic<double>> first_result(n);
  std::atomic<int> validated{0};
  for (auto& f : first_result) f = -1;
  const auto t0 = Clock::now();
  for (int c = 0; c < sweeps; ++c) {
    callers.emplace_back([&, c] {
      const auto i = static_cast<std::size_t>(c);
      auto stub = NewStub(server.address(), true);
      armbench::v1::SweepRequest request;
      for (int r = 0; r < runs_per_sweep; ++r) {
        *request.add_runs() = CostlySweepRun(r, duration, c * runs_per_sweep + r);
      }
      auto reader = stub->Sweep(contexts[i].get(), request);
      armbench::v1::SweepResponse response;
      if (reader->Read(&response)) first_result[i] = Since(t0);
      ++validated;
      while (reader->Read(&response)) {
      }
      reader->Finish();
    });
  }
  // Once every sweep is validated, all are cancelled: what follows measures the validation only.
  std::thread canceller([&] {
    while (validated.load() < sweeps && Since(t0) < 600) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    for (auto& c : contexts) c->TryCancel();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the sweeps are validating
  auto stub = NewStub(server.address(), true);
  auto request = Arm3(0.05);
  request.set_summary_only(true);
  const auto t1 = Clock::now();
  int refusals = 0;
  const grpc::Status status =
      SimulateUntilAdmitted(*stub, request, 600, std::chrono::milliseconds(100), &refusals);
  std::printf("    the ordinary Simulate: code %d after %.2f s (%d RESOURCE_EXHAUSTED retries)\n",
              status.error_code(), Since(t1), refusals);
  canceller.join();
  for (std::thread& t : callers) t.join();
  double first = 1e300, last = 0;
  for (const auto& f : first_result) {
    first = std::min(first, f.load());
    last = std::max(last, f.load());
  }
  std::printf("    the sweeps' first results (every run validated) from %.2f s to %.2f s "
              "(then cancelled)\n",
              first, last);
}

// A Stability study of 16 controllers on an idle default server; a Compare that the
// server can never hold at once.
void StudyAdmission(const std::string& binary) {
  std::printf("\n[28.7] an idle server, --workers 2 --max-queue 16: Stability with 10 and 16 "
              "controllers (0.05 s horizons); with --max-queue 2, a Compare of 5 runs\n");
  {
    ServerProcess server(binary, {"--workers", "2", "--max-queue", "16"});
    if (!server.WaitReady(start_timeout_s)) return;
    auto stub = NewStub(server.address(), true);
    for (int controllers : {10, 16}) {
      armbench::v1::StabilityRequest request;
      request.set_preset("paper-arm3");
      request.mutable_options()->set_duration(0.05);
      request.mutable_dt()->set_high(4e-5);
      request.mutable_control_period()->set_high(4e-5);
      for (int i = 0; i < controllers; ++i) {
        auto* run = request.add_runs();
        run->set_label("pd" + std::to_string(i));
        run->mutable_controller()->mutable_pd()->set_kp(100.0 + 10.0 * i);
      }
      grpc::ClientContext ctx;
      armbench::v1::StabilityResponse response;
      const auto t0 = Clock::now();
      const grpc::Status status = stub->Stability(&ctx, request, &response);
      std::printf("    Stability, %d controllers: code %d after %.2f s, %d results '%s'\n",
                  controllers, status.error_code(), Since(t0), response.results_size(),
                  status.error_message().c_str());
    }
  }
  ServerProcess server(binary, {"--workers", "2", "--max-queue", "2"});
  if (!server.WaitReady(start_timeout_s)) return;
  auto stub = NewStub(server.address(), true);
  armbench::v1::CompareRequest compare;
  compare.set_preset("paper-arm3");
  compare.mutable_options()->set_duration(0.05);
  for (int i = 0; i < 5; ++i) {
    auto* run = compare.add_runs();
    run->set_label("pd" + std::to_string(i));
    run->mutable_controller()->mutable_pd();
  }
  grpc::ClientContext ctx;
  auto reader = stub->Compare(&ctx, compare);
  armbench::v1::CompareResponse response;
  while (reader->Read(&response)) {
  }
  const grpc::Status status = reader->Finish();
  std::printf("    Compare, 5 runs, --max-queue 2: code %d '%s'\n", status.error_code(),
              status.error_message().c_str());
}

// The messages of Control's limits: each names its bound and the value that broke it.
void Messages(const std::string& binary) {
  std::printf("\n[28.11] messages: tick_timeout 600.0001, a tick timeout, no ControlStart\n");
  ServerProcess server(binary, {"--workers", "1"});
  if (!server.WaitReady(start_timeout_s)) return;
  auto stub = NewStub(server.address(), true);
  const auto control = [&](const armbench::v1::ControlRequest* first, int answers) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
    auto stream = stub->Control(&ctx);
    if (first != nullptr) stream->Write(*first);
    armbench::v1::ControlResponse response;
    armbench::v1::ControlRequest answer;
    answer.mutable_action()->mutable_u()->Resize(3, 0.0);
    while (stream->Read(&response)) {
      if (response.has_observation() && answers-- > 0) {
        answer.mutable_action()->set_tick(response.observation().tick());
        stream->Write(answer);
      }
    }
    return stream->Finish();
  };
  armbench::v1::ControlRequest start;
  start.mutable_start()->set_preset("paper-arm3");
  start.mutable_start()->mutable_options()->set_duration(0.01);
  start.mutable_start()->set_tick_timeout(600.0001);
  grpc::Status s = control(&start, 0);
  std::printf("    tick_timeout 600.0001: code %d '%s'\n", s.error_code(),
              s.error_message().c_str());
  start.mutable_start()->set_tick_timeout(0.2);
  s = control(&start, 3);
  std::printf("    no answer to tick 3 within 0.2 s: code %d '%s'\n", s.error_code(),
              s.error_message().c_str());
  const auto t0 = Clock::now();
  s = control(nullptr, 0);
  std::printf("    no ControlStart: code %d '%s' after %.1f s\n", s.error_code(),
              s.error_message().c_str(), Since(t0));
}

}  // namespace

int main(int argc, char** argv) {
  std::string binary = "build/server/armbench-server";
  std::string scenario = "all";
  int flood_calls = 20000, flood_rounds = 4, sweep_flood_calls = 2000;
  CLI::App app{"armbench_load: a hostile client's load against an armbench-server binary"};
  app.add_option("--server-binary", binary, "the armbench-server to start")->capture_default_str();
  app.add_option("--scenario", scenario,
                 "all, emfile, segments, slow-reader, stall-attack, flood, sweep-flood, "
                 "open-calls, silent-control; at the server's edge: issue28 (all of these), "
                 "nonreading-control, lockstep, sweep-cost, study-admission, messages")
      ->capture_default_str()
      ->check(CLI::IsMember({"all", "emfile", "segments", "slow-reader", "stall-attack", "flood",
                             "sweep-flood", "open-calls", "silent-control", "issue28",
                             "nonreading-control", "lockstep", "sweep-cost", "study-admission",
                             "messages"}));
  app.add_option("--flood-calls", flood_calls, "calls per flood round")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--sweep-flood-calls", sweep_flood_calls, "Sweep calls per sweep-flood round")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--flood-server-flag", flood_server_flags,
                 "a flag for the flood scenarios' servers (repeatable: --flood-server-flag "
                 "--max-handler-threads --flood-server-flag 300)");
  app.add_option("--check-flood-rss", check_flood_rss_mb,
                 "exit 1 if a flood round leaves the server's RSS above this once it settled "
                 "[MB] (0: no check)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--flood-settle", flood_settle_s,
                 "seconds a flood round lets the server settle before its RSS is read")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 600.0));
  app.add_option("--flood-settle-max", flood_settle_max_s,
                 "with --check-flood-rss: seconds after a round's calls its RSS may take to fall "
                 "to the bound (read every 0.25 s after --flood-settle; 0: --flood-settle only)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 600.0));
  app.add_option("--start-timeout", start_timeout_s,
                 "seconds a started server may take to answer (a wrapper such as heaptrack is "
                 "slower)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--flood-rounds", flood_rounds, "flood rounds")
      ->capture_default_str()
      ->check(CLI::Range(1, 10));
  // One slow-reader case of its own instead of the scenario's four.
  int reader_chunk_samples = 0;
  double reader_interval = 1.0, reader_stall_timeout = 10.0, reader_seconds = 20.0;
  bool reader_polling = false, reader_no_bdp_probe = false, check_slow_reader = false;
  app.add_option("--reader-chunk-samples", reader_chunk_samples,
                 "slow-reader: run one case with messages of this many samples (~220 bytes "
                 "each) instead of the scenario's four")
      ->check(CLI::Range(1, 100000));
  app.add_option("--reader-interval", reader_interval, "slow-reader case: seconds per message")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--reader-stall-timeout", reader_stall_timeout,
                 "slow-reader case: the server's --stall-timeout")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--reader-seconds", reader_seconds, "slow-reader case: how long it reads slowly")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 600.0));
  app.add_flag("--reader-polling", reader_polling,
               "slow-reader case: a thread of the client polls a completion queue meanwhile");
  app.add_flag("--reader-no-bdp-probe", reader_no_bdp_probe,
               "slow-reader case: the client's channel does not grow its window by BDP probing "
               "(GRPC_ARG_HTTP2_BDP_PROBE 0: 64 KB)");
  app.add_flag("--check-slow-reader", check_slow_reader,
               "exit 1 if a slow reader does not stream on");
  app.add_option("--server-log-level", server_log_level,
                 "the started servers' --log-level (debug: gRPC's GRPC_TRACE output too)")
      ->capture_default_str();
  double control_stall_timeout = 60;
  app.add_option("--control-stall-timeout", control_stall_timeout,
                 "nonreading-control: the server's --stall-timeout")
      ->capture_default_str()
      ->check(CLI::Range(10.0, 3600.0));
  int cost_sweeps = 9, cost_sweep_runs = 8;
  double cost_sweep_duration = 60;
  app.add_option("--cost-sweeps", cost_sweeps, "sweep-cost: Sweeps validating at once")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  app.add_option("--cost-sweep-runs", cost_sweep_runs, "sweep-cost: runs per Sweep")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  app.add_option("--cost-sweep-duration", cost_sweep_duration,
                 "sweep-cost: seconds per run (dt 1e-5)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 3600.0));
  int open_calls = 200;
  app.add_option("--open-calls", open_calls, "open-calls: calls held open at once")
      ->capture_default_str()
      ->check(CLI::Range(1, 2000));
  bool check_flood_ordinary = false;
  app.add_flag("--check-flood-ordinary", check_flood_ordinary,
               "exit 1 if an ordinary call from the second connection failed during the flood");
  CLI11_PARSE(app, argc, argv);
  signal(SIGPIPE, SIG_IGN);
  setvbuf(stdout, nullptr, _IOLBF, 0);  // figures appear as they are measured
  const bool all = scenario == "all";
  if (all || scenario == "emfile") Emfile(binary);
  if (all || scenario == "segments") Segments(binary);
  int readers_stopped = 0;
  if (all || scenario == "slow-reader") {
    if (reader_chunk_samples > 0) {
      readers_stopped +=
          SlowReader(binary, reader_chunk_samples, reader_interval, reader_stall_timeout,
                     reader_polling, reader_seconds, !reader_no_bdp_probe);
    } else {
      // ~220 KB messages, one per second, under the shortest stall timeout the server accepts
      // (kMinStallTimeout; 3 s is refused at start), by a sync client and by one that polls.
      readers_stopped += SlowReader(binary, 1000, 1.0, 10, false, 25);
      readers_stopped += SlowReader(binary, 1000, 1.0, 10, true, 25);
      // ~3.5 KB messages, 20 per second: the client's transport holds more than its window and
      // sends no window update until its application has read the excess (docs/operations.md: still open).
      readers_stopped += SlowReader(binary, 10, 0.05, 10, true, 25);
      // The same with a client whose window stays at 64 KB: no excess to read first.
      readers_stopped += SlowReader(binary, 10, 0.05, 10, true, 25, /*bdp_probe=*/false);
    }
  }
  if (all || scenario == "stall-attack") StallAttack(binary);
  if (all || scenario == "flood") Flood(binary, flood_calls, flood_rounds);
  if (all || scenario == "sweep-flood") SweepFlood(binary, sweep_flood_calls, flood_rounds);
  if (all || scenario == "open-calls") OpenCalls(binary, open_calls);
  if (all || scenario == "silent-control") SilentControl(binary);
  const bool issue28 = all || scenario == "issue28";
  if (issue28 || scenario == "nonreading-control") NonReadingControl(binary, control_stall_timeout);
  if (issue28 || scenario == "lockstep") Lockstep(binary);
  if (issue28 || scenario == "sweep-cost") {
    SweepCost(binary, cost_sweeps, cost_sweep_runs, cost_sweep_duration);
  }
  if (issue28 || scenario == "study-admission") StudyAdmission(binary);
  if (issue28 || scenario == "messages") Messages(binary);
  if (check_slow_reader && readers_stopped > 0) {
    std::printf("\nCHECK FAILED: %d steady slow reader(s) did not stream on (cancelled as "
                "stalled, or no server: above)\n",
                readers_stopped);
    return 1;
  }
  if (check_flood_ordinary && flood_ordinary_failed > 0) {
    std::printf("\nCHECK FAILED: %d ordinary call(s) from a second connection failed during "
                "the stream flood\n",
                flood_ordinary_failed);
    return 1;
  }
  if (check_flood_rss_mb > 0 && flood_settled_rss_mb > check_flood_rss_mb) {
    std::printf("\nCHECK FAILED: a flood round left the server at %.0f MB once it settled "
                "(--check-flood-rss %.0f MB): the freed memory stayed resident\n",
                flood_settled_rss_mb, check_flood_rss_mb);
    return 1;
  }
  return 0;
}
