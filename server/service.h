#pragma once
// The armbench.v1.ArmBench service: validation, admission, runs on the worker pool, streaming.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "armbench/v1/armbench.grpc.pb.h"
#include "server/options.h"
#include "server/translate.h"
#include "server/worker_pool.h"

namespace armbench::server {

/// The server's version string ("armbench 0.1.0").
std::string ServerVersion();

/// Sync-API service. A call is validated on its handler thread, admitted onto the worker pool
/// (all of a Compare's runs or none; beyond workers + max_queue: RESOURCE_EXHAUSTED at once),
/// and streamed by the handler thread alone while the runs fill a bounded queue.
class Service final : public v1::ArmBench::Service {
 public:
  explicit Service(const ServerOptions& options);
  ~Service() override;

  grpc::Status ListPresets(grpc::ServerContext* context, const v1::ListPresetsRequest* request,
                           v1::ListPresetsResponse* response) override;
  grpc::Status ListControllers(grpc::ServerContext* context,
                               const v1::ListControllersRequest* request,
                               v1::ListControllersResponse* response) override;
  grpc::Status Simulate(grpc::ServerContext* context, const v1::SimulateRequest* request,
                        grpc::ServerWriter<v1::SimulateResponse>* writer) override;
  grpc::Status Compare(grpc::ServerContext* context, const v1::CompareRequest* request,
                       grpc::ServerWriter<v1::CompareResponse>* writer) override;

  /// New calls are refused with UNAVAILABLE from now on.
  void BeginDrain();
  /// Every admitted run stops within one chunk (its stream ends with UNAVAILABLE).
  void CancelAll();
  /// Waits until no run is admitted, or `deadline`; true when idle.
  bool WaitIdle(std::chrono::steady_clock::time_point deadline) const;

  const WorkerPool& pool() const { return pool_; }

 private:
  struct Job;
  absl::StatusOr<Job> MakeJob(ResolvedRun run, std::string label,
                              absl::string_view field_prefix);
  template <class Response>
  grpc::Status Stream(grpc::ServerContext* context, grpc::ServerWriter<Response>* writer,
                      std::vector<Job>& jobs, bool summary_only);
  template <class Response, class Queue>
  void RunJob(Job& job, Queue& queue, const std::function<bool()>& cancelled, bool summary_only);

  const ServerOptions options_;
  std::atomic<bool> draining_{false};
  std::atomic<bool> cancel_all_{false};
  std::atomic<std::uint64_t> next_run_{1};
  WorkerPool pool_;  // last: its workers are joined before the rest goes away
};

}  // namespace armbench::server
