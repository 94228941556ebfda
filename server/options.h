#pragma once
// The server's flags, as one struct (main.cc parses them; tests set them directly), and their
// bounds, once: ServerOptions::Validate checks every field by them, armbench-server's flag parser
// checks each flag's value by the same rows (ServerOptionBound), and Server::Start refuses
// options that fail them.

#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <variant>

#include "absl/status/status.h"
#include "base/field_path.h"
#include "server/tls.h"

namespace armbench::server {

struct ServerOptions {
  std::string listen{"127.0.0.1:50051"};  ///< host:port for TCP; empty: in-process only
  int workers{static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))};  ///< ≥ 1
  int max_queue{16};               ///< runs admitted beyond `workers` to wait, ≥ 0
  /// Queue slots one client connection's runs may take beyond `workers` once it holds runs
  /// (ConnectionQuota); -1: half of max_queue. A value ≥ max_queue leaves max_queue alone.
  int max_queue_per_connection{-1};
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
  // Connections: what an idle or hostile client may hold.
  double max_connection_idle{300.0};  ///< [s] a connection without calls is closed (GOAWAY)
  double handshake_timeout{10.0};     ///< [s] a connection that sends no HTTP/2 preface is closed
  int max_streams_per_connection{32}; ///< concurrent calls on one connection (HTTP/2 setting)
  int max_free_heap_mb{64};         ///< [MiB] freed heap kept before it goes back to the system
  TlsFiles tls;                    ///< TLS (and mutual TLS) files; empty: plaintext
  // The results store: every run the server ends, kept (store/store.h).
  std::string store;               ///< an SQLite file or postgresql:// URI; empty: no store
  bool store_samples{false};       ///< keep every run's samples too (compressed)
  double store_retention_days{0};  ///< [days] stored runs older than this are deleted; 0: none
  // The web dashboard: the store, read-only, over HTTP(S) (server/dashboard_listener.h).
  std::string http;                ///< host:port of the dashboard; empty: none (needs `store`)
  double http_idle_timeout{5.0};   ///< [s] a keep-alive connection without a request is closed
  int http_max_requests{8};        ///< requests the dashboard serves at once (a thread each)

  /// OK when every option is within its bound (kServerOptionBounds; `listen` and `http` empty
  /// or a host:port, ParseListenAddress; `http` only with `store`); else INVALID_ARGUMENT naming the first that is not by its
  /// flag, with the bound: "--workers: must be >= 1, got 0", "--grace-period: must be finite,
  /// got inf".
  absl::Status Validate() const;
};

/// The lower bound of one numeric option, as its flag says it: a finite value >= `min` (> `min`
/// when `strict`); integers by their own type. One row per option of ServerOptions.
struct ServerOptionBound {
  using Field = std::variant<int ServerOptions::*, std::int64_t ServerOptions::*,
                             double ServerOptions::*>;
  std::string_view flag;  ///< "--workers"
  Field field;            ///< &ServerOptions::workers
  double min;
  bool strict{false};

  /// The field's value in `options` against the bound: "must be >= 1, got 0" under `path` (the
  /// flag's name, or none when the caller names it, as CLI11 does).
  absl::Status Check(const ServerOptions& options, const base::FieldPath& path) const;
  /// ">= 1", "> 0": the bound, as the messages and --help say it.
  std::string Text() const;
};

/// Every bounded option of ServerOptions, in the order of its fields.
std::span<const ServerOptionBound> ServerOptionBounds();

/// The row of `flag`; null when the flag has no bound.
const ServerOptionBound* FindServerOptionBound(std::string_view flag);

/// The shortest --stall-timeout the binary accepts (0, never, aside) [s]. The server sees a
/// client's progress only through the HTTP/2 window updates its transport sends, and a gRPC C++
/// sync client reads its connection only inside a call that has to wait or at gRPC's backup poll
/// (every 5 s, GRPC_CLIENT_CHANNEL_BACKUP_POLL_INTERVAL_MS): a steady reader's progress may show
/// up to 5 s late, so twice that. In-process servers (the tests) may go
/// lower: their clients share the server's poller.
inline constexpr double kMinStallTimeout = 10.0;

/// How often the server pings a connection that has calls [s]: a quarter of --stall-timeout
/// (at least 0.1 s, at most 60 s; 60 s without a stall timeout). Besides finding dead peers,
/// the ping is what makes a slow reader's progress visible: a gRPC (chttp2) client does not send
/// the window update for a message its application has read until it writes anyway (or until
/// half its window, megabytes once BDP probing has grown it, is free again), and the ack of a
/// ping is such a write. So a client that reads at least one message per
/// (stall_timeout − this) shows progress before its stall timeout.
inline double PingInterval(const ServerOptions& o) {
  constexpr double kWithoutStallTimeout = 60.0, kFastest = 0.1;
  return o.stall_timeout > 0 ? std::clamp(o.stall_timeout / 4, kFastest, kWithoutStallTimeout)
                             : kWithoutStallTimeout;
}

/// The runs one connection may hold at once (resolving max_queue_per_connection = -1).
inline int RunsPerConnection(const ServerOptions& o) {
  return o.workers +
         (o.max_queue_per_connection >= 0 ? o.max_queue_per_connection : o.max_queue / 2);
}

}  // namespace armbench::server
