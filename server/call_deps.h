#pragma once
// What each RPC's unit (server/<rpc>_call.*) is given by the service: its explicit
// dependencies, in one struct, instead of a god class's privates.

#include <atomic>
#include <functional>
#include <string>

#include "absl/status/status.h"
#include "grpcpp/server_context.h"
#include "server/call_registry.h"
#include "server/connection_quota.h"
#include "server/options.h"
#include "server/request_limits.h"
#include "server/run_builder.h"
#include "server/worker_pool.h"

namespace armbench::server {

/// The server's lifecycle as its calls see it (Server::Shutdown sets it).
class ServingState {
 public:
  explicit ServingState(double stall_timeout) : stall_timeout_(stall_timeout) {}
  /// New calls are refused with UNAVAILABLE.
  bool draining() const { return draining_.load(); }
  /// Every admitted run stops within one chunk.
  bool cancel_all() const { return cancel_all_.load(); }
  void BeginDrain() { draining_ = true; }
  void CancelAll() { cancel_all_ = true; }
  /// The flags themselves, for a caller that keeps a reference (server/control_call.cc).
  const std::atomic<bool>& draining_flag() const { return draining_; }
  const std::atomic<bool>& cancel_all_flag() const { return cancel_all_; }

  /// Why a run was cancelled, for its summary and the log line ("" for a client's own cancel).
  std::string CancelDetail(const Call& call) const;
  /// The status of a streaming call that ended without a failure inside a run: stalled,
  /// aborted, cancelled by its client, or cut short by shutdown; OK otherwise.
  grpc::Status EndStatus(const Call& call, grpc::ServerContextBase* context) const;
  /// A streaming call's status at its end: its runs' first `failure` when there was one, else
  /// EndStatus.
  grpc::Status FinalStatus(const absl::Status& failure, const Call& call,
                           grpc::ServerContextBase* context) const;
  /// The status of a call whose build `status` failed: UNAVAILABLE when the server's shutdown
  /// cancelled it, the build's error otherwise.
  grpc::Status BuildFailure(const absl::Status& status) const;
  /// Whether a call's building should stop: its client went away or the server is stopping.
  std::function<bool()> Stopping(grpc::ServerContextBase* context) const;

 private:
  const double stall_timeout_;
  std::atomic<bool> draining_{false};
  std::atomic<bool> cancel_all_{false};
};

/// Test-only hook of a run: called at its start with its run id, on the thread that runs it.
using RunHook = std::function<void(const std::string& run_id)>;

/// The dependencies of a call's reactor; every member outlives every call (the service owns
/// them and is destroyed only after the gRPC server stopped).
struct CallDeps {
  const ServerOptions& options;
  const RequestLimits& limits;
  WorkerPool& pool;
  ConnectionQuota& connections;
  CallRegistry& calls;
  RunBuilder& runs;
  const ServingState& serving;
  const RunHook& run_hook;         // a throw from it stands for any failure inside a run
  const RunHook& validation_hook;  // Sweep: before each run is validated
};

}  // namespace armbench::server
