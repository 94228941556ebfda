#include "server/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <barrier>
#include <future>
#include <latch>
#include <memory>
#include <new>
#include <vector>

namespace armbench::server {
namespace {

// A pool of that size (every size here is within WorkerPool::Create's bounds).
std::unique_ptr<WorkerPool> Pool(int workers, int max_queue) {
  auto pool = WorkerPool::Create(workers, max_queue);
  EXPECT_TRUE(pool.ok()) << pool.status();
  return pool.ok() ? *std::move(pool) : nullptr;
}

// A task that holds its worker until Release(); WaitStarted() returns once it runs.
class Gate {
 public:
  WorkerPool::Task Task() {
    return [this] {
      started_.count_down();
      open_.wait();
    };
  }
  void WaitStarted() { started_.wait(); }
  void Release() { release_.set_value(); }

 private:
  std::promise<void> release_;
  std::shared_future<void> open_ = release_.get_future().share();
  std::latch started_{1};
};

TEST(WorkerPoolTest, AdmitsUpToWorkersPlusQueueAndAllOrNothing) {
  const auto pool = Pool(1, 1);
  Gate gate;
  std::vector<std::uint64_t> ids;
  ASSERT_TRUE(pool->TrySubmit({gate.Task()}, &ids));
  gate.WaitStarted();
  // One worker busy, one queue slot: two more do not fit, even though one would.
  EXPECT_FALSE(pool->TrySubmit({[] {}, [] {}}, &ids));
  EXPECT_EQ(ids.size(), 1u);
  std::atomic<int> ran{0};
  EXPECT_TRUE(pool->TrySubmit({[&] { ++ran; }}, &ids));
  EXPECT_FALSE(pool->TrySubmit({[&] { ++ran; }}, &ids));
  EXPECT_EQ(pool->pending(), 2);
  gate.Release();
  EXPECT_TRUE(pool->WaitIdle(std::chrono::steady_clock::now() + std::chrono::seconds(60)));
  EXPECT_EQ(ran.load(), 1);
}

TEST(WorkerPoolTest, WithdrawnTasksNeverRun) {
  const auto pool = Pool(1, 2);
  Gate gate;
  std::vector<std::uint64_t> busy, queued;
  ASSERT_TRUE(pool->TrySubmit({gate.Task()}, &busy));
  gate.WaitStarted();
  std::atomic<bool> ran{false};
  ASSERT_TRUE(pool->TrySubmit({[&] { ran = true; }}, &queued));
  EXPECT_EQ(pool->Withdraw(busy), 0);  // started: not withdrawn
  EXPECT_EQ(pool->Withdraw(queued), 1);
  EXPECT_EQ(pool->pending(), 1);
  gate.Release();
  EXPECT_TRUE(pool->WaitIdle(std::chrono::steady_clock::now() + std::chrono::seconds(60)));
  EXPECT_FALSE(ran.load());
}

TEST(WorkerPoolTest, RunsTasksConcurrentlyOnItsWorkers) {
  const auto pool = Pool(3, 0);
  std::latch all_running(3);
  std::vector<std::uint64_t> ids;
  std::vector<WorkerPool::Task> tasks(3, [&] { all_running.arrive_and_wait(); });
  ASSERT_TRUE(pool->TrySubmit(std::move(tasks), &ids));
  EXPECT_TRUE(pool->WaitIdle(std::chrono::steady_clock::now() + std::chrono::seconds(60)));
}

TEST(WorkerPoolTest, DestructionRunsWhatIsQueued) {
  std::atomic<int> ran{0};
  {
    const auto pool = Pool(1, 4);
    std::vector<std::uint64_t> ids;
    ASSERT_TRUE(pool->TrySubmit({[&] { ++ran; }, [&] { ++ran; }, [&] { ++ran; }}, &ids));
  }
  EXPECT_EQ(ran.load(), 3);
}

TEST(WorkerPoolTest, WaitDoneReturnsOnceTheTasksWorkerIsFree) {
  const auto pool = Pool(1, 1);
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::vector<std::uint64_t> first, second;
  ASSERT_TRUE(pool->TrySubmit({[&] { gate.wait(); }}, &first));
  ASSERT_TRUE(pool->TrySubmit({[] {}}, &second));  // queued behind it
  EXPECT_EQ(pool->Withdraw(second), 1);
  pool->WaitDone(second);  // withdrawn: done at once
  std::thread releaser([&] { release.set_value(); });
  pool->WaitDone(first);
  EXPECT_EQ(pool->pending(), 0);  // the worker is counted free by the time WaitDone returns
  releaser.join();
}

}  // namespace
}  // namespace armbench::server

namespace armbench::server {
namespace {

TEST(WorkerPoolAdmissionTest, AnAdmissionHoldsItsSlotsUntilSubmittedOrDropped) {
  const auto pool = Pool(1, 1);
  auto admission = pool->TryAdmit(2);
  ASSERT_TRUE(admission.has_value());
  EXPECT_EQ(pool->pending(), 2);
  EXPECT_FALSE(pool->TryAdmit(1).has_value());  // full while the work is still being built
  admission.reset();                             // building failed: the slots go back
  EXPECT_EQ(pool->pending(), 0);
  auto again = pool->TryAdmit(1);
  ASSERT_TRUE(again.has_value());
  std::atomic<bool> ran{false};
  std::vector<std::uint64_t> ids;
  again->Submit({[&] { ran = true; }}, &ids);
  pool->WaitDone(ids);
  EXPECT_TRUE(ran);
  EXPECT_EQ(pool->pending(), 0);
}

TEST(WorkerPoolAdmissionTest, AParkedTaskFreesItsWorkerAndItsSlot) {
  const auto pool = Pool(1, 0);
  std::latch parked(1), release(1);
  std::vector<std::uint64_t> first, second;
  ASSERT_TRUE(pool->TrySubmit({[&] {
                                ASSERT_TRUE(pool->Park());
                                parked.count_down();
                                release.wait();  // waiting on its client
                                pool->Unpark();
                              }},
                             &first));
  parked.wait();
  EXPECT_EQ(pool->pending(), 0);
  EXPECT_EQ(pool->parked(), 1);
  // The single worker's slot is free: another task is admitted and runs meanwhile.
  std::atomic<bool> ran{false};
  ASSERT_TRUE(pool->TrySubmit({[&] { ran = true; }}, &second));
  pool->WaitDone(second);
  EXPECT_TRUE(ran);
  release.count_down();
  pool->WaitDone(first);
  EXPECT_EQ(pool->parked(), 0);
  EXPECT_TRUE(pool->WaitIdle(std::chrono::steady_clock::now() + std::chrono::seconds(30)));
}

// WaitUntil is the sync point on the counts: it returns once a task computes, once it parks,
// once it computes again, each change waking it (no caller sleeps a guessed time).
TEST(WorkerPoolAdmissionTest, WaitUntilWakesAtEachChangeOfTheCounts) {
  const auto pool = Pool(1, 0);
  const auto within = [] { return std::chrono::steady_clock::now() + std::chrono::seconds(30); };
  std::latch go_park(1), go_resume(1), go_end(1);
  std::vector<std::uint64_t> ids;
  ASSERT_TRUE(pool->TrySubmit({[&] {
                                go_park.wait();
                                ASSERT_TRUE(pool->Park());
                                go_resume.wait();
                                pool->Unpark();
                                go_end.wait();
                              }},
                             &ids));
  using Counts = WorkerPool::Counts;
  EXPECT_TRUE(pool->WaitUntil([](const Counts& c) { return c.running == 1; }, within()));
  go_park.count_down();
  EXPECT_TRUE(pool->WaitUntil([](const Counts& c) { return c.parked == 1 && c.running == 0; },
                              within()));
  go_resume.count_down();
  EXPECT_TRUE(pool->WaitUntil([](const Counts& c) { return c.parked == 0 && c.running == 1; },
                              within()));
  go_end.count_down();
  EXPECT_TRUE(pool->WaitUntil([](const Counts& c) { return c.running == 0 && c.pending == 0; },
                              within()));
  // A condition that never holds returns false at its deadline.
  EXPECT_FALSE(pool->WaitUntil([](const Counts& c) { return c.running == 5; },
                               std::chrono::steady_clock::now() + std::chrono::milliseconds(20)));
  pool->WaitDone(ids);
}

// `workers` bounds the tasks computing at once, parked and resumed ones
// included. 18 tasks park (2 workers, 16 queue slots: 18 parking places), then resume together;
// each computes in pairs (a barrier of 2, so the peak is reached) and the pool's instrumented
// counter never sees more than 2 computing (an Unpark that returned at once would let all 18
// compute together).
TEST(WorkerPoolAdmissionTest, ParkedTasksResumeOnlyIntoAFreeWorker) {
  constexpr int kWorkers = 2, kTasks = 18;
  const auto pool = Pool(kWorkers, kTasks - kWorkers);
  std::latch all_parked(kTasks), resume(1);
  std::barrier pair(kWorkers);
  std::atomic<int> computing{0}, most_computing{0};
  std::vector<WorkerPool::Task> tasks(static_cast<std::size_t>(kTasks), [&] {
    ASSERT_TRUE(pool->Park());
    all_parked.count_down();
    resume.wait();  // its client took the data
    pool->Unpark();
    const int now = ++computing;
    int seen = most_computing.load();
    while (now > seen && !most_computing.compare_exchange_weak(seen, now)) {
    }
    EXPECT_LE(pool->running(), kWorkers);
    pair.arrive_and_wait();  // computes beside the other resumed task
    --computing;
  });
  std::vector<std::uint64_t> ids;
  ASSERT_TRUE(pool->TrySubmit(std::move(tasks), &ids));
  all_parked.wait();
  EXPECT_EQ(pool->parked(), kTasks);
  EXPECT_EQ(pool->pending(), 0);
  resume.count_down();
  pool->WaitDone(ids);
  EXPECT_EQ(pool->peak_computing(), kWorkers);
  EXPECT_LE(most_computing.load(), kWorkers);
  EXPECT_EQ(pool->parked(), 0);
}

TEST(WorkerPoolAdmissionTest, ParkingPlacesAreBounded) {
  const auto pool = Pool(1, 0);  // one parking place
  std::latch done(1);
  std::atomic<bool> second_parked{true};
  std::vector<std::uint64_t> ids;
  ASSERT_TRUE(pool->TrySubmit({[&] {
                                ASSERT_TRUE(pool->Park());
                                std::vector<std::uint64_t> inner;
                                // A second task runs on the freed worker and cannot park.
                                ASSERT_TRUE(pool->TrySubmit({[&] {
                                                              second_parked = pool->Park();
                                                              done.count_down();
                                                            }},
                                                           &inner));
                                done.wait();
                                pool->Unpark();
                              }},
                             &ids));
  pool->WaitDone(ids);
  EXPECT_FALSE(second_parked);
}

TEST(WorkerPoolAdmissionTest, AThrowingTaskDoesNotTakeThePoolDown) {
  const auto pool = Pool(1, 1);
  std::vector<std::uint64_t> ids;
  ASSERT_TRUE(pool->TrySubmit({[] { throw std::bad_alloc(); }, [] { throw 42; }}, &ids));
  pool->WaitDone(ids);
  std::atomic<bool> ran{false};
  ASSERT_TRUE(pool->TrySubmit({[&] { ran = true; }}, &ids));
  pool->WaitDone(ids);
  EXPECT_TRUE(ran);
  EXPECT_EQ(pool->pending(), 0);
}

// Any number of tasks runs through a window of slots, never more admitted
// at once, each freed slot taken by the window's next task behind whatever queued meanwhile.
TEST(WorkerPoolAdmissionTest, SubmitThroughRunsEveryTaskThroughItsSlotsInTurn) {
  const auto pool = Pool(1, 1);
  auto window = pool->TryAdmit(1);
  ASSERT_TRUE(window.has_value());
  std::vector<int> order;  // written by the one worker only
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::latch first_started(1);
  std::vector<WorkerPool::Task> tasks;
  tasks.push_back([&] {
    order.push_back(0);
    first_started.count_down();
    gate.wait();
  });
  for (int i = 1; i < 5; ++i) tasks.push_back([&order, i] { order.push_back(i); });
  std::vector<std::uint64_t> ids;
  window->SubmitThrough(std::move(tasks), &ids);
  EXPECT_EQ(ids.size(), 5u);
  first_started.wait();
  EXPECT_EQ(pool->pending(), 1);  // five tasks, one slot
  // Another call's task queues while the window's first one runs: it gets the worker first.
  std::vector<std::uint64_t> other;
  ASSERT_TRUE(pool->TrySubmit({[&order] { order.push_back(100); }}, &other));
  EXPECT_FALSE(pool->TrySubmit({[] {}}, &other));  // full: the window's slot plus that one
  release.set_value();
  pool->WaitDone(ids);
  pool->WaitDone(other);
  EXPECT_EQ(order, (std::vector<int>{0, 100, 1, 2, 3, 4}));
  EXPECT_EQ(pool->pending(), 0);
}

TEST(WorkerPoolAdmissionTest, WithdrawTakesBackTheBacklogAndPassesNoSlotToIt) {
  const auto pool = Pool(1, 2);
  Gate gate;
  std::vector<std::uint64_t> busy;
  ASSERT_TRUE(pool->TrySubmit({gate.Task()}, &busy));
  gate.WaitStarted();
  auto window = pool->TryAdmit(2);
  ASSERT_TRUE(window.has_value());
  std::atomic<int> ran{0};
  std::vector<std::uint64_t> ids;
  window->SubmitThrough(std::vector<WorkerPool::Task>(5, [&] { ++ran; }), &ids);
  EXPECT_EQ(pool->pending(), 3);
  // Two queued, three in the backlog: all five come back, none runs.
  EXPECT_EQ(pool->Withdraw(ids), 5);
  EXPECT_EQ(pool->pending(), 1);
  pool->WaitDone(ids);
  gate.Release();
  EXPECT_TRUE(pool->WaitIdle(std::chrono::steady_clock::now() + std::chrono::seconds(60)));
  EXPECT_EQ(ran.load(), 0);
}

TEST(WorkerPoolAdmissionTest, AWithdrawnQueuedTaskPassesItsSlotToTheBacklog) {
  const auto pool = Pool(1, 1);
  Gate gate;
  std::vector<std::uint64_t> busy;
  ASSERT_TRUE(pool->TrySubmit({gate.Task()}, &busy));
  gate.WaitStarted();
  auto window = pool->TryAdmit(1);
  ASSERT_TRUE(window.has_value());
  std::atomic<int> ran{0};
  std::vector<std::uint64_t> ids;
  window->SubmitThrough(std::vector<WorkerPool::Task>(3, [&] { ++ran; }), &ids);
  const std::vector<std::uint64_t> first{ids[0]};
  EXPECT_EQ(pool->Withdraw(first), 1);  // the queued one: its slot goes to the next
  EXPECT_EQ(pool->pending(), 2);
  gate.Release();
  pool->WaitDone(ids);
  EXPECT_EQ(ran.load(), 2);
  EXPECT_EQ(pool->pending(), 0);
}

// A task's completion runs once its slot is free again (what a reactor finishes on: a call that
// ended never still counts against admission), and never for a task that was withdrawn.
TEST(WorkerPoolTest, ATasksCompletionRunsOnceItsSlotIsFree) {
  const auto pool = Pool(1, 1);
  Gate gate;
  std::promise<int> pending_at_completion;
  std::atomic<int> completions{0};
  std::vector<std::uint64_t> busy, queued;
  ASSERT_TRUE(pool->TrySubmit({gate.Task()},
                             &busy, [&] {
                               ++completions;
                               pending_at_completion.set_value(pool->pending());
                             }));
  gate.WaitStarted();
  ASSERT_TRUE(pool->TrySubmit({[] {}}, &queued, [&] { ++completions; }));
  EXPECT_EQ(pool->Withdraw(queued), 1);
  gate.Release();
  EXPECT_EQ(pending_at_completion.get_future().get(), 0);  // its slot was already free
  EXPECT_TRUE(pool->WaitIdle(std::chrono::steady_clock::now() + std::chrono::seconds(60)));
  EXPECT_EQ(completions.load(), 1);  // the withdrawn task's never ran
}

// A caller that found the pool full is called back once a slot frees (no poll), and at once
// when there is room already.
TEST(WorkerPoolTest, NotifyWhenRoomCallsBackOnceASlotFrees) {
  const auto pool = Pool(1, 0);
  Gate gate;
  std::vector<std::uint64_t> ids;
  ASSERT_TRUE(pool->TrySubmit({gate.Task()}, &ids));
  gate.WaitStarted();
  EXPECT_FALSE(pool->HasRoom(1));
  std::promise<bool> room;
  pool->NotifyWhenRoom([&] { room.set_value(pool->HasRoom(1)); });
  auto called = room.get_future();
  EXPECT_EQ(called.wait_for(std::chrono::seconds(0)), std::future_status::timeout);
  gate.Release();
  EXPECT_TRUE(called.get());  // called once the task ended, with the slot free
  EXPECT_TRUE(pool->WaitIdle(std::chrono::steady_clock::now() + std::chrono::seconds(60)));
  bool at_once = false;
  pool->NotifyWhenRoom([&] { at_once = true; });
  EXPECT_TRUE(at_once);
}

}  // namespace
}  // namespace armbench::server
