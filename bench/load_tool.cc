// armbench_load: reproduces issue 10's findings 1–5 against an armbench-server binary and prints
// their figures. Loopback only; every scenario starts its own server (so its RSS and its file
// limit are its own), is bounded in calls and in time, and stops the server at the end.
//
//   armbench_load --server-binary build/server/armbench-server [--scenario all|emfile|segments|
//                 slow-reader|stall-attack|flood] [--flood-calls 20000] [--flood-rounds 4]
//
// Figures: recovery after EMFILE (or the exit status when the server exits to be restarted),
// RSS and time of a 100,000-segment request (and its rejection latency with the worker busy),
// when a steady slow reader is cancelled, the wait of an ordinary request under a stall attack,
// RSS over rounds of a stream flood.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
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
                                 "--log-level", "warn"});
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

std::unique_ptr<ArmBench::Stub> NewStub(const std::string& address, bool own_connection) {
  grpc::ChannelArguments args;
  if (own_connection) args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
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

void Emfile(const std::string& binary) {
  constexpr rlim_t kLimit = 64;
  constexpr int kConnections = 100;
  std::printf("\n[1] EMFILE: server under RLIMIT_NOFILE %d, %d idle loopback connections\n",
              static_cast<int>(kLimit), kConnections);
  ServerProcess server(binary, {"--workers", "1"}, kLimit);
  if (!server.WaitReady(10)) {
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
    if (!server.WaitReady(10)) return;
    const double before = server.RssMb();
    auto stub = NewStub(server.address(), true);
    grpc::ClientContext ctx;
    const auto t0 = Clock::now();
    auto reader = stub->Simulate(&ctx, request);
    armbench::v1::SimulateResponse r;
    while (reader->Read(&r)) {
    }
    const grpc::Status status = reader->Finish();
    std::printf("    idle server: %s after %.3f s; RSS %.0f MB before, peak %.0f MB\n",
                status.ok() ? "OK" : ("code " + std::to_string(status.error_code()) + " '" +
                                      status.error_message().substr(0, 100) + "'").c_str(),
                Since(t0), before, server.RssMb("VmHWM:"));
  }
  {
    ServerProcess server(binary, {"--workers", "1", "--max-queue", "0", "--max-request-bytes",
                                  "16777216"});
    if (!server.WaitReady(10)) return;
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
    auto reader = stub->Simulate(&ctx, request);
    armbench::v1::SimulateResponse r;
    while (reader->Read(&r)) {
    }
    const grpc::Status status = reader->Finish();
    std::printf("    worker busy: code %d after %.3f s (rejection latency); RSS %.0f MB before, "
                "peak %.0f MB\n",
                status.error_code(), Since(t0), before, server.RssMb("VmHWM:"));
    busy_ctx.TryCancel();
    busy->Finish();
  }
}

// ---- 3: a steady slow reader ----------------------------------------------------------------

void SlowReader(const std::string& binary, int chunk_samples, double interval) {
  constexpr double kStall = 3.0, kBound = 20.0;
  std::printf("\n[3] a reader taking one message (%d samples) per %.2f s, --stall-timeout %.0f\n",
              chunk_samples, interval, kStall);
  const double kInterval = interval;
  ServerProcess server(binary, {"--stall-timeout", "3"});
  if (!server.WaitReady(10)) return;
  auto stub = NewStub(server.address(), true);
  grpc::ClientContext ctx;
  auto request = Arm3(20);
  request.mutable_options()->set_chunk_samples(chunk_samples);
  auto reader = stub->Simulate(&ctx, request);
  armbench::v1::SimulateResponse r;
  const auto t0 = Clock::now();
  int messages = 0;
  bool ended = false;
  while (Since(t0) < kBound) {
    if (!reader->Read(&r)) {
      ended = true;
      break;
    }
    ++messages;
    if (r.has_summary()) {
      std::printf("    summary at %.1f s: reason %d '%s'\n", Since(t0), r.summary().reason(),
                  r.summary().detail().c_str());
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(kInterval));
  }
  if (!ended) {
    std::printf("    still streaming after %.0f s (%d messages read): not taken for stalled\n",
                kBound, messages);
    ctx.TryCancel();
    reader->Finish();
    return;
  }
  const grpc::Status status = reader->Finish();
  std::printf("    stream ended at %.1f s after %d messages: code %d '%s'\n", Since(t0), messages,
              status.error_code(), status.error_message().c_str());
}

// ---- 4: a stall attack ------------------------------------------------------------------------

void StallAttack(const std::string& binary) {
  constexpr int kAttackers = 18;
  std::printf("\n[4] %d never-reading streams, --stall-timeout 3, --workers 2 --max-queue 16; "
              "the wait of an ordinary request\n",
              kAttackers);
  ServerProcess server(binary, {"--stall-timeout", "3", "--workers", "2", "--max-queue", "16"});
  if (!server.WaitReady(10)) return;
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
  grpc::Status status;
  while (Since(t0) < 120) {
    grpc::ClientContext ctx;
    auto reader = stub->Simulate(&ctx, ordinary);
    armbench::v1::SimulateResponse r;
    while (reader->Read(&r)) {
    }
    status = reader->Finish();
    if (status.error_code() != grpc::StatusCode::RESOURCE_EXHAUSTED) break;
    ++refusals;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::printf("    ordinary request: code %d after %.1f s (%d RESOURCE_EXHAUSTED retries)\n",
              status.error_code(), Since(t0), refusals);
  for (auto& a : attackers) a->ctx.TryCancel();
  for (auto& a : attackers) a->reader->Finish();
}

// ---- 5: a stream flood ------------------------------------------------------------------------

void Flood(const std::string& binary, int calls, int rounds) {
  constexpr int kThreads = 8;
  std::printf("\n[5] one connection opening and resetting %d calls, %d rounds\n", calls, rounds);
  ServerProcess server(binary, {});
  if (!server.WaitReady(10)) return;
  auto stub = NewStub(server.address(), true);  // one channel: one connection
  std::printf("    RSS before: %.0f MB\n", server.RssMb());
  const auto request = Arm3(20);
  for (int round = 0; round < rounds; ++round) {
    const auto t0 = Clock::now();
    std::atomic<int> next{0};
    std::vector<std::thread> threads;
    for (int k = 0; k < kThreads; ++k) {
      threads.emplace_back([&] {
        while (next.fetch_add(1) < calls && Since(t0) < 120) {
          grpc::ClientContext ctx;
          auto reader = stub->Simulate(&ctx, request);
          ctx.TryCancel();
          reader->Finish();
        }
      });
    }
    for (std::thread& t : threads) t.join();
    const double took = Since(t0);
    std::this_thread::sleep_for(std::chrono::seconds(2));  // let the server settle (and trim)
    std::printf("    round %d: %.1f s, RSS %.0f MB (peak %.0f MB)\n", round + 1, took,
                server.RssMb(), server.RssMb("VmHWM:"));
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string binary = "build/server/armbench-server";
  std::string scenario = "all";
  int flood_calls = 20000, flood_rounds = 4;
  CLI::App app{"armbench_load: issue 10's findings 1-5 against an armbench-server binary"};
  app.add_option("--server-binary", binary, "the armbench-server to start")->capture_default_str();
  app.add_option("--scenario", scenario, "all, emfile, segments, slow-reader, stall-attack, flood")
      ->capture_default_str()
      ->check(CLI::IsMember({"all", "emfile", "segments", "slow-reader", "stall-attack", "flood"}));
  app.add_option("--flood-calls", flood_calls, "calls per flood round")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--flood-rounds", flood_rounds, "flood rounds")
      ->capture_default_str()
      ->check(CLI::Range(1, 10));
  CLI11_PARSE(app, argc, argv);
  signal(SIGPIPE, SIG_IGN);
  setvbuf(stdout, nullptr, _IOLBF, 0);  // figures appear as they are measured
  const bool all = scenario == "all";
  if (all || scenario == "emfile") Emfile(binary);
  if (all || scenario == "segments") Segments(binary);
  if (all || scenario == "slow-reader") {
    SlowReader(binary, 1000, 1.0);  // ~220 KB messages
    SlowReader(binary, 10, 0.05);   // ~2 KB messages: progress seen once per HTTP/2 window update
  }
  if (all || scenario == "stall-attack") StallAttack(binary);
  if (all || scenario == "flood") Flood(binary, flood_calls, flood_rounds);
  return 0;
}
