/**
 * @file stats.h
 * @brief Timing helpers: a scoped stage timer and a summary of per-stage figures over a run.
 */
#pragma once

#include <chrono>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "omni_topo_slam/core/types.h"

namespace omni_topo_slam
{
/** @brief Measures wall time from construction to stop() (or destruction) into a StageTimes. */
class StageTimer
{
public:
  StageTimer(StageTimes& times, std::string name);
  ~StageTimer();
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

  /// Records the elapsed time now; later calls do nothing. Returns the milliseconds recorded.
  double stop();

private:
  StageTimes& times_;
  std::string name_;
  std::chrono::steady_clock::time_point start_;
  bool stopped_ = false;
};

/// Milliseconds elapsed since `start`.
double msSince(std::chrono::steady_clock::time_point start);

/** @brief Collects per-frame StageTimes and prints median / mean / p95 / max per stage. */
class TimingSummary
{
public:
  void add(const StageTimes& times);
  std::size_t frames() const { return frames_; }
  /// Median of a stage over all frames that ran it (0 if none).
  double median(const std::string& stage) const;
  /// Median of the per-frame total.
  double medianTotal() const;
  /// Stage names in first-seen order.
  const std::vector<std::string>& stageNames() const { return order_; }
  /// A table with one row per stage (and the total), for humans.
  void print(std::ostream& os) const;

private:
  std::size_t frames_ = 0;
  std::vector<std::string> order_;
  std::map<std::string, std::vector<double>> samples_;
  std::vector<double> totals_;
};

/// The q-quantile (0..1) of `values` (copied); 0 for an empty vector.
double quantile(std::vector<double> values, double q);

}  // namespace omni_topo_slam
