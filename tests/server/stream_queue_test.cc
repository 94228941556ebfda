#include "server/stream_queue.h"

#include <gtest/gtest.h>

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

TEST(StreamQueueTest, AProducerWaitsWhileFullAndCloseReleasesIt) {
  Queue queue(1, 1);
  ASSERT_TRUE(queue.Push(1));
  bool second = true;
  std::thread producer([&] { second = queue.Push(2); });  // blocks: full
  queue.Close();
  producer.join();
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

}  // namespace
}  // namespace armbench::server
