#pragma once
// What the server benchmarks share: the process's CPU clock, an armbench server on loopback
// with a stub connected to it, and one in a process of its own.

#include <benchmark/benchmark.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <grpcpp/grpcpp.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "armbench/v1/armbench.grpc.pb.h"
#include "server/server.h"

namespace armbench::bench {

/// CPU time of the whole process (simulation, server, transport and client threads) [s].
inline double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// A one-worker server on 127.0.0.1 (any free port) and a stub on it.
struct LoopbackServer {
  std::unique_ptr<server::Server> server;
  std::unique_ptr<v1::ArmBench::Stub> stub;
};

/// Starts it, or marks `state` skipped with the reason and returns nullopt.
inline std::optional<LoopbackServer> StartLoopbackServer(benchmark::State& state) {
  server::ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.workers = 1;
  auto started = server::Server::Start(options);
  if (!started.ok()) {
    state.SkipWithError(std::string(started.status().message()).c_str());
    return std::nullopt;
  }
  LoopbackServer out;
  out.server = *std::move(started);
  out.stub = v1::ArmBench::NewStub(grpc::CreateChannel(
      "127.0.0.1:" + std::to_string(out.server->port()), grpc::InsecureChannelCredentials()));
  return out;
}

/// armbench-server in a process of its own on 127.0.0.1 (the system picks the port), as a
/// remote client meets it: its gRPC threads share no poller with the client's. Stopped
/// (SIGTERM, then waited for) with this object.
class ServerProcess {
 public:
  /// Starts it with `workers`, or marks `state` skipped with the reason and returns null.
  static std::unique_ptr<ServerProcess> Start(benchmark::State& state, int workers) {
    int out[2];
    if (pipe(out) != 0) {
      state.SkipWithError("pipe failed");
      return nullptr;
    }
    const std::string workers_text = std::to_string(workers);
    std::vector<std::string> args = {ARMBENCH_SERVER_BINARY, "--listen", "127.0.0.1:0",
                                     "--workers", workers_text};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, out[1], STDERR_FILENO);
    posix_spawn_file_actions_addclose(&actions, out[0]);
    auto process = std::unique_ptr<ServerProcess>(new ServerProcess);
    const int rc = posix_spawn(&process->pid_, ARMBENCH_SERVER_BINARY, &actions, nullptr,
                               argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(out[1]);
    if (rc != 0) {
      close(out[0]);
      state.SkipWithError("could not start " ARMBENCH_SERVER_BINARY);
      return nullptr;
    }
    // Its log until it says where it listens ("... (port N) ..."); then drained to its end, so
    // that the server never blocks on a full pipe.
    FILE* log = fdopen(out[0], "r");
    char* line = nullptr;
    std::size_t capacity = 0;
    while (getline(&line, &capacity, log) > 0) {
      const std::string text(line);
      if (const std::size_t at = text.find("(port "); at != std::string::npos) {
        process->port_ = std::stoi(text.substr(at + 6));
        break;
      }
    }
    free(line);
    process->drain_ = std::thread([log] {
      char buffer[4096];
      while (fread(buffer, 1, sizeof buffer, log) > 0) {
      }
      fclose(log);
    });
    if (process->port_ == 0) {
      state.SkipWithError("the server process ended before it listened");
      return nullptr;
    }
    return process;
  }
  ~ServerProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
    if (drain_.joinable()) drain_.join();
  }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  int port() const { return port_; }
  std::unique_ptr<v1::ArmBench::Stub> Stub() const {
    return v1::ArmBench::NewStub(grpc::CreateChannel("127.0.0.1:" + std::to_string(port_),
                                                     grpc::InsecureChannelCredentials()));
  }

 private:
  ServerProcess() = default;
  pid_t pid_{0};
  int port_{0};
  std::thread drain_;
};

}  // namespace armbench::bench
