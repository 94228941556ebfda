#pragma once
// A fixed pool of simulation workers with explicit, all-or-nothing admission.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"

namespace armbench::server {

/// At most `workers` tasks run at once and at most `max_queue` wait; a submission that does not
/// fit is refused at once (the caller answers RESOURCE_EXHAUSTED), never queued unboundedly.
///
/// Admission comes before the work is even built: TryAdmit() holds slots, which the caller then
/// fills (Admission::Submit) or gives back (the Admission's destruction).
///
/// A running task that waits on its client (its stream is full) parks: it then counts neither
/// against the workers nor against admission, so a client that does not read holds no CPU slot
/// and no queue slot while ordinary requests wait. At most `workers + max_queue` tasks are
/// parked at once (one thread each); beyond that, a waiting task keeps its slot. A parked task
/// resumes (Unpark) only into a free worker, ahead of the queue: `workers` is a hard bound on
/// the tasks computing at once, parked and resumed ones included.
class WorkerPool {
 public:
  using Task = std::function<void()>;

  /// A pool of `workers` ≥ 1 workers admitting `max_queue` ≥ 0 tasks beyond them; nothing out of
  /// these bounds is clamped: INVALID_ARGUMENT names it ("workers: must be >= 1, got 0").
  static absl::StatusOr<std::unique_ptr<WorkerPool>> Create(int workers, int max_queue);
  /// Runs what is still queued, then joins the workers.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Slots held for tasks not built yet. Move-only; releases what was not submitted.
  class Admission {
   public:
    Admission(Admission&& other) noexcept;
    Admission& operator=(Admission&&) = delete;
    ~Admission();
    /// Queues the tasks (at most the slots held; the rest of the slots are released). Their
    /// ids (for Withdraw and WaitDone) are appended to `ids`.
    void Submit(std::vector<Task> tasks, std::vector<std::uint64_t>* ids);
    /// Queues the first slots() tasks and each further one as soon as one of these ends, in
    /// the slot it frees (FIFO: behind whatever was queued meanwhile): any number of tasks runs
    /// through slots() slots, never more admitted at once, and a freed worker goes to whoever
    /// queued first. The tasks not yet queued wait in the admission's backlog, counted neither
    /// as admitted nor as queued (Withdraw removes them too). Ids as Submit, in task order.
    void SubmitThrough(std::vector<Task> tasks, std::vector<std::uint64_t>* ids);
    int slots() const { return slots_; }

   private:
    friend class WorkerPool;
    Admission(WorkerPool* pool, int slots) : pool_(pool), slots_(slots) {}
    WorkerPool* pool_;
    int slots_;
  };

  /// `n` slots, or nothing when pending() + n > workers + max_queue.
  std::optional<Admission> TryAdmit(int n);

  /// Whether `n` slots would be admitted now (nothing is held: a call asks before work that
  /// must not hold slots, and admits afterwards).
  bool HasRoom(int n) const;

  /// Admits every task or none: they fit when pending() + tasks.size() ≤ workers + max_queue.
  /// On success the tasks' ids (for Withdraw) are appended to `ids`.
  bool TrySubmit(std::vector<Task> tasks, std::vector<std::uint64_t>* ids);
  /// One task as TrySubmit, and `after` run on its worker's thread once the task has returned
  /// and its worker is counted free (off the pool's lock): a callback call ends there, so a
  /// client that saw its call end finds its slot free. A withdrawn task's `after` never runs.
  bool TrySubmit(Task task, std::vector<std::uint64_t>* ids, Task after);

  /// Removes the tasks among `ids` that have not started; returns how many it removed.
  int Withdraw(std::span<const std::uint64_t> ids);

  /// Called from a running task that is about to wait on its client: true when it is parked
  /// (its worker and admission slot are free for others until Unpark()), false when the parking
  /// places are full (it keeps its slot). Unpark() only after a true.
  bool Park();
  /// Blocks until a worker is free (resumed tasks go before queued ones), then takes it.
  void Unpark();

  /// Slots taken: admitted and not finished (running + queued + held), parked tasks excluded.
  int pending() const;
  int running() const;
  int parked() const;
  /// The most tasks that ever computed at once (running and not parked): never above workers().
  int peak_computing() const;

  /// Waits until nothing is admitted, running or parked, or `deadline`; true when idle.
  bool WaitIdle(std::chrono::steady_clock::time_point deadline) const;

  /// The pool's counts at one moment, as running(), parked() and pending() give them.
  struct Counts {
    int running{0};
    int parked{0};
    int pending{0};
  };
  /// Waits until `ready` holds for the counts, or `deadline`; true when it held. Woken by every
  /// change of them (a task admitted, queued, started, parked, resumed or ended): the sync point
  /// of a caller that must act once a run computes or parks, instead of a guessed sleep.
  bool WaitUntil(const std::function<bool(const Counts&)>& ready,
                 std::chrono::steady_clock::time_point deadline) const;

  /// Waits until none of the tasks `ids` is queued or running (each has finished or was
  /// withdrawn) and its worker is counted free again.
  void WaitDone(std::span<const std::uint64_t> ids) const;

  int workers() const { return workers_; }
  int max_queue() const { return max_queue_; }

 private:
  WorkerPool(int workers, int max_queue);  // within Create's bounds
  struct Entry {
    std::uint64_t id;
    Task task;
    std::uint64_t group{0};  // the SubmitThrough whose slot it runs in; 0: none
    Task after{};            // run once the task's worker is counted free (may be empty)
  };
  void Work(std::stop_token stop);
  int PendingLocked() const;
  /// One more task computes now (started or resumed): the peak follows. Under mu_.
  void NoteComputingLocked();
  /// A task of `group` left its slot (it ended, or was withdrawn from the queue): the group's
  /// next backlogged task is queued in it. Under mu_.
  void PassSlotLocked(std::uint64_t group);

  const int workers_;
  const int max_queue_;
  const int max_parked_;
  mutable std::mutex mu_;  // guards the queues, the counts and running_ids_ below
  std::condition_variable_any work_;   // a task was queued, a worker freed, or stop
  mutable std::condition_variable idle_;  // the counts changed (WaitIdle, WaitDone, WaitUntil)
  std::deque<Entry> queue_;
  std::deque<Entry> backlog_;  // SubmitThrough's tasks waiting for their group's next free slot
  std::vector<std::uint64_t> running_ids_;  // size() == running_
  int running_{0};   // started and not finished, parked ones included
  int parked_{0};
  int resuming_{0};  // parked tasks in Unpark waiting for a free worker (served first)
  int peak_computing_{0};
  int held_{0};      // slots of Admissions not yet submitted
  std::uint64_t next_id_{1};
  std::uint64_t next_group_{1};
  std::vector<std::jthread> threads_;  // last: joined first on destruction
};

}  // namespace armbench::server
