#include "server/flags.h"

#include <cstdio>
#include <cstdlib>
#include <string_view>
#include <variant>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "base/check.h"
#include "server/listen_address.h"
#include "store/build_info.h"
#include "spdlog/fmt/fmt.h"

namespace armbench::server {
namespace {

// A flag's value against its bound (server/options.h's row, the one ServerOptions::Validate and
// Server::Start apply): "must be >= 1, got 0", unnamed (CLI11 adds the flag's name: "--workers:
// must be >= 1, got 0").
absl::Status CheckFlag(const ServerOptionBound& bound, const std::string& input) {
  ServerOptions probe;
  const bool number = std::visit(
      [&](auto member) { return CLI::detail::lexical_cast(input, probe.*member); }, bound.field);
  if (!number) return absl::InvalidArgumentError("must be a number, got " + input);
  return bound.Check(probe, base::FieldPath());
}

// A status as a CLI11 validator's answer: empty when it is OK, else its message.
std::string ForCli11(const absl::Status& status) {
  return status.ok() ? std::string() : std::string(status.message());
}

// The CLI11 validator of a flag that has a row in server/options.h (every numeric option does).
CLI::Validator Bounded(std::string_view flag) {
  const ServerOptionBound* bound = FindServerOptionBound(flag);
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
  const ServerOptionBound* bound = FindServerOptionBound("--stall-timeout");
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
        return ForCli11(base::Check::AtLeast(base::FieldPath(), value, 0));
      },
      ">= 0");
}

// --listen checked before gRPC sees it (server/listen_address.h).
CLI::Validator ListenValidator() {
  return CLI::Validator(
      [](std::string& input) -> std::string {
        return ForCli11(ParseListenAddress(input).status());
      },
      "HOST:PORT");
}

}  // namespace

void AddServerFlags(CLI::App& app, ServerOptions& o, std::string& log_level,
                    std::int64_t& max_open_files) {
  app.set_version_flag("--version", store::VersionText());
  const auto bounded = [&app](const char* flag, auto& field, const char* description) {
    return app.add_option(flag, field, description)->capture_default_str()->check(Bounded(flag));
  };
  app.add_option("--listen", o.listen, "host:port to listen on (port 0: the system picks)")
      ->capture_default_str()
      ->check(ListenValidator());
  // Its default is the machine's core count: shown as such, so that the help and the docs are
  // the same on every machine.
  bounded("--workers", o.workers, "simulations computing at once (a hard bound)")
      ->default_str("cores");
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


std::string FlagsMarkdown(const CLI::App& app) {
  // A cell of a Markdown table: '|' escaped, no line breaks.
  const auto cell = [](std::string text) {
    return absl::StrReplaceAll(text, {{"|", "\\|"}, {"\n", " "}});
  };
  std::string md =
      "| flag | value | default | what it sets |\n"
      "|---|---|---|---|\n";
  for (const CLI::Option* option : app.get_options()) {
    if (option->get_name() == "--help") continue;
    const std::string value = option->get_type_name();
    const std::string default_text = option->get_default_str();
    absl::StrAppend(&md, "| `", option->get_name(), "` | ", value.empty() ? "—" : cell(value),
                    " | ", default_text.empty() ? "—" : absl::StrCat("`", default_text, "`"), " | ",
                    cell(option->get_description()), " |\n");
  }
  return md;
}

}  // namespace armbench::server
