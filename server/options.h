#pragma once
// The server's flags, as one struct (main.cc parses them; tests set them directly).

#include <algorithm>
#include <cstdint>
#include <string>
#include <thread>

#include "server/tls.h"

namespace armbench::server {

struct ServerOptions {
  std::string listen{"127.0.0.1:50051"};  ///< host:port for TCP; empty: in-process only
  int workers{static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))};  ///< ≥ 1
  int max_queue{16};               ///< runs admitted beyond `workers` to wait, ≥ 0
  double max_duration{3600.0};     ///< per run [s]
  std::int64_t max_steps{1'000'000'000};  ///< physics steps per run
  double grace_period{10.0};       ///< [s] running streams get on shutdown before cancellation
  double stall_timeout{60.0};      ///< [s] a stream whose client accepts no write for this long is
                                   ///< cancelled; 0: never
  int max_request_bytes{4 << 20};  ///< larger requests: RESOURCE_EXHAUSTED
  int max_chunk_bytes{1 << 20};    ///< sample data per SampleChunk (chunks shrink to fit)
  int max_compare_runs{16};        ///< controllers per Compare
  int max_sweep_runs{1024};        ///< runs per Sweep call (all are validated before any starts)
  /// Physics steps (duration / dt) of a Sweep call's runs in total: what its validation (each
  /// run's pre-run check grows with its steps) and its runs cost. Ten runs at the default
  /// --max-steps; a 1,024-point study of 20 s paper-arm3 runs is 2.048e9.
  std::int64_t max_sweep_steps{10'000'000'000};
  int max_joints{64};              ///< links of an inline arm
  // Connections (issue 10): what an idle or hostile client may hold.
  double max_connection_idle{300.0};  ///< [s] a connection without calls is closed (GOAWAY)
  double handshake_timeout{10.0};     ///< [s] a connection that sends no HTTP/2 preface is closed
  int max_streams_per_connection{32}; ///< concurrent calls on one connection (HTTP/2 setting)
  int max_handler_threads{0};         ///< gRPC handler threads; 0: 4·(workers + max_queue) + 16
  int max_free_heap_mb{64};         ///< [MiB] freed heap kept before it goes back to the system
  TlsFiles tls;                    ///< TLS (and mutual TLS) files; empty: plaintext
};

/// The shortest --stall-timeout the binary accepts (0, never, aside) [s]. The server sees a
/// client's progress only through the HTTP/2 window updates its transport sends, and a gRPC C++
/// sync client reads its connection only inside a call that has to wait or at gRPC's backup poll
/// (every 5 s, GRPC_CLIENT_CHANNEL_BACKUP_POLL_INTERVAL_MS): a steady reader's progress may show
/// up to 5 s late, so twice that (issue 10, finding 3). In-process servers (the tests) may go
/// lower: their clients share the server's poller.
inline constexpr double kMinStallTimeout = 10.0;

/// How often the server pings a connection that has calls [s]: a quarter of --stall-timeout
/// (at least 0.1 s, at most 60 s; 60 s without a stall timeout). Besides finding dead peers,
/// the ping is what makes a slow reader's progress visible: a gRPC (chttp2) client does not send
/// the window update for a message its application has read until it writes anyway (or until
/// half its window, megabytes once BDP probing has grown it, is free again), and the ack of a
/// ping is such a write. So a client that reads at least one message per
/// (stall_timeout − this) shows progress before its stall timeout (issue 10, finding 3).
inline double PingInterval(const ServerOptions& o) {
  constexpr double kWithoutStallTimeout = 60.0, kFastest = 0.1;
  return o.stall_timeout > 0 ? std::clamp(o.stall_timeout / 4, kFastest, kWithoutStallTimeout)
                             : kWithoutStallTimeout;
}

/// The handler threads `options` allow (resolving max_handler_threads = 0).
inline int HandlerThreads(const ServerOptions& o) {
  return o.max_handler_threads > 0 ? o.max_handler_threads : 4 * (o.workers + o.max_queue) + 16;
}

}  // namespace armbench::server
