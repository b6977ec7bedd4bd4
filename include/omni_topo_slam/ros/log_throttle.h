/**
 * @file log_throttle.h
 * @brief Throttling of repeated warnings per kind of problem, so one noisy problem does not
 * hide another (ROS_WARN_THROTTLE throttles per line of code).
 */
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>

namespace omni_topo_slam_ros
{
/** @brief Lets a message of each kind through at most once per period. Thread-safe. */
class LogThrottle
{
public:
  using Clock = std::chrono::steady_clock;

  explicit LogThrottle(double period_s) : period_(std::chrono::duration<double>(period_s)) {}

  /**
   * @brief True if a message of kind `key` may be logged at `now`.
   * @param suppressed set to the number of messages of that kind held back since the last one
   */
  bool allow(const std::string& key, std::int64_t& suppressed, Clock::time_point now = Clock::now());

  /// The kind of a message: its text with every run of digits replaced by '#' and every quoted
  /// text ('...' or "...") by '*', so "frame 12 is 256x155" and "frame 13 is 300x155" are one
  /// kind, "unsupported encoding 'x'" and "unsupported encoding 'y'" another, and "truncated
  /// image" a third. Quoted text is what the input chose (encodings, formats, frame names): a
  /// stream of ever new encodings stays one kind, throttled, and adds no key.
  static std::string kindOf(const std::string& message);

  /// Kinds remembered at most; beyond, the kind logged longest ago is forgotten (a backstop:
  /// kindOf keeps the kinds few).
  static constexpr std::size_t kMaxKinds = 256;
  /// Kinds remembered now.
  std::size_t size() const;

private:
  struct Entry
  {
    Clock::time_point last;
    std::int64_t suppressed = 0;
  };
  const std::chrono::duration<double> period_;
  mutable std::mutex mutex_;
  std::map<std::string, Entry> entries_;
};

}  // namespace omni_topo_slam_ros
