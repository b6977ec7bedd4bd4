/**
 * @file progress.h
 * @brief A one-line progress bar on stderr for long offline runs ("[#####.....] 120/400 ...").
 */
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace omni_topo_slam
{
/**
 * @brief Redraws at most a few times per second; silent when disabled and when stderr is not a
 * terminal (a log file or a pipe would collect every redraw).
 */
class ProgressBar
{
public:
  /// @param total number of steps (0 = unknown: counts without a bar)
  /// @param enabled false: never draws; true: draws if stderr is a terminal
  ProgressBar(std::size_t total, bool enabled);
  /// Whether it draws.
  bool enabled() const { return enabled_; }
  /// Shows `done` steps and a short status text.
  void update(std::size_t done, const std::string& status = "");
  /// Draws the final state and ends the line.
  void finish();

private:
  void draw(std::size_t done, const std::string& status);

  std::size_t total_;
  bool enabled_;
  std::size_t last_done_ = 0;
  std::string last_status_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace omni_topo_slam
