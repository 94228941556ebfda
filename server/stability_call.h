#pragma once
// The Stability RPC: the step-size study (sim/stability.h) of each requested controller, its dt
// study and its control-period study run as separate tasks on the service's worker pool, at most
// --workers of them at a time.

#include <functional>
#include <string>

#include "armbench/v1/armbench.pb.h"
#include "grpcpp/grpcpp.h"
#include "server/connection_quota.h"
#include "server/options.h"
#include "server/request_limits.h"
#include "server/worker_pool.h"

namespace armbench::server {

/// Bounds the request (`limits`, before its `set` entries are parsed and after), resolves it and
/// checks its cost (errors name its fields: "runs[1].controller…", "dt.high: …"), admits a
/// window of at most `pool.workers()` slots (RESOURCE_EXHAUSTED when it does not fit now, or
/// when `connection` holds its share of `connections` already) before
/// any simulation is built, validates every run, runs the studies through the window in turn,
/// waits for them and fills `response`. `cancelled` is polled by
/// every run; `shutting_down` says whether a cancel is the server's (UNAVAILABLE). A throw inside
/// a study (`run_hook`, may be empty, is called first with the study's name) ends the call
/// INTERNAL; whichever way the call ends, it returns only once no study is running.
grpc::Status RunStabilityCall(const v1::StabilityRequest& request, const ServerOptions& options,
                              const RequestLimits& limits, WorkerPool& pool,
                              ConnectionQuota& connections, const std::string& connection,
                              const std::function<bool()>& cancelled,
                              const std::function<bool()>& shutting_down,
                              const std::function<void(const std::string&)>& run_hook,
                              v1::StabilityResponse* response);

}  // namespace armbench::server
