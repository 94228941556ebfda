#include "server/worker_pool.h"

#include <algorithm>

namespace armbench::server {

WorkerPool::WorkerPool(int workers, int max_queue)
    : workers_(std::max(1, workers)), max_queue_(std::max(0, max_queue)) {
  threads_.reserve(static_cast<std::size_t>(workers_));
  for (int i = 0; i < workers_; ++i) {
    threads_.emplace_back([this](std::stop_token stop) { Work(stop); });
  }
}

WorkerPool::~WorkerPool() {
  {
    // Let the workers drain the queue before they see the stop request.
    std::unique_lock lock(mu_);
    idle_.wait(lock, [this] { return queue_.empty(); });
  }
  for (std::jthread& t : threads_) t.request_stop();
  work_.notify_all();
  threads_.clear();
}

bool WorkerPool::TrySubmit(std::vector<Task> tasks, std::vector<std::uint64_t>* ids) {
  {
    std::lock_guard lock(mu_);
    const std::size_t pending = queue_.size() + static_cast<std::size_t>(running_);
    if (pending + tasks.size() > static_cast<std::size_t>(workers_ + max_queue_)) return false;
    for (Task& task : tasks) {
      ids->push_back(next_id_);
      queue_.push_back({next_id_++, std::move(task)});
    }
  }
  work_.notify_all();
  return true;
}

int WorkerPool::Withdraw(std::span<const std::uint64_t> ids) {
  std::lock_guard lock(mu_);
  const auto removed = std::erase_if(queue_, [&](const Entry& e) {
    return std::find(ids.begin(), ids.end(), e.id) != ids.end();
  });
  if (removed > 0) idle_.notify_all();
  return static_cast<int>(removed);
}

int WorkerPool::pending() const {
  std::lock_guard lock(mu_);
  return static_cast<int>(queue_.size()) + running_;
}

int WorkerPool::running() const {
  std::lock_guard lock(mu_);
  return running_;
}

bool WorkerPool::WaitIdle(std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock lock(mu_);
  return idle_.wait_until(lock, deadline, [this] { return queue_.empty() && running_ == 0; });
}

void WorkerPool::WaitDone(std::span<const std::uint64_t> ids) const {
  const auto contains = [&](std::uint64_t id) {
    return std::find(ids.begin(), ids.end(), id) != ids.end();
  };
  std::unique_lock lock(mu_);
  idle_.wait(lock, [&] {
    return std::none_of(running_ids_.begin(), running_ids_.end(), contains) &&
           std::none_of(queue_.begin(), queue_.end(),
                        [&](const Entry& e) { return contains(e.id); });
  });
}

void WorkerPool::Work(std::stop_token stop) {
  std::unique_lock lock(mu_);
  while (true) {
    work_.wait(lock, stop, [this] { return !queue_.empty(); });
    if (queue_.empty()) return;  // stop requested and nothing left
    Entry entry = std::move(queue_.front());
    queue_.pop_front();
    ++running_;
    running_ids_.push_back(entry.id);
    lock.unlock();
    entry.task();
    entry.task = nullptr;  // release the task's captures before reporting it done
    lock.lock();
    --running_;
    std::erase(running_ids_, entry.id);
    idle_.notify_all();
  }
}

}  // namespace armbench::server
