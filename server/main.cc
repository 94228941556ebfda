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
#include <cstring>
#include <mutex>
#include <string>
#include <thread>

#include "CLI/CLI.hpp"
#include "server/listen_address.h"
#include "server/server.h"
#include "spdlog/fmt/fmt.h"
#include "spdlog/spdlog.h"

namespace {

// A bound check that says what it wants: "--workers: must be >= 1, got 0" (CLI11 adds the
// flag's name), rather than CLI11's "Value 0 not in range 0.000000 to 1.797693e+308".
template <class T>
CLI::Validator AtLeast(T min, bool strictly = false) {
  const std::string bound = fmt::format("{}", min);
  return CLI::Validator(
      [=](std::string& input) -> std::string {
        T value{};
        if (!CLI::detail::lexical_cast(input, value)) return "must be a number, got " + input;
        if (strictly ? value > min : value >= min) return {};
        return std::string("must be ") + (strictly ? "> " : ">= ") + bound + ", got " + input;
      },
      std::string(strictly ? "> " : ">= ") + bound);
}

// --stall-timeout: 0 (never) or at least kMinStallTimeout, with the reason in the message.
CLI::Validator StallTimeoutValidator() {
  using armbench::server::kMinStallTimeout;
  return CLI::Validator(
      [](std::string& input) -> std::string {
        double value = 0;
        if (!CLI::detail::lexical_cast(input, value)) return "must be a number, got " + input;
        if (value == 0 || value >= kMinStallTimeout) return {};
        return fmt::format(
            "must be 0 (never) or >= {} s, got {}: a gRPC C++ sync client reads its connection "
            "only inside a call that waits or at gRPC's 5 s backup poll, so the server may see "
            "a steady reader's progress up to 5 s late",
            kMinStallTimeout, input);
      },
      fmt::format("0 or >= {}", kMinStallTimeout));
}

// --listen checked before gRPC sees it (server/listen_address.h).
CLI::Validator ListenValidator() {
  return CLI::Validator(
      [](std::string& input) -> std::string {
        auto parsed = armbench::server::ParseListenAddress(input);
        return parsed.ok() ? std::string() : std::string(parsed.status().message());
      },
      "HOST:PORT");
}

// The soft RLIMIT_NOFILE: `limit` > 0 sets it (at most the hard limit), 0 raises it to the
// hard limit. Every connection is a file handle, and the usual soft default (1024) is what a
// thousand idle connections exhaust.
bool SetOpenFileLimit(std::int64_t limit) {
  rlimit nofile{};
  if (getrlimit(RLIMIT_NOFILE, &nofile) != 0) return true;  // keep what we have
  const rlim_t wanted = limit > 0 ? static_cast<rlim_t>(limit) : nofile.rlim_max;
  if (nofile.rlim_max != RLIM_INFINITY && wanted > nofile.rlim_max) {
    std::fprintf(stderr, "--max-open-files: must be <= %llu (the hard limit), got %lld\n",
                 static_cast<unsigned long long>(nofile.rlim_max), static_cast<long long>(limit));
    return false;
  }
  nofile.rlim_cur = wanted;
  if (setrlimit(RLIMIT_NOFILE, &nofile) != 0) {
    std::fprintf(stderr, "--max-open-files: setrlimit failed: %s\n", std::strerror(errno));
    return false;
  }
  spdlog::info("open file limit {} (hard limit {})", static_cast<unsigned long long>(wanted),
               static_cast<unsigned long long>(nofile.rlim_max));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  armbench::server::ServerOptions o;
  std::string log_level = "info";
  CLI::App app{"armbench-server: the armbench gRPC benchmark service (armbench.v1.ArmBench)"};
  app.add_option("--listen", o.listen, "host:port to listen on (port 0: the system picks)")
      ->capture_default_str()
      ->check(ListenValidator());
  app.add_option("--workers", o.workers, "simulations run at once")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--max-queue", o.max_queue, "admitted runs waiting for a worker")
      ->capture_default_str()
      ->check(AtLeast(0));
  app.add_option("--max-duration", o.max_duration, "longest simulated duration per run [s]")
      ->capture_default_str()
      ->check(AtLeast(0.0, /*strictly=*/true));
  app.add_option("--max-steps", o.max_steps, "most physics steps per run")
      ->capture_default_str()
      ->check(AtLeast<std::int64_t>(1));
  app.add_option("--grace-period", o.grace_period,
                 "on SIGTERM/SIGINT, time running streams get before they are cancelled [s]")
      ->capture_default_str()
      ->check(AtLeast(0.0));
  app.add_option("--stall-timeout", o.stall_timeout,
                 "a stream whose client keeps its receive window closed for this long is "
                 "cancelled [s]; connections with calls are pinged every quarter of it (at "
                 "least 0.1 s) so that a slow reader's progress shows; 0: never")
      ->capture_default_str()
      ->check(StallTimeoutValidator());
  app.add_option("--max-request-bytes", o.max_request_bytes, "largest request accepted")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--max-chunk-bytes", o.max_chunk_bytes, "sample bytes per SampleChunk")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--max-joints", o.max_joints,
                 "links of an inline arm, and entries of any per-joint list of a request")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--max-compare-runs", o.max_compare_runs, "runs of one Compare")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--max-connection-idle", o.max_connection_idle,
                 "a connection without calls for this long is closed [s]")
      ->capture_default_str()
      ->check(AtLeast(0.0, /*strictly=*/true));
  app.add_option("--handshake-timeout", o.handshake_timeout,
                 "a connection that does not start HTTP/2 within this is closed [s]")
      ->capture_default_str()
      ->check(AtLeast(0.0, /*strictly=*/true));
  app.add_option("--max-streams-per-connection", o.max_streams_per_connection,
                 "concurrent calls one connection may carry")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--max-handler-threads", o.max_handler_threads,
                 "gRPC handler threads (beyond them calls get RESOURCE_EXHAUSTED); "
                 "0: 4*(workers + max-queue) + 16")
      ->capture_default_str()
      ->check(AtLeast(0));
  app.add_option("--max-free-heap", o.max_free_heap_mb,
                 "freed heap the process keeps before it gives it back to the system [MiB] "
                 "(a stream flood frees hundreds of MiB at once)")
      ->capture_default_str()
      ->check(AtLeast(1));
  std::int64_t max_open_files = 0;
  app.add_option("--max-open-files", max_open_files,
                 "soft limit on open files (connections); 0: raise it to the hard limit")
      ->capture_default_str()
      ->check(AtLeast<std::int64_t>(0));
  app.add_option("--max-sweep-runs", o.max_sweep_runs,
                 "runs per Sweep call (each is validated before any starts)")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--max-sweep-steps", o.max_sweep_steps,
                 "physics steps (duration / dt) of a Sweep call's runs in total (checked before "
                 "any is validated)")
      ->capture_default_str()
      ->check(AtLeast<std::int64_t>(1));
  app.add_option("--tls-cert", o.tls.cert,
                 "serve TLS with this certificate chain (PEM); needs --tls-key")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-key", o.tls.key, "the private key of --tls-cert (PEM)")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-client-ca", o.tls.client_ca,
                 "mutual TLS: require a client certificate signed by this CA (PEM)")
      ->check(CLI::ExistingFile);
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical, off")
      ->capture_default_str()
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));
  if (!SetOpenFileLimit(max_open_files)) return 1;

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
  std::mutex stop_mu;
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
    return 1;
  }
  spdlog::info("{} listening on {} (port {}), {} workers, queue {}",
               armbench::server::ServerVersion(), o.listen, (*server)->port(), o.workers,
               o.max_queue);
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
                     listener_failure, armbench::server::kExitListenerFailed);
    lock.unlock();
    pthread_kill(signal_waiter.native_handle(), SIGTERM);  // ends its sigwait
    signal_waiter.join();
    (*server)->Shutdown();
    return armbench::server::kExitListenerFailed;
  }
  lock.unlock();
  signal_waiter.join();
  spdlog::info("received {}: draining", received == SIGTERM ? "SIGTERM" : "SIGINT");
  (*server)->Shutdown();
  return 0;
}
