#pragma once
// The --listen value, checked before gRPC sees it: gRPC binds a missing port as 443, takes
// ports modulo 65536 and serves nothing on an empty address, all without an error.

#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace armbench::server {

struct ListenAddress {
  std::string host;  ///< "127.0.0.1", "localhost", "[::1]" (brackets kept), "0.0.0.0"
  int port{0};       ///< 0..65535; 0: the system picks one
  /// "host:port", as gRPC takes it.
  std::string ToString() const;
  /// True for 127.0.0.0/8, [::1] and localhost.
  bool IsLoopback() const;
};

/// "host:port" or "[v6-address]:port" with a decimal port in 0..65535. INVALID_ARGUMENT saying
/// what is wrong and quoting the value: "must be host:port, got '127.0.0.1' (no port)".
absl::StatusOr<ListenAddress> ParseListenAddress(std::string_view text);

}  // namespace armbench::server
