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
  omni_topo_slam::FrameInput input;                ///< image, stamp, frame index (pose: looked up later)
  std_msgs::Header header;                         ///< the image message's header
  std::chrono::steady_clock::time_point received;  ///< arrival, for the latency figure
  std::uint64_t generation = 0;                    ///< map generation at arrival (see TopoSlamRos)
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

/**
 * @brief ~max_rate_hz: admits frames at most `rate_hz` times per second of image stamps.
 *
 * A frame is due one period after the last admitted one was due, less a tenth of a period for
 * jitter, so a 5 Hz camera with stamps a little early still gives every frame at max_rate_hz 5,
 * and a faster one gives no more than `rate_hz` on average. After a gap longer than a period (or
 * stamps going backwards: a looped bag) the next frame is admitted and the schedule restarts from
 * it, so a pause is never made up for by a burst. Stamps, not arrival times, so a bag played at
 * any speed gives the same frames. Not thread-safe (the node calls it under its input lock).
 */
class StampThrottle
{
public:
  /// @param rate_hz most frames per second (0 = admit all)
  explicit StampThrottle(double rate_hz) : period_(rate_hz > 0.0 ? 1.0 / rate_hz : 0.0) {}
  /// True if the frame stamped `stamp` (s) is to be processed; it then counts as admitted.
  bool admit(double stamp);

private:
  double period_;
  bool started_ = false;
  double due_ = 0.0;
  double last_ = 0.0;
};

}  // namespace omni_topo_slam_ros
