#pragma once
// A fixed pool of simulation workers with explicit, all-or-nothing admission.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <span>
#include <thread>
#include <vector>

namespace armbench::server {

/// At most `workers` tasks run at once and at most `max_queue` wait; a submission that does not
/// fit is refused at once (the caller answers RESOURCE_EXHAUSTED), never queued unboundedly.
class WorkerPool {
 public:
  using Task = std::function<void()>;

  /// workers ≥ 1, max_queue ≥ 0.
  WorkerPool(int workers, int max_queue);
  /// Runs what is still queued, then joins the workers.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Admits every task or none: they fit when pending() + tasks.size() ≤ workers + max_queue.
  /// On success the tasks' ids (for Withdraw) are appended to `ids`.
  bool TrySubmit(std::vector<Task> tasks, std::vector<std::uint64_t>* ids);

  /// Removes the tasks among `ids` that have not started; returns how many it removed.
  int Withdraw(std::span<const std::uint64_t> ids);

  /// Tasks admitted and not finished (running + queued).
  int pending() const;
  int running() const;

  /// Waits until pending() == 0 or `deadline`; true when idle.
  bool WaitIdle(std::chrono::steady_clock::time_point deadline) const;

  /// Waits until none of the tasks `ids` is queued or running (each has finished or was
  /// withdrawn) and its worker is counted free again.
  void WaitDone(std::span<const std::uint64_t> ids) const;

  int workers() const { return workers_; }
  int max_queue() const { return max_queue_; }

 private:
  struct Entry {
    std::uint64_t id;
    Task task;
  };
  void Work(std::stop_token stop);

  const int workers_;
  const int max_queue_;
  mutable std::mutex mu_;
  std::condition_variable_any work_;   // a task was queued, or stop
  mutable std::condition_variable idle_;  // pending_ dropped
  std::deque<Entry> queue_;
  std::vector<std::uint64_t> running_ids_;  // size() == running_
  int running_{0};
  std::uint64_t next_id_{1};
  std::vector<std::jthread> threads_;  // last: joined first on destruction
};

}  // namespace armbench::server
