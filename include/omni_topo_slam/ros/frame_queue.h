/**
 * @file frame_queue.h
 * @brief The bounded hand-over between the image callback and the processing worker.
 *
 * Policy: when the queue is full the OLDEST waiting frame is dropped (and counted) so the worker
 * always processes the most recent images: for localisation a stale frame is worth less than a
 * fresh one. Frames keep the index they were given on arrival, so a drop leaves a gap in the
 * frame indices, never a shift.
 */
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>

#include <std_msgs/Header.h>

#include "omni_topo_slam/core/pipeline.h"

namespace omni_topo_slam_ros
{
/** @brief One converted image waiting for the worker. */
struct QueuedFrame
{
  omni_topo_slam::FrameInput input;               ///< image, stamp, frame index (pose: looked up later)
  std_msgs::Header header;                        ///< the image message's header
  std::chrono::steady_clock::time_point received; ///< arrival, for the latency figure
  std::uint64_t generation = 0;                   ///< map generation at arrival (see TopoSlamRos)
};

/** @brief A bounded FIFO that drops its oldest entry when full. Thread-safe. */
class FrameQueue
{
public:
  /// @throws std::invalid_argument if capacity is 0
  explicit FrameQueue(std::size_t capacity);

  /// Appends a frame; returns true if the oldest frame had to be dropped to make room.
  /// Frames pushed after close() are discarded (and not counted as dropped).
  bool push(QueuedFrame frame);

  /// Waits for a frame; nullopt once the queue is closed (pending frames are discarded).
  std::optional<QueuedFrame> pop();

  /// Wakes the waiting consumer; every later pop() returns nullopt.
  void close();

  std::size_t size() const;
  std::size_t capacity() const { return capacity_; }

private:
  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<QueuedFrame> frames_;
  bool closed_ = false;
};

}  // namespace omni_topo_slam_ros
