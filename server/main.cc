// armbench-server: serves armbench.v1.ArmBench until SIGTERM/SIGINT, then drains and exits 0.

#include <malloc.h>

#include <csignal>
#include <cstdio>
#include <pthread.h>

#include "CLI/CLI.hpp"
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

}  // namespace

int main(int argc, char** argv) {
  armbench::server::ServerOptions o;
  std::string log_level = "info";
  CLI::App app{"armbench-server: the armbench gRPC benchmark service (armbench.v1.ArmBench)"};
  app.add_option("--listen", o.listen, "host:port to listen on")->capture_default_str();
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
                 "a stream whose client accepts no message for this long is cancelled, freeing "
                 "its worker [s]; 0: never")
      ->capture_default_str()
      ->check(AtLeast(0.0));
  app.add_option("--max-request-bytes", o.max_request_bytes, "largest request accepted")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--max-chunk-bytes", o.max_chunk_bytes, "sample bytes per SampleChunk")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--max-sweep-runs", o.max_sweep_runs,
                 "runs per Sweep call (each is validated before any starts)")
      ->capture_default_str()
      ->check(AtLeast(1));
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

  // Chunks are a few hundred KiB each: keep such buffers on the heap instead of mmap/munmap and
  // page faults per chunk (measured: 5x fewer page faults, streaming overhead down).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);

  // Signals go to this thread only (sigwait below), never to gRPC's or the workers' threads.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  auto server = armbench::server::Server::Start(o);
  if (!server.ok()) {
    std::fprintf(stderr, "armbench-server: %s\n", std::string(server.status().message()).c_str());
    return 1;
  }
  spdlog::info("{} listening on {} (port {}), {} workers, queue {}",
               armbench::server::ServerVersion(), o.listen, (*server)->port(), o.workers,
               o.max_queue);
  int received = 0;
  sigwait(&signals, &received);
  spdlog::info("received {}: draining", received == SIGTERM ? "SIGTERM" : "SIGINT");
  (*server)->Shutdown();
  return 0;
}
