#pragma once
// Helpers shared by the server tests: a started server, a stub, and a stream read to its end.

#include <grpcpp/grpcpp.h>
#include <sys/wait.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "armbench/v1/armbench.grpc.pb.h"
#include "server/server.h"

namespace armbench::server::testing {

/// Options for a test server: in-process only, 2 workers, small limits.
inline ServerOptions TestOptions() {
  ServerOptions o;
  o.listen = "";
  o.workers = 2;
  o.max_queue = 2;
  o.max_duration = 60.0;
  o.max_steps = 10'000'000;
  o.grace_period = 0.5;
  return o;
}

inline std::unique_ptr<Server> StartServer(const ServerOptions& options) {
  auto server = Server::Start(options);
  if (!server.ok()) return nullptr;
  return *std::move(server);
}

inline std::unique_ptr<v1::ArmBench::Stub> InProcessStub(Server& server) {
  return v1::ArmBench::NewStub(server.InProcessChannel());
}

/// Everything one run streamed: its header, its samples (columns concatenated across chunks),
/// its chunks' sizes and its summary.
struct CollectedRun {
  bool has_header{false};
  bool has_summary{false};
  v1::RunHeader header;
  std::vector<std::vector<double>> columns;  // in header signal order
  std::vector<int> chunk_sizes;
  std::vector<std::int64_t> chunk_starts;
  // The divergence tail's chunks (SampleChunk.divergence_tail), kept apart.
  std::vector<std::vector<double>> tail_columns;
  std::vector<std::int64_t> tail_chunk_starts;
  std::int64_t tail_samples{0};
  bool regular_after_tail{false};  // a regular chunk came after a tail chunk
  v1::RunSummary summary;
  bool message_after_summary{false};
  bool message_before_header{false};

  void Add(const v1::RunHeader& h) {
    has_header = true;
    header = h;
    columns.assign(static_cast<std::size_t>(h.signals_size()), {});
    tail_columns.assign(static_cast<std::size_t>(h.signals_size()), {});
  }
  void Add(const v1::SampleChunk& c) {
    if (!has_header) message_before_header = true;
    if (has_summary) message_after_summary = true;
    std::vector<std::vector<double>>* into = &columns;
    if (c.divergence_tail()) {
      tail_chunk_starts.push_back(c.first_sample());
      tail_samples += c.sample_count();
      into = &tail_columns;
    } else {
      if (tail_samples > 0) regular_after_tail = true;
      chunk_sizes.push_back(c.sample_count());
      chunk_starts.push_back(c.first_sample());
    }
    for (int i = 0; i < c.columns_size() && i < static_cast<int>(into->size()); ++i) {
      const auto& v = c.columns(i).values();
      (*into)[static_cast<std::size_t>(i)].insert((*into)[static_cast<std::size_t>(i)].end(),
                                                  v.begin(), v.end());
    }
  }
  void Add(const v1::RunSummary& s) {
    if (!has_header) message_before_header = true;
    if (has_summary) message_after_summary = true;
    has_summary = true;
    summary = s;
  }
  /// Adds whichever part a Simulate/Compare response holds.
  template <class Response>
  void AddResponse(const Response& r) {
    if (r.has_header()) Add(r.header());
    if (r.has_chunk()) Add(r.chunk());
    if (r.has_summary()) Add(r.summary());
  }
};

struct SimulateResult {
  grpc::Status status;
  CollectedRun run;
};

/// Runs a Simulate to its end.
inline SimulateResult Simulate(v1::ArmBench::Stub& stub, const v1::SimulateRequest& request,
                               grpc::ClientContext* context = nullptr) {
  grpc::ClientContext local;
  grpc::ClientContext* ctx = context != nullptr ? context : &local;
  SimulateResult out;
  auto reader = stub.Simulate(ctx, request);
  v1::SimulateResponse response;
  while (reader->Read(&response)) out.run.AddResponse(response);
  out.status = reader->Finish();
  return out;
}

/// A short paper-arm3 request (duration in s).
inline v1::SimulateRequest ShortArm3(double duration) {
  v1::SimulateRequest r;
  r.set_preset("paper-arm3");
  r.mutable_options()->set_duration(duration);
  return r;
}

/// A shell command's exit and its output (stdout and stderr, when the command redirects it).
struct CommandResult {
  bool exited{false};  ///< ended by exit() rather than a signal
  int code{-1};        ///< its exit code when exited
  std::string output;
};
inline CommandResult RunCommand(const std::string& command) {
  CommandResult r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) r.output += buffer;
  const int status = pclose(pipe);
  r.exited = WIFEXITED(status);
  if (r.exited) r.code = WEXITSTATUS(status);
  return r;
}

}  // namespace armbench::server::testing
