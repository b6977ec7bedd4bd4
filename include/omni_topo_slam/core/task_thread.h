/**
 * @file task_thread.h
 * @brief One long-lived thread that runs tasks in the order they are given: what
 * std::async(std::launch::async, ...) does, without starting a thread per call.
 *
 * Why not std::async: OpenCV keeps the thread-local data of every thread that ever called
 * cv::parallel_for_ (which cv::resize, cv::cvtColor and others call inside) until the process
 * exits (opencv/opencv#23252). A new thread per frame thus leaves a few hundred bytes behind per
 * frame, for ever: most of the soak run's growth, before the Pipeline ran its side tasks here.
 */
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>

namespace omni_topo_slam
{
/** @brief A thread that runs the tasks handed to it one after the other. Thread-safe. */
class TaskThread
{
public:
  TaskThread();
  /// Runs the tasks still queued, then joins the thread.
  ~TaskThread();
  TaskThread(const TaskThread&) = delete;
  TaskThread& operator=(const TaskThread&) = delete;

  /**
   * @brief Queues `task`; its result (or the exception it throws) arrives through the future.
   * A task must not wait for a later task of the same thread.
   */
  template <typename F>
  std::future<std::invoke_result_t<F&>> run(F task)
  {
    using Result = std::invoke_result_t<F&>;
    // std::function needs a copyable callable; the packaged task itself is move-only.
    auto packaged = std::make_shared<std::packaged_task<Result()>>(std::move(task));
    std::future<Result> result = packaged->get_future();
    post([packaged] { (*packaged)(); });
    return result;
  }

private:
  void post(std::function<void()> job);
  void loop();

  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> jobs_;
  bool stopping_ = false;
  std::thread thread_;  ///< last: starts once the members it uses exist
};

}  // namespace omni_topo_slam
