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

/// The q-quantile (0..1) of `values` (copied); 0 for an empty vector.
double quantile(std::vector<double> values, double q);

/**
 * @brief Collects per-frame StageTimes and prints median / mean / p95 / max per stage.
 *
 * "total" is the sum of a frame's stages. Stages can overlap (segmentation runs beside the
 * features), so the frame's elapsed time, when the caller measures it, is kept apart as "wall".
 */
class TimingSummary
{
public:
  void add(const StageTimes& times);
  /// As add(times), with the frame's elapsed wall time (ms).
  void add(const StageTimes& times, double wall_ms);
  std::size_t frames() const { return frames_; }
  /// Median of a stage over all frames that ran it (0 if none).
  double median(const std::string& stage) const;
  /// Median of the per-frame total.
  double medianTotal() const;
  /// Median of the per-frame wall time (0 if none was given).
  double medianWall() const { return quantile(walls_, 0.5); }
  /// Per-frame wall times in the order added.
  const std::vector<double>& walls() const { return walls_; }
  /// Stage names in first-seen order.
  const std::vector<std::string>& stageNames() const { return order_; }
  /// A table with one row per stage (and the total), for humans.
  void print(std::ostream& os) const;

private:
  std::size_t frames_ = 0;
  std::vector<std::string> order_;
  std::map<std::string, std::vector<double>> samples_;
  std::vector<double> totals_;
  std::vector<double> walls_;
};

}  // namespace omni_topo_slam
