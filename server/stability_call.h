#pragma once
// The Stability RPC: the step-size study (sim/stability.h) of each requested controller, its dt
// study and its control-period study run as separate tasks on the service's worker pool.

#include <functional>

#include "armbench/v1/armbench.pb.h"
#include "grpcpp/grpcpp.h"
#include "server/options.h"
#include "server/worker_pool.h"

namespace armbench::server {

/// Resolves and validates the request (errors name its fields: "runs[1].controller…",
/// "dt.high: …"), admits every study on `pool` at once or none (RESOURCE_EXHAUSTED), waits for
/// them and fills `response`. `cancelled` is polled by every run.
grpc::Status RunStabilityCall(const v1::StabilityRequest& request, const ServerOptions& options,
                              WorkerPool& pool, const std::function<bool()>& cancelled,
                              v1::StabilityResponse* response);

}  // namespace armbench::server
