#pragma once
// What the server benchmarks share: the process's CPU clock and an armbench server on loopback
// with a stub connected to it.

#include <benchmark/benchmark.h>
#include <grpcpp/grpcpp.h>

#include <ctime>
#include <memory>
#include <optional>
#include <string>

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

}  // namespace armbench::bench
