// armbench-server: serves armbench.v1.ArmBench until SIGTERM/SIGINT, then drains and exits 0.

#include <malloc.h>
#include <sys/resource.h>

#include <fcntl.h>
#include <pthread.h>
#include <unistd.h>

#include <cerrno>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <variant>

#include "CLI/CLI.hpp"
#include "absl/status/status.h"
#include "base/check.h"
#include "server/dashboard_listener.h"
#include "server/options.h"
#include "server/listen_address.h"
#include "server/server.h"
#include "spdlog/fmt/fmt.h"
#include "spdlog/spdlog.h"

namespace {

// armbench-server's exit statuses (a flag CLI11 refuses exits with CLI11's own, 105 for a value
// out of its bound): its listener failed (EX_TEMPFAIL: restart me), or it could not start (the
// open-file limit, the address).
constexpr int kExitListenerFailed = 75;
constexpr int kExitStartFailed = 1;

using armbench::server::ServerOptionBound;

// A flag's value against its bound (server/options.h's row, the one ServerOptions::Validate and
// Server::Start apply): "must be >= 1, got 0", unnamed (CLI11 adds the flag's name: "--workers:
// must be >= 1, got 0").
absl::Status CheckFlag(const ServerOptionBound& bound, const std::string& input) {
  armbench::server::ServerOptions probe;
  const bool number = std::visit(
      [&](auto member) { return CLI::detail::lexical_cast(input, probe.*member); }, bound.field);
  if (!number) return absl::InvalidArgumentError("must be a number, got " + input);
  return bound.Check(probe, armbench::base::FieldPath());
}

// A status as a CLI11 validator's answer: empty when it is OK, else its message.
std::string ForCli11(const absl::Status& status) {
  return status.ok() ? std::string() : std::string(status.message());
}

// The CLI11 validator of a flag that has a row in server/options.h (every numeric option does).
CLI::Validator Bounded(std::string_view flag) {
  const ServerOptionBound* bound = armbench::server::FindServerOptionBound(flag);
  if (bound == nullptr) {  // a flag added here without its row: a bug, found at start
    std::fprintf(stderr, "armbench-server: %.*s has no bound in server/options.h\n",
                 static_cast<int>(flag.size()), flag.data());
    std::abort();
  }
  return CLI::Validator([bound](std::string& input) { return ForCli11(CheckFlag(*bound, input)); },
                        bound->Text());
}

// --stall-timeout: its bound, and beyond it 0 (never) or at least kMinStallTimeout, with the
// reason in the message (the binary's own floor: in-process servers may go lower).
CLI::Validator StallTimeoutValidator() {
  using armbench::server::kMinStallTimeout;
  const ServerOptionBound* bound = armbench::server::FindServerOptionBound("--stall-timeout");
  return CLI::Validator(
      [bound](std::string& input) -> std::string {
        if (absl::Status refused = CheckFlag(*bound, input); !refused.ok()) {
          return ForCli11(refused);
        }
        double value = 0;
        CLI::detail::lexical_cast(input, value);
        if (value == 0 || value >= kMinStallTimeout) return {};
        return fmt::format(
            "must be 0 (never) or >= {} s, got {}: a gRPC C++ sync client reads its connection "
            "only inside a call that waits or at gRPC's 5 s backup poll, so the server may see "
            "a steady reader's progress up to 5 s late",
            kMinStallTimeout, input);
      },
      fmt::format("0 or >= {}", kMinStallTimeout));
}

// --max-open-files (the process's, not the service's): an integer >= 0.
CLI::Validator OpenFilesValidator() {
  return CLI::Validator(
      [](std::string& input) -> std::string {
        std::int64_t value = 0;
        if (!CLI::detail::lexical_cast(input, value)) return "must be a number, got " + input;
        return ForCli11(armbench::base::Check::AtLeast(armbench::base::FieldPath(), value, 0));
      },
      ">= 0");
}

// --listen checked before gRPC sees it (server/listen_address.h).
CLI::Validator ListenValidator() {
  return CLI::Validator(
      [](std::string& input) -> std::string {
        return ForCli11(armbench::server::ParseListenAddress(input).status());
      },
      "HOST:PORT");
}

// The soft RLIMIT_NOFILE: `limit` > 0 sets it (at most the hard limit), 0 raises it to the
// hard limit. Every connection is a file handle, and the usual soft default (1024) is what a
// thousand idle connections exhaust.
absl::Status SetOpenFileLimit(std::int64_t limit) {
  rlimit nofile{};
  if (getrlimit(RLIMIT_NOFILE, &nofile) != 0) return absl::OkStatus();  // keep what we have
  const rlim_t wanted = limit > 0 ? static_cast<rlim_t>(limit) : nofile.rlim_max;
  if (nofile.rlim_max != RLIM_INFINITY && wanted > nofile.rlim_max) {
    return absl::InvalidArgumentError(
        fmt::format("--max-open-files: must be <= {} (the hard limit), got {}",
                    static_cast<unsigned long long>(nofile.rlim_max), limit));
  }
  nofile.rlim_cur = wanted;
  if (setrlimit(RLIMIT_NOFILE, &nofile) != 0) {
    return absl::PermissionDeniedError(
        fmt::format("--max-open-files: setrlimit failed: {}", std::strerror(errno)));
  }
  spdlog::info("open file limit {} (hard limit {})", static_cast<unsigned long long>(wanted),
               static_cast<unsigned long long>(nofile.rlim_max));
  return absl::OkStatus();
}

// The flags, each numeric one checked by its row of server/options.h.
void AddFlags(CLI::App& app, armbench::server::ServerOptions& o, std::string& log_level,
              std::int64_t& max_open_files) {
  const auto bounded = [&app](const char* flag, auto& field, const char* description) {
    return app.add_option(flag, field, description)->capture_default_str()->check(Bounded(flag));
  };
  app.add_option("--listen", o.listen, "host:port to listen on (port 0: the system picks)")
      ->capture_default_str()
      ->check(ListenValidator());
  bounded("--workers", o.workers, "simulations run at once");
  bounded("--max-queue", o.max_queue, "admitted runs waiting for a worker");
  bounded("--max-queue-per-connection", o.max_queue_per_connection,
          "queue slots the runs of one client connection may take beyond --workers (its "
          "first call is bounded by the queue alone); -1: half of --max-queue");
  bounded("--max-duration", o.max_duration, "longest simulated duration per run [s]");
  bounded("--max-steps", o.max_steps, "most physics steps per run");
  bounded("--grace-period", o.grace_period,
          "on SIGTERM/SIGINT, time running streams get before they are cancelled [s]");
  app.add_option("--stall-timeout", o.stall_timeout,
                 "a stream whose client keeps its receive window closed for this long is "
                 "cancelled [s]; connections with calls are pinged every quarter of it (at "
                 "least 0.1 s) so that a slow reader's progress shows; 0: never")
      ->capture_default_str()
      ->check(StallTimeoutValidator());
  bounded("--max-request-bytes", o.max_request_bytes, "largest request accepted");
  bounded("--max-chunk-bytes", o.max_chunk_bytes, "sample bytes per SampleChunk");
  bounded("--max-joints", o.max_joints,
          "links of an inline arm, and entries of any per-joint list of a request");
  bounded("--max-compare-runs", o.max_compare_runs, "runs of one Compare");
  bounded("--max-connection-idle", o.max_connection_idle,
          "a connection without calls for this long is closed [s]");
  bounded("--handshake-timeout", o.handshake_timeout,
          "a connection that does not start HTTP/2 within this is closed [s]");
  bounded("--max-streams-per-connection", o.max_streams_per_connection,
          "concurrent calls one connection may carry");
  bounded("--max-handler-threads", o.max_handler_threads,
          "gRPC handler threads (beyond them calls get RESOURCE_EXHAUSTED); "
          "0: 4*(workers + max-queue) + 16");
  bounded("--max-free-heap", o.max_free_heap_mb,
          "freed heap the process keeps before it gives it back to the system [MiB] "
          "(a stream flood frees hundreds of MiB at once)");
  app.add_option("--max-open-files", max_open_files,
                 "soft limit on open files (connections); 0: raise it to the hard limit")
      ->capture_default_str()
      ->check(OpenFilesValidator());
  bounded("--max-sweep-runs", o.max_sweep_runs,
          "runs per Sweep call (each is validated before any starts)");
  bounded("--max-sweep-steps", o.max_sweep_steps,
          "physics steps (duration / dt) of a Sweep call's runs in total (checked before "
          "any is validated)");
  app.add_option("--tls-cert", o.tls.cert,
                 "serve TLS with this certificate chain (PEM); needs --tls-key")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-key", o.tls.key, "the private key of --tls-cert (PEM)")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-client-ca", o.tls.client_ca,
                 "mutual TLS: require a client certificate signed by this CA (PEM)")
      ->check(CLI::ExistingFile);
  app.add_option("--store", o.store,
                 "keep every run the server ends (completed, diverged or cancelled) in this "
                 "SQLite file (WAL mode; created if absent) or PostgreSQL database "
                 "(postgresql://USER@HOST/DB: replicas share it), for ListRuns, GetRun, DeleteRuns");
  app.add_flag("--store-samples", o.store_samples,
               "keep every run's samples in the store too (compressed); needs --store")
      ->needs("--store");
  bounded("--store-retention", o.store_retention_days,
          "delete stored runs older than this many days (at start, then hourly); 0: keep all")
      ->needs("--store");
  app.add_option("--http", o.http,
                 "also serve the web dashboard of --store on this host:port (HTTPS with "
                 "--tls-cert; docs/dashboard.md); loopback unless told otherwise")
      ->check(ListenValidator())
      ->needs("--store");
  bounded("--http-idle-timeout", o.http_idle_timeout,
          "a dashboard connection without a request for this long is closed [s]")
      ->needs("--http");
  bounded("--http-max-requests", o.http_max_requests,
          "dashboard requests served at once (more connections wait to be accepted)")
      ->needs("--http");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical, off")
      ->capture_default_str()
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
}

}  // namespace

int main(int argc, char** argv) {
  armbench::server::ServerOptions o;
  std::string log_level = "info";
  std::int64_t max_open_files = 0;
  CLI::App app{"armbench-server: the armbench gRPC benchmark service (armbench.v1.ArmBench)"};
  AddFlags(app, o, log_level, max_open_files);
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));
  if (absl::Status limit = SetOpenFileLimit(max_open_files); !limit.ok()) {
    std::fprintf(stderr, "%s\n", std::string(limit.message()).c_str());
    return kExitStartFailed;
  }

  // Chunks are a few hundred KiB each: keep such buffers on the heap instead of mmap/munmap and
  // page faults per chunk (measured: 5x fewer page faults, streaming overhead down).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  // A burst of calls runs on many gRPC threads; glibc gives each its own arena (up to 8 per
  // core), each keeping its freed memory. A few arenas, trimmed once idle (call_registry.cc),
  // keep a stream flood from leaving its peak resident.
  mallopt(M_ARENA_MAX, 4);

  // Signals go to this thread only (sigwait below), never to gRPC's or the workers' threads.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  // Two descriptors held back for the exit path of a process that ran out of them (the
  // listener's EMFILE): its log line, the drain and the runtime's own checks (a sanitizer's
  // memory probe opens a pipe) get descriptors again once these are closed.
  int reserved_fds[2] = {open("/dev/null", O_RDONLY | O_CLOEXEC),
                         open("/dev/null", O_RDONLY | O_CLOEXEC)};

  // Stops main(): a signal (exit 0 after draining) or the listener's failure (exit 75).
  std::mutex stop_mu;  // guards received and listener_failure
  std::condition_variable stop_cv;
  int received = 0;
  std::string listener_failure;
  armbench::server::SetListenerFailureHandler([&](const std::string& why) {
    std::lock_guard lock(stop_mu);
    if (listener_failure.empty()) listener_failure = why.empty() ? "accept failed" : why;
    stop_cv.notify_all();
  });

  auto server = armbench::server::Server::Start(o);
  if (!server.ok()) {
    std::fprintf(stderr, "armbench-server: %s\n", std::string(server.status().message()).c_str());
    return kExitStartFailed;
  }
  spdlog::info("{} listening on {} (port {}), {} workers, queue {}",
               armbench::server::ServerVersion(), o.listen, (*server)->port(), o.workers,
               o.max_queue);
  std::unique_ptr<armbench::server::DashboardListener> dashboard;
  if (!o.http.empty()) {
    auto started = armbench::server::DashboardListener::Start(o);
    if (!started.ok()) {
      std::fprintf(stderr, "armbench-server: %s\n",
                   std::string(started.status().message()).c_str());
      (*server)->Shutdown();
      return kExitStartFailed;
    }
    dashboard = *std::move(started);
    spdlog::info("dashboard on {} (port {})", dashboard->url(), dashboard->port());
  }
  std::thread signal_waiter([&] {
    int signal = 0;
    sigwait(&signals, &signal);
    std::lock_guard lock(stop_mu);
    received = signal;
    stop_cv.notify_all();
  });
  std::unique_lock lock(stop_mu);
  stop_cv.wait(lock, [&] { return received != 0 || !listener_failure.empty(); });
  if (received == 0) {
    // gRPC 1.51 stops accepting on a listener after an accept4 error (EMFILE: out of file
    // handles) and never resumes, while the process stays alive: exit non-zero so that the
    // supervisor restarts the server, after the running streams had their grace period.
    for (int& fd : reserved_fds) {
      if (fd >= 0) close(fd);
      fd = -1;
    }
    spdlog::critical("the listener stopped accepting connections ({}); gRPC does not recover "
                     "from this: draining, then exiting with status {} to be restarted",
                     listener_failure, kExitListenerFailed);
    lock.unlock();
    pthread_kill(signal_waiter.native_handle(), SIGTERM);  // ends its sigwait
    signal_waiter.join();
    dashboard.reset();
    (*server)->Shutdown();
    return kExitListenerFailed;
  }
  lock.unlock();
  signal_waiter.join();
  spdlog::info("received {}: draining", received == SIGTERM ? "SIGTERM" : "SIGINT");
  dashboard.reset();
  (*server)->Shutdown();
  return 0;
}
