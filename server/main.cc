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
#include <thread>

#include "CLI/CLI.hpp"
#include "absl/status/status.h"
#include "server/dashboard_listener.h"
#include "server/flags.h"
#include "server/options.h"
#include "server/server.h"
#include "store/build_info.h"
#include "spdlog/fmt/fmt.h"
#include "spdlog/spdlog.h"

namespace {

// armbench-server's exit statuses (a flag CLI11 refuses exits with CLI11's own, 105 for a value
// out of its bound): its listener failed (EX_TEMPFAIL: restart me), or it could not start (the
// open-file limit, the address).
constexpr int kExitListenerFailed = 75;
constexpr int kExitStartFailed = 1;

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

}  // namespace

int main(int argc, char** argv) {
  armbench::server::ServerOptions o;
  std::string log_level = "info";
  std::int64_t max_open_files = 0;
  CLI::App app{"armbench-server: the armbench gRPC benchmark service (armbench.v1.ArmBench)"};
  armbench::server::AddServerFlags(app, o, log_level, max_open_files);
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
               armbench::store::VersionText(), o.listen, (*server)->port(), o.workers,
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
