#include "server/stream_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace armbench::server {
namespace {

using Queue = StreamQueue<int>;

TEST(StreamQueueTest, DeliversInOrderThenFinishesWhenEveryProducerIsDone) {
  int wakes = 0;
  Queue queue(4, 1, [&] { ++wakes; });
  ASSERT_TRUE(queue.Push(1));
  ASSERT_TRUE(queue.Push(2));
  EXPECT_EQ(wakes, 0);  // the writer was not idle: nobody to wake
  int got = 0;
  EXPECT_EQ(queue.Take(&got), Queue::Next::kMessage);
  EXPECT_EQ(got, 1);
  EXPECT_EQ(queue.Take(&got), Queue::Next::kMessage);
  EXPECT_EQ(got, 2);
  EXPECT_EQ(queue.Take(&got), Queue::Next::kIdle);
  queue.ProducerDone();
  EXPECT_EQ(wakes, 1);  // the idle writer is woken to finish
  EXPECT_EQ(queue.Take(&got), Queue::Next::kFinished);
}

TEST(StreamQueueTest, APushWakesAnIdleWriterOnce) {
  int wakes = 0;
  Queue queue(4, 1, [&] { ++wakes; });
  int got = 0;
  EXPECT_EQ(queue.Take(&got), Queue::Next::kIdle);
  ASSERT_TRUE(queue.Push(7));
  ASSERT_TRUE(queue.Push(8));
  EXPECT_EQ(wakes, 1);  // the second push finds the writer awake
  EXPECT_EQ(queue.Take(&got), Queue::Next::kMessage);
  EXPECT_EQ(got, 7);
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
  Queue queue(1, 1, [] {});
  ASSERT_TRUE(queue.Push(1));
  std::atomic<bool> returned{false};
  bool second = true;
  std::thread producer([&] {
    second = queue.Push(2);  // blocks: full
    returned = true;
  });
  ASSERT_TRUE(BlockedWithin(queue, 1));
  EXPECT_FALSE(returned.load());
  queue.Close();
  producer.join();
  EXPECT_TRUE(returned.load());
  EXPECT_EQ(queue.blocked_producers(), 0);
  EXPECT_FALSE(second);
  EXPECT_FALSE(queue.Push(3));
  queue.ProducerDone();
  int got = 0;
  EXPECT_EQ(queue.Take(&got), Queue::Next::kFinished);  // what waited was dropped
}

TEST(StreamQueueTest, ATakeMakesRoomForABlockedProducer) {
  std::atomic<int> wakes{0};
  Queue queue(1, 1, [&] { ++wakes; });
  ASSERT_TRUE(queue.Push(1));
  std::thread producer([&] {
    EXPECT_TRUE(queue.Push(2));
    queue.ProducerDone();
  });
  ASSERT_TRUE(BlockedWithin(queue, 1));
  int got = 0;
  ASSERT_EQ(queue.Take(&got), Queue::Next::kMessage);
  EXPECT_EQ(got, 1);
  producer.join();  // the take made room: the push went through
  ASSERT_EQ(queue.Take(&got), Queue::Next::kMessage);
  EXPECT_EQ(got, 2);
  EXPECT_EQ(queue.Take(&got), Queue::Next::kFinished);
  EXPECT_EQ(wakes.load(), 0);  // the writer never went idle
}

// A producer that finds the queue full runs `before_wait` once (where a run parks its worker)
// and then waits for the writer, not for a timer.
TEST(StreamQueueTest, AFullQueueRunsBeforeWaitOnceThenWaitsForTheWriter) {
  Queue queue(1, 1, [] {});
  ASSERT_TRUE(queue.Push(1));
  std::atomic<int> before{0};
  bool second = false;
  std::thread producer([&] { second = queue.Push(2, [&] { ++before; }); });
  ASSERT_TRUE(BlockedWithin(queue, 1));
  EXPECT_EQ(before.load(), 1);
  int got = 0;
  ASSERT_EQ(queue.Take(&got), Queue::Next::kMessage);
  producer.join();
  EXPECT_TRUE(second);
  EXPECT_EQ(before.load(), 1);
  ASSERT_EQ(queue.Take(&got), Queue::Next::kMessage);
  EXPECT_EQ(got, 2);
  ASSERT_TRUE(queue.Push(3, [&] { ++before; }));  // room: no wait, nothing to park for
  EXPECT_EQ(before.load(), 1);
}

TEST(StreamQueueTest, WaitForProgressReturnsOnNotifyOrClose) {
  Queue queue(1, 1, [] {});
  std::atomic<bool> progressed{false};
  std::thread waiter([&] { queue.WaitForProgress([&] { return progressed.load(); }); });
  progressed = true;
  queue.NotifyProgress();
  waiter.join();
  std::thread closed([&] { queue.WaitForProgress([] { return false; }); });
  queue.Close();
  closed.join();
  EXPECT_TRUE(queue.closed());
}

}  // namespace
}  // namespace armbench::server
