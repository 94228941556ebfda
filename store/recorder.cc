#include "store/recorder.h"

#include <random>

#include "absl/strings/str_format.h"
#include "spdlog/spdlog.h"

namespace armbench::store {
namespace {

// The writer stores at most this many runs per transaction: a large batch amortizes the
// commit, a bounded one keeps a commit's latency bounded.
constexpr std::size_t kMaxBatch = 256;
// How often the writer applies --store-retention while it runs.
constexpr absl::Duration kRetentionEvery = absl::Hours(1);

std::string RandomInstance() {
  std::random_device device;
  const std::uint64_t bits = (std::uint64_t{device()} << 32) ^ device();
  return absl::StrFormat("%012x", bits & 0xffffffffffffULL);
}

}  // namespace

absl::StatusOr<std::unique_ptr<RunRecorder>> RunRecorder::Create(std::unique_ptr<Store> store,
                                                                 const RecorderOptions& options) {
  if (!(options.retention_days >= 0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "--store-retention: must be >= 0, got %g", options.retention_days));
  }
  return std::unique_ptr<RunRecorder>(new RunRecorder(std::move(store), options));
}

RunRecorder::RunRecorder(std::unique_ptr<Store> store, const RecorderOptions& options)
    : options_(options), store_(std::move(store)), instance_(RandomInstance()) {
  ApplyRetention();
  writer_ = std::thread([this] { WriteLoop(); });
}

RunRecorder::~RunRecorder() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  wake_.notify_one();
  writer_.join();
}

std::string RunRecorder::StoredRunId(const std::string& server_run_id) const {
  return absl::StrCat(instance_, "-", server_run_id);
}

std::shared_future<absl::Status> RunRecorder::Record(v1::GetRunResponse run) {
  std::promise<absl::Status> stored;
  std::shared_future<absl::Status> future = stored.get_future().share();
  {
    std::lock_guard lock(mu_);
    queue_.push_back({std::move(run), std::move(stored)});
  }
  wake_.notify_one();
  return future;
}

void RunRecorder::ApplyRetention() {
  last_retention_ = absl::Now();
  if (options_.retention_days <= 0) return;
  auto deleted =
      store_->DeleteStartedBefore(last_retention_ - absl::Hours(24 * options_.retention_days));
  if (!deleted.ok()) {
    spdlog::error("store retention: {}", deleted.status().ToString());
  } else if (*deleted > 0) {
    spdlog::info("store retention: deleted {} runs older than {} days", *deleted,
                 options_.retention_days);
  }
}

void RunRecorder::WriteLoop() {
  std::vector<Pending> batch;
  std::vector<v1::GetRunResponse> runs;
  while (true) {
    {
      std::unique_lock lock(mu_);
      wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and everything is stored
      while (!queue_.empty() && batch.size() < kMaxBatch) {
        batch.push_back(std::move(queue_.front()));
        queue_.pop_front();
      }
    }
    runs.clear();
    for (Pending& p : batch) runs.push_back(std::move(p.run));
    const absl::Status status = store_->Put(runs);
    if (!status.ok()) spdlog::error("store: {} runs not stored: {}", runs.size(), status.ToString());
    for (Pending& p : batch) p.stored.set_value(status);
    batch.clear();
    if (absl::Now() - last_retention_ > kRetentionEvery) ApplyRetention();
  }
}

}  // namespace armbench::store
