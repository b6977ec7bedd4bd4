// TaskThread (task_thread.h): one long-lived thread that runs the tasks handed to it in order,
// hands back their results and exceptions, and runs what is still queued before it stops.
// No timing: every wait is on a future or a promise.
#include <gtest/gtest.h>

#include <future>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "omni_topo_slam/core/task_thread.h"

using namespace omni_topo_slam;

TEST(TaskThread, ReturnsEachTasksResult)
{
  TaskThread thread;
  std::future<int> answer = thread.run([] { return 6 * 7; });
  std::future<std::string> text = thread.run([] { return std::string("place"); });
  std::future<void> nothing = thread.run([] {});
  EXPECT_EQ(answer.get(), 42);
  EXPECT_EQ(text.get(), "place");
  nothing.get();  // does not throw
}

TEST(TaskThread, RunsTasksOneAfterTheOtherInTheOrderGiven)
{
  // The vector is only touched by the tasks, so it needs no lock if (and only if) they run one
  // at a time, on one thread.
  std::vector<int> order;
  std::vector<std::future<void>> done;
  {
    TaskThread thread;
    for (int i = 0; i < 100; ++i)
      done.push_back(thread.run([&order, i] { order.push_back(i); }));
    for (auto& d : done)
      d.get();
  }
  ASSERT_EQ(order.size(), 100u);
  for (int i = 0; i < 100; ++i)
    EXPECT_EQ(order[static_cast<std::size_t>(i)], i);
}

TEST(TaskThread, RunsEveryTaskOnOneThreadThatIsNotTheCaller)
{
  TaskThread thread;
  const std::thread::id first = thread.run([] { return std::this_thread::get_id(); }).get();
  EXPECT_NE(first, std::this_thread::get_id());
  for (int i = 0; i < 10; ++i)
    EXPECT_EQ(thread.run([] { return std::this_thread::get_id(); }).get(), first);
}

TEST(TaskThread, AnExceptionReachesTheFutureAndTheThreadGoesOn)
{
  TaskThread thread;
  std::future<int> failing = thread.run([]() -> int { throw std::runtime_error("task failed"); });
  std::future<int> next = thread.run([] { return 1; });
  try
  {
    failing.get();
    ADD_FAILURE() << "the task's exception did not reach its future";
  }
  catch (const std::runtime_error& e)
  {
    EXPECT_STREQ(e.what(), "task failed");
  }
  EXPECT_EQ(next.get(), 1);
  EXPECT_EQ(thread.run([] { return 2; }).get(), 2);
}

TEST(TaskThread, TakesMoveOnlyTasks)
{
  TaskThread thread;
  auto owned = std::make_unique<int>(5);
  std::future<int> result = thread.run([p = std::move(owned)] { return *p + 1; });
  EXPECT_EQ(result.get(), 6);
}

TEST(TaskThread, TheDestructorRunsTheTasksStillQueued)
{
  // The first task holds the thread until the gate opens, which happens once the destroying
  // thread is about to call the destructor: the other five are queued behind it then (unless the
  // destructor is slower to start than the gate to open; either way, each of them must run).
  std::promise<void> gate;
  std::shared_future<void> opened = gate.get_future().share();
  std::vector<int> ran;  // touched by the tasks only, then read after the destructor returned
  auto thread = std::make_unique<TaskThread>();
  std::future<void> held = thread->run([opened, &ran] {
    opened.wait();
    ran.push_back(0);
  });
  for (int i = 1; i <= 5; ++i)
    thread->run([&ran, i] { ran.push_back(i); });  // futures dropped: nobody waits for these
  std::promise<void> destroying;
  std::future<void> about_to_destroy = destroying.get_future();
  std::thread destroyer([&thread, &destroying] {
    destroying.set_value();
    thread.reset();
  });
  about_to_destroy.wait();
  gate.set_value();
  destroyer.join();  // the destructor returned: every task that will ever run has run
  EXPECT_EQ(ran, (std::vector<int>{ 0, 1, 2, 3, 4, 5 }));
  held.get();
}

TEST(TaskThread, TasksFromSeveralThreadsAllRunInEachSendersOrder)
{
  TaskThread thread;
  constexpr int kSenders = 4;
  constexpr int kTasks = 200;
  std::vector<std::vector<int>> seen(kSenders);  // touched by the task thread only
  std::vector<std::thread> senders;
  std::vector<std::vector<std::future<void>>> done(kSenders);
  for (int s = 0; s < kSenders; ++s)
    senders.emplace_back([&, s] {
      for (int i = 0; i < kTasks; ++i)
        done[static_cast<std::size_t>(s)].push_back(
            thread.run([&seen, s, i] { seen[static_cast<std::size_t>(s)].push_back(i); }));
    });
  for (auto& sender : senders)
    sender.join();
  for (auto& futures : done)
    for (auto& d : futures)
      d.get();
  for (int s = 0; s < kSenders; ++s)
  {
    const auto& got = seen[static_cast<std::size_t>(s)];
    ASSERT_EQ(got.size(), static_cast<std::size_t>(kTasks)) << "sender " << s;
    for (int i = 0; i < kTasks; ++i)
      EXPECT_EQ(got[static_cast<std::size_t>(i)], i) << "sender " << s;
  }
}
