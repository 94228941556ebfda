#pragma once
// A call's runs from their resolved scenario to a built simulation with its header, and from
// their end to the results store: what every RPC that runs simulations shares.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "armbench/v1/armbench.pb.h"
#include "base/field_path.h"
#include "config/translate.h"
#include "controllers/controller.h"
#include "server/options.h"
#include "server/worker_pool.h"
#include "sim/simulation.h"
#include "store/recorder.h"

namespace armbench::server {

/// A run resolved and checked, not built yet.
struct PlannedRun {
  config::ResolvedRun run;
  std::string label;
  base::FieldPath controller_path;  // the run's Controller: "controller", "runs[2].controller"
  // Replaces the scenario's law when set (a Control client's RemoteController).
  std::unique_ptr<controllers::Controller> controller;
  v1::RunContext context{};  // the request's tags, command line and group
};

/// A built run.
struct Job {
  std::string run_id;
  std::string label;
  std::unique_ptr<sim::Simulation> sim;
  v1::RunHeader header;
  int chunk_samples{config::kDefaultChunkSamples};
  v1::RunContext context;
};

/// Builds runs (ids, simulations, headers) and hands ended ones to the store. Thread-safe.
class RunBuilder {
 public:
  /// `recorder`: null without --store. `pool`: where a run waiting for the store parks.
  RunBuilder(const ServerOptions& options, store::RunRecorder* recorder, WorkerPool& pool)
      : options_(options), recorder_(recorder), pool_(pool) {}

  /// A fresh run id ("r000042").
  std::string NewRunId();
  /// `run_id` empty: a fresh one. `cancelled` is polled by the simulation's pre-run check (its
  /// cost grows with the run's length): true ends the build with CANCELLED.
  absl::StatusOr<Job> BuildJob(PlannedRun planned, std::string run_id,
                               const std::function<bool()>& cancelled);
  /// The job of `planned` once its simulation `sim` is built.
  Job JobOf(PlannedRun planned, std::unique_ptr<sim::Simulation> sim, std::string run_id);
  /// The one call of a run's end path with the store (server/run_builder.cc): hands the ended
  /// run to the store's writer and waits, parked (its worker and admission slot serve other
  /// runs meanwhile), until it is committed, so a run reported ended is durable. Nothing
  /// without --store, or for a run that was never built (no header). On the run's worker.
  void StoreEnded(const v1::RunHeader& header, const std::string& label,
                  const v1::RunContext& context, const v1::RunSummary& summary,
                  std::vector<v1::SampleChunk> chunks);
  bool StoresSamples() const { return recorder_ != nullptr && recorder_->keeps_samples(); }
  store::RunRecorder* recorder() const { return recorder_; }

 private:
  const ServerOptions& options_;
  store::RunRecorder* const recorder_;
  WorkerPool& pool_;
  std::atomic<std::uint64_t> next_run_{1};
};

}  // namespace armbench::server
