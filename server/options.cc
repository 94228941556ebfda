#include "server/options.h"

#include <cmath>
#include <string>
#include <type_traits>

#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "server/listen_address.h"

namespace armbench::server {
namespace {

using O = ServerOptions;

// One row per bounded field, in field order. The stall timeout's binary-only floor
// (kMinStallTimeout) is armbench-server's own rule on top of this one: in-process servers (the
// tests) may go lower.
constexpr ServerOptionBound kBounds[] = {
    {"--workers", &O::workers, 1},
    {"--max-queue", &O::max_queue, 0},
    {"--max-queue-per-connection", &O::max_queue_per_connection, -1},
    {"--max-duration", &O::max_duration, 0, /*strict=*/true},
    {"--max-steps", &O::max_steps, 1},
    {"--grace-period", &O::grace_period, 0},
    {"--stall-timeout", &O::stall_timeout, 0},
    {"--max-request-bytes", &O::max_request_bytes, 1},
    {"--max-chunk-bytes", &O::max_chunk_bytes, 1},
    {"--max-compare-runs", &O::max_compare_runs, 1},
    {"--max-sweep-runs", &O::max_sweep_runs, 1},
    {"--max-sweep-steps", &O::max_sweep_steps, 1},
    {"--max-joints", &O::max_joints, 1},
    {"--max-connection-idle", &O::max_connection_idle, 0, /*strict=*/true},
    {"--handshake-timeout", &O::handshake_timeout, 0, /*strict=*/true},
    {"--max-streams-per-connection", &O::max_streams_per_connection, 1},
    {"--max-free-heap", &O::max_free_heap_mb, 1},
    {"--store-retention", &O::store_retention_days, 0},
    {"--http-idle-timeout", &O::http_idle_timeout, 0, /*strict=*/true},
    {"--http-max-requests", &O::http_max_requests, 1},
};

}  // namespace

absl::Status ServerOptionBound::Check(const ServerOptions& options,
                                      const base::FieldPath& path) const {
  return std::visit(
      [&](auto member) -> absl::Status {
        const auto value = options.*member;
        using T = std::remove_const_t<decltype(value)>;
        if constexpr (std::is_floating_point_v<T>) {
          if (!std::isfinite(value)) return base::Check::Finite(path, value);
        }
        const T bound = static_cast<T>(min);  // an integer's bound is an integer
        if (strict ? value > bound : value >= bound) return absl::OkStatus();
        return base::Check::Violated(path, Text(), value);
      },
      field);
}

std::string ServerOptionBound::Text() const {
  const bool integer = !std::holds_alternative<double ServerOptions::*>(field);
  return absl::StrCat(strict ? "> " : ">= ",
                      integer ? absl::StrCat(static_cast<long long>(min)) : base::Shortest(min));
}

std::span<const ServerOptionBound> ServerOptionBounds() { return kBounds; }

const ServerOptionBound* FindServerOptionBound(std::string_view flag) {
  for (const ServerOptionBound& bound : kBounds) {
    if (bound.flag == flag) return &bound;
  }
  return nullptr;
}

absl::Status ServerOptions::Validate() const {
  if (!listen.empty()) {
    if (auto parsed = ParseListenAddress(listen); !parsed.ok()) {
      return base::Check::Invalid(base::FieldPath().Field("--listen"),
                                  std::string(parsed.status().message()));
    }
  }
  if (!http.empty()) {
    const base::FieldPath path = base::FieldPath().Field("--http");
    if (auto parsed = ParseListenAddress(http); !parsed.ok()) {
      return base::Check::Invalid(path, std::string(parsed.status().message()));
    }
    if (store.empty()) {
      return base::Check::Invalid(path, "needs --store (the dashboard shows the results store)");
    }
  }
  for (const ServerOptionBound& bound : kBounds) {
    if (absl::Status s = bound.Check(*this, base::FieldPath().Field(bound.flag)); !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

}  // namespace armbench::server
