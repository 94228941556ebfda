#include "server/worker_pool.h"

#include <algorithm>
#include <exception>
#include <typeinfo>

#include "base/check.h"
#include "spdlog/spdlog.h"

namespace armbench::server {

absl::StatusOr<std::unique_ptr<WorkerPool>> WorkerPool::Create(int workers, int max_queue) {
  const base::FieldPath root;
  if (absl::Status s = base::Check::AtLeast(root.Field("workers"), workers, 1); !s.ok()) return s;
  if (absl::Status s = base::Check::AtLeast(root.Field("max_queue"), max_queue, 0); !s.ok()) {
    return s;
  }
  return std::unique_ptr<WorkerPool>(new WorkerPool(workers, max_queue));
}

WorkerPool::WorkerPool(int workers, int max_queue)
    : workers_(workers), max_queue_(max_queue), max_parked_(workers_ + max_queue_) {
  // One thread per worker and per parking place: a parked task keeps its thread (it is blocked
  // in its stream) while another thread runs the next task.
  const int threads = workers_ + max_parked_;
  threads_.reserve(static_cast<std::size_t>(threads));
  for (int i = 0; i < threads; ++i) {
    threads_.emplace_back([this](std::stop_token stop) { Work(stop); });
  }
}

WorkerPool::~WorkerPool() {
  {
    // Let the workers drain the queue before they see the stop request.
    std::unique_lock lock(mu_);
    idle_.wait(lock, [this] { return queue_.empty() && backlog_.empty(); });
  }
  for (std::jthread& t : threads_) t.request_stop();
  work_.notify_all();
  threads_.clear();
}

int WorkerPool::PendingLocked() const {
  return static_cast<int>(queue_.size()) + running_ - parked_ + held_;
}

WorkerPool::Admission::Admission(Admission&& other) noexcept
    : pool_(other.pool_), slots_(other.slots_) {
  other.pool_ = nullptr;
  other.slots_ = 0;
}

WorkerPool::Admission::~Admission() {
  if (pool_ == nullptr || slots_ == 0) return;
  {
    std::lock_guard lock(pool_->mu_);
    pool_->held_ -= slots_;
  }
  pool_->idle_.notify_all();
}

void WorkerPool::Admission::Submit(std::vector<Task> tasks, std::vector<std::uint64_t>* ids) {
  if (pool_ == nullptr) return;
  {
    std::lock_guard lock(pool_->mu_);
    const int n = std::min(slots_, static_cast<int>(tasks.size()));
    for (int i = 0; i < n; ++i) {
      ids->push_back(pool_->next_id_);
      pool_->queue_.push_back({pool_->next_id_++, std::move(tasks[static_cast<std::size_t>(i)])});
    }
    pool_->held_ -= slots_;
    slots_ = 0;
  }
  pool_->work_.notify_all();
  pool_->idle_.notify_all();
}

void WorkerPool::Admission::SubmitThrough(std::vector<Task> tasks,
                                          std::vector<std::uint64_t>* ids) {
  if (pool_ == nullptr) return;
  {
    std::lock_guard lock(pool_->mu_);
    const std::uint64_t group = pool_->next_group_++;
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      ids->push_back(pool_->next_id_);
      Entry entry{pool_->next_id_++, std::move(tasks[i]), group};
      (static_cast<int>(i) < slots_ ? pool_->queue_ : pool_->backlog_).push_back(std::move(entry));
    }
    pool_->held_ -= slots_;
    slots_ = 0;
  }
  pool_->work_.notify_all();
  pool_->idle_.notify_all();
}

void WorkerPool::PassSlotLocked(std::uint64_t group) {
  if (group == 0) return;
  const auto next = std::find_if(backlog_.begin(), backlog_.end(),
                                 [group](const Entry& e) { return e.group == group; });
  if (next == backlog_.end()) return;
  queue_.push_back(std::move(*next));
  backlog_.erase(next);
}

std::optional<WorkerPool::Admission> WorkerPool::TryAdmit(int n) {
  std::lock_guard lock(mu_);
  if (PendingLocked() + n > workers_ + max_queue_) return std::nullopt;
  held_ += n;
  return Admission(this, n);
}

bool WorkerPool::HasRoom(int n) const {
  std::lock_guard lock(mu_);
  return PendingLocked() + n <= workers_ + max_queue_;
}

bool WorkerPool::TrySubmit(std::vector<Task> tasks, std::vector<std::uint64_t>* ids) {
  auto admission = TryAdmit(static_cast<int>(tasks.size()));
  if (!admission) return false;
  admission->Submit(std::move(tasks), ids);
  return true;
}

bool WorkerPool::TrySubmit(Task task, std::vector<std::uint64_t>* ids, Task after) {
  {
    std::lock_guard lock(mu_);
    if (PendingLocked() + 1 > workers_ + max_queue_) return false;
    ids->push_back(next_id_);
    queue_.push_back({next_id_++, std::move(task), 0, std::move(after)});
  }
  work_.notify_all();
  idle_.notify_all();
  return true;
}

int WorkerPool::Withdraw(std::span<const std::uint64_t> ids) {
  const auto listed = [&](const Entry& e) {
    return std::find(ids.begin(), ids.end(), e.id) != ids.end();
  };
  std::lock_guard lock(mu_);
  // The backlog first, so that a withdrawn queued task's slot never passes to a task that is
  // being withdrawn too.
  std::size_t removed = std::erase_if(backlog_, listed);
  std::vector<std::uint64_t> freed_groups;
  for (auto it = queue_.begin(); it != queue_.end();) {
    if (!listed(*it)) {
      ++it;
      continue;
    }
    freed_groups.push_back(it->group);
    it = queue_.erase(it);
    ++removed;
  }
  for (const std::uint64_t group : freed_groups) PassSlotLocked(group);
  if (removed > 0) {
    idle_.notify_all();
    work_.notify_all();
  }
  return static_cast<int>(removed);
}

bool WorkerPool::Park() {
  {
    std::lock_guard lock(mu_);
    if (parked_ >= max_parked_) return false;
    ++parked_;
  }
  work_.notify_all();  // a queued task may start on another thread
  idle_.notify_all();
  return true;
}

void WorkerPool::Unpark() {
  // Into a free worker only, before any queued task starts: a resumed run holds its memory
  // already, and computing beside `workers` others would break the bound.
  std::unique_lock lock(mu_);
  ++resuming_;
  work_.wait(lock, [this] { return running_ - parked_ < workers_; });
  --resuming_;
  --parked_;
  NoteComputingLocked();
  if (resuming_ == 0) work_.notify_all();  // queued tasks may take what is left
  idle_.notify_all();  // (WaitUntil: it computes again)
}

void WorkerPool::NoteComputingLocked() {
  peak_computing_ = std::max(peak_computing_, running_ - parked_);
}

int WorkerPool::peak_computing() const {
  std::lock_guard lock(mu_);
  return peak_computing_;
}

int WorkerPool::pending() const {
  std::lock_guard lock(mu_);
  return PendingLocked();
}

int WorkerPool::running() const {
  std::lock_guard lock(mu_);
  return running_ - parked_;
}

int WorkerPool::parked() const {
  std::lock_guard lock(mu_);
  return parked_;
}

bool WorkerPool::WaitIdle(std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mu_);
  return idle_.wait_until(lock, deadline,
                          [this] { return queue_.empty() && running_ == 0 && held_ == 0; });
}

bool WorkerPool::WaitUntil(const std::function<bool(const Counts&)>& ready,
                           std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mu_);
  return idle_.wait_until(lock, deadline, [&] {
    return ready(Counts{running_ - parked_, parked_, PendingLocked()});
  });
}

void WorkerPool::WaitDone(std::span<const std::uint64_t> ids) const {
  const auto contains = [&](std::uint64_t id) {
    return std::find(ids.begin(), ids.end(), id) != ids.end();
  };
  std::unique_lock lock(mu_);
  idle_.wait(lock, [&] {
    const auto listed = [&](const Entry& e) { return contains(e.id); };
    return std::none_of(running_ids_.begin(), running_ids_.end(), contains) &&
           std::none_of(queue_.begin(), queue_.end(), listed) &&
           std::none_of(backlog_.begin(), backlog_.end(), listed);
  });
}

void WorkerPool::Work(std::stop_token stop) {
  std::unique_lock lock(mu_);
  while (true) {
    // Stop comes only once the queue has drained (see the destructor).
    if (!work_.wait(lock, stop, [this] {
          return !queue_.empty() && running_ - parked_ < workers_ && resuming_ == 0;
        })) {
      return;
    }
    Entry entry = std::move(queue_.front());
    queue_.pop_front();
    ++running_;
    NoteComputingLocked();
    running_ids_.push_back(entry.id);
    lock.unlock();
    idle_.notify_all();  // (WaitUntil: a task computes)
    // The pool's edge: a task's exception must not reach std::jthread (std::terminate would
    // take the server down). Tasks report their own failures; this is the last line.
    try {
      entry.task();
    } catch (const std::exception& e) {
      spdlog::error("worker: task {} threw {}: {}", entry.id, typeid(e).name(), e.what());
    } catch (...) {
      spdlog::error("worker: task {} threw a non-standard exception", entry.id);
    }
    entry.task = nullptr;  // release the task's captures before reporting it done
    lock.lock();
    --running_;
    std::erase(running_ids_, entry.id);
    PassSlotLocked(entry.group);  // its group's next task takes the slot (queued last)
    idle_.notify_all();
    work_.notify_all();  // a worker is free: a queued task may start on any thread
    if (entry.after) {
      lock.unlock();
      entry.after();
      entry.after = nullptr;
      lock.lock();
    }
  }
}

}  // namespace armbench::server
