#include "omni_topo_slam/core/task_thread.h"

namespace omni_topo_slam
{
TaskThread::TaskThread() : thread_(&TaskThread::loop, this)
{
}

TaskThread::~TaskThread()
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  ready_.notify_one();
  thread_.join();
}

void TaskThread::post(std::function<void()> job)
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  ready_.notify_one();
}

void TaskThread::loop()
{
  for (;;)
  {
    std::function<void()> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      ready_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
      if (jobs_.empty())
        return;  // stopping, and nothing left to run
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    job();  // a packaged task: its exception goes to its future
  }
}

}  // namespace omni_topo_slam
