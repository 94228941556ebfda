#include "server/stream_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace armbench::server {
namespace {

using Queue = StreamQueue<int>;
constexpr auto kWait = std::chrono::milliseconds(10);

TEST(StreamQueueTest, DeliversInOrderThenFinishesWhenEveryProducerIsDone) {
  Queue queue(4, 1);
  ASSERT_TRUE(queue.Push(1));
  ASSERT_TRUE(queue.Push(2));
  int got = 0;
  EXPECT_EQ(queue.Pop(&got, kWait), Queue::PopResult::kMessage);
  EXPECT_EQ(got, 1);
  EXPECT_EQ(queue.Pop(&got, kWait), Queue::PopResult::kMessage);
  EXPECT_EQ(got, 2);
  EXPECT_EQ(queue.Pop(&got, kWait), Queue::PopResult::kTimeout);
  queue.ProducerDone();
  EXPECT_EQ(queue.Pop(&got, kWait), Queue::PopResult::kFinished);
}

// Waits (up to 10 s) until `n` producers are blocked in Push().
bool BlockedWithin(const Queue& queue, int n) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (queue.blocked_producers() != n) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

TEST(StreamQueueTest, AProducerWaitsWhileFullAndCloseReleasesIt) {
  Queue queue(1, 1);
  ASSERT_TRUE(queue.Push(1));
  std::atomic<bool> returned{false};
  bool second = true;
  std::thread producer([&] {
    second = queue.Push(2);  // blocks: full
    returned = true;
  });
  ASSERT_TRUE(BlockedWithin(queue, 1));
  // Still blocked several wake-up steps later.
  std::this_thread::sleep_for(3 * Queue::kPushStep);
  EXPECT_FALSE(returned.load());
  EXPECT_EQ(queue.blocked_producers(), 1);
  queue.Close();
  producer.join();
  EXPECT_TRUE(returned.load());
  EXPECT_EQ(queue.blocked_producers(), 0);
  EXPECT_FALSE(second);
  EXPECT_FALSE(queue.Push(3));
  queue.ProducerDone();
  int got = 0;
  EXPECT_EQ(queue.Pop(&got, kWait), Queue::PopResult::kFinished);  // what waited was dropped
}

TEST(StreamQueueTest, APopMakesRoomForABlockedProducer) {
  Queue queue(1, 1);
  ASSERT_TRUE(queue.Push(1));
  std::thread producer([&] {
    EXPECT_TRUE(queue.Push(2));
    queue.ProducerDone();
  });
  int got = 0;
  std::vector<int> all;
  while (queue.Pop(&got, kWait) != Queue::PopResult::kFinished) {
    if (got != 0) all.push_back(got);
    got = 0;
  }
  producer.join();
  EXPECT_EQ(all, (std::vector<int>{1, 2}));
}

// A blocked Push() asks `give_up` every step, so a cancelled call's producer returns even if
// nobody closes the queue.
TEST(StreamQueueTest, ABlockedProducerGivesUpWhenAsked) {
  Queue queue(1, 1);
  ASSERT_TRUE(queue.Push(1));
  std::atomic<bool> cancelled{false};
  std::atomic<int> asked{0};
  bool second = true;
  std::thread producer([&] {
    second = queue.Push(2, [&] {
      ++asked;
      return cancelled.load();
    });
  });
  ASSERT_TRUE(BlockedWithin(queue, 1));
  cancelled = true;
  producer.join();
  EXPECT_FALSE(second);
  EXPECT_GE(asked.load(), 1);
  EXPECT_FALSE(queue.closed());
  int got = 0;
  EXPECT_EQ(queue.Pop(&got, kWait), Queue::PopResult::kMessage);
  EXPECT_EQ(got, 1);  // the first message stays; the second was dropped
  EXPECT_EQ(queue.Pop(&got, kWait), Queue::PopResult::kTimeout);
}

}  // namespace
}  // namespace armbench::server
