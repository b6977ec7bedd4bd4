#include "omni_topo_slam/ros/frame_queue.h"

#include <stdexcept>

namespace omni_topo_slam_ros
{
FrameQueue::FrameQueue(std::size_t capacity) : capacity_(capacity)
{
  if (capacity == 0)
    throw std::invalid_argument("parameter 'queue_size' must be at least 1");
}

bool FrameQueue::push(QueuedFrame frame)
{
  bool dropped = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_)
      return false;
    if (frames_.size() >= capacity_)
    {
      frames_.pop_front();
      dropped = true;
    }
    frames_.push_back(std::move(frame));
  }
  ready_.notify_one();
  return dropped;
}

std::optional<QueuedFrame> FrameQueue::pop()
{
  std::unique_lock<std::mutex> lock(mutex_);
  ready_.wait(lock, [this] { return closed_ || !frames_.empty(); });
  if (closed_)
    return std::nullopt;
  QueuedFrame frame = std::move(frames_.front());
  frames_.pop_front();
  return frame;
}

void FrameQueue::close()
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    frames_.clear();
  }
  ready_.notify_all();
}

std::size_t FrameQueue::size() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return frames_.size();
}

bool StampThrottle::admit(double stamp)
{
  if (period_ <= 0.0)
    return true;
  const double slack = 0.1 * period_;
  const bool restart = !started_ || stamp < last_ || stamp - due_ > period_;
  last_ = stamp;
  if (!restart && stamp + slack < due_)
    return false;
  due_ = restart ? stamp + period_ : due_ + period_;
  started_ = true;
  return true;
}

}  // namespace omni_topo_slam_ros
