#pragma once
// The in-process server behind the CLI when no --server is given: the server library's
// service on a grpc::Server with no listening port, reached over an in-process channel.

#include <grpcpp/grpcpp.h>

#include <memory>

#include "absl/status/statusor.h"

namespace armbench::client {

class InProcessServer {
 public:
  virtual ~InProcessServer() = default;
  /// A channel to the server; valid while this object lives.
  virtual std::shared_ptr<grpc::Channel> channel() = 0;
};

/// Starts the service with the server library's default limits (workers: the hardware
/// concurrency), keeping its runs in the store `store` (an SQLite file; empty: none), with their
/// samples when `store_samples` (the dashboard's plots).
absl::StatusOr<std::unique_ptr<InProcessServer>> StartInProcessServer(
    const std::string& store = "", bool store_samples = false);

}  // namespace armbench::client
