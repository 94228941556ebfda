#pragma once
// The armbench.v1.ArmBench service: validation, admission, runs on the worker pool, streaming.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "armbench/v1/armbench.grpc.pb.h"
#include "server/options.h"
#include "server/translate.h"
#include "server/worker_pool.h"

namespace armbench::server {

/// The server's version string ("armbench 0.1.0").
std::string ServerVersion();

/// The longest status message a call returns [bytes]: gRPC sends it in a header, and headers
/// beyond 8 KiB reach the client as RESOURCE_EXHAUSTED instead of the error itself.
inline constexpr std::size_t kMaxStatusMessageBytes = 1024;
/// `message` cut to kMaxStatusMessageBytes (at a UTF-8 character boundary, ending in "…").
std::string CappedMessage(std::string message);
/// The gRPC status for `s`: the same code, the message capped.
grpc::Status ToGrpc(const absl::Status& s);

/// Sync-API service. A call is validated on its handler thread, admitted onto the worker pool
/// (all of a Compare's runs or none; beyond workers + max_queue: RESOURCE_EXHAUSTED at once),
/// and streamed by the handler thread alone while the runs fill a bounded queue.
class Service final : public v1::ArmBench::Service {
 public:
  explicit Service(const ServerOptions& options);
  ~Service() override;

  grpc::Status ListPresets(grpc::ServerContext* context, const v1::ListPresetsRequest* request,
                           v1::ListPresetsResponse* response) override;
  grpc::Status ListModels(grpc::ServerContext* context, const v1::ListModelsRequest* request,
                          v1::ListModelsResponse* response) override;
  grpc::Status ListControllers(grpc::ServerContext* context,
                               const v1::ListControllersRequest* request,
                               v1::ListControllersResponse* response) override;
  grpc::Status Simulate(grpc::ServerContext* context, const v1::SimulateRequest* request,
                        grpc::ServerWriter<v1::SimulateResponse>* writer) override;
  grpc::Status Compare(grpc::ServerContext* context, const v1::CompareRequest* request,
                       grpc::ServerWriter<v1::CompareResponse>* writer) override;
  /// Defined in server/sweep_call.cc.
  grpc::Status Sweep(grpc::ServerContext* context, const v1::SweepRequest* request,
                     grpc::ServerWriter<v1::SweepResponse>* writer) override;
  grpc::Status Stability(grpc::ServerContext* context, const v1::StabilityRequest* request,
                         v1::StabilityResponse* response) override;
  /// In control_call.cc.
  grpc::Status Control(
      grpc::ServerContext* context,
      grpc::ServerReaderWriter<v1::ControlResponse, v1::ControlRequest>* stream) override;

  /// New calls are refused with UNAVAILABLE from now on.
  void BeginDrain();
  /// Every admitted run stops within one chunk; a stream whose client reads still gets its
  /// summaries and ends with UNAVAILABLE.
  void CancelAll();
  /// Every live call is cancelled outright (ServerContext::TryCancel) and its queue closed, so
  /// its runs and its writer return even when the client has stopped reading. Calls that
  /// start later are aborted as they register.
  void AbortAll();
  /// Waits until no call is live and no run admitted, or `deadline`; true when idle.
  bool WaitIdle(std::chrono::steady_clock::time_point deadline) const;
  /// Streaming calls in progress.
  int live_calls() const;

  const WorkerPool& pool() const { return pool_; }

 private:
  struct Job;
  struct Call;
  class Registration;
  void Watch(std::stop_token stop);
  /// `controller_path`: where the run's Controller is in the request ("runs[1].controller").
  /// `controller` (may be null) replaces the scenario's law (a Control client's).
  absl::StatusOr<Job> MakeJob(ResolvedRun run, std::string label,
                              const base::FieldPath& controller_path,
                              std::unique_ptr<controllers::Controller> controller = nullptr);
  template <class Response>
  grpc::Status Stream(grpc::ServerContext* context, grpc::ServerWriter<Response>* writer,
                      std::vector<Job>& jobs, bool summary_only);
  struct SweepJob;
  std::string CancelDetail(const Call& call) const;
  void RunSweepJob(SweepJob& job, const Call& call, const std::function<bool()>& cancelled,
                   v1::SweepResponse* out);
  template <class Response, class Queue>
  void RunJob(Job& job, Queue& queue, const Call& call, const std::function<bool()>& cancelled,
              bool summary_only);

  const ServerOptions options_;
  std::atomic<bool> draining_{false};
  std::atomic<bool> cancel_all_{false};
  std::atomic<std::uint64_t> next_run_{1};
  mutable std::mutex calls_mu_;
  mutable std::condition_variable_any calls_cv_;  // a call ended
  std::set<Call*> calls_;                         // live streaming calls
  bool abort_all_{false};                         // guarded by calls_mu_
  WorkerPool pool_;       // its workers are joined before the rest goes away
  std::jthread watcher_;  // last: stopped first; the stall watchdog (--stall-timeout > 0)
};

}  // namespace armbench::server
