#pragma once
// RunRecorder: what a server hands every ended run to. A run goes into a queue and one writer
// thread stores the queue in batches (one transaction each), so the worker that ended the run
// never waits on the disk; the future Record returns is ready once the run is committed, and
// the server reports the run ended (sends its summary) only then: a run a client was told has
// ended survives the server being killed.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "armbench/v1/armbench.pb.h"
#include "store/store.h"

namespace armbench::store {

struct RecorderOptions {
  /// Keep the runs' samples (--store-samples).
  bool samples{false};
  /// Delete runs older than this many days (--store-retention); 0: keep every run.
  double retention_days{0};
};

class RunRecorder {
 public:
  /// Starts the writer thread over `store`; applies the retention once now.
  static absl::StatusOr<std::unique_ptr<RunRecorder>> Create(std::unique_ptr<Store> store,
                                                             const RecorderOptions& options);
  /// Stores what is queued, then stops the writer.
  ~RunRecorder();

  /// The id a run of this server (`server_run_id`, "r000042") is stored under: unique across
  /// restarts and replicas ("<12 random hex digits>-r000042").
  std::string StoredRunId(const std::string& server_run_id) const;
  bool keeps_samples() const { return options_.samples; }

  /// Queues `run` (entry().run_id set) and returns at once; the future is ready once the run
  /// is committed (OK) or its transaction failed (the error, also logged).
  std::shared_future<absl::Status> Record(v1::GetRunResponse run);

  /// For reads (ListRuns, GetRun) and deletes: the store is thread-safe.
  Store& store() { return *store_; }

 private:
  struct Pending {
    v1::GetRunResponse run;
    std::promise<absl::Status> stored;
  };
  RunRecorder(std::unique_ptr<Store> store, const RecorderOptions& options);
  void WriteLoop();
  void ApplyRetention();

  const RecorderOptions options_;
  std::unique_ptr<Store> store_;
  const std::string instance_;  // this recorder's prefix of stored ids
  std::mutex mu_;
  std::condition_variable wake_;
  std::deque<Pending> queue_;  // guarded by mu_
  bool stopping_{false};       // guarded by mu_
  absl::Time last_retention_;  // the writer's
  std::thread writer_;         // last: it starts once everything above exists
};

}  // namespace armbench::store
