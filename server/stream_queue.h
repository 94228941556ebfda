#pragma once
// The bounded hand-off between a call's runs (producers, on pool workers) and the call's single
// writer (the handler thread).

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <utility>

namespace armbench::server {

/// Producers block in Push() while `capacity` messages wait, so a slow reader holds a stream's
/// memory at `capacity` messages plus one chunk in the making per run; only the handler writes
/// to the stream, so at most one write is in flight. Close() (the stream broke or the call was
/// cancelled) drops what waits and makes every Push() fail, which stops the runs.
template <class Message>
class StreamQueue {
 public:
  enum class PopResult { kMessage, kTimeout, kFinished };
  /// How often a blocked Push() asks its `give_up`.
  static constexpr auto kPushStep = std::chrono::milliseconds(50);

  /// producers: how many runs will call ProducerDone().
  StreamQueue(std::size_t capacity, int producers)
      : capacity_(capacity < 1 ? 1 : capacity), producers_(producers) {}

  /// Blocks while full; false when closed or when `give_up` (asked every kPushStep while full,
  /// without the queue's lock held) says so: the message is then dropped.
  bool Push(Message message, const std::function<bool()>& give_up = {}) {
    std::unique_lock lock(mu_);
    while (!closed_ && queue_.size() >= capacity_) {
      ++blocked_;
      const bool room = not_full_.wait_for(
          lock, kPushStep, [this] { return closed_ || queue_.size() < capacity_; });
      --blocked_;
      if (room || !give_up) continue;
      lock.unlock();
      const bool stop = give_up();
      lock.lock();
      if (stop) return false;
    }
    if (closed_) return false;
    queue_.push_back(std::move(message));
    not_empty_.notify_one();
    return true;
  }

  /// Producers blocked in Push() right now (for tests and diagnostics).
  int blocked_producers() const {
    std::lock_guard lock(mu_);
    return blocked_;
  }

  /// The next message; kTimeout after `timeout`; kFinished once every producer is done and
  /// nothing waits.
  PopResult Pop(Message* out, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mu_);
    const bool ready = not_empty_.wait_for(
        lock, timeout, [this] { return !queue_.empty() || producers_ == 0; });
    if (!queue_.empty()) {
      *out = std::move(queue_.front());
      queue_.pop_front();
      not_full_.notify_one();
      return PopResult::kMessage;
    }
    return ready ? PopResult::kFinished : PopResult::kTimeout;
  }

  /// No more messages are accepted; waiting ones are dropped.
  void Close() {
    std::lock_guard lock(mu_);
    closed_ = true;
    queue_.clear();
    not_full_.notify_all();
  }

  bool closed() const {
    std::lock_guard lock(mu_);
    return closed_;
  }

  /// `n` producers will push no more.
  void ProducerDone(int n = 1) {
    std::lock_guard lock(mu_);
    producers_ -= n;
    not_empty_.notify_all();
  }

 private:
  const std::size_t capacity_;
  mutable std::mutex mu_;  // guards every member below
  std::condition_variable not_full_, not_empty_;
  std::deque<Message> queue_;
  int producers_;
  int blocked_{0};
  bool closed_{false};
};

}  // namespace armbench::server
