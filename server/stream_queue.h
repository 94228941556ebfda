#pragma once
// The bounded hand-off between a call's runs (producers, on pool workers) and the call's single
// writer (its reactor, which writes one message at a time and takes the next on OnWriteDone).

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <utility>

namespace armbench::server {

/// Producers block in Push() while `capacity` messages wait (AddCapacity raises it), so a slow
/// reader holds a stream's memory at `capacity` messages plus one chunk in the making per run. The writer never blocks:
/// Take() hands it the next message, or tells it that every producer is done, or marks it idle;
/// an idle writer is woken (`wake`, called once, off the queue's lock) by the next Push() or by
/// the last ProducerDone(). So at most one write is in flight and nothing polls. Close() (the
/// stream broke or the call was cancelled) drops what waits and makes every Push() fail, which
/// stops the runs.
template <class Message>
class StreamQueue {
 public:
  enum class Next { kMessage, kIdle, kFinished };

  /// producers: how many runs will call ProducerDone(). `wake`: resumes an idle writer (it then
  /// calls Take() again); it is called on the producer's thread.
  StreamQueue(std::size_t capacity, int producers, std::function<void()> wake)
      : capacity_(capacity < 1 ? 1 : capacity), producers_(producers), wake_(std::move(wake)) {}

  /// `more` messages may wait from now on (a run that was built adds its share).
  void AddCapacity(std::size_t more) {
    {
      std::lock_guard lock(mu_);
      capacity_ += more;
    }
    not_full_.notify_all();
  }

  /// Blocks while full (woken by Take and Close, never by a timer); false when closed: the
  /// message is then dropped. `before_wait`, when set, runs once (off the lock) before the first
  /// wait: the run parks its worker there (WorkerPool::Park) while its client catches up.
  bool Push(Message message, const std::function<void()>& before_wait = {}) {
    std::unique_lock lock(mu_);
    if (!closed_ && queue_.size() >= capacity_ && before_wait) {
      lock.unlock();
      before_wait();
      lock.lock();
    }
    if (!closed_ && queue_.size() >= capacity_) {
      ++blocked_;
      not_full_.wait(lock, [this] { return closed_ || queue_.size() < capacity_; });
      --blocked_;
    }
    if (closed_) return false;
    queue_.push_back(std::move(message));
    const bool wake = TakeIdleWriterLocked();
    lock.unlock();
    if (wake) wake_();
    return true;
  }

  /// Producers blocked in Push() right now (for tests and diagnostics).
  int blocked_producers() const {
    std::lock_guard lock(mu_);
    return blocked_;
  }

  /// The writer's next step: kMessage (into `out`), kFinished once every producer is done and
  /// nothing waits, else kIdle: the writer stops until `wake`.
  Next Take(Message* out) {
    std::lock_guard lock(mu_);
    if (!queue_.empty()) {
      *out = std::move(queue_.front());
      queue_.pop_front();
      not_full_.notify_one();
      return Next::kMessage;
    }
    if (producers_ == 0) return Next::kFinished;
    writer_idle_ = true;
    return Next::kIdle;
  }

  /// Blocks a producer until `done` holds, re-checked whenever the writer reports progress
  /// (NotifyProgress) or the queue closes; `done` must read what those notifications follow.
  void WaitForProgress(const std::function<bool()>& done) {
    std::unique_lock lock(mu_);
    progress_.wait(lock, [&] { return closed_ || done(); });
  }
  /// A write completed (or anything a WaitForProgress's `done` reads changed).
  void NotifyProgress() {
    { const std::lock_guard lock(mu_); }  // a waiter between its check and its wait sees it
    progress_.notify_all();
  }

  /// No more messages are accepted; waiting ones are dropped.
  void Close() {
    {
      std::lock_guard lock(mu_);
      closed_ = true;
      queue_.clear();
    }
    not_full_.notify_all();
    progress_.notify_all();
  }

  bool closed() const {
    std::lock_guard lock(mu_);
    return closed_;
  }

  /// `n` producers will push no more; the last one wakes an idle writer (it then finishes).
  void ProducerDone(int n = 1) {
    if (n == 0) return;
    std::unique_lock lock(mu_);
    producers_ -= n;
    const bool wake = producers_ == 0 && TakeIdleWriterLocked();
    lock.unlock();
    if (wake) wake_();
  }

 private:
  // True (and the writer no longer idle) when the writer waits for a wake.
  bool TakeIdleWriterLocked() {
    if (!writer_idle_) return false;
    writer_idle_ = false;
    return true;
  }

  std::size_t capacity_;
  mutable std::mutex mu_;  // guards every member below but wake_
  std::condition_variable not_full_, progress_;
  std::deque<Message> queue_;
  int producers_;
  int blocked_{0};
  bool closed_{false};
  bool writer_idle_{false};  // the writer stopped at kIdle; the next Push or last ProducerDone wakes it
  const std::function<void()> wake_;
};

}  // namespace armbench::server
